// twip._twip's route to the `mujoco` package (python/twip/_mujoco.py): the
// model of the robot a scenario (or one run of its rollout) simulates,
// compiled by the twin (sim::MakeTwin) and handed over as MuJoCo's binary
// model format, which mujoco.MjModel reads back to the same bits; and the
// twin's own open-loop drive of that model, the C++ side of the test that
// both step alike.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "bindings.h"
#include "sim/closed_loop.h"
#include "sim/rollout.h"
#include "sim/run_scenario.h"
#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace twip::python {
namespace {

// The run's scenario: the scenario itself (run < 0; a rollout's sections
// aside) or run `run` of its rollout.
sim::RunScenario RobotScenario(const std::string& text, const std::string& path, const std::string& data_dir,
                               int64_t seed, int64_t run) {
  if (run >= 0) return sim::PrepareRun(Spec(text, path, data_dir, seed), static_cast<uint64_t>(run)).scenario;
  nlohmann::json j = sim::ParseScenarioObject(sim::OverrideScenarioText(text, path, seed, -1), path);
  j.erase("randomize");
  j.erase("success");
  const std::string mjcf = data_dir + "/mjcf";
  return sim::ParseRunScenario(j.dump(), path, mjcf + "/scene.xml", mjcf);
}

// The model as an MJB buffer (mj_saveModel), and the file it came from.
nb::tuple ModelBinary(const std::string& text, const std::string& path, const std::string& data_dir, int64_t seed,
                      int64_t run) {
  const sim::RunScenario rs = RobotScenario(text, path, data_dir, seed, run);
  sim::Twin twin = sim::MakeTwin(rs);
  std::string buffer(static_cast<size_t>(mj_sizeModel(twin.model())), '\0');
  mj_saveModel(twin.model(), nullptr, buffer.data(), static_cast<int>(buffer.size()));
  return nb::make_tuple(nb::bytes(buffer.data(), buffer.size()), rs.base.model);
}

std::vector<double> Copy(const mjtNum* x, int n) { return std::vector<double>(x, x + n); }

// The twin (sim::Twin) of that robot from its start (reset, mj_forward),
// `steps` physics steps at held terminal voltages: its time, qpos, qvel,
// act and sensordata after them.
nb::dict Drive(const std::string& text, const std::string& path, const std::string& data_dir, int64_t seed,
               int64_t run, double u_R, double u_L, int64_t steps) {
  sim::Twin twin = sim::MakeTwin(RobotScenario(text, path, data_dir, seed, run));
  {
    nb::gil_scoped_release nogil;
    twin.SetVoltages(u_R, u_L);
    for (int64_t k = 0; k < steps; ++k) twin.Step();
  }
  const mjModel* m = twin.model();
  const mjData* d = twin.data();
  nb::dict out;
  out["time"] = d->time;
  out["qpos"] = Copy(d->qpos, m->nq);
  out["qvel"] = Copy(d->qvel, m->nv);
  out["act"] = Copy(d->act, m->na);
  out["sensordata"] = Copy(d->sensordata, m->nsensordata);
  return out;
}

}  // namespace

void BindMujoco(nb::module_& m) {
  m.def("robot_model_mjb", &ModelBinary, "text"_a, "path"_a, "data_dir"_a, "seed"_a, "run"_a);
  m.def("twin_drive", &Drive, "text"_a, "path"_a, "data_dir"_a, "seed"_a, "run"_a, "u_R"_a, "u_L"_a, "steps"_a);
}

}  // namespace twip::python
