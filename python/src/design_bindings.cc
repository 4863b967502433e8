// twip._twip's linearizations and designs as numpy arrays
// (python/twip/_design.py): the analytic models of model/linearize.h as
// `twip linearize` gives them, the MuJoCo twin's (sim/mujoco_linearize.h, as
// `twip linearize --source mujoco`), the controller design of Chapter 5
// (controller/design.h, `twip design`) and the CQLKF's design (estimator/
// design.h), whose gains the firmware runs in float.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <string>
#include <tuple>

#include "bindings.h"
#include "controller/design.h"
#include "estimator/design.h"
#include "model/linearize.h"
#include "model/params.h"
#include "sim/mujoco_linearize.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace twip::python {
namespace {

nb::object Array(const Eigen::MatrixXd& M) { return nb::cast(Eigen::MatrixXd(M)); }
nb::object Array(const Eigen::VectorXd& v) { return nb::cast(Eigen::VectorXd(v)); }
nb::object Array(const Eigen::VectorXcd& v) { return nb::cast(Eigen::VectorXcd(v)); }

// One linear system: states, inputs, A, B, dt (0: continuous) and the
// eigenvalues of A (sorted by real part, then imaginary part).
nb::dict System(const model::LinearSystem& s) {
  nb::dict d;
  d["states"] = s.states;
  d["inputs"] = s.inputs;
  d["A"] = Array(s.A);
  d["B"] = Array(s.B);
  d["dt"] = s.dt;
  d["eigenvalues"] = Array(model::Eigenvalues(s.A));
  return d;
}

// `twip linearize --model M [--decoupled] [--discrete dt]`, Table A.1's robot.
nb::dict Linearize(const std::string& name, bool decoupled, double dt) {
  const model::ModelKind kind = model::ParseModelKind(name);
  const model::LinearSystem continuous = model::LinearizeUpright(kind, model::Params{});
  auto finish = [&](const model::LinearSystem& s) {
    nb::dict j = System(dt > 0 ? model::DiscretizeZoh(s, dt) : s);
    if (dt > 0) j["continuous_eigenvalues"] = Array(model::Eigenvalues(s.A));
    return j;
  };
  if (!decoupled) return finish(continuous);
  const model::DecoupledSystem d = model::Decouple(kind, continuous);
  nb::dict out;
  out["forward"] = finish(d.forward);
  out["heading"] = finish(d.heading);
  out["coupling_residual"] = d.coupling_residual;
  return out;
}

// `twip linearize --source mujoco [--discrete dt]`: discrete over the physics
// step, or over dt with the input held.
nb::dict LinearizeMujoco(const std::string& scene, double dt) {
  sim::TwinLinearization lin;
  {
    nb::gil_scoped_release nogil;
    lin = sim::LinearizeTwinLinearFriction(scene);
  }
  model::LinearSystem sys{lin.A, lin.B, lin.states, lin.inputs, lin.dt};
  if (dt > 0) {
    std::tie(sys.A, sys.B) = sim::HeldOver(lin, dt);
    sys.dt = dt;
  }
  nb::dict j = System(sys);
  j["physics_dt"] = lin.dt;
  j["continuous_eigenvalues"] = Array(lin.eigenvalues);
  j["z_equilibrium"] = lin.z_equilibrium;
  return j;
}

// `twip design`'s gains and models (without the domains of attraction).
nb::dict Design() {
  const controller::ControllerDesign d = controller::DesignController();
  nb::dict j;
  j["states"] = d.coupled.states;
  j["inputs"] = d.coupled.inputs;
  j["dt"] = d.inputs.dt;
  j["K"] = Array(d.K);
  j["K_Fw"] = Array(Eigen::MatrixXd(d.K_Fw));
  j["K_He"] = Array(Eigen::MatrixXd(d.K_He));
  j["coupled"] = System(d.coupled);
  j["forward"] = System(d.forward);
  j["heading"] = System(d.heading);
  j["closed_loop_eigenvalues"] = Array(model::Eigenvalues(d.ClosedLoop()));
  nb::dict residual;
  residual["forward"] = d.dare_residual_Fw;
  residual["heading"] = d.dare_residual_He;
  j["dare_residual"] = residual;
  return j;
}

// The CQLKF for a preset ("twin": the firmware's, "table_c2": the thesis's)
// with the weights of `weights` (Table C.2's names) over it.
nb::dict DesignEstimator(const std::string& preset, const nb::dict& weights) {
  if (preset != "twin" && preset != "table_c2") {
    throw nb::value_error(("estimator weights '" + preset + "': known presets are \"twin\" (the firmware's) "
                           "and \"table_c2\" (the thesis's Table C.2)").c_str());
  }
  estimator::EstimatorInputs in = preset == "twin" ? estimator::TwinTunedInputs() : estimator::EstimatorInputs{};
  for (const auto& [key, value] : weights) {
    estimator::EstimatorWeight(in, nb::cast<std::string>(key)) = nb::cast<double>(value);
  }
  const estimator::EstimatorDesign d = estimator::DesignEstimator(in);
  nb::dict j;
  j["states"] = d.lower.states;
  j["dt"] = in.dt;
  j["A_l"] = Array(d.lower.A);
  j["B_l"] = Array(d.lower.B);
  j["C_l"] = Array(d.C_l);
  j["Q_l"] = Array(d.Q_l);
  j["R_l"] = Array(d.R_l);
  j["P_l"] = Array(d.P_l);
  j["M_l"] = Array(d.M_l);
  j["dare_residual"] = d.dare_residual;
  j["m_theta"] = d.theta.m;
  j["p_theta"] = d.theta.p;
  j["sg_smooth"] = Array(d.sg_smooth);
  j["sg_derivative"] = Array(d.sg_derivative);
  nb::dict used;
  for (const std::string& n : estimator::EstimatorWeightNames()) used[n.c_str()] = estimator::EstimatorWeight(in, n);
  j["weights"] = used;
  return j;
}

}  // namespace

void BindDesign(nb::module_& m) {
  m.def("linearize", &Linearize, "model"_a, "decoupled"_a, "dt"_a);
  m.def("linearize_mujoco", &LinearizeMujoco, "scene"_a, "dt"_a);
  m.def("design", &Design);
  m.def("estimator_design", &DesignEstimator, "preset"_a, "weights"_a);
}

}  // namespace twip::python
