#include "sim/trajectory_ref.h"

#include <cmath>

#include <Eigen/Dense>

#include "controller/generated/runtime_params.h"
#include "controller/runtime/angles.h"
#include "controller/runtime/control_law.h"
#include "controller/runtime/friction_compensation.h"
#include "controller/runtime/guidance.h"
#include "model/linearize.h"
#include "model/params.h"

namespace twip::sim {

std::vector<firmware::TrajectoryPoint> FigureEight(const FigureEightSpec& spec, double x0,
                                                   double y0, double theta0) {
  namespace rt = controller::rt;
  namespace gen = controller::gen;
  const double dt = 0.005;
  const model::LinearSystem sys =
      model::DiscretizeZoh(model::LinearizeUpright(model::ModelKind::kC, model::Params{}), dt);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);  // c-d order (d, theta, alpha, ...)
  x(rt::kTheta) = theta0;
  double X = x0, Y = y0;
  double s = 0, t = 0;
  const double s_end = 2 * M_PI * spec.laps;
  std::vector<firmware::TrajectoryPoint> out;
  const int per_point = static_cast<int>(firmware::kTrajectoryTicks);
  double t_stop = -1;
  for (int k = 0;; ++k) {
    // The carrot and its heading (the path tangent).
    const double cx = x0 + spec.a * std::sin(s), cy = y0 + 0.5 * spec.a * std::sin(2 * s);
    const double tx = spec.a * std::cos(s), ty = spec.a * std::cos(2 * s);
    const float heading = static_cast<float>(std::atan2(ty, tx));
    const rt::PlanarPose carrot{static_cast<float>(cx), static_cast<float>(cy), heading};
    const rt::PlanarPose pose{static_cast<float>(X), static_cast<float>(Y),
                              static_cast<float>(x(rt::kTheta))};
    const rt::GuidanceResult g =
        rt::Guidance(rt::GuidanceParams{}, carrot, pose, static_cast<float>(x(rt::kVD)));
    float e[rt::kStates];
    for (int i = 0; i < rt::kStates; ++i) e[i] = static_cast<float>(-x(i));
    e[rt::kD] = g.e_d;
    e[rt::kTheta] = g.e_theta;
    rt::WheelVoltages u = rt::ControlLaw(gen::kK, e);
    u.u_R = std::fmax(-gen::kUBattery, std::fmin(gen::kUBattery, u.u_R));
    u.u_L = std::fmax(-gen::kUBattery, std::fmin(gen::kUBattery, u.u_L));
    if (k % per_point == 0) {
      const float r_W = gen::kRW, d_W = gen::kDW;
      const float w_R = rt::OmegaDeltaR(r_W, d_W, x(rt::kVAlpha), x(rt::kVD), x(rt::kVTheta));
      const float w_L = rt::OmegaDeltaL(r_W, d_W, x(rt::kVAlpha), x(rt::kVD), x(rt::kVTheta));
      const rt::WheelVoltages u_F = rt::FrictionCompensation(gen::kFriction, w_R, w_L);
      firmware::TrajectoryPoint p;
      p.n = static_cast<uint32_t>(out.size());
      p.x = static_cast<float>(X);
      p.y = static_cast<float>(Y);
      p.theta = static_cast<float>(x(rt::kTheta));
      p.alpha = static_cast<float>(x(rt::kAlpha));
      p.v_alpha = static_cast<float>(x(rt::kVAlpha));
      p.v_d = static_cast<float>(x(rt::kVD));
      p.v_theta = static_cast<float>(x(rt::kVTheta));
      p.i_R = static_cast<float>(x(rt::kIR));
      p.i_L = static_cast<float>(x(rt::kIL));
      p.u_R = u.u_R + u_F.u_R;
      p.u_L = u.u_L + u_F.u_L;
      out.push_back(p);
      if (t_stop >= 0 && t >= t_stop + spec.settle) break;
    }
    // (6.14) kinematics, then the linear model.
    X += dt * x(rt::kVD) * std::cos(x(rt::kTheta));
    Y += dt * x(rt::kVD) * std::sin(x(rt::kTheta));
    const Eigen::Vector2d uv(u.u_R, u.u_L);
    x = sys.A * x + sys.B * uv;
    t += dt;
    if (s < s_end) {
      s = std::fmin(s_end, s + dt * spec.omega * (1 - std::exp(-t / spec.tau)));
      if (s >= s_end) t_stop = t;
    }
  }
  return out;
}

}  // namespace twip::sim
