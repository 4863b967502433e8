// Discrete-time algebraic Riccati equation (DARE)
//
//   X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,           (1)
//
// whose stabilizing solution X = X^T >= 0 gives the LQR gain
// K = (R + B^T X B)^-1 B^T X A of u[k] = -K x[k] (Section 5.4 designs its
// two LQRYs with it). Sizes: A n x n, B n x m, Q n x n symmetric >= 0,
// R m x m symmetric > 0.
//
// SolveDare: the structure-preserving doubling algorithm (SDA) of Chu, Fan
// and Lin (2005), quadratically convergent, iterated in quadruple precision
// (__float128: weights spanning tens of decades, as the thesis's Table C.2,
// lose the small entries of X in double; docs/decisions.md, "The DARE in
// quadruple precision"); needs (A, B) stabilizable and (Q, A) detectable,
// throws std::invalid_argument on bad sizes or R not positive definite,
// std::runtime_error if it does not converge.
// SolveFilterDare: the stationary Kalman filter of x[k+1] = A x[k] + w,
// y = C x + v (covariances Q, R) by duality: the a priori covariance P =
// SolveDare(A^T, C^T, Q, R).X and the update gain M = P C^T (C P C^T + R)^-1,
// both from the quad solution.
// SolveDareByIteration: the Riccati difference equation iterated from X = Q
// until it stops changing (linear convergence): an independent route used by
// the tests to check SolveDare.
#pragma once

#include <Eigen/Dense>

namespace twip::controller {

struct DareSolution {
  Eigen::MatrixXd X;  // stabilizing solution of (1)
  Eigen::MatrixXd K;  // (R + B^T X B)^-1 B^T X A, for u = -K x
  int iterations = 0;
  // max_ij |rhs(X) - X|_ij / sqrt(|X_ii X_jj|) of (1) in quad, before X is
  // rounded to double (0 for SolveDareByIteration, which does not compute it)
  double scaled_residual = 0;
};

DareSolution SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                       const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

struct FilterDareSolution {
  Eigen::MatrixXd P;  // a priori error covariance
  Eigen::MatrixXd M;  // update gain P C^T (C P C^T + R)^-1
  int iterations = 0;
  double scaled_residual = 0;  // as DareSolution's, of the dual DARE
};

FilterDareSolution SolveFilterDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                   const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

DareSolution SolveDareByIteration(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                  const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                  int max_iterations = 1000000);

}  // namespace twip::controller
