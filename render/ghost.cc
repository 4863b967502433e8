#include "render/ghost.h"

#include <algorithm>
#include <cmath>

#include "model/integrators.h"
#include "model/limits.h"

namespace twip::render {

model::CModel::State CStateOf(const sim::Twin& twin) {
  const mjData* d = twin.data();
  const auto& l = twin.layout();
  model::CModel::State x;
  x << d->qpos[l.x], d->qpos[l.y], d->qpos[l.theta], d->qpos[l.alpha], d->qvel[l.alpha], twin.v_d(),
      d->qvel[l.theta], d->act[l.i_R], d->act[l.i_L];
  return x;
}

CModelGhost::CModelGhost(const sim::Twin& twin, const model::Params& p)
    : CModelGhost(twin.layout(), CStateOf(twin),
                  std::vector<mjtNum>(twin.data()->qpos, twin.data()->qpos + twin.model()->nq), twin.time(), p) {}

CModelGhost::CModelGhost(const sim::TwipLayout& layout, const model::CModel::State& x,
                         const std::vector<mjtNum>& qpos, double t, const model::Params& p)
    : model_(p), layout_(layout), x_(x), t_(t), qpos_(qpos) {
  wheel_R0_ = qpos_[layout_.wheel_R];
  wheel_L0_ = qpos_[layout_.wheel_L];
  theta0_ = x_(model::CModel::kTheta);
  alpha0_ = x_(model::CModel::kAlpha);
  UpdateQpos();
}

void CModelGhost::Step(const Eigen::Vector2d& u, double dt) {
  if (!(dt > 0)) return;
  using C = model::CModel;
  using Aug = Eigen::Matrix<double, C::kStates + 1, 1>;  // (x_c, d)
  const model::Limits lim = model::Limits::FromParams(model_.params());
  const Eigen::Vector2d us = model::SaturateInput(u, lim);
  const int n = std::max(1, static_cast<int>(std::ceil(dt / kGhostMaxSubstep - 1e-9)));
  Eigen::Vector2d push = Eigen::Vector2d::Zero();
  const auto f = [this, &push](const Aug& xa, const Eigen::Vector2d& uu) {
    Aug dx;
    dx.head<C::kStates>() = model_.Derivative(xa.head<C::kStates>(), uu, push);
    dx(C::kStates) = xa(C::kVD);  // d_dot = v_d
    return dx;
  };
  Aug xa;
  xa << x_, d_;
  for (int k = 0; k < n; ++k) {
    const double t = t_ + dt * k / n;
    push.setZero();
    for (const sim::Push& p : pushes_) {
      if (t >= p.t && t < p.t + p.duration) push += Eigen::Vector2d(p.f_x, p.f_y);
    }
    xa = model::RkStep(model::RkScheme::kRk4, f, xa, us, dt / n, 1);
    xa.head<C::kStates>() = model::ApplyStateLimits<C>(xa.head<C::kStates>(), lim);
  }
  x_ = xa.head<C::kStates>();
  d_ = xa(C::kStates);
  t_ += dt;
  UpdateQpos();
}

void CModelGhost::UpdateQpos() {
  using C = model::CModel;
  const model::Params& p = model_.params();
  const double turn = p.d_W / p.r_W * (x_(C::kTheta) - theta0_);
  const double tilt = x_(C::kAlpha) - alpha0_;
  qpos_[layout_.x] = x_(C::kXB);
  qpos_[layout_.y] = x_(C::kYB);
  qpos_[layout_.theta] = x_(C::kTheta);
  qpos_[layout_.alpha] = x_(C::kAlpha);
  qpos_[layout_.wheel_R] = wheel_R0_ + d_ / p.r_W + turn - tilt;  // integral of (3.116)
  qpos_[layout_.wheel_L] = wheel_L0_ + d_ / p.r_W - turn - tilt;
}

}  // namespace twip::render
