#include "trajectory/symbolic.h"

#include <numbers>
#include <stdexcept>

#include "model/energy.h"  // gq:: indices of (3.46)
#include "model/lagrange.h"  // kGroundCoords
#include "model/lagrange_terms.h"
#include "trajectory/optimizer.h"
#include "trajectory/problem.h"

namespace twip::trajectory {

namespace {

using casadi::SX;
namespace gq = model::gq;

// The entries: model/lagrange_terms.h, the same code as model::MassMatrix etc.
struct Trig {
  SX ct, st, ca, sa;
  Trig(const SX& theta, const SX& alpha) : ct(cos(theta)), st(sin(theta)), ca(cos(alpha)), sa(sin(alpha)) {}
};

SX MassMatrix(const model::Params& p, const SX& theta, const SX& alpha) {
  const Trig t(theta, alpha);
  SX M(8, 8);
  model::terms::SetMassMatrix(p, t.ct, t.st, t.ca, t.sa, M);
  return M;
}

SX MassMatrixDTheta(const model::Params& p, const SX& theta, const SX& alpha) {
  const Trig t(theta, alpha);
  SX D(8, 8);
  model::terms::SetMassMatrixDTheta(p, t.ct, t.st, t.ca, t.sa, D);
  return D;
}

SX MassMatrixDAlpha(const model::Params& p, const SX& theta, const SX& alpha) {
  const Trig t(theta, alpha);
  SX D(8, 8);
  model::terms::SetMassMatrixDAlpha(p, t.ct, t.st, t.ca, t.sa, D);
  return D;
}

// K = Mdot qdot - dT/dq (3.2a), as model::KineticTerm.
SX KineticTerm(const model::Params& p, const SX& theta, const SX& alpha, const SX& dq) {
  const SX Dt = MassMatrixDTheta(p, theta, alpha);
  const SX Da = MassMatrixDAlpha(p, theta, alpha);
  const SX M_dot = Dt * dq(gq::kTheta) + Da * dq(gq::kAlpha);
  SX K = mtimes(M_dot, dq);
  K(gq::kTheta) -= 0.5 * dot(dq, mtimes(Dt, dq));
  K(gq::kAlpha) -= 0.5 * dot(dq, mtimes(Da, dq));
  return K;
}

// P of (3.2a) for V = V_B + V_M (3.34), (3.36), as model::PotentialTerm.
SX PotentialTerm(const model::Params& p, const SX& alpha, const SX& dq) {
  SX P(8, 1);
  model::terms::SetPotentialTerm(p, SX(sin(alpha)), dq, P);
  return P;
}

// (3.50) + (3.51) u.
SX ForceC(const model::Params& p, bool coulomb, const SX& dq, const SX& u) {
  SX F(8, 1);
  model::terms::SetDissipativeForceC(p, dq, coulomb, F);
  F(gq::kQR) = F(gq::kQR) + u(0);
  F(gq::kQL) = F(gq::kQL) + u(1);
  return F;
}

// (3.55) S(theta), columns v_alpha, v_d, v_theta, i_R, i_L; and Sdot.
SX SelectionMatrix(const model::Params& p, const SX& theta) {
  SX S(8, 5);
  model::terms::SetSelectionMatrix(p, SX(cos(theta)), SX(sin(theta)), S);
  return S;
}

SX SelectionMatrixDot(const SX& theta, const SX& v_theta) {
  SX S_dot(8, 5);
  model::terms::SetSelectionMatrixDot(SX(cos(theta)), SX(sin(theta)), v_theta, S_dot);
  return S_dot;
}

// A x = b for a symmetric positive definite A by LDL^T elimination without
// pivoting (stable for SPD matrices), skipping structural zeros. CasADi's
// generic SX::solve uses a QR factorization (square roots and sign tests),
// which makes the expression and its second derivatives several times longer.
SX SolveSpd(const SX& A_in, const SX& b_in) {
  const casadi_int n = A_in.size1();
  SX A = densify(A_in), b = densify(b_in);
  for (casadi_int j = 0; j < n; ++j) {  // forward elimination
    for (casadi_int i = j + 1; i < n; ++i) {
      const SX a_ij = A(i, j);
      if (a_ij.is_zero()) continue;
      const SX l = a_ij / A(j, j);
      for (casadi_int c = j + 1; c < n; ++c) {
        if (!A(j, c).is_zero()) A(i, c) = A(i, c) - l * A(j, c);
      }
      A(i, j) = 0;
      b(i) = b(i) - l * b(j);
    }
  }
  SX x(n, 1);
  for (casadi_int i = n - 1; i >= 0; --i) {  // back substitution
    SX r = b(i);
    for (casadi_int c = i + 1; c < n; ++c) {
      if (!A(i, c).is_zero()) r -= A(i, c) * x(c);
    }
    x(i) = r / A(i, i);
  }
  return x;
}

// (3.5) nu_dot = -(S^T M S)^-1 S^T (M Sdot nu + K + P - F).
SX ProjectedAcceleration(const SX& M, const SX& S, const SX& S_dot, const SX& nu, const SX& K,
                         const SX& P, const SX& F) {
  const SX M_nu = mtimes(S.T(), mtimes(M, S));
  const SX rhs = mtimes(S.T(), mtimes(M, mtimes(S_dot, nu)) + K + P - F);
  return -SolveSpd(M_nu, rhs);
}

// The Lagrangian (3.1) L = T - V of (3.48)-(3.49) at (q, qdot), from the
// templated energy terms of model/energy.h (the same code the model's
// variational integrator differentiates), evaluated with SX scalars.
SX LagrangianSx(const model::Params& p, const SX& q, const SX& dq) {
  std::array<casadi::SXElem, gq::kSize> qa, va;
  for (int i = 0; i < gq::kSize; ++i) {
    qa[i] = q.nonzeros().at(i);
    va[i] = dq.nonzeros().at(i);
  }
  return SX(model::ComputeEnergyTerms(p, qa, va).L());
}

void RequireShape(const SX& x, int rows, const char* what) {
  if (x.size1() != rows || x.size2() != 1) {
    throw std::invalid_argument(std::string("twip::trajectory: ") + what + " must be " +
                                std::to_string(rows) + " x 1");
  }
}

}  // namespace

SX CDerivativeSx(const model::Params& p, const model::ModelOptions& o, const SX& x, const SX& u) {
  RequireShape(x, model::CModel::kStates, "c-model state");
  RequireShape(u, 2, "input");
  using M = model::CModel;
  const SX theta = x(M::kTheta), alpha = x(M::kAlpha), v_d = x(M::kVD), v_theta = x(M::kVTheta);
  const SX nu = x(casadi::Slice(M::kVAlpha, M::kStates));
  // The accelerations do not depend on the heading theta (the floor is the
  // same in every direction: rotating the robot about the vertical leaves
  // (3.5) unchanged), so they are formed at theta = 0, where the rotation
  // terms vanish from the expression; only the kinematics use theta. The
  // tests hold this to model::CModel at random theta.
  const SX theta0 = SX(0.0);
  const SX S = SelectionMatrix(p, theta0);
  const SX dq = mtimes(S, nu);  // (3.3)
  const SX nu_dot =
      ProjectedAcceleration(MassMatrix(p, theta0, alpha), S, SelectionMatrixDot(theta0, v_theta), nu,
                            KineticTerm(p, theta0, alpha, dq), PotentialTerm(p, alpha, dq),
                            ForceC(p, o.coulomb_friction, dq, u));
  return vertcat(std::vector<SX>{v_d * cos(theta), v_d * sin(theta), v_theta, x(M::kVAlpha),
                                 nu_dot});  // (3.96)-(3.97)
}

SX GDerivativeSx(const model::Params& p, const model::ModelOptions& o, const SX& x, const SX& u) {
  RequireShape(x, model::GModel::kStates, "g-model state");
  RequireShape(u, 2, "input");
  using G = model::GModel;
  constexpr double kAlphaGround = std::numbers::pi / 2.0;  // lying on the ground (3.1.8)
  const SX theta = x(G::kTheta), v_d = x(G::kVD), v_theta = x(G::kVTheta);
  const SX nu = vertcat(v_d, v_theta);
  // (3.87): S of (3.55) at the ground coordinates (x_B, y_B, theta, phi_R, phi_L), columns v_d, v_theta.
  const std::vector<casadi_int> rows(model::kGroundCoords.begin(), model::kGroundCoords.end());
  const std::vector<casadi_int> cols = {1, 2};
  const SX theta0 = SX(0.0);  // heading-invariant accelerations, as in CDerivativeSx
  const SX S8 = SelectionMatrix(p, theta0);
  const SX S = S8(rows, cols);
  const SX S_dot = SelectionMatrixDot(theta0, v_theta)(rows, cols);
  const SX M = MassMatrix(p, theta0, SX(kAlphaGround))(rows, rows);
  SX dq8(8, 1);
  const SX dq5 = mtimes(S, nu);
  for (int i = 0; i < 5; ++i) dq8(model::kGroundCoords[i]) = dq5(i);
  const SX K = KineticTerm(p, theta0, SX(kAlphaGround), dq8)(rows);
  const SX P(5, 1);  // (3.82): the potential is constant
  // (3.83)-(3.84): static motor torque on the wheels, omega_delta = phi_dot.
  const double kn2r = p.k_E * p.k_M * p.n_WM * p.n_WM / p.R_M;
  const double b = p.n_WM * p.k_M / p.R_M;
  const SX tau_DR = model::terms::Friction(p, SX(dq8(gq::kPhiR)), o.coulomb_friction) + kn2r * dq8(gq::kPhiR);
  const SX tau_DL = model::terms::Friction(p, SX(dq8(gq::kPhiL)), o.coulomb_friction) + kn2r * dq8(gq::kPhiL);
  SX F(5, 1);
  F(3) = -tau_DR + b * u(0);
  F(4) = -tau_DL + b * u(1);
  const SX nu_dot = ProjectedAcceleration(M, S, S_dot, nu, K, P, F);
  return vertcat(std::vector<SX>{v_d * cos(theta), v_d * sin(theta), v_theta, nu_dot});
}

SX CInputPowerSx(const SX& x, const SX& u) {
  return u(0) * x(model::CModel::kIR) + u(1) * x(model::CModel::kIL);  // (3.99)
}

SX GStaticCurrentsSx(const model::Params& p, const SX& x, const SX& u) {
  using G = model::GModel;
  const SX w_R = x(G::kVD) / p.r_W + p.d_W / p.r_W * x(G::kVTheta);  // (3.116), v_alpha = 0
  const SX w_L = x(G::kVD) / p.r_W - p.d_W / p.r_W * x(G::kVTheta);
  return vertcat((u(0) - p.k_E * p.n_WM * w_R) / p.R_M,
                 (u(1) - p.k_E * p.n_WM * w_L) / p.R_M);  // (3.68)
}

SX GInputPowerSx(const model::Params& p, const SX& x, const SX& u) {
  return dot(u, GStaticCurrentsSx(p, x, u));
}

casadi::Function MakeStepFunction(ModelKind kind, const model::Params& p,
                                  const model::ModelOptions& o, model::RkScheme scheme,
                                  int substeps, double dt) {
  const int nx = kind == ModelKind::kC ? model::CModel::kStates : model::GModel::kStates;
  const SX x = SX::sym("x", nx);
  const SX u = SX::sym("u", 2);
  // (4.2): the state augmented by the energy e; f_aug does not depend on e.
  auto f_aug = [&](const SX& z, const SX& v) -> SX {
    const SX xs = z(casadi::Slice(0, nx));
    const SX dx = kind == ModelKind::kC ? CDerivativeSx(p, o, xs, v) : GDerivativeSx(p, o, xs, v);
    const SX power = kind == ModelKind::kC ? CInputPowerSx(xs, v) : GInputPowerSx(p, xs, v);
    return vertcat(dx, power);
  };
  const SX z0 = vertcat(x, SX(1, 1));
  // The same Runge-Kutta code as the model's integrators ((4.3a)-(4.3f)).
  const SX z1 = model::RkStep(scheme, f_aug, z0, u, dt, substeps);
  const std::string name = std::string(kind == ModelKind::kC ? "c" : "g") + "_step_" +
                           SchemeName(scheme) + "x" + std::to_string(substeps);
  return casadi::Function(name, {x, u}, {z1(casadi::Slice(0, nx)), z1(nx)}, {"x", "u"},
                          {"x_next", "e"});
}

casadi::Function MakeVariationalStepFunction(const model::Params& p, const model::ModelOptions& o,
                                             double h) {
  using M = model::CModel;
  if (p.I_Wxx != p.I_Wzz) {
    throw std::invalid_argument(
        "twip::trajectory: the variational scheme needs I_Wxx = I_Wzz (the c-model state has no "
        "wheel angles)");
  }
  if (!(h > 0.0)) throw std::invalid_argument("twip::trajectory: dt must be positive");
  const SX x = SX::sym("x", M::kStates), u = SX::sym("u", 2), xn = SX::sym("x_next", M::kStates);
  // dL/dq and dL/dqdot as one function, called at the three points below.
  const SX qs = SX::sym("q", gq::kSize), vs = SX::sym("qdot", gq::kSize);
  const SX Ls = LagrangianSx(p, qs, vs);
  const casadi::Function dL("dL", {qs, vs}, {gradient(Ls, qs), gradient(Ls, vs)});
  auto L_q = [&](const SX& q, const SX& v) { return dL(std::vector<SX>{densify(q), densify(v)})[0]; };
  auto L_v = [&](const SX& q, const SX& v) { return dL(std::vector<SX>{densify(q), densify(v)})[1]; };

  const SX th0 = x(M::kTheta), th1 = xn(M::kTheta), th_mid = 0.5 * (th0 + th1);
  const SX d_x = xn(M::kXB) - x(M::kXB), d_y = xn(M::kYB) - x(M::kYB), d_th = th1 - th0;
  const SX forward = cos(th_mid) * d_x + sin(th_mid) * d_y;
  SX dq = SX::zeros(gq::kSize, 1);
  dq(gq::kXB) = d_x;
  dq(gq::kYB) = d_y;
  dq(gq::kTheta) = d_th;
  dq(gq::kAlpha) = xn(M::kAlpha) - x(M::kAlpha);
  dq(gq::kPhiR) = (forward + p.d_W * d_th) / p.r_W;  // (3.52) at the midpoint
  dq(gq::kPhiL) = (forward - p.d_W * d_th) / p.r_W;
  dq(gq::kQR) = 0.5 * h * (x(M::kIR) + xn(M::kIR));
  dq(gq::kQL) = 0.5 * h * (x(M::kIL) + xn(M::kIL));
  SX q0 = SX::zeros(gq::kSize, 1);
  q0(gq::kXB) = x(M::kXB);
  q0(gq::kYB) = x(M::kYB);
  q0(gq::kTheta) = th0;
  q0(gq::kAlpha) = x(M::kAlpha);
  const SX q1 = q0 + dq, q_mid = q0 + 0.5 * dq, v = dq / h;

  const SX S0 = SelectionMatrix(p, th0), S1 = SelectionMatrix(p, th1);
  const SX nu0 = x(casadi::Slice(M::kVAlpha, M::kStates));
  const SX nu1 = xn(casadi::Slice(M::kVAlpha, M::kStates));
  const SX Lq_mid = L_q(q_mid, v), Lv_mid = L_v(q_mid, v);
  const SX half_F = 0.5 * h * ForceC(p, o.coulomb_friction, v, u);
  // D1 L_d = h/2 L_q - L_v, D2 L_d = h/2 L_q + L_v at (q_mid, v).
  const SX p0 = L_v(q0, mtimes(S0, nu0));
  const SX del = mtimes(S0.T(), p0 + 0.5 * h * Lq_mid - Lv_mid + half_F);
  const SX p1 = 0.5 * h * Lq_mid + Lv_mid + half_F;
  const SX legendre = mtimes(S1.T(), L_v(q1, mtimes(S1, nu1)) - p1);
  const SX lateral = -sin(th_mid) * d_x + cos(th_mid) * d_y;

  // Scale: (S^T M S)^-1 at theta = alpha = 0 (constant).
  const Eigen::Matrix<double, 8, 5> Sn = model::SelectionMatrix(p, 0.0);
  const Eigen::Matrix<double, 5, 5> Mnu_inv =
      (Sn.transpose() * model::MassMatrix(p, 0.0, 0.0) * Sn).inverse();
  casadi::DM W = casadi::DM::zeros(5, 5);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) W(i, j) = Mnu_inv(i, j);
  const SX r_del = mtimes(SX(W), del);
  const SX r_leg = mtimes(SX(W), legendre);
  const SX r = vertcat(std::vector<SX>{r_del, r_leg(casadi::Slice(0, 3)), lateral});
  const SX e = u(0) * dq(gq::kQR) + u(1) * dq(gq::kQL);
  return casadi::Function("c_step_variational", {x, u, xn}, {r, e}, {"x", "u", "x_next"},
                          {"r", "e"});
}

namespace {
Eigen::VectorXd Eval(const casadi::Function& f, const Eigen::VectorXd& x, const Eigen::Vector2d& u) {
  const std::vector<casadi::DM> r = f(std::vector<casadi::DM>{
      casadi::DM(std::vector<double>(x.data(), x.data() + x.size())),
      casadi::DM(std::vector<double>{u(0), u(1)})});
  std::vector<double> out;
  for (const casadi::DM& d : r) {
    const std::vector<double> v(d);
    out.insert(out.end(), v.begin(), v.end());
  }
  return Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size()));
}

ModelKind KindOf(const Eigen::VectorXd& x) {
  if (x.size() == model::CModel::kStates) return ModelKind::kC;
  if (x.size() == model::GModel::kStates) return ModelKind::kG;
  throw std::invalid_argument("twip::trajectory: a state has 9 (c-model) or 5 (g-model) entries");
}
}  // namespace

Eigen::VectorXd EvalSymbolicDerivative(const Eigen::VectorXd& x, const Eigen::Vector2d& u,
                                       const model::Params& p, const model::ModelOptions& o) {
  const ModelKind kind = KindOf(x);
  const SX xs = SX::sym("x", x.size()), us = SX::sym("u", 2);
  const SX dx = kind == ModelKind::kC ? CDerivativeSx(p, o, xs, us) : GDerivativeSx(p, o, xs, us);
  return Eval(casadi::Function("f", {xs, us}, {dx}), x, u);
}

Eigen::VectorXd EvalSymbolicStep(const Eigen::VectorXd& x, const Eigen::Vector2d& u,
                                 const Discretization& d, double dt, const model::Params& p,
                                 const model::ModelOptions& o) {
  return Eval(MakeStepFunction(KindOf(x), p, o, d.scheme, d.substeps, dt), x, u);
}

bool LoadIpoptPlugin(std::string* why) {
  try {
    casadi::load_nlpsol("ipopt");
    return casadi::has_nlpsol("ipopt");
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return false;
  }
}

}  // namespace twip::trajectory
