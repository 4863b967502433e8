#include "model/lagrange.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "model/energy.h"
#include "model/lagrange_terms.h"

namespace twip::model {

namespace {

// Relative difference below which two parameters count as equal, for the
// structural checks of ValidateParams (exact equality up to round-off of a
// parameter file written with ~15 significant digits).
constexpr double kParamEqualRelTol = 1e-12;

bool RelEqual(double a, double b) {
  return std::abs(a - b) <= kParamEqualRelTol * std::max(std::abs(a), std::abs(b));
}

void RequirePositive(double v, const char* name) {
  if (!(v > 0.0)) {
    throw std::invalid_argument(std::string("twip::model::Params::") + name +
                                " must be positive, got " + std::to_string(v));
  }
}

}  // namespace

void ValidateParams(const Params& p, bool require_equal_motor_constants) {
  RequirePositive(p.g, "g");
  RequirePositive(p.m_B, "m_B");
  RequirePositive(p.l_B, "l_B");
  RequirePositive(p.I_Bxx, "I_Bxx");
  RequirePositive(p.I_Byy, "I_Byy");
  RequirePositive(p.I_Bzz, "I_Bzz");
  RequirePositive(p.m_W, "m_W");
  RequirePositive(p.I_Wxx, "I_Wxx");
  RequirePositive(p.I_Wyy, "I_Wyy");
  RequirePositive(p.I_Wzz, "I_Wzz");
  RequirePositive(p.r_W, "r_W");
  RequirePositive(p.d_W, "d_W");
  RequirePositive(p.n_WM, "n_WM");
  RequirePositive(p.n_WG, "n_WG");
  RequirePositive(p.k_E, "k_E");
  RequirePositive(p.k_M, "k_M");
  RequirePositive(p.L_M, "L_M");
  if (p.l_W < 0.0 || p.I_M < 0.0 || p.I_G < 0.0 || p.R_M < 0.0 || p.d_V < 0.0 || p.d_C < 0.0 ||
      p.d_0 < 0.0) {
    throw std::invalid_argument(
        "twip::model::Params: l_W, I_M, I_G, R_M, d_V, d_C, d_0 must be non-negative");
  }
  if (!RelEqual(p.I_Wxx, p.I_Wzz)) {
    throw std::invalid_argument(
        "twip::model::Params: the wheel must be axisymmetric about its axle (I_Wxx == I_Wzz); "
        "the reduced models carry no wheel angle, so (3.27) must not depend on phi_R, phi_L");
  }
  if (require_equal_motor_constants && !RelEqual(p.k_E, p.k_M)) {
    throw std::invalid_argument(
        "twip::model::Params: the c-model's Lagrangian (3.36) needs k_E == k_M (SI units); "
        "set both to the same value");
  }
}

double FrictionTorque(const Params& p, double omega_delta, bool coulomb) {
  return terms::Friction(p, omega_delta, coulomb);
}

// The entries: model/lagrange_terms.h (shared with the optimizer's SX model).
Matrix8d MassMatrix(const Params& p, double theta, double alpha) {
  Matrix8d M = Matrix8d::Zero();
  terms::SetMassMatrix(p, std::cos(theta), std::sin(theta), std::cos(alpha), std::sin(alpha), M);
  return M;
}

Matrix8d MassMatrixDTheta(const Params& p, double theta, double alpha) {
  Matrix8d D = Matrix8d::Zero();
  terms::SetMassMatrixDTheta(p, std::cos(theta), std::sin(theta), std::cos(alpha), std::sin(alpha), D);
  return D;
}

Matrix8d MassMatrixDAlpha(const Params& p, double theta, double alpha) {
  Matrix8d D = Matrix8d::Zero();
  terms::SetMassMatrixDAlpha(p, std::cos(theta), std::sin(theta), std::cos(alpha), std::sin(alpha), D);
  return D;
}

Vector8d KineticTerm(const Params& p, const Vector8d& q, const Vector8d& dq) {
  const double theta = q(gq::kTheta), alpha = q(gq::kAlpha);
  const Matrix8d Dt = MassMatrixDTheta(p, theta, alpha);
  const Matrix8d Da = MassMatrixDAlpha(p, theta, alpha);
  // (d^2 T / d qdot dq) qdot = Mdot qdot with Mdot = dM/dtheta thetadot + dM/dalpha alphadot.
  const Matrix8d M_dot = Dt * dq(gq::kTheta) + Da * dq(gq::kAlpha);
  Vector8d K = M_dot * dq;
  // dT/dq = 1/2 qdot^T (dM/dq_i) qdot, nonzero for theta and alpha only.
  K(gq::kTheta) -= 0.5 * dq.dot(Dt * dq);
  K(gq::kAlpha) -= 0.5 * dq.dot(Da * dq);
  return K;
}

Vector8d PotentialTerm(const Params& p, const Vector8d& q, const Vector8d& dq) {
  Vector8d P = Vector8d::Zero();
  terms::SetPotentialTerm(p, std::sin(q(gq::kAlpha)), dq, P);
  return P;
}

Vector8d DissipativeForceC(const Params& p, const Vector8d& dq, bool coulomb) {
  Vector8d F = Vector8d::Zero();
  terms::SetDissipativeForceC(p, dq, coulomb, F);
  return F;
}

Eigen::Matrix<double, 8, 2> ExternalForcingC() {
  Eigen::Matrix<double, 8, 2> E = Eigen::Matrix<double, 8, 2>::Zero();  // (3.51)
  E(gq::kQR, 0) = 1.0;
  E(gq::kQL, 1) = 1.0;
  return E;
}

Eigen::Matrix<double, 3, 8> ConstraintMatrix(const Params& p, double theta) {
  const double ct = std::cos(theta), st = std::sin(theta);
  Eigen::Matrix<double, 3, 8> A = Eigen::Matrix<double, 3, 8>::Zero();  // (3.52)
  A(0, gq::kXB) = -st;
  A(0, gq::kYB) = ct;
  A(1, gq::kXB) = ct;
  A(1, gq::kYB) = st;
  A(1, gq::kTheta) = p.d_W;
  A(1, gq::kPhiR) = -p.r_W;
  A(2, gq::kXB) = ct;
  A(2, gq::kYB) = st;
  A(2, gq::kTheta) = -p.d_W;
  A(2, gq::kPhiL) = -p.r_W;
  return A;
}

Eigen::Matrix<double, 8, 5> SelectionMatrix(const Params& p, double theta) {
  Eigen::Matrix<double, 8, 5> S = Eigen::Matrix<double, 8, 5>::Zero();
  terms::SetSelectionMatrix(p, std::cos(theta), std::sin(theta), S);
  return S;
}

Eigen::Matrix<double, 8, 5> SelectionMatrixDot(const Params&, double theta, double v_theta) {
  Eigen::Matrix<double, 8, 5> S_dot = Eigen::Matrix<double, 8, 5>::Zero();
  terms::SetSelectionMatrixDot(std::cos(theta), std::sin(theta), v_theta, S_dot);
  return S_dot;
}

namespace {
Eigen::Matrix<double, 5, 2> SelectGround(const Eigen::Matrix<double, 8, 5>& S8) {
  Eigen::Matrix<double, 5, 2> out;
  for (int i = 0; i < 5; ++i) {
    out(i, 0) = S8(kGroundCoords[i], 1);  // v_d
    out(i, 1) = S8(kGroundCoords[i], 2);  // v_theta
  }
  return out;
}
}  // namespace

Eigen::Matrix<double, 5, 5> MassMatrixGround(const Params& p, double theta) {
  const Matrix8d M = MassMatrix(p, theta, std::numbers::pi / 2.0);  // lying: alpha = pi/2
  Eigen::Matrix<double, 5, 5> out;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) out(i, j) = M(kGroundCoords[i], kGroundCoords[j]);
  return out;
}

Eigen::Matrix<double, 5, 2> SelectionMatrixGround(const Params& p, double theta) {
  return SelectGround(SelectionMatrix(p, theta));  // (3.87)
}

Eigen::Matrix<double, 5, 2> SelectionMatrixGroundDot(const Params& p, double theta,
                                                     double v_theta) {
  return SelectGround(SelectionMatrixDot(p, theta, v_theta));
}

}  // namespace twip::model
