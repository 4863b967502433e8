// CheckSolution: the constraints of (4.4) recomputed in double precision with
// model::CModel and model::RkStep (or model::VariationalIntegrator),
// independently of the symbolic copy.
#include <algorithm>
#include <cmath>
#include <optional>

#include "model/energy.h"  // gq::
#include "model/variational.h"

#include "trajectory/optimizer.h"

namespace twip::trajectory {

namespace {
double Excess(double value, double limit) { return std::max(0.0, std::abs(value) - limit); }
}  // namespace

double Residuals::Max() const {
  return std::max({dynamics, input, input_rate, current, tilt, heading_rate, boundary, checkpoints,
                   equality});
}

nlohmann::json Residuals::ToJson() const {
  return {{"dynamics", dynamics},         {"input_V", input},
          {"input_rate_V_per_step", input_rate}, {"current_A", current},
          {"tilt_rad", tilt},             {"heading_rate_rad_s", heading_rate},
          {"boundary", boundary},         {"checkpoints", checkpoints},
          {"equality", equality},         {"energy_J", energy_J}};
}

Residuals CheckSolution(const Problem& p, const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                        const model::Params& params, const model::ModelOptions& mo) {
  using C = model::CModel;
  const int N = p.steps;
  if (X.rows() != C::kStates || X.cols() != N + 1 || U.rows() != 2 || U.cols() != N) {
    throw std::invalid_argument("CheckSolution: X must be 9 x (N+1) and U 2 x N");
  }
  const C m(params, mo);
  using Aug = Eigen::Matrix<double, C::kStates + 1, 1>;
  // (4.2): the state with the input energy appended.
  auto f_aug = [&m](const Aug& z, const Eigen::Vector2d& u) {
    const C::State x = z.head<C::kStates>();
    Aug dz;
    dz.head<C::kStates>() = m.Derivative(x, u);
    dz(C::kStates) = m.InputPower(x, u);
    return dz;
  };
  // The variational scheme: Newton's method on the full discrete equations
  // (8 coordinates, 3 multipliers), started afresh from each x[k] (wheel
  // angles and charges 0); the charge increments give the energy.
  std::optional<model::VariationalIntegrator> vi;
  if (p.c_scheme.variational) vi.emplace(params, mo, p.dt);
  Residuals r;
  const TrajectoryLimits& l = p.limits;
  const double du_max = l.du_max_per_s * p.dt;
  for (int k = 0; k < N; ++k) {
    const Eigen::Vector2d u = U.col(k);
    if (vi) {
      const model::VariationalIntegrator::DiscreteState s1 = vi->Step(vi->Initialize(X.col(k)), u);
      r.dynamics = std::max(r.dynamics, (vi->ToState(s1) - X.col(k + 1)).cwiseAbs().maxCoeff());
      r.energy_J += u(0) * s1.q(model::gq::kQR) + u(1) * s1.q(model::gq::kQL);
    } else {
      Aug z = Aug::Zero();
      z.head<C::kStates>() = X.col(k);
      const Aug z1 = model::RkStep(p.c_scheme.scheme, f_aug, z, u, p.dt, p.c_scheme.substeps);
      r.dynamics =
          std::max(r.dynamics, (z1.head<C::kStates>() - X.col(k + 1)).cwiseAbs().maxCoeff());
      r.energy_J += z1(C::kStates);
    }
    r.input = std::max({r.input, Excess(U(0, k), l.u_max), Excess(U(1, k), l.u_max)});
    const Eigen::Vector2d prev = k > 0 ? Eigen::Vector2d(U.col(k - 1)) : Eigen::Vector2d::Zero();
    r.input_rate = std::max({r.input_rate, Excess(U(0, k) - prev(0), du_max),
                             Excess(U(1, k) - prev(1), du_max)});
  }
  r.input_rate = std::max({r.input_rate, Excess(U(0, N - 1), du_max), Excess(U(1, N - 1), du_max)});
  for (int k = 0; k <= N; ++k) {
    r.current = std::max({r.current, Excess(X(C::kIR, k), l.i_max), Excess(X(C::kIL, k), l.i_max)});
    r.tilt = std::max(r.tilt, Excess(X(C::kAlpha, k), l.alpha_max));
    r.heading_rate = std::max(r.heading_rate, Excess(X(C::kVTheta, k), l.v_theta_max));
  }
  r.boundary = std::max((X.col(0) - p.initial).cwiseAbs().maxCoeff(),
                        (X.col(N) - p.final).cwiseAbs().maxCoeff());
  for (const Checkpoint& c : p.checkpoints) {
    r.checkpoints = std::max({r.checkpoints, std::abs(X(C::kXB, c.k) - c.x_B),
                              std::abs(X(C::kYB, c.k) - c.y_B),
                              std::abs(X(C::kTheta, c.k) - c.theta)});
  }
  for (const EqualityGroup& g : p.equality) {
    for (size_t j = 1; j < g.k.size(); ++j) {
      r.equality = std::max(r.equality, (X.col(g.k[0]) - X.col(g.k[j])).cwiseAbs().maxCoeff());
    }
  }
  return r;
}

}  // namespace twip::trajectory
