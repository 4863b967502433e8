#include "controller/runtime/command_governor.h"

#include <cmath>

namespace twip::controller::rt {
namespace {

float Quadratic(const float P[kStates][kStates], const float a[kStates], const float b[kStates]) {
  float sum = 0.0f;
  for (int i = 0; i < kStates; ++i) {
    float row = 0.0f;
    for (int j = 0; j < kStates; ++j) row += P[i][j] * b[j];
    sum += a[i] * row;
  }
  return sum;
}

// e_R = L e for one or two degrees of freedom (5.42).
void Reference(const DoaSet& s, const float e[kStates], bool two_dof, float e_R[kStates]) {
  for (int i = 0; i < kStates; ++i) e_R[i] = 0.0f;
  if (two_dof) {
    for (int j = 0; j < kStates; ++j) {
      e_R[kD] += s.L[0][j] * e[j];
      e_R[kTheta] += s.L[1][j] * e[j];
    }
  } else {
    for (int j = 0; j < kStates; ++j) e_R[kD] += s.L_d[j] * e[j];
  }
}

void Difference(const float a[kStates], const float b[kStates], float out[kStates]) {
  for (int i = 0; i < kStates; ++i) out[i] = a[i] - b[i];
}

}  // namespace

float Lyapunov(const DoaSet& s, const float e[kStates]) { return Quadratic(s.P, e, e); }

GovernorResult GovernSetpoint(const DoaSet& s, const float e[kStates], float eta_L) {
  GovernorResult r;
  r.eta_L = eta_L;
  r.eta_S = s.k_S * eta_L;
  r.V_D = Lyapunov(s, e);
  for (int i = 0; i < kStates; ++i) {
    r.e_C[i] = e[i];
    r.e_T[i] = 0.0f;
  }
  if (r.V_D <= r.eta_S) {
    r.V_T = r.V_D;
    return r;  // inactive: e_T = e_D = 0
  }
  float e_R[kStates], diff[kStates];
  Reference(s, e, /*two_dof=*/false, e_R);
  Difference(e, e_R, diff);
  float V_R = Lyapunov(s, diff);
  if (V_R > r.eta_S) {
    r.two_dof = true;
    Reference(s, e, /*two_dof=*/true, e_R);
    Difference(e, e_R, diff);
    V_R = Lyapunov(s, diff);
  }
  if (V_R <= r.eta_S) {
    // (5.45) with e_D = 0: a c^2 + b c + (V_R - eta_S) = 0, a = V(e_R),
    // b = 2 e_R^T P (e - e_R). f(0) = V_R <= eta_S < V_D = f(1) and f is a
    // convex parabola, so exactly one root lies in [0, 1): the larger one.
    const float a = Lyapunov(s, e_R);
    const float b = 2.0f * Quadratic(s.P, e_R, diff);
    const float c0 = V_R - r.eta_S;  // <= 0
    float c = 0.0f;
    if (a > 0.0f) {
      const float disc = b * b - 4.0f * a * c0;
      const float root = std::sqrt(disc > 0.0f ? disc : 0.0f);
      // The larger root without cancellation: (-b + root) / (2a), written as
      // -2 c0 / (b + root) when b > 0.
      c = b > 0.0f ? (b + root > 0.0f ? -2.0f * c0 / (b + root) : 0.0f) : (-b + root) / (2.0f * a);
    }
    if (!(c >= 0.0f)) c = 0.0f;  // round-off at V_R = eta_S (and NaN)
    if (c >= 1.0f) c = 0.0f;     // cannot happen for V_D > eta_S; keep the safe side
    r.c = c;
    r.status = GovernorStatus::kTemporary;
    for (int i = 0; i < kStates; ++i) {
      r.e_T[i] = (1.0f - c) * e_R[i];  // (5.43)
      // e - e_T = (e - e_R) + c e_R: no cancellation when |e| >> |e_C|.
      r.e_C[i] = diff[i] + c * e_R[i];  // (5.34)
    }
  } else {
    r.c = 0.0f;
    r.status = V_R <= eta_L ? GovernorStatus::kReferenceOnly : GovernorStatus::kOutsideDoa;
    for (int i = 0; i < kStates; ++i) {
      r.e_T[i] = e_R[i];
      r.e_C[i] = diff[i];  // (5.34)
    }
  }
  r.V_T = Lyapunov(s, r.e_C);
  return r;
}

float DynamicLimitingLevel(const DoaSet& s, const WheelVoltages& u_ff, float alpha_desired,
                           float i_R_desired, float i_L_desired) {
  // (5.57)-(5.59): the largest share of a limit taken by the trajectory.
  float nu = std::fabs(u_ff.u_R) / s.u_C;
  nu = std::fmax(nu, std::fabs(u_ff.u_L) / s.u_C);
  nu = std::fmax(nu, std::fabs(alpha_desired) / s.e_alpha);
  nu = std::fmax(nu, std::fabs(i_R_desired) / s.e_i);
  nu = std::fmax(nu, std::fabs(i_L_desired) / s.e_i);
  if (nu >= 1.0f) return 0.0f;  // nothing left for the controller
  return s.eta0 * (1.0f - nu) * (1.0f - nu);  // (5.60)
}

TrajectoryGovernorResult GovernTrajectory(const DoaSet& sal, const DoaSet& dal,
                                          const float e[kStates], const WheelVoltages& u_ff,
                                          float alpha_desired, float i_R_desired,
                                          float i_L_desired) {
  TrajectoryGovernorResult t;
  t.static_alloc = GovernSetpoint(sal, e, sal.eta0);
  t.dynamic_alloc =
      GovernSetpoint(dal, e, DynamicLimitingLevel(dal, u_ff, alpha_desired, i_R_desired, i_L_desired));
  const GovernorResult& s = t.static_alloc;
  const GovernorResult& d = t.dynamic_alloc;
  bool use_dynamic;
  if (s.has_temporary() && d.has_temporary()) {
    t.which = TrajectoryCase::kAllTemporary;
    const float ts = std::fabs(s.e_T[kTheta]), td = std::fabs(d.e_T[kTheta]);
    if (ts != td) {
      use_dynamic = td < ts;
    } else {
      use_dynamic = std::fabs(d.e_T[kD]) < std::fabs(s.e_T[kD]);
    }
  } else if (s.has_temporary() || d.has_temporary()) {
    t.which = TrajectoryCase::kOneTemporary;
    use_dynamic = d.has_temporary();
  } else {
    const bool s_in = s.status == GovernorStatus::kReferenceOnly;
    const bool d_in = d.status == GovernorStatus::kReferenceOnly;
    t.which = s_in && d_in ? TrajectoryCase::kAllDoa : TrajectoryCase::kFallback;
    if (s_in != d_in) {
      use_dynamic = d_in;
    } else {
      // Ratio of V(e_C) to eta_L; eta_L = 0 (trajectory takes everything) loses.
      const float rs = s.eta_L > 0.0f ? s.V_T / s.eta_L : INFINITY;
      const float rd = d.eta_L > 0.0f ? d.V_T / d.eta_L : INFINITY;
      use_dynamic = rd < rs;
    }
  }
  t.method = use_dynamic ? Allocation::kDynamic : Allocation::kStatic;
  t.selected = use_dynamic ? d : s;
  return t;
}

}  // namespace twip::controller::rt
