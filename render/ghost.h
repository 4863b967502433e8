// The ghost: the analytic c-model (model/models.h, (3.60)) run alongside the
// twin with the same terminal voltages, as a MuJoCo pose the Renderer draws
// translucent over the twin (Overlays::ghost_qpos).
//
// Mapping (as in sim/validate.cc): the c-state (x_B, y_B, theta, alpha,
// v_alpha, v_d, v_theta, i_R, i_L) is read from the twin's qpos/qvel/act; back
// to qpos: x, y, theta, alpha from the c-state, the axle height z held at its
// start value (the c-model has no z), and the wheel angles (relative to the
// body, mjcf/README.md) as the integral of omega_delta (3.116):
//   wheel_R = wheel_R0 + d / r_W + (d_W / r_W) (theta - theta0) - (alpha - alpha0)
//   wheel_L = wheel_L0 + d / r_W - (d_W / r_W) (theta - theta0) - (alpha - alpha0)
// with the distance driven d = integral of v_d, integrated with the c-state.
#pragma once

#include <vector>

#include <Eigen/Dense>
#include <mujoco/mujoco.h>

#include "model/models.h"
#include "model/params.h"
#include "sim/run.h"
#include "sim/twin.h"

namespace twip::render {

// RK4 substep of the ghost [s]: the RK4 stability limit at the c-model's
// fastest eigenvalue (-3721 1/s, Table 3.2) is 2.8 / 3721 = 0.75 ms
// (model/integrators.h); a third of it keeps the step error small.
inline constexpr double kGhostMaxSubstep = 0.25e-3;

class CModelGhost {
 public:
  // Starts from the twin's current state.
  explicit CModelGhost(const sim::Twin& twin, const model::Params& p = model::Params{});
  // Starts from c-state x at time t, with the twin's full qpos (for z and the
  // wheel angles) and its layout (e.g. read back from a run's trace).
  CModelGhost(const sim::TwipLayout& layout, const model::CModel::State& x, const std::vector<mjtNum>& qpos,
              double t, const model::Params& p = model::Params{});

  // The pushes of the run (a horizontal force on the body's centre of
  // gravity over [t, t + duration)), which the ghost receives as the twin
  // does: each substep with the force of its start time.
  void SetPushes(std::vector<sim::Push> pushes) { pushes_ = std::move(pushes); }

  // Advances the c-model by dt [s] with terminal voltages u = (u_R, u_L) [V]
  // held (saturated to the battery), RK4 with substeps <= kGhostMaxSubstep,
  // each followed by the state limits of Section 3.1.9 (current limit, floor).
  void Step(const Eigen::Vector2d& u, double dt);

  const model::CModel::State& state() const { return x_; }
  double time() const { return t_; }
  // qpos of the twin's model (m->nq values) at the ghost's pose.
  const mjtNum* qpos() const { return qpos_.data(); }

 private:
  void UpdateQpos();
  model::CModel model_;
  sim::TwipLayout layout_;
  model::CModel::State x_;
  double t_ = 0;
  double d_ = 0;                        // [m] distance driven along A_x since the start
  double wheel_R0_ = 0, wheel_L0_ = 0;  // [rad] wheel angles at the start
  double theta0_ = 0, alpha0_ = 0;      // [rad] heading and tilt at the start
  std::vector<mjtNum> qpos_;
  std::vector<sim::Push> pushes_;
};

// The c-state of the twin's current state (x_B, y_B, theta, alpha, v_alpha,
// v_d, v_theta, i_R, i_L).
model::CModel::State CStateOf(const sim::Twin& twin);

}  // namespace twip::render
