// The terms of the c-model's Lagrange equation (3.2a) for any scalar type:
// double for the model (model/lagrange.cc, Eigen matrices) and CasADi's SX
// for the trajectory optimizer (trajectory/symbolic.cc), one formula each.
// The Set* functions write the nonzero entries of a zero-initialized matrix
// or vector through m(i, j) / v(i); the trigonometric values come from the
// caller (std:: or casadi functions). Derivation: docs/model.md.
#pragma once

#include <cmath>

#include "model/lagrange.h"

namespace twip::model::terms {

// (3.37) friction torque at the relative wheel speed w.
template <class S>
S Friction(const Params& p, const S& w, bool coulomb) {
  using std::tanh;
  S tau = p.d_V * w;
  if (coulomb) tau = tau + p.d_C * tanh(p.d_0 * w);
  return tau;
}

// M(theta, alpha) of (3.2a): T = 1/2 qdot^T M qdot from (3.26)-(3.33) with
// (3.12), (3.14), (3.20)-(3.25); mbl = m_B l_B. The wheels are axisymmetric
// (I_Wxx = I_Wzz), so the wheel rotational energy is 1/2 (I_Wxx theta_dot^2 +
// I_Wyy phi_dot^2) each.
template <class Mat, class S>
void SetMassMatrix(const Params& p, const S& ct, const S& st, const S& ca, const S& sa, Mat& M) {
  const double mbl = p.m_B * p.l_B;
  M(gq::kXB, gq::kXB) = M(gq::kYB, gq::kYB) = p.m_B + 2.0 * p.m_W;
  M(gq::kXB, gq::kTheta) = M(gq::kTheta, gq::kXB) = -mbl * sa * st;
  M(gq::kYB, gq::kTheta) = M(gq::kTheta, gq::kYB) = mbl * sa * ct;
  M(gq::kXB, gq::kAlpha) = M(gq::kAlpha, gq::kXB) = mbl * ca * ct;
  M(gq::kYB, gq::kAlpha) = M(gq::kAlpha, gq::kYB) = mbl * ca * st;
  M(gq::kTheta, gq::kTheta) = (p.m_B * p.l_B * p.l_B + p.I_Bxx) * sa * sa + p.I_Bzz * ca * ca +
                              2.0 * p.m_W * p.l_W * p.l_W + 2.0 * p.I_Wxx;
  // (3.31)-(3.33): per side I_M (1 - n_WM)^2 + I_G (1 + n_WG)^2 on alpha_dot^2,
  // minus the correction 2 (I_M + I_G) for both sides.
  const double rotor_gear_aa =
      p.I_M * (1.0 - p.n_WM) * (1.0 - p.n_WM) + p.I_G * (1.0 + p.n_WG) * (1.0 + p.n_WG);
  M(gq::kAlpha, gq::kAlpha) =
      p.m_B * p.l_B * p.l_B + p.I_Byy + 2.0 * rotor_gear_aa - 2.0 * (p.I_M + p.I_G);
  const double rotor_gear_ap = p.I_M * p.n_WM * (1.0 - p.n_WM) - p.I_G * p.n_WG * (1.0 + p.n_WG);
  M(gq::kAlpha, gq::kPhiR) = M(gq::kPhiR, gq::kAlpha) = rotor_gear_ap;
  M(gq::kAlpha, gq::kPhiL) = M(gq::kPhiL, gq::kAlpha) = rotor_gear_ap;
  const double wheel_pp = p.I_Wyy + p.I_M * p.n_WM * p.n_WM + p.I_G * p.n_WG * p.n_WG;
  M(gq::kPhiR, gq::kPhiR) = M(gq::kPhiL, gq::kPhiL) = wheel_pp;
  M(gq::kQR, gq::kQR) = M(gq::kQL, gq::kQL) = p.L_M;  // (3.35)
}

// dM/dtheta and dM/dalpha.
template <class Mat, class S>
void SetMassMatrixDTheta(const Params& p, const S& ct, const S& st, const S& ca, const S& sa, Mat& D) {
  const double mbl = p.m_B * p.l_B;
  D(gq::kXB, gq::kTheta) = D(gq::kTheta, gq::kXB) = -mbl * sa * ct;
  D(gq::kYB, gq::kTheta) = D(gq::kTheta, gq::kYB) = -mbl * sa * st;
  D(gq::kXB, gq::kAlpha) = D(gq::kAlpha, gq::kXB) = -mbl * ca * st;
  D(gq::kYB, gq::kAlpha) = D(gq::kAlpha, gq::kYB) = mbl * ca * ct;
}

template <class Mat, class S>
void SetMassMatrixDAlpha(const Params& p, const S& ct, const S& st, const S& ca, const S& sa, Mat& D) {
  const double mbl = p.m_B * p.l_B;
  D(gq::kXB, gq::kTheta) = D(gq::kTheta, gq::kXB) = -mbl * ca * st;
  D(gq::kYB, gq::kTheta) = D(gq::kTheta, gq::kYB) = mbl * ca * ct;
  D(gq::kXB, gq::kAlpha) = D(gq::kAlpha, gq::kXB) = -mbl * sa * ct;
  D(gq::kYB, gq::kAlpha) = D(gq::kAlpha, gq::kYB) = -mbl * sa * st;
  D(gq::kTheta, gq::kTheta) = 2.0 * (p.m_B * p.l_B * p.l_B + p.I_Bxx - p.I_Bzz) * sa * ca;
}

// P of (3.2a): dV_B/dalpha (3.34), and -d/dt(dV_M/dqdot) = -(d^2 V_M /
// dqdot dq) qdot from (3.36) with dV_M/dalphadot = -kn (q_R + q_L),
// dV_M/dphidot_R = kn q_R, dV_M/dphidot_L = kn q_L; dV_M/dq_R, dV_M/dq_L are
// the back-EMF voltages.
template <class Vec, class S>
void SetPotentialTerm(const Params& p, const S& sin_alpha, const Vec& dq, Vec& P) {
  const double kn = p.k_E * p.n_WM;
  const auto i_R = dq(gq::kQR), i_L = dq(gq::kQL);
  P(gq::kAlpha) = -p.g * p.m_B * p.l_B * sin_alpha + kn * (i_R + i_L);
  P(gq::kPhiR) = -kn * i_R;
  P(gq::kPhiL) = -kn * i_L;
  P(gq::kQR) = kn * (dq(gq::kPhiR) - dq(gq::kAlpha));  // (3.29)
  P(gq::kQL) = kn * (dq(gq::kPhiL) - dq(gq::kAlpha));  // (3.30)
}

// (3.50): friction on the relative wheel speeds, the winding resistances.
template <class Vec>
void SetDissipativeForceC(const Params& p, const Vec& dq, bool coulomb, Vec& F) {
  const auto tau_FR = Friction(p, dq(gq::kPhiR) - dq(gq::kAlpha), coulomb);
  const auto tau_FL = Friction(p, dq(gq::kPhiL) - dq(gq::kAlpha), coulomb);
  F(gq::kAlpha) = tau_FR + tau_FL;
  F(gq::kPhiR) = -tau_FR;
  F(gq::kPhiL) = -tau_FL;
  F(gq::kQR) = -p.R_M * dq(gq::kQR);
  F(gq::kQL) = -p.R_M * dq(gq::kQL);
}

// (3.55) S(theta), columns v_alpha, v_d, v_theta, i_R, i_L; and its time
// derivative at the heading rate v_theta.
template <class Mat, class S>
void SetSelectionMatrix(const Params& p, const S& ct, const S& st, Mat& Sel) {
  Sel(gq::kXB, 1) = ct;
  Sel(gq::kYB, 1) = st;
  Sel(gq::kTheta, 2) = 1.0;
  Sel(gq::kAlpha, 0) = 1.0;
  Sel(gq::kPhiR, 1) = 1.0 / p.r_W;
  Sel(gq::kPhiR, 2) = p.d_W / p.r_W;
  Sel(gq::kPhiL, 1) = 1.0 / p.r_W;
  Sel(gq::kPhiL, 2) = -p.d_W / p.r_W;
  Sel(gq::kQR, 3) = 1.0;
  Sel(gq::kQL, 4) = 1.0;
}

template <class Mat, class S>
void SetSelectionMatrixDot(const S& ct, const S& st, const S& v_theta, Mat& S_dot) {
  S_dot(gq::kXB, 1) = -st * v_theta;
  S_dot(gq::kYB, 1) = ct * v_theta;
}

}  // namespace twip::model::terms
