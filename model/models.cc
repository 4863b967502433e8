#include "model/models.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "model/energy.h"
#include "model/lagrange.h"

namespace twip::model {

namespace {

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Vector3d = Eigen::Vector3d;

// Static motor torque (3.69) on the wheel relative to the body, split into
// the dissipative part tau_D (with friction (3.37), as in (3.70)) and the
// externally forced part n_WM k_M / R_M u (3.71).
double DissipativeTorque(const Params& p, double omega_delta, bool coulomb) {
  return FrictionTorque(p, omega_delta, coulomb) +
         p.k_E * p.k_M * p.n_WM * p.n_WM / p.R_M * omega_delta;
}

// (3.5) for the c-model: nu_dot for nu_c = (v_alpha, v_d, v_theta, i_R, i_L).
Vector5d CNuDot(const Params& p, const ModelOptions& o, double theta, double alpha,
                const Vector5d& nu, const Input& u, const Vector8d& F_push) {
  Vector8d q = Vector8d::Zero();
  q(gq::kTheta) = theta;
  q(gq::kAlpha) = alpha;
  const Eigen::Matrix<double, 8, 5> S = SelectionMatrix(p, theta);
  const Eigen::Matrix<double, 8, 5> S_dot = SelectionMatrixDot(p, theta, nu(2));
  const Vector8d dq = S * nu;  // (3.3)
  const Matrix8d M = MassMatrix(p, theta, alpha);
  const Vector8d K = KineticTerm(p, q, dq);
  const Vector8d P = PotentialTerm(p, q, dq);
  const Vector8d F = DissipativeForceC(p, dq, o.coulomb_friction) + ExternalForcingC() * u + F_push;
  return ProjectedAcceleration<8, 5>(M, S, S_dot, nu, K, P, F);
}

// (3.70)-(3.71) along q_n.
Eigen::Matrix<double, 6, 1> NForce(const Params& p, const ModelOptions& o,
                                   const Eigen::Matrix<double, 6, 1>& dq, const Input& u) {
  const double tau_DR = DissipativeTorque(p, dq(gq::kPhiR) - dq(gq::kAlpha), o.coulomb_friction);
  const double tau_DL = DissipativeTorque(p, dq(gq::kPhiL) - dq(gq::kAlpha), o.coulomb_friction);
  const double b = p.n_WM * p.k_M / p.R_M;
  Eigen::Matrix<double, 6, 1> F = Eigen::Matrix<double, 6, 1>::Zero();
  F(gq::kAlpha) = tau_DR + tau_DL - b * (u(0) + u(1));
  F(gq::kPhiR) = -tau_DR + b * u(0);
  F(gq::kPhiL) = -tau_DL + b * u(1);
  return F;
}

// (3.5) for the n-model, nu_n = (v_alpha, v_d, v_theta).
Vector3d NNuDot(const Params& p, const ModelOptions& o, double theta, double alpha,
                const Vector3d& nu, const Input& u) {
  Vector8d q = Vector8d::Zero();
  q(gq::kTheta) = theta;
  q(gq::kAlpha) = alpha;
  const Eigen::Matrix<double, 6, 3> S = SelectionMatrix(p, theta).topLeftCorner<6, 3>();  // (3.74)
  const Eigen::Matrix<double, 6, 3> S_dot =
      SelectionMatrixDot(p, theta, nu(2)).topLeftCorner<6, 3>();
  const Eigen::Matrix<double, 6, 1> dq6 = S * nu;
  Vector8d dq = Vector8d::Zero();
  dq.head<6>() = dq6;
  const Eigen::Matrix<double, 6, 6> M = MassMatrix(p, theta, alpha).topLeftCorner<6, 6>();
  const Eigen::Matrix<double, 6, 1> K = KineticTerm(p, q, dq).head<6>();
  Eigen::Matrix<double, 6, 1> P = Eigen::Matrix<double, 6, 1>::Zero();
  P(gq::kAlpha) = -p.g * p.m_B * p.l_B * std::sin(alpha);  // dV/dq of (3.64)
  return ProjectedAcceleration<6, 3>(M, S, S_dot, nu, K, P, NForce(p, o, dq6, u));
}

// (3.5) for the g-model: alpha = pi/2, alpha_dot = 0 in all energy terms (3.81).
Eigen::Vector2d GNuDot(const Params& p, const ModelOptions& o, double theta,
                       const Eigen::Vector2d& nu, const Input& u) {
  constexpr double kAlphaGround = std::numbers::pi / 2.0;  // lying on the ground (3.1.8)
  Vector8d q = Vector8d::Zero();
  q(gq::kTheta) = theta;
  q(gq::kAlpha) = kAlphaGround;
  const Eigen::Matrix<double, 5, 2> S = SelectionMatrixGround(p, theta);
  const Eigen::Matrix<double, 5, 2> S_dot = SelectionMatrixGroundDot(p, theta, nu(1));
  const Eigen::Matrix<double, 5, 1> dq5 = S * nu;
  Vector8d dq = Vector8d::Zero();
  for (int i = 0; i < 5; ++i) dq(kGroundCoords[i]) = dq5(i);
  const Eigen::Matrix<double, 5, 5> M = MassMatrixGround(p, theta);
  const Vector8d K8 = KineticTerm(p, q, dq);
  Eigen::Matrix<double, 5, 1> K;
  for (int i = 0; i < 5; ++i) K(i) = K8(kGroundCoords[i]);
  const Eigen::Matrix<double, 5, 1> P = Eigen::Matrix<double, 5, 1>::Zero();  // (3.82) constant
  // (3.83)-(3.84), omega_delta = phi_dot since alpha_dot = 0.
  const double tau_DR = DissipativeTorque(p, dq(gq::kPhiR), o.coulomb_friction);
  const double tau_DL = DissipativeTorque(p, dq(gq::kPhiL), o.coulomb_friction);
  const double b = p.n_WM * p.k_M / p.R_M;
  Eigen::Matrix<double, 5, 1> F = Eigen::Matrix<double, 5, 1>::Zero();
  F(3) = -tau_DR + b * u(0);
  F(4) = -tau_DL + b * u(1);
  return ProjectedAcceleration<5, 2>(M, S, S_dot, nu, K, P, F);
}

// Mechanical energy T + V_B at (theta, alpha) with nu mapped to qdot by S.
double StoredEnergyAt(const Params& p, double theta, double alpha, const Vector5d& nu) {
  const Vector8d dq = SelectionMatrix(p, theta) * nu;
  std::array<double, gq::kSize> q8{}, dq8{};
  q8[gq::kTheta] = theta;
  q8[gq::kAlpha] = alpha;
  for (int i = 0; i < gq::kSize; ++i) dq8[i] = dq(i);
  const EnergyTerms<double> e = ComputeEnergyTerms(p, q8, dq8);
  return e.T() + e.V_B;
}

}  // namespace

double OmegaDeltaR(const Params& p, double v_alpha, double v_d, double v_theta) {
  return v_d / p.r_W + p.d_W / p.r_W * v_theta - v_alpha;  // (3.116)
}
double OmegaDeltaL(const Params& p, double v_alpha, double v_d, double v_theta) {
  return v_d / p.r_W - p.d_W / p.r_W * v_theta - v_alpha;
}

double StaticCurrent(const Params& p, double u, double omega_delta) {
  return (u - p.k_E * p.n_WM * omega_delta) / p.R_M;  // (3.68)
}

// ---------------------------------------------------------------- c-model

CModel::CModel(const Params& p, const ModelOptions& o) : p_(p), o_(o) {
  ValidateParams(p_, /*require_equal_motor_constants=*/true);
}

CModel::State CModel::Derivative(const State& x, const Input& u, const Eigen::Vector2d& f_body) const {
  State dx;
  const double theta = x(kTheta), v_d = x(kVD);
  // A horizontal force on the body's centre of gravity, at l_B up the body
  // from the axle midpoint: (x_B + l_B sin(alpha) cos(theta), y_B + l_B
  // sin(alpha) sin(theta)); its generalized force along q is J^T f.
  Vector8d F_push = Vector8d::Zero();
  if (f_body(0) != 0 || f_body(1) != 0) {
    const double sa = std::sin(x(kAlpha)), ca = std::cos(x(kAlpha));
    const double st = std::sin(theta), ct = std::cos(theta);
    F_push(gq::kXB) = f_body(0);
    F_push(gq::kYB) = f_body(1);
    F_push(gq::kTheta) = p_.l_B * sa * (-st * f_body(0) + ct * f_body(1));
    F_push(gq::kAlpha) = p_.l_B * ca * (ct * f_body(0) + st * f_body(1));
  }
  dx(kXB) = v_d * std::cos(theta);  // (3.96)
  dx(kYB) = v_d * std::sin(theta);  // (3.97)
  dx(kTheta) = x(kVTheta);
  dx(kAlpha) = x(kVAlpha);
  dx.segment<5>(kVAlpha) = CNuDot(p_, o_, theta, x(kAlpha), x.segment<5>(kVAlpha), u, F_push);
  return dx;
}

CModel::State CModel::Drift(const State& x) const { return Derivative(x, Input::Zero()); }

Eigen::Matrix<double, CModel::kStates, 2> CModel::InputMatrix() const {
  Eigen::Matrix<double, kStates, 2> G = Eigen::Matrix<double, kStates, 2>::Zero();  // (3.59)
  G(kIR, 0) = 1.0 / p_.L_M;
  G(kIL, 1) = 1.0 / p_.L_M;
  return G;
}

Eigen::Matrix<double, CModel::kStates, CModel::kStates> CModel::OmegaTransform() const {
  Eigen::Matrix<double, kStates, kStates> T = Eigen::Matrix<double, kStates, kStates>::Identity();
  T.row(kVD).setZero();  // (3.92): row of omega_delta_R
  T(kVD, kVAlpha) = -1.0;
  T(kVD, kVD) = 1.0 / p_.r_W;
  T(kVD, kVTheta) = p_.d_W / p_.r_W;
  T.row(kVTheta).setZero();  // row of omega_delta_L
  T(kVTheta, kVAlpha) = -1.0;
  T(kVTheta, kVD) = 1.0 / p_.r_W;
  T(kVTheta, kVTheta) = -p_.d_W / p_.r_W;
  return T;
}

double CModel::InputPower(const State& x, const Input& u) const {
  return u(0) * x(kIR) + u(1) * x(kIL);  // (3.99)
}

double CModel::FrictionLoss(const State& x) const {
  const double wR = OmegaDeltaR(p_, x(kVAlpha), x(kVD), x(kVTheta));
  const double wL = OmegaDeltaL(p_, x(kVAlpha), x(kVD), x(kVTheta));
  return FrictionTorque(p_, wR, o_.coulomb_friction) * wR +
         FrictionTorque(p_, wL, o_.coulomb_friction) * wL;  // (3.100)
}

double CModel::ResistiveLoss(const State& x) const {
  return p_.R_M * (x(kIR) * x(kIR) + x(kIL) * x(kIL));  // (3.101)
}

double CModel::StoredEnergy(const State& x) const {
  return StoredEnergyAt(p_, x(kTheta), x(kAlpha), x.segment<5>(kVAlpha));
}

std::vector<std::string> CModel::StateNames() {
  return {"x_B", "y_B", "theta", "alpha", "v_alpha", "v_d", "v_theta", "i_R", "i_L"};
}

// ---------------------------------------------------------------- n-model

NModel::NModel(const Params& p, const ModelOptions& o) : p_(p), o_(o) {
  ValidateParams(p_, /*require_equal_motor_constants=*/false);
  if (!(p_.R_M > 0.0)) {
    throw std::invalid_argument("twip::model::NModel: R_M must be positive for (3.68)");
  }
}

NModel::State NModel::Derivative(const State& x, const Input& u) const {
  State dx;
  const double theta = x(kTheta), v_d = x(kVD);
  dx(kXB) = v_d * std::cos(theta);
  dx(kYB) = v_d * std::sin(theta);
  dx(kTheta) = x(kVTheta);
  dx(kAlpha) = x(kVAlpha);
  dx.segment<3>(kVAlpha) = NNuDot(p_, o_, theta, x(kAlpha), x.segment<3>(kVAlpha), u);
  return dx;
}

NModel::State NModel::Drift(const State& x) const { return Derivative(x, Input::Zero()); }

Eigen::Matrix<double, NModel::kStates, 2> NModel::InputMatrix(const State& x) const {
  // (3.77) g_n = (S^T M S)^-1 S^T E with E of (3.71).
  const double theta = x(kTheta), alpha = x(kAlpha);
  const Eigen::Matrix<double, 6, 3> S = SelectionMatrix(p_, theta).topLeftCorner<6, 3>();
  const Eigen::Matrix<double, 6, 6> M = MassMatrix(p_, theta, alpha).topLeftCorner<6, 6>();
  Eigen::Matrix<double, 6, 2> E = Eigen::Matrix<double, 6, 2>::Zero();
  const double b = p_.n_WM * p_.k_M / p_.R_M;
  E(gq::kAlpha, 0) = E(gq::kAlpha, 1) = -b;
  E(gq::kPhiR, 0) = b;
  E(gq::kPhiL, 1) = b;
  Eigen::Matrix<double, kStates, 2> G = Eigen::Matrix<double, kStates, 2>::Zero();
  G.bottomRows<3>() = (S.transpose() * M * S).ldlt().solve(S.transpose() * E);
  return G;
}

Eigen::Matrix<double, NModel::kStates, NModel::kStates> NModel::OmegaTransform() const {
  Eigen::Matrix<double, kStates, kStates> T = Eigen::Matrix<double, kStates, kStates>::Identity();
  T.row(kVD).setZero();  // (3.93)
  T(kVD, kVAlpha) = -1.0;
  T(kVD, kVD) = 1.0 / p_.r_W;
  T(kVD, kVTheta) = p_.d_W / p_.r_W;
  T.row(kVTheta).setZero();
  T(kVTheta, kVAlpha) = -1.0;
  T(kVTheta, kVD) = 1.0 / p_.r_W;
  T(kVTheta, kVTheta) = -p_.d_W / p_.r_W;
  return T;
}

Eigen::Vector2d NModel::Currents(const State& x, const Input& u) const {
  return {StaticCurrent(p_, u(0), OmegaDeltaR(p_, x(kVAlpha), x(kVD), x(kVTheta))),
          StaticCurrent(p_, u(1), OmegaDeltaL(p_, x(kVAlpha), x(kVD), x(kVTheta)))};
}

double NModel::InputPower(const State& x, const Input& u) const { return u.dot(Currents(x, u)); }

double NModel::FrictionLoss(const State& x) const {
  const double wR = OmegaDeltaR(p_, x(kVAlpha), x(kVD), x(kVTheta));
  const double wL = OmegaDeltaL(p_, x(kVAlpha), x(kVD), x(kVTheta));
  return FrictionTorque(p_, wR, o_.coulomb_friction) * wR +
         FrictionTorque(p_, wL, o_.coulomb_friction) * wL;
}

double NModel::ResistiveLoss(const State& x, const Input& u) const {
  return p_.R_M * Currents(x, u).squaredNorm();
}

double NModel::StoredEnergy(const State& x) const {
  Vector5d nu = Vector5d::Zero();
  nu.head<3>() = x.segment<3>(kVAlpha);
  return StoredEnergyAt(p_, x(kTheta), x(kAlpha), nu);
}

std::vector<std::string> NModel::StateNames() {
  return {"x_B", "y_B", "theta", "alpha", "v_alpha", "v_d", "v_theta"};
}

// ---------------------------------------------------------------- g-model

GModel::GModel(const Params& p, const ModelOptions& o) : p_(p), o_(o) {
  ValidateParams(p_, /*require_equal_motor_constants=*/false);
  if (!(p_.R_M > 0.0)) {
    throw std::invalid_argument("twip::model::GModel: R_M must be positive for (3.68)");
  }
}

GModel::State GModel::Derivative(const State& x, const Input& u) const {
  State dx;
  const double theta = x(kTheta), v_d = x(kVD);
  dx(kXB) = v_d * std::cos(theta);
  dx(kYB) = v_d * std::sin(theta);
  dx(kTheta) = x(kVTheta);
  dx.segment<2>(kVD) = GNuDot(p_, o_, theta, x.segment<2>(kVD), u);
  return dx;
}

GModel::State GModel::Drift(const State& x) const { return Derivative(x, Input::Zero()); }

Eigen::Matrix<double, GModel::kStates, 2> GModel::InputMatrix() const {
  // (3.90): constant, since M_g does not depend on the state in S^T M S.
  const Eigen::Matrix<double, 5, 2> S = SelectionMatrixGround(p_, 0.0);
  const Eigen::Matrix<double, 5, 5> M = MassMatrixGround(p_, 0.0);
  Eigen::Matrix<double, 5, 2> E = Eigen::Matrix<double, 5, 2>::Zero();
  const double b = p_.n_WM * p_.k_M / p_.R_M;
  E(3, 0) = b;
  E(4, 1) = b;
  Eigen::Matrix<double, kStates, 2> G = Eigen::Matrix<double, kStates, 2>::Zero();
  G.bottomRows<2>() = (S.transpose() * M * S).ldlt().solve(S.transpose() * E);
  return G;
}

Eigen::Matrix<double, GModel::kStates, GModel::kStates> GModel::OmegaTransform() const {
  Eigen::Matrix<double, kStates, kStates> T = Eigen::Matrix<double, kStates, kStates>::Identity();
  T(kVD, kVD) = 1.0 / p_.r_W;  // (3.94)
  T(kVD, kVTheta) = p_.d_W / p_.r_W;
  T(kVTheta, kVD) = 1.0 / p_.r_W;
  T(kVTheta, kVTheta) = -p_.d_W / p_.r_W;
  return T;
}

Eigen::Vector2d GModel::Currents(const State& x, const Input& u) const {
  return {StaticCurrent(p_, u(0), OmegaDeltaR(p_, 0.0, x(kVD), x(kVTheta))),
          StaticCurrent(p_, u(1), OmegaDeltaL(p_, 0.0, x(kVD), x(kVTheta)))};
}

double GModel::InputPower(const State& x, const Input& u) const { return u.dot(Currents(x, u)); }

double GModel::FrictionLoss(const State& x) const {
  const double wR = OmegaDeltaR(p_, 0.0, x(kVD), x(kVTheta));
  const double wL = OmegaDeltaL(p_, 0.0, x(kVD), x(kVTheta));
  return FrictionTorque(p_, wR, o_.coulomb_friction) * wR +
         FrictionTorque(p_, wL, o_.coulomb_friction) * wL;
}

double GModel::ResistiveLoss(const State& x, const Input& u) const {
  return p_.R_M * Currents(x, u).squaredNorm();
}

double GModel::StoredEnergy(const State& x) const {
  constexpr double kAlphaGround = std::numbers::pi / 2.0;
  Vector5d nu = Vector5d::Zero();
  nu(1) = x(kVD);
  nu(2) = x(kVTheta);
  return StoredEnergyAt(p_, x(kTheta), kAlphaGround, nu);  // v_alpha = 0
}

std::vector<std::string> GModel::StateNames() { return {"x_B", "y_B", "theta", "v_d", "v_theta"}; }

}  // namespace twip::model
