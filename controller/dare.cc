#include "controller/dare.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace twip::controller {
namespace {

constexpr int kSdaMaxIterations = 100;  // doubling: 2^100 Riccati steps
// The Riccati difference iteration stops when one step changes X by less
// than this relative amount.
constexpr double kIterationRelTol = 1e-14;

void Validate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
              const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m || n == 0 || m == 0) {
    throw std::invalid_argument("DARE: inconsistent sizes A " + std::to_string(A.rows()) + "x" +
                                std::to_string(A.cols()) + ", B " + std::to_string(B.rows()) +
                                "x" + std::to_string(B.cols()) + ", Q " +
                                std::to_string(Q.rows()) + "x" + std::to_string(Q.cols()) +
                                ", R " + std::to_string(R.rows()) + "x" +
                                std::to_string(R.cols()));
  }
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("DARE: R must be symmetric positive definite");
  }
}

Eigen::MatrixXd Gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd S = R + B.transpose() * X * B;
  return S.ldlt().solve(B.transpose() * X * A);
}

double MaxAbs(const Eigen::MatrixXd& M) { return M.cwiseAbs().maxCoeff(); }

// Quadruple precision (113-bit significand, about 34 digits) for the doubling
// iteration: weights that span tens of decades (the thesis's Table C.2: r_Gy
// 4.4e-27 next to q_i 5.1e12) make I + G_k H_k so ill-conditioned that double
// precision returns a solution whose small entries, and so the gain, are
// wrong while its max-norm residual looks like round-off (docs/decisions.md,
// "The DARE in quadruple precision"). The matrices are small (n <= 10):
// software quad arithmetic makes the estimator's design about 1 ms
// (bench/design_bench, docs/performance.md).
using Quad = __float128;

struct QMat {
  Eigen::Index rows = 0, cols = 0;
  std::vector<Quad> v;
  QMat(Eigen::Index r, Eigen::Index c) : rows(r), cols(c), v(static_cast<size_t>(r * c), Quad(0)) {}
  explicit QMat(const Eigen::MatrixXd& m) : QMat(m.rows(), m.cols()) {
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j) (*this)(i, j) = m(i, j);
  }
  Quad& operator()(Eigen::Index i, Eigen::Index j) { return v[static_cast<size_t>(i * cols + j)]; }
  Quad operator()(Eigen::Index i, Eigen::Index j) const { return v[static_cast<size_t>(i * cols + j)]; }
  Eigen::MatrixXd AsDouble() const {
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = static_cast<double>((*this)(i, j));
    return m;
  }
};

Quad Abs(Quad x) { return x < 0 ? -x : x; }

QMat Identity(Eigen::Index n) {
  QMat I(n, n);
  for (Eigen::Index i = 0; i < n; ++i) I(i, i) = 1;
  return I;
}
QMat operator*(const QMat& a, const QMat& b) {
  QMat c(a.rows, b.cols);
  for (Eigen::Index i = 0; i < a.rows; ++i)
    for (Eigen::Index k = 0; k < a.cols; ++k) {
      const Quad aik = a(i, k);
      if (aik == 0) continue;
      for (Eigen::Index j = 0; j < b.cols; ++j) c(i, j) += aik * b(k, j);
    }
  return c;
}
QMat operator+(QMat a, const QMat& b) {
  for (size_t i = 0; i < a.v.size(); ++i) a.v[i] += b.v[i];
  return a;
}
QMat operator-(QMat a, const QMat& b) {
  for (size_t i = 0; i < a.v.size(); ++i) a.v[i] -= b.v[i];
  return a;
}
QMat Transpose(const QMat& a) {
  QMat t(a.cols, a.rows);
  for (Eigen::Index i = 0; i < a.rows; ++i)
    for (Eigen::Index j = 0; j < a.cols; ++j) t(j, i) = a(i, j);
  return t;
}
QMat Sym(const QMat& a) {  // (a + a^T) / 2
  QMat s = Transpose(a) + a;
  for (Quad& x : s.v) x /= 2;
  return s;
}
Quad MaxAbs(const QMat& a) {
  Quad m = 0;
  for (Quad x : a.v) m = Abs(x) > m ? Abs(x) : m;
  return m;
}
// Solves M X = B by Gaussian elimination with partial pivoting (M square);
// throws std::runtime_error on a zero pivot.
QMat Solve(QMat M, QMat B) {
  const Eigen::Index n = M.rows;
  for (Eigen::Index c = 0; c < n; ++c) {
    Eigen::Index p = c;
    for (Eigen::Index r = c + 1; r < n; ++r)
      if (Abs(M(r, c)) > Abs(M(p, c))) p = r;
    if (M(p, c) == 0) throw std::runtime_error("DARE: a singular matrix in the doubling iteration");
    if (p != c) {
      for (Eigen::Index j = 0; j < n; ++j) std::swap(M(c, j), M(p, j));
      for (Eigen::Index j = 0; j < B.cols; ++j) std::swap(B(c, j), B(p, j));
    }
    for (Eigen::Index r = c + 1; r < n; ++r) {
      const Quad f = M(r, c) / M(c, c);
      if (f == 0) continue;
      for (Eigen::Index j = c; j < n; ++j) M(r, j) -= f * M(c, j);
      for (Eigen::Index j = 0; j < B.cols; ++j) B(r, j) -= f * B(c, j);
    }
  }
  for (Eigen::Index c = n - 1; c >= 0; --c) {
    for (Eigen::Index j = 0; j < B.cols; ++j) {
      Quad s = B(c, j);
      for (Eigen::Index k = c + 1; k < n; ++k) s -= M(c, k) * B(k, j);
      B(c, j) = s / M(c, c);
    }
  }
  return B;
}

// SDA stops when the update of H_k is below this, relative to ||H_k||
// (quad round-off is 1.9e-34; quadratic convergence reaches it in one or
// two more steps).
constexpr double kSdaQuadRelTol = 1e-30;

// max_ij |rhs(X)_ij - X_ij| / sqrt(|X_ii X_jj|) of (1), in quad: the residual
// relative to each entry's own scale (a max-norm residual is blind to the
// small entries when X spans many decades).
double ScaledResidual(const QMat& A, const QMat& B, const QMat& Q, const QMat& R, const QMat& X) {
  const QMat At = Transpose(A), XB = X * B;
  const QMat S = R + Transpose(B) * XB;
  const QMat rhs = At * X * A - At * XB * Solve(S, Transpose(XB) * A) + Q;
  double worst = 0;
  for (Eigen::Index i = 0; i < X.rows; ++i)
    for (Eigen::Index j = 0; j < X.cols; ++j) {
      const double scale = std::sqrt(std::abs(static_cast<double>(X(i, i))) *
                                     std::abs(static_cast<double>(X(j, j))));
      const double e = static_cast<double>(Abs(rhs(i, j) - X(i, j)));
      worst = std::max(worst, scale > 0 ? e / scale : e);
    }
  return worst;
}

// The stabilizing X of (1) by SDA in quad precision; iterations through *k.
QMat SdaQuad(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
             const Eigen::MatrixXd& R, int* iterations) {
  const Eigen::Index n = A.rows();
  const QMat I = Identity(n), Bq(B);
  // SDA-1: A_0 = A, G_0 = B R^-1 B^T, H_0 = Q;
  //   W = I + G_k H_k,
  //   A_{k+1} = A_k W^-1 A_k,
  //   G_{k+1} = G_k + A_k W^-1 G_k A_k^T,
  //   H_{k+1} = H_k + A_k^T H_k W^-1 A_k  ->  X.
  QMat Ak(A);
  QMat Gk = Bq * Solve(QMat(R), Transpose(Bq));
  QMat Hk = Sym(QMat(Q));
  for (int k = 1; k <= kSdaMaxIterations; ++k) {
    const QMat W = I + Gk * Hk;
    const QMat WinvA = Solve(W, Ak);
    const QMat WinvG = Solve(W, Gk);
    const QMat H_next = Hk + Transpose(Ak) * Hk * WinvA;
    const QMat G_next = Gk + Ak * WinvG * Transpose(Ak);
    Ak = Ak * WinvA;
    const Quad change = MaxAbs(H_next - Hk);
    Hk = Sym(H_next);
    Gk = Sym(G_next);
    const Quad scale = MaxAbs(Hk) > 1 ? MaxAbs(Hk) : Quad(1);
    if (!std::isfinite(static_cast<double>(scale))) break;
    if (change <= Quad(kSdaQuadRelTol) * scale) {
      *iterations = k;
      return Hk;
    }
  }
  throw std::runtime_error(
      "SolveDare: the doubling iteration did not converge; is (A, B) stabilizable and "
      "(Q, A) detectable?");
}

}  // namespace

DareSolution SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                       const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Validate(A, B, Q, R);
  DareSolution s;
  const QMat X = SdaQuad(A, B, Q, R, &s.iterations);
  s.scaled_residual = ScaledResidual(QMat(A), QMat(B), QMat(Q), QMat(R), X);
  // K = (R + B^T X B)^-1 B^T X A, in quad as well.
  const QMat Bq(B), Aq(A), BtX = Transpose(Bq) * X;
  s.X = X.AsDouble();
  s.K = Solve(QMat(R) + BtX * Bq, BtX * Aq).AsDouble();
  return s;
}

FilterDareSolution SolveFilterDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Validate(A.transpose(), C.transpose(), Q, R);
  FilterDareSolution s;
  // Duality: the filter's a priori covariance is the LQR solution of (A^T, C^T).
  const QMat P = SdaQuad(A.transpose(), C.transpose(), Q, R, &s.iterations);
  s.scaled_residual = ScaledResidual(QMat(A.transpose()), QMat(C.transpose()), QMat(Q), QMat(R), P);
  const QMat Cq(C), PCt = P * Transpose(Cq);
  // M = P C^T S^-1 with S = C P C^T + R symmetric: M^T = S^-1 C P.
  const QMat S = Cq * PCt + QMat(R);
  s.P = P.AsDouble();
  s.M = Transpose(Solve(S, Transpose(PCt))).AsDouble();
  return s;
}

DareSolution SolveDareByIteration(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                  const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                  int max_iterations) {
  Validate(A, B, Q, R);
  Eigen::MatrixXd X = 0.5 * (Q + Q.transpose());
  for (int k = 1; k <= max_iterations; ++k) {
    const Eigen::MatrixXd K = Gain(A, B, R, X);
    Eigen::MatrixXd next = A.transpose() * X * (A - B * K) + Q;
    next = 0.5 * (next + next.transpose());
    const double change = MaxAbs(next - X);
    X = next;
    if (!X.allFinite()) break;
    if (change <= kIterationRelTol * std::max(1.0, MaxAbs(X))) {
      DareSolution s;
      s.X = X;
      s.K = Gain(A, B, R, X);
      s.iterations = k;
      return s;
    }
  }
  throw std::runtime_error("SolveDareByIteration: no convergence");
}

}  // namespace twip::controller
