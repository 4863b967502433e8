// `twip linearize --source mujoco`: the MuJoCo twin linearized by finite
// differences around its upright equilibrium (sim/mujoco_linearize.h), with
// its continuous-time eigenvalues matched to the analytic c-model's.
#include <cmath>
#include <stdexcept>

#include "apps/cmd_linearize.h"
#include "apps/commands.h"
#include "sim/mujoco_linearize.h"
#include "sim/robot.h"

namespace twip::apps {
namespace {

nlohmann::json Complex(const std::complex<double>& z) { return {z.real(), z.imag()}; }

nlohmann::json MuJoCoLinearization(const LinearizeRequest& req) {
  if (req.model != "c") {
    throw std::invalid_argument("--source mujoco linearizes the twin, which has motor currents: "
                                "use --model c (the default)");
  }
  if (req.decoupled) {
    throw std::invalid_argument("--source mujoco gives the twin's full state; --decoupled applies "
                                "to the analytic models only");
  }
  // Linear friction, as the analytic linearization assumes (Section 3.3.1).
  sim::Twin twin(sim::LoadRobotVariant(DefaultScene(), sim::RobotVariant(DefaultScene(), {{"friction.coulomb", 0}})),
                 DefaultScene() + " (linear friction)");
  const sim::TwinLinearization lin = sim::LinearizeTwin(twin);
  model::LinearSystem sys;
  sys.states = lin.states;
  sys.inputs = lin.inputs;
  sys.A = lin.A;
  sys.B = lin.B;
  sys.dt = lin.dt;
  if (req.discrete_dt > 0) {
    // The twin's transition over the requested period with the input held (ZOH).
    const double ratio = req.discrete_dt / lin.dt;
    const long k = std::lround(ratio);
    if (k < 1 || std::abs(ratio - k) > 1e-9 * ratio) {
      throw std::invalid_argument("--discrete must be a multiple of the twin's physics step (" +
                                  std::to_string(lin.dt) + " s)");
    }
    Eigen::MatrixXd Ak = Eigen::MatrixXd::Identity(lin.A.rows(), lin.A.cols());
    Eigen::MatrixXd Bk = Eigen::MatrixXd::Zero(lin.B.rows(), lin.B.cols());
    for (long s = 0; s < k; ++s) {
      Bk = lin.A * Bk + lin.B;
      Ak = lin.A * Ak;
    }
    sys.A = Ak;
    sys.B = Bk;
    sys.dt = req.discrete_dt;
  }
  nlohmann::json j = LinearSystemToJson(sys);
  j["source"] = "mujoco";
  j["physics_dt"] = lin.dt;
  j["z_equilibrium"] = lin.z_equilibrium;
  nlohmann::json cont = nlohmann::json::array();
  for (int i = 0; i < lin.eigenvalues.size(); ++i) cont.push_back(Complex(lin.eigenvalues[i]));
  j["continuous_eigenvalues"] = cont;
  // Matched against the analytic c-model's forward and heading eigenvalues.
  const model::LinearSystem c = model::LinearizeUpright(model::ModelKind::kC, model::Params{});
  const model::DecoupledSystem dec = model::Decouple(model::ModelKind::kC, c);
  std::vector<std::pair<std::string, std::complex<double>>> analytic;
  const Eigen::VectorXcd fw = model::Eigenvalues(dec.forward.A), he = model::Eigenvalues(dec.heading.A);
  for (int i = 0; i < fw.size(); ++i) analytic.push_back({"forward", fw[i]});
  for (int i = 0; i < he.size(); ++i) analytic.push_back({"heading", he[i]});
  const sim::ModeComparison cmp = sim::MatchModes(lin, analytic);
  for (const auto& m : cmp.matched) {
    j["matched"].push_back({{"subsystem", m.label}, {"analytic", Complex(m.analytic)},
                            {"mujoco", Complex(m.mujoco)}, {"error", m.error},
                            {"dominant_state", m.dominant_state}});
  }
  for (const auto& e : cmp.extra) {
    j["extra"].push_back({{"mujoco", Complex(e.mujoco)}, {"dominant_state", e.dominant_state},
                          {"explanation", sim::ExplainExtraMode(e)}});
  }
  return j;
}

}  // namespace

void RegisterMuJoCoLinearizeSource() { RegisterLinearizeSource("mujoco", MuJoCoLinearization); }

}  // namespace twip::apps
