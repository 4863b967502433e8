#include "controller/runtime/guidance.h"

#include <cmath>

#include "controller/runtime/angles.h"

namespace twip::controller::rt {

GuidanceResult Guidance(const GuidanceParams& p, const PlanarPose& desired,
                        const PlanarPose& estimated, float v_d, GuidanceLatch* latch) {
  GuidanceResult r;
  const float e_x = desired.x - estimated.x;
  const float e_y = desired.y - estimated.y;
  r.delta_d = std::sqrt(e_x * e_x + e_y * e_y);  // (5.9)
  // (5.10) with the quadrant from atan2; atan2(0, 0) = 0 (only used with Delta_d = 0).
  r.delta_theta = std::atan2(e_y, e_x);
  constexpr float kHalfPi = 0.5f * kPi;
  if (r.delta_d >= p.R) {
    if (latch != nullptr) latch->align = false;
    r.e_theta = WrapAngle(r.delta_theta - estimated.theta);  // (5.11)
    if (std::fabs(r.e_theta) <= kHalfPi) {                   // (5.12)
      r.e_d = r.delta_d;
      r.regime = GuidanceRegime::kFar;
    } else {
      r.e_d = 0.0f;  // outside the view range: turn first
      r.regime = GuidanceRegime::kFarBehind;
    }
    return r;
  }
  if (p.final_approach_radius > 0.0f) {
    // Final approach (GuidanceParams): the projection of the error on the
    // robot's own axis, so driving and turning never fight.
    const float psi = WrapAngle(r.delta_theta - estimated.theta);
    r.e_d = std::cos(psi) * r.delta_d;
    bool align = r.delta_d < p.final_approach_radius;  // entry band
    if (latch != nullptr) {
      // Hysteresis: once turning, keep turning until Delta_d >= r_X.
      const float r_X = std::fmax(p.final_approach_exit_radius, p.final_approach_radius);
      if (latch->align) align = r.delta_d < r_X;
      latch->align = align;
    }
    if (!align) {
      r.regime = GuidanceRegime::kApproach;
      // Point the axis (either end) at the target: fold psi into [-pi/2, pi/2).
      r.e_theta = psi >= kHalfPi ? psi - kPi : (psi < -kHalfPi ? psi + kPi : psi);
    } else {
      r.regime = GuidanceRegime::kAlign;
      r.e_theta = WrapAngle(desired.theta - estimated.theta);
    }
    return r;
  }
  r.regime = GuidanceRegime::kNear;
  const float phi = WrapAngle(r.delta_theta - desired.theta);
  r.e_d = std::cos(phi) * r.delta_d;  // (5.13)
  float delta_Z;                      // (5.14)
  const bool ahead = std::fabs(phi) <= kHalfPi;
  const bool forward = v_d >= 0.0f;
  if (ahead) {
    delta_Z = forward ? phi : -phi;
  } else {
    delta_Z = forward ? -phi + kPi : phi + kPi;
  }
  delta_Z = WrapAngle(delta_Z);
  float scale = r.delta_d / p.R;  // (5.15)
  const float speed = std::fabs(v_d);
  if (speed < p.v_lim) scale *= speed / p.v_lim;
  r.e_theta = WrapAngle(WrapAngle(desired.theta - estimated.theta) + delta_Z * scale);
  return r;
}

}  // namespace twip::controller::rt
