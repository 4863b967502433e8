// twip._twip: the C++ side of the Python package (python/twip/, docs/python.md).
// Scenarios are parsed by the same parser as `twip run`; runs and stepped
// loops are sim::RunClosedLoop and sim::ClosedLoop; the GIL is released
// while C++ runs and taken again only to call a Python controller.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "bindings.h"
#include "plugins/register.h"
#include "py_controllers.h"
#include "sim/closed_loop.h"
#include "sim/controllers.h"
#include "sim/encoder_lqr.h"
#include "sim/load.h"
#include "sim/output_file.h"
#include "sim/run.h"
#include "sim/run_files.h"
#include "sim/run_metrics.h"
#include "sim/run_scenario.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace twip::python {
namespace {

// A scenario as parsed, with its text and name for re-parsing with a seed.
struct Scenario {
  std::string text, path, data_dir;
  sim::RunScenario rs;
};

Scenario Parse(const std::string& text, const std::string& path, const std::string& data_dir, int64_t seed,
               double duration) {
  const std::string mjcf = data_dir + "/mjcf";
  Scenario s{text, path, data_dir, {}};
  s.rs = sim::ParseRunScenario(sim::OverrideScenarioText(text, path, seed, duration), path, mjcf + "/scene.xml",
                               mjcf);
  return s;
}

// The run's scenario with the controller chosen from Python: None (the
// scenario's own), a registered name, "voltages" (held terminal voltages)
// or a callable. `volts` receives the voltage controller.
sim::RunScenario WithController(const Scenario& sc, nb::handle controller,
                                std::shared_ptr<VoltageController>* volts) {
  sim::RunScenario rs = sc.rs;
  if (controller.is_none()) return rs;
  if (nb::isinstance<nb::str>(controller)) {
    const std::string name = nb::cast<std::string>(controller);
    if (name == "voltages") {
      if (!volts) throw nb::value_error("controller 'voltages' is set through Sim.set_voltages: use twip.Sim");
      rs.controller = name;
      rs.make_controller = [volts](const sim::ControllerSetup& s) {
        const auto* hal = dynamic_cast<const sim::FirmwareHal*>(s.hal);
        *volts = std::make_shared<VoltageController>(s.hal, hal ? hal->u_battery() : s.scenario->params.u_battery);
        return std::shared_ptr<firmware::Controller>(*volts);
      };
      return rs;
    }
    if (!sim::HasController(name)) {
      throw nb::value_error(("no controller '" + name + "' (known: " + sim::ControllerNamesText() +
                             ", voltages, or a Python callable)")
                                .c_str());
    }
    rs.controller = name;
    return rs;
  }
  if (!PyCallable_Check(controller.ptr())) {
    throw nb::type_error("controller must be None, a controller's name or a callable f(registers, rx_bytes)");
  }
  rs.controller = "python";
  nb::object f = nb::borrow(controller);
  rs.make_controller = [f](const sim::ControllerSetup& s) {
    return std::make_shared<CallableController>(s.hal, f);
  };
  return rs;
}

std::string SummaryText(const nlohmann::json& j) { return j.dump(); }

// Lets Ctrl-C stop a long run: every 200 ticks (1 s simulated) it takes the
// GIL and checks Python's signal handlers; their exception (KeyboardInterrupt)
// stops the run and comes out of Sim.step or twip.run.
class SignalCheck final : public sim::RunObserver {
 public:
  void OnTick(const sim::TickView& v) override {
    if (v.tick % 200 != 199) return;
    nb::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw nb::python_error();
  }
};

// A closed loop stepped from Python (twip.Sim).
class Loop {
 public:
  Loop(const Scenario& sc, nb::handle controller)
      : rs_(std::make_unique<sim::RunScenario>(WithController(sc, controller, &volts_))),
        metrics_(std::make_unique<sim::RunMetrics>()),
        loop_(std::make_unique<sim::ClosedLoop>(*rs_,
                                                std::vector<sim::RunObserver*>{metrics_.get(), &signals_})) {}
  ~Loop() {  // the loop (and a Python controller in it) before the scenario that holds its factory
    loop_.reset();
    rs_.reset();
  }

  int64_t Step(int64_t ticks) {
    if (ticks < 0) throw nb::value_error("step: ticks must be >= 0");
    if (failed_) {
      throw std::runtime_error("the run was stopped by an exception in its controller: reset() starts it again");
    }
    int64_t done = 0;
    try {
      nb::gil_scoped_release nogil;
      while (done < ticks && loop_->StepTick()) ++done;
      if (loop_->done()) loop_->Finish();
    } catch (...) {
      failed_ = true;
      throw;
    }
    return done;
  }

  void SetVoltages(double u_R, double u_L) {
    if (!volts_) throw nb::value_error("set_voltages needs Sim(scenario, controller=\"voltages\")");
    volts_->Set(u_R, u_L);
  }

  double time() const { return loop_->twin().data()->time; }
  int64_t ticks() const { return loop_->ticks(); }
  bool done() const { return loop_->done(); }

  nb::dict State() const {
    const sim::TrueState s = sim::ReadTrueState(loop_->twin(), loop_->true_d());
    nb::dict d;
    d["t"] = s.t;
    d["x"] = s.x;
    d["y"] = s.y;
    d["theta"] = s.theta;
    d["alpha"] = s.alpha;
    d["v_alpha"] = s.v_alpha;
    d["d"] = s.d;
    d["v_d"] = s.v_d;
    d["v_theta"] = s.v_theta;
    d["i_R"] = s.i_R;
    d["i_L"] = s.i_L;
    return d;
  }

  nb::dict Registers() const {
    return RegistersDict(loop_->hal().Imu(), loop_->hal().Encoders());
  }

  nb::tuple Duties() const { return nb::make_tuple(loop_->hal().duty_R(), loop_->hal().duty_L()); }

  nb::object Mode() const {
    const firmware::Firmware* fw = loop_->firmware();
    if (!fw) return nb::none();
    return nb::int_(static_cast<int>(fw->mode()));
  }

  std::string Summary() const { return SummaryText(sim::RunSummaryJson(*loop_, metrics_->Summary(*loop_))); }
  std::string controller() const { return rs_->controller; }

 private:
  std::shared_ptr<VoltageController> volts_;
  std::unique_ptr<sim::RunScenario> rs_;
  std::unique_ptr<sim::RunMetrics> metrics_;
  SignalCheck signals_;
  std::unique_ptr<sim::ClosedLoop> loop_;
  bool failed_ = false;
};

std::string Run(const Scenario& sc, nb::handle controller, const std::string& out) {
  const sim::RunScenario rs = WithController(sc, controller, nullptr);
  nlohmann::json j;
  SignalCheck signals;
  {
    nb::gil_scoped_release nogil;
    sim::RunClosedLoop(rs, out, {&signals}, &j);
  }
  return SummaryText(j);
}

}  // namespace

void BindBatch(nb::module_& m);  // vector.cc: the twins of the Gymnasium environments

}  // namespace twip::python

NB_MODULE(_twip, m) {
  using namespace twip;
  using python::Loop;
  using python::Scenario;
  m.doc() = "The C++ side of the twip package (docs/python.md).";
  m.attr("source_dir") = TWIP_SOURCE_DIR;
  // Into the process's one libmujoco (the `mujoco` package's): the scenes load
  // in mujoco.MjModel too.
  plugins::RegisterPlugins();
  nb::exception<sim::ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  nb::exception<sim::LoadError>(m, "ModelError", PyExc_ValueError);
  nb::exception<sim::OutputError>(m, "OutputError", PyExc_OSError);

  nb::class_<Scenario>(m, "Scenario")
      .def_ro("text", &Scenario::text)
      .def_ro("path", &Scenario::path)
      .def_ro("data_dir", &Scenario::data_dir)
      .def_prop_ro("duration", [](const Scenario& s) { return s.rs.base.duration; })
      .def_prop_ro("seed", [](const Scenario& s) { return s.rs.base.seed; })
      .def_prop_ro("model", [](const Scenario& s) { return s.rs.base.model; })
      .def_prop_ro("controller", [](const Scenario& s) { return s.rs.controller; });
  m.def("parse_scenario", &python::Parse, "text"_a, "path"_a, "data_dir"_a, "seed"_a = -1, "duration"_a = -1.0);
  m.def("run", &python::Run, "scenario"_a, "controller"_a.none(), "out"_a);
  m.def("controller_names", &sim::ControllerNames);
  m.def("remove_run_outputs", [](const std::string& dir) { sim::RemoveRunOutputs(dir); }, "dir"_a);
  m.def("encoder_lqr_gain", [](double dt) {
    const Eigen::Matrix<double, 2, 6> K = sim::EncoderLqr::Design(dt);
    std::vector<std::vector<double>> rows(2, std::vector<double>(6));
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 6; ++j) rows[i][j] = K(i, j);
    return rows;
  }, "dt"_a);

  nb::class_<Loop>(m, "Loop")
      .def(nb::init<const Scenario&, nb::handle>(), "scenario"_a, "controller"_a.none())
      .def("step", &Loop::Step, "ticks"_a)
      .def("set_voltages", &Loop::SetVoltages, "u_R"_a, "u_L"_a)
      .def_prop_ro("time", &Loop::time)
      .def_prop_ro("ticks", &Loop::ticks)
      .def_prop_ro("done", &Loop::done)
      .def_prop_ro("state", &Loop::State)
      .def_prop_ro("registers", &Loop::Registers)
      .def_prop_ro("duties", &Loop::Duties)
      .def_prop_ro("mode", &Loop::Mode)
      .def_prop_ro("controller", &Loop::controller)
      .def("summary", &Loop::Summary);
  python::BindBatch(m);
  python::BindRollout(m);
  python::BindMujoco(m);
  python::BindDesign(m);
#ifdef TWIP_HAVE_RENDER
  python::BindRender(m);
#endif
}
