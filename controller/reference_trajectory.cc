#include "controller/reference_trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "model/integrators.h"
#include "trajectory/problem.h"

namespace twip::controller {
namespace {

using C = model::CModel;

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }  // [-pi, pi]

void Validate(const FigureEightOptions& o) {
  auto in = [](double v, double lo, double hi) { return v > lo && v <= hi; };
  if (!in(o.half_width, 0, 10) || !in(o.half_height, 0, 10))
    throw std::invalid_argument("figure eight: half_width and half_height must be in (0, 10] m");
  if (!(o.period > 0) || !(o.ramp >= 0) || !(o.duration > 0))
    throw std::invalid_argument("figure eight: period and duration must be > 0, ramp >= 0");
  if (!in(o.dt, 0, 0.1) || o.substeps < 1 || !(o.approach_radius > 0))
    throw std::invalid_argument("figure eight: dt in (0, 0.1] s, substeps >= 1, approach_radius > 0");
}

// The eight stands in for an optimal trajectory, so it must keep the
// trajectory limits of Section 4.2 on the input, the currents and the tilt,
// (c-i), (c-iii) and (c-iv): the quantities whose share of the limits the
// command governor's allocations account for ((5.48)-(5.50), (5.57)-(5.59)).
// A fast eight or a short ramp makes the tracking law tilt and drive harder
// than any trajectory the controller was designed for (the share nu of the
// dynamic allocation nears 1, eta_L of (5.60) nears 0). The heading rate
// (c-v) enters no DoA and is not checked.
void CheckEightWithinLimits(const trajectory::Trajectory& r, const FigureEightOptions& o) {
  AllocationLimits a;
  a.dt = r.dt;
  const TrajectoryCheck c =
      CheckTrajectory(r, TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits(), a);
  const trajectory::TrajectoryLimits lim;
  struct Limit {
    const char* what;
    double worst, max, scale;  // scale: SI to the unit printed
    const char* unit;
    int k;
  };
  const Limit limits[] = {
      {"(c-i) |u|", c.max_u, lim.u_max, 1, "V", c.max_u_step},
      {"(c-iii) |i|", c.max_i, lim.i_max, 1, "A", c.max_i_step},
      {"(c-iv) |alpha|", c.max_alpha, lim.alpha_max, 180 / M_PI, "deg", c.max_alpha_step}};
  std::string beyond;
  for (const Limit& l : limits) {
    if (l.worst <= l.max) continue;
    char part[160];
    std::snprintf(part, sizeof part, "%s%s = %.3g %s at t = %.3f s (limit %.3g %s)",
                  beyond.empty() ? "" : ", ", l.what, l.worst * l.scale, l.unit,
                  static_cast<double>(l.k) * r.dt, l.max * l.scale, l.unit);
    beyond += part;
  }
  if (beyond.empty()) return;
  char head[160];
  std::snprintf(head, sizeof head,
                "figure eight (half_width %g m, half_height %g m, period %g s, ramp %g s): ",
                o.half_width, o.half_height, o.period, o.ramp);
  throw std::invalid_argument(head + ("its reference goes beyond the trajectory limits of "
                                      "Section 4.2: " + beyond +
                                      "; a longer period or ramp, or a smaller eight, asks less"));
}

}  // namespace

KinematicPose FigureEightPose(const FigureEightOptions& o, double t) {
  // Phase s(t) with rate s' = w sigma(t / ramp), sigma the quintic smoothstep
  // 10 tau^3 - 15 tau^4 + 6 tau^5 (rate and its first two derivatives start
  // at zero: the robot starts from rest without a jerk step).
  const double w = 2.0 * M_PI / o.period;
  double s, s_dot;
  if (o.ramp > 0 && t < o.ramp) {
    const double tau = std::max(0.0, t / o.ramp);
    const double t3 = tau * tau * tau;
    s_dot = w * t3 * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    s = w * o.ramp * t3 * tau * (2.5 - 3.0 * tau + tau * tau);
  } else {
    s_dot = w;
    s = w * (0.5 * o.ramp + (t - o.ramp));
  }
  const double A = o.half_width, B = o.half_height;
  const double xs = A * std::cos(s), ys = 2.0 * B * std::cos(2.0 * s);        // d/ds
  const double xss = -A * std::sin(s), yss = -4.0 * B * std::sin(2.0 * s);  // d2/ds2
  KinematicPose p;
  p.x = A * std::sin(s);
  p.y = B * std::sin(2.0 * s);
  // The tangent never vanishes (xs = 0 only where ys = -2B); heading
  // continuous in s: atan2 with the branch cut moved off the path's turns.
  p.theta = std::atan2(ys, xs);
  if (xs < 0.0 && ys >= 0.0) p.theta -= 2.0 * M_PI;
  const double speed_s = std::hypot(xs, ys);
  p.v = speed_s * s_dot;
  p.omega = (xs * yss - ys * xss) / (speed_s * speed_s) * s_dot;
  return p;
}

trajectory::Trajectory GenerateFigureEight(const ControllerDesign& d, const FigureEightOptions& o) {
  Validate(o);
  const model::Params& p = d.params;
  const model::CModel model(p, model::ModelOptions{/*coulomb_friction=*/true});
  const double u_coulomb = CoulombCompensationVoltage(p);  // (5.6)
  trajectory::Trajectory r;
  r.name = "figure_eight";
  r.dt = o.dt;
  const long rows = std::lround(o.duration / o.dt) + 1;
  C::State x = C::State::Zero();
  const KinematicPose p0 = FigureEightPose(o, 0.0);
  x(C::kXB) = p0.x;
  x(C::kYB) = p0.y;
  x(C::kTheta) = p0.theta;
  r.X.resize(C::kStates, rows);
  r.U.resize(2, rows);
  for (long k = 0; k < rows; ++k) {
    const KinematicPose ref = FigureEightPose(o, static_cast<double>(k) * o.dt);
    // Tracking law: the LQR (5.24) on the along-track error and on the
    // heading error plus the lateral error over R, which is (5.13)-(5.15)
    // for small errors at speed (Delta_Z Delta_d / R -> e_lat / R), with
    // the friction compensation (5.6). c-d error order (d, theta, alpha,
    // v_alpha, v_d, v_theta, i_R, i_L).
    const double ex = ref.x - x(C::kXB), ey = ref.y - x(C::kYB), th = x(C::kTheta);
    const double e_along = std::cos(th) * ex + std::sin(th) * ey;
    const double e_lat = -std::sin(th) * ex + std::cos(th) * ey;
    Eigen::Matrix<double, 8, 1> e;
    e << e_along, Wrap(ref.theta - th) + e_lat / o.approach_radius, -x(C::kAlpha),
        -x(C::kVAlpha), ref.v - x(C::kVD), ref.omega - x(C::kVTheta), -x(C::kIR), -x(C::kIL);
    Eigen::Vector2d u = d.K * e;
    u(0) += u_coulomb * std::tanh(p.d_0 * model::OmegaDeltaR(p, x(C::kVAlpha), x(C::kVD), x(C::kVTheta)));
    u(1) += u_coulomb * std::tanh(p.d_0 * model::OmegaDeltaL(p, x(C::kVAlpha), x(C::kVD), x(C::kVTheta)));
    u = u.cwiseMax(-p.u_battery).cwiseMin(p.u_battery);
    r.X.col(k) = x;
    r.U.col(k) = u;
    x = model::RkStepModel(model::RkScheme::kRk4, model, x, u, o.dt, o.substeps);
  }
  CheckEightWithinLimits(r, o);
  return r;
}

TrajectoryCheck CheckTrajectory(const trajectory::Trajectory& r, const DoaLimits& sal,
                                const DoaLimits& dal, const AllocationLimits& a) {
  if (r.rows() < 1) throw std::invalid_argument("trajectory '" + r.name + "' has no rows");
  if (std::abs(r.dt - a.dt) > 1e-9)
    throw std::invalid_argument("trajectory '" + r.name + "': dt_s = " + std::to_string(r.dt) +
                                " s, but (5.71) is per controller step of " +
                                std::to_string(a.dt) + " s: resample the trajectory to it");
  TrajectoryCheck c;
  std::vector<double> u_R, u_L, alpha, i_R, i_L;
  for (int k = 0; k < r.rows(); ++k) {
    const C::State x = r.X.col(k);
    const Eigen::Vector2d u = r.U.col(k);
    u_R.push_back(u(0));
    u_L.push_back(u(1));
    alpha.push_back(x(C::kAlpha));
    i_R.push_back(x(C::kIR));
    i_L.push_back(x(C::kIL));
    auto update = [k](double v, double& max, int& step) {
      if (v > max) max = v, step = k;
    };
    update(u.cwiseAbs().maxCoeff(), c.max_u, c.max_u_step);
    update(std::max(std::abs(x(C::kIR)), std::abs(x(C::kIL))), c.max_i, c.max_i_step);
    update(std::abs(x(C::kAlpha)), c.max_alpha, c.max_alpha_step);
    c.max_v_d = std::max(c.max_v_d, std::abs(x(C::kVD)));
    c.max_v_theta = std::max(c.max_v_theta, std::abs(x(C::kVTheta)));
  }
  c.sal_u_C = a.u_battery - a.u_F_max - c.max_u;  // (5.48)
  c.sal_e_i = a.i_lim - a.i_F_max - c.max_i;      // (5.49)
  c.sal_e_alpha = a.alpha_lim - c.max_alpha;      // (5.50)
  c.sal_ok = sal.u_C <= c.sal_u_C && sal.e_i <= c.sal_e_i && sal.e_alpha <= c.sal_e_alpha;
  const std::vector<double> nu = AllocationShare(dal, u_R, u_L, alpha, i_R, i_L);
  c.max_nu = *std::max_element(nu.begin(), nu.end());
  c.required_beta = RequiredDecayRate(nu, &c.required_beta_step);
  c.beta = dal.beta;
  c.dal_ok = c.required_beta <= c.beta && c.required_beta < 1.0;
  return c;
}

}  // namespace twip::controller
