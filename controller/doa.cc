#include "controller/doa.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "model/models.h"

namespace twip::controller {
namespace {

using I = model::CdModel::Index;
constexpr int n = model::CdModel::kStates;  // 8 = 2^3: the geometric-mean tree is complete

// Adds the upper triangle of coef * M to G_var of `block` at offset (r0, c0)
// for a symmetric placement: entries of a block (r0.., c0..) with r0 != c0
// stand for the transposed block too.
void AddDense(LmiProblem& p, int var, int block, int r0, int c0, const Eigen::MatrixXd& M) {
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c) {
      const int R = r0 + static_cast<int>(r), C = c0 + static_cast<int>(c);
      if (M(r, c) == 0.0) continue;
      if (r0 == c0 && R > C) continue;  // diagonal block: upper triangle only
      p.Add(var, block, R, C, M(r, c));
    }
}

double MinEigRelative(const Eigen::MatrixXd& G) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff() / std::max(1e-300, es.eigenvalues().cwiseAbs().maxCoeff());
}

void Validate(const DoaLimits& l) {
  if (!(l.u_C > 0 && l.e_alpha > 0 && l.e_i > 0))
    throw std::invalid_argument("DoA '" + l.name + "': limits must be positive");
  if (!(l.beta > 0 && l.beta < 1))
    throw std::invalid_argument("DoA '" + l.name + "': beta must be in (0, 1)");
  if (!(l.k_S > 0 && l.k_S <= 1))
    throw std::invalid_argument("DoA '" + l.name + "': k_S must be in (0, 1]");
}

}  // namespace

DoaLimits SetpointDoaLimits() {
  DoaLimits l;
  l.name = "setpoint";
  l.u_C = 7.14;                 // u_bat - u_F,max = 7.4 V - 0.26 V
  l.e_alpha = M_PI / 6.0;       // tilt limited to pi/6 for linearity
  l.e_i = 2.82;                 // 3 A - 0.18 A of the friction compensation
  l.beta = 4e-3;
  l.k_S = 2.0 / 3.0;
  return l;
}

DoaLimits TrajectoryStaticDoaLimits() {
  DoaLimits l;
  l.name = "trajectory_static";
  l.u_C = 2.85;  // (5.48)
  l.e_alpha = 0.34;
  l.e_i = 2.45;
  l.beta = 4e-3;
  l.k_S = 0.5;
  return l;
}

DoaLimits TrajectoryDynamicDoaLimits() {
  DoaLimits l;
  l.name = "trajectory_dynamic";
  l.u_C = 7.14;  // (5.51)-(5.53) at a zero trajectory
  l.e_alpha = 0.39;
  l.e_i = 2.82;
  l.beta = 6.6e-3;
  l.k_S = 0.5;
  return l;
}

std::vector<DoaLimits> ThesisDoaLimits() {
  return {SetpointDoaLimits(), TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits()};
}

std::vector<double> AllocationShare(const DoaLimits& l, const std::vector<double>& u_R,
                                    const std::vector<double>& u_L,
                                    const std::vector<double>& alpha,
                                    const std::vector<double>& i_R,
                                    const std::vector<double>& i_L) {
  const size_t n_k = u_R.size();
  if (u_L.size() != n_k || alpha.size() != n_k || i_R.size() != n_k || i_L.size() != n_k)
    throw std::invalid_argument("AllocationShare: sequences of different lengths");
  std::vector<double> nu(n_k);
  for (size_t k = 0; k < n_k; ++k) {
    nu[k] = std::max({std::abs(u_R[k]) / l.u_C, std::abs(u_L[k]) / l.u_C,
                      std::abs(alpha[k]) / l.e_alpha, std::abs(i_R[k]) / l.e_i,
                      std::abs(i_L[k]) / l.e_i});  // (5.57)-(5.59)
    nu[k] = std::min(nu[k], 1.0);
  }
  return nu;
}

double RequiredDecayRate(const std::vector<double>& nu) { return RequiredDecayRate(nu, nullptr); }

double RequiredDecayRate(const std::vector<double>& nu, int* step) {
  double beta = 0.0;
  int at = -1;
  for (size_t k = 0; k + 1 < nu.size(); ++k) {
    const double dnu = nu[k + 1] - nu[k];
    if (dnu <= 0.0) continue;  // a growing level set needs no decay
    const double free = 1.0 - nu[k];
    if (free <= 0.0) {
      beta = std::numeric_limits<double>::infinity();
      at = static_cast<int>(k);
      break;
    }
    const double b = (2.0 * free * dnu - dnu * dnu) / (free * free);  // (5.71)
    if (b > beta) {
      beta = b;
      at = static_cast<int>(k);
    }
  }
  if (step) *step = at;
  return beta;
}

Eigen::MatrixXd ReferenceProjection(const Eigen::MatrixXd& P, const std::vector<int>& dofs) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(P.rows(), static_cast<Eigen::Index>(dofs.size()));
  for (size_t k = 0; k < dofs.size(); ++k) N(dofs[k], static_cast<Eigen::Index>(k)) = 1.0;  // (5.35)
  const Eigen::MatrixXd NtPN = N.transpose() * P * N;
  return N * NtPN.ldlt().solve(N.transpose() * P);  // (5.42)
}

DoaResult EstimateDoa(const ControllerDesign& d, const DoaLimits& limits,
                      const SdpOptions& options) {
  Validate(limits);
  if (d.K.cols() != n) throw std::invalid_argument("EstimateDoa: expects the 8-state c-d model");
  // Diagonal scaling e = S z for the solver: s_j is the largest |e_j| that,
  // alone, keeps every limit (5.33d)-(5.33e), so the scaled ellipsoid has
  // axes of order one (the states span 0.3 m to 50 rad/s). The problem in z
  // is (5.33) with A_z = S^-1 A_cl S, k_z = S k, Q = S Q_z S, and
  // log det Q = log det Q_z + const: the same maximizer.
  const int limited[3] = {I::kAlpha, I::kIR, I::kIL};
  const double lim[3] = {limits.e_alpha, limits.e_i, limits.e_i};
  Eigen::VectorXd s(n);
  for (int j = 0; j < n; ++j) {
    double sj = std::numeric_limits<double>::infinity();
    for (int r = 0; r < 2; ++r)
      if (d.K(r, j) != 0.0) sj = std::min(sj, limits.u_C / std::abs(d.K(r, j)));
    for (int k = 0; k < 3; ++k)
      if (j == limited[k]) sj = std::min(sj, lim[k]);
    if (!std::isfinite(sj)) sj = 1.0;
    s(j) = sj;
  }
  const Eigen::MatrixXd Acl = s.cwiseInverse().asDiagonal() * d.ClosedLoop() * s.asDiagonal();
  const Eigen::MatrixXd K = d.K * s.asDiagonal();

  LmiProblem p;
  // Q symmetric: one variable per (i <= j).
  int q_var[n][n];
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) q_var[i][j] = q_var[j][i] = p.AddVariable();
  // D lower triangular (i >= j).
  int d_var[n][n];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) d_var[i][j] = p.AddVariable();

  const int decay = p.AddSdpBlock(2 * n);   // (5.33c)
  const int logdet = p.AddSdpBlock(2 * n);  // [Q, D; D^T, diag(D)] >= 0
  const int lp = p.AddLpBlock(5);           // (5.33d), (5.33e)
  const double u2 = limits.u_C * limits.u_C;
  double e2[3];  // scaled: Q_jj = s_j^2 Qz_jj <= lim^2
  for (int k = 0; k < 3; ++k) e2[k] = lim[k] * lim[k] / (s(limited[k]) * s(limited[k]));
  p.Add(0, lp, 0, 0, u2);
  p.Add(0, lp, 1, 1, u2);
  for (int k = 0; k < 3; ++k) p.Add(0, lp, 2 + k, 2 + k, e2[k]);

  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      const int v = q_var[i][j];
      Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, n);
      E(i, j) = E(j, i) = 1.0;
      AddDense(p, v, decay, 0, 0, (1.0 - limits.beta) * E);
      AddDense(p, v, decay, n, n, E);
      AddDense(p, v, decay, 0, n, E * Acl.transpose());  // upper-right block Q A_cl^T
      AddDense(p, v, logdet, 0, 0, E);
      for (int r = 0; r < 2; ++r) {
        const double kEk = (K.row(r) * E * K.row(r).transpose())(0, 0);
        if (kEk != 0.0) p.Add(v, lp, r, r, -kEk);
      }
      for (int k = 0; k < 3; ++k)
        if (i == limited[k] && j == limited[k]) p.Add(v, lp, 2 + k, 2 + k, -1.0);
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) {
      p.Add(d_var[i][j], logdet, i, n + j, 1.0);  // D (lower triangular) top-right
      if (i == j) p.Add(d_var[i][i], logdet, n + i, n + i, 1.0);  // diag(D)
    }
  // Geometric-mean tree over diag(D): level 1 pairs, level 2 pairs, top.
  auto mean2 = [&](int a_var, int b_var) {
    const int mean = p.AddVariable();
    const int blk = p.AddSdpBlock(2);
    p.Add(a_var, blk, 0, 0, 1.0);
    p.Add(b_var, blk, 1, 1, 1.0);
    p.Add(mean, blk, 0, 1, 1.0);
    return mean;
  };
  std::vector<int> level = {d_var[0][0], d_var[1][1], d_var[2][2], d_var[3][3],
                            d_var[4][4], d_var[5][5], d_var[6][6], d_var[7][7]};
  while (level.size() > 1) {
    std::vector<int> next;
    for (size_t k = 0; k + 1 < level.size(); k += 2) next.push_back(mean2(level[k], level[k + 1]));
    level = next;
  }
  const int t = level[0];
  p.SetObjective(t, -1.0);  // maximize (det Q)^(1/8)

  DoaResult r;
  r.limits = limits;
  r.sdp = SolveSdpa(p, options);
  if (!r.sdp.optimal) {
    throw std::runtime_error("EstimateDoa '" + limits.name + "': SDPA ended with phase " +
                             r.sdp.phase + " after " + std::to_string(r.sdp.iterations) +
                             " iterations");
  }
  Eigen::MatrixXd Qz(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Qz(i, j) = r.sdp.x(q_var[i][j] - 1);
  r.Q = s.asDiagonal() * Qz * s.asDiagonal();
  r.P = r.Q.inverse();
  r.P = 0.5 * (r.P + r.P.transpose());
  r.eta0 = 1.0;
  r.log_det_Q = std::log(r.Q.determinant());
  r.L = ReferenceProjection(r.P, {I::kD, I::kTheta});
  r.L_d = ReferenceProjection(r.P, {I::kD});

  // Independent checks of what SDPA returned, in the original coordinates.
  const Eigen::MatrixXd Acl0 = d.ClosedLoop();
  const Eigen::MatrixXd& K0 = d.K;
  Eigen::MatrixXd G(2 * n, 2 * n);
  G << (1.0 - limits.beta) * r.Q, r.Q * Acl0.transpose(), Acl0 * r.Q, r.Q;
  r.decay_lmi_min_eig = MinEigRelative(G);
  Eigen::LLT<Eigen::MatrixXd> llt(r.Q);  // Q = C C^T; P^-1/2 ~ C
  const Eigen::MatrixXd C = llt.matrixL();
  const Eigen::MatrixXd M = C.transpose() * Acl0.transpose() * r.P * Acl0 * C;
  r.decay_max_ratio = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (M + M.transpose()),
                                                                     Eigen::EigenvaluesOnly)
                          .eigenvalues()
                          .maxCoeff();
  double worst = 0.0;
  for (int row = 0; row < 2; ++row)
    worst = std::max(worst, (K0.row(row) * r.Q * K0.row(row).transpose())(0, 0) / u2);
  for (int k = 0; k < 3; ++k)
    worst = std::max(worst, r.Q(limited[k], limited[k]) / (lim[k] * lim[k]));
  r.limit_max_ratio = worst;
  return r;
}

}  // namespace twip::controller
