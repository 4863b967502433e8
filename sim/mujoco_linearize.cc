#include "sim/mujoco_linearize.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sim/load.h"
#include "sim/robot.h"

namespace twip::sim {

TwinLinearization LinearizeTwinLinearFriction(const std::string& scene) {
  Twin twin(LoadRobotVariant(scene, RobotVariant(scene, {{"friction.coulomb", 0}})), scene + " (linear friction)");
  return LinearizeTwin(twin);
}

std::pair<Eigen::MatrixXd, Eigen::MatrixXd> HeldOver(const TwinLinearization& lin, double period) {
  const double ratio = period / lin.dt;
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
  return {Ak, Bk};
}

TwinLinearization LinearizeTwin(Twin& twin, double settle) {
  mjModel* m = twin.model();
  mjData* d = twin.data();
  twin.ResetUpright(0.0);
  twin.SetVoltages(0, 0);
  while (d->time < settle) twin.Step();
  mju_zero(d->qvel, m->nv);
  mju_zero(d->act, m->na);
  mju_zero(d->qacc_warmstart, m->nv);
  mj_forward(m, d);

  TwinLinearization lin;
  lin.dt = m->opt.timestep;
  lin.z_equilibrium = d->qpos[twin.layout().z];
  for (int j = 0; j < m->njnt; ++j) lin.states.push_back(mj_id2name(m, mjOBJ_JOINT, j));
  for (int j = 0; j < m->njnt; ++j) lin.states.push_back(std::string("v_") + mj_id2name(m, mjOBJ_JOINT, j));
  lin.states.push_back("i_R");
  lin.states.push_back("i_L");
  lin.inputs = {"u_R", "u_L"};
  const int nx = 2 * m->nv + m->na;
  // MuJoCo writes row-major arrays; Eigen's default is column-major.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A(nx, nx), B(nx, m->nu);
  constexpr double kEps = 1e-6;  // FD perturbation: states are O(1) in SI units
  mjd_transitionFD(m, d, kEps, /*flg_centered=*/1, A.data(), B.data(), nullptr, nullptr);
  lin.A = A;
  lin.B = B;
  // Order: MuJoCo's tangent state is (dq, dv, act) with dq in joint order, as names above.
  Eigen::EigenSolver<Eigen::MatrixXd> es(lin.A);
  lin.eigenvalues.resize(nx);
  for (int i = 0; i < nx; ++i) lin.eigenvalues[i] = std::log(es.eigenvalues()[i]) / lin.dt;
  lin.eigenvectors = es.eigenvectors();
  return lin;
}

namespace {

std::string Dominant(const TwinLinearization& lin, int mode) {
  int best = 0;
  double best_abs = -1;
  for (int r = 0; r < lin.eigenvectors.rows(); ++r) {
    const double a = std::abs(lin.eigenvectors(r, mode));
    if (a > best_abs) {
      best_abs = a;
      best = r;
    }
  }
  return lin.states[best];
}

}  // namespace

namespace {

// Forward or heading: the forward modes move both wheels alike, the heading
// modes in opposition (the decoupling (3.118)-(3.124)).
enum class ModeClass { kForward, kHeading };

ModeClass Classify(const TwinLinearization& lin, int mode) {
  auto at = [&](const char* name) {
    for (size_t r = 0; r < lin.states.size(); ++r) {
      if (lin.states[r] == name) return lin.eigenvectors(static_cast<int>(r), mode);
    }
    return std::complex<double>(0);
  };
  const double sym = std::abs(at("v_wheel_R") + at("v_wheel_L")) + std::abs(at("i_R") + at("i_L")) +
                     std::abs(at("v_alpha")) + std::abs(at("v_x"));
  const double anti = std::abs(at("v_wheel_R") - at("v_wheel_L")) + std::abs(at("i_R") - at("i_L")) +
                      std::abs(at("v_theta"));
  return sym >= anti ? ModeClass::kForward : ModeClass::kHeading;
}

}  // namespace

ModeComparison MatchModes(const TwinLinearization& lin,
                          const std::vector<std::pair<std::string, std::complex<double>>>& analytic) {
  const int n = static_cast<int>(lin.eigenvalues.size());
  std::vector<bool> used(n, false);
  ModeComparison out;
  constexpr double kZero = 1e-6;  // [1/s] an analytic eigenvalue this small is an integrator
  for (const auto& [label, lambda] : analytic) {
    const bool is_zero = std::abs(lambda) < kZero;
    const bool want_heading = label.rfind("heading", 0) == 0;
    int best = -1;
    double best_err = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      if (used[i]) continue;
      // Zero modes form one degenerate eigenspace (x, y, theta, wheel angles):
      // any of them is the counterpart of an analytic integrator.
      if (!is_zero && Classify(lin, i) != (want_heading ? ModeClass::kHeading : ModeClass::kForward)) {
        continue;
      }
      const double err = is_zero ? std::abs(lin.eigenvalues[i])
                                 : std::abs(lin.eigenvalues[i] - lambda) / std::abs(lambda);
      if (err < best_err) {
        best_err = err;
        best = i;
      }
    }
    ModeMatch mm{label, lambda, {}, best_err, ""};
    if (best >= 0) {
      used[best] = true;
      mm.mujoco = lin.eigenvalues[best];
      mm.dominant_state = Dominant(lin, best);
    }
    out.matched.push_back(mm);
  }
  for (int i = 0; i < n; ++i) {
    if (used[i]) continue;
    out.extra.push_back({"extra", {}, lin.eigenvalues[i], 0, Dominant(lin, i)});
  }
  return out;
}

std::string ExplainExtraMode(const ModeMatch& e) {
  const std::string& s = e.dominant_state;
  const double re = e.mujoco.real();
  if (std::abs(e.mujoco) < 1e-3) {
    return "integrator of " + s + " (a position the dynamics do not depend on)";
  }
  if (s == "z" || s == "v_z") return "contact normal compliance (axle height on the soft contact)";
  if (s == "y" || s == "v_y") return "lateral friction compliance of the tyre contacts (no side slip, (3.45))";
  if (re < -100) {
    // Fast and damped, in the wheel/body/heading velocities: the soft friction
    // constraints of the tyres let the contact points creep for a few ms.
    return "rolling-constraint compliance of the soft tyre contacts ((3.44)), dominated by " + s;
  }
  return "mode dominated by " + s;
}

}  // namespace twip::sim
