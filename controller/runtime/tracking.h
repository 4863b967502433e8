// The tracking error of the thesis's Section 5.3 in the c-d coordinates the
// controller works in (runtime, float, header only): the planar part through
// the guidance (5.9)-(5.15), the rest as desired minus estimated (5.7),
// (5.8). One place for setpoints (desired state at rest) and trajectories
// (desired state and feedforward of the trajectory at this step).
#pragma once

#include "controller/runtime/control_law.h"
#include "controller/runtime/guidance.h"

namespace twip::controller::rt {

// A c-model state (3.60), (x_B, y_B, theta, alpha, v_alpha, v_d, v_theta,
// i_R, i_L) [m, m, rad, rad, rad/s, m/s, rad/s, A, A].
struct CState {
  float x = 0.0f, y = 0.0f, theta = 0.0f;
  float alpha = 0.0f, v_alpha = 0.0f, v_d = 0.0f, v_theta = 0.0f;
  float i_R = 0.0f, i_L = 0.0f;
};

// e (5.8) in the c-d order (d, theta, alpha, v_alpha, v_d, v_theta, i_R,
// i_L): e_d, e_theta from the guidance with the estimated v_d, the others
// desired - estimated. Returns the guidance's result (regime, Delta_d, ...).
// latch: the final approach's state (Guidance()).
inline GuidanceResult TrackingError(const GuidanceParams& p, const CState& desired,
                                    const CState& estimated, float e[kStates],
                                    GuidanceLatch* latch = nullptr) {
  const GuidanceResult g = Guidance(p, {desired.x, desired.y, desired.theta},
                                    {estimated.x, estimated.y, estimated.theta}, estimated.v_d,
                                    latch);
  e[kD] = g.e_d;
  e[kTheta] = g.e_theta;
  e[kAlpha] = desired.alpha - estimated.alpha;
  e[kVAlpha] = desired.v_alpha - estimated.v_alpha;
  e[kVD] = desired.v_d - estimated.v_d;
  e[kVTheta] = desired.v_theta - estimated.v_theta;
  e[kIR] = desired.i_R - estimated.i_R;
  e[kIL] = desired.i_L - estimated.i_L;
  return g;
}

}  // namespace twip::controller::rt
