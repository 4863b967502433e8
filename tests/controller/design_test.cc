// DARE solver and the LQRY design of Section 5.4 (5.16)-(5.24).
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>

#include "controller/dare.h"
#include "controller/design.h"

namespace twip::controller {
namespace {

// Round-off bound of a DARE residual relative to ||X|| for these small
// (n <= 8) well-scaled problems: a few hundred ulps.
constexpr double kDareResidualTol = 1e-12;
// SDA and the Riccati difference iteration stop at 1e-14 relative change;
// their solutions agree to what the slower (linear) one leaves: 1e-9 of ||X||.
constexpr double kIndependentRouteRelTol = 1e-9;
// T_cd, T_u are integer matrices; the composition K only round-off.
constexpr double kRoundOff = 1e-12;

double RelDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

double SpectralRadius(const Eigen::MatrixXd& A) {
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

TEST(DareTest, ScalarMatchesClosedForm) {
  // x+ = a x + b u, cost q x^2 + r u^2: X solves b^2 X^2 + (r - a^2 r - q b^2) X - q r = 0.
  const double a = 1.2, b = 0.5, q = 2.0, r = 3.0;
  const double B2 = b * b, lin = r - a * a * r - q * B2;
  const double X = (-lin + std::sqrt(lin * lin + 4.0 * B2 * q * r)) / (2.0 * B2);
  const DareSolution s = SolveDare(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                                   Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r));
  EXPECT_NEAR(s.X(0, 0), X, kDareResidualTol * X);
  EXPECT_NEAR(s.K(0, 0), a * b * X / (r + B2 * X), kDareResidualTol);
}

TEST(DareTest, DoubleIntegratorAgreesWithIterationAndHasSmallResidual) {
  const double h = 0.01;
  Eigen::Matrix2d A;
  A << 1, h, 0, 1;
  Eigen::Vector2d B(0.5 * h * h, h);
  const Eigen::Matrix2d Q = Eigen::Vector2d(1.0, 0.1).asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  const DareSolution sda = SolveDare(A, B, Q, R);
  const DareSolution it = SolveDareByIteration(A, B, Q, R);
  EXPECT_LT(sda.scaled_residual, kDareResidualTol);
  EXPECT_LT(RelDiff(sda.X, it.X), kIndependentRouteRelTol);
  EXPECT_LT(SpectralRadius(A - B * sda.K), 1.0);
  EXPECT_LT(sda.iterations, 40);  // doubling: quadratic convergence
}

TEST(DareTest, RejectsBadInput) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2), B = Eigen::MatrixXd::Ones(2, 1);
  EXPECT_THROW(SolveDare(A, B, Eigen::MatrixXd::Identity(2, 2), -Eigen::MatrixXd::Identity(1, 1)),
               std::invalid_argument);
  EXPECT_THROW(SolveDare(A, B, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(1, 1)),
               std::invalid_argument);
}

TEST(DesignTest, DecoupledModelsAreTheBlocksOfTheCoupledDiscreteModel) {
  const ControllerDesign d = DesignController();
  ASSERT_EQ(d.coupled.A.rows(), 8);
  EXPECT_DOUBLE_EQ(d.coupled.dt, 0.005);
  const Eigen::MatrixXd At = d.T_cd * d.coupled.A * d.T_cd.inverse();
  const Eigen::MatrixXd Bt = d.T_cd * d.coupled.B * d.T_u.inverse();
  EXPECT_LT(RelDiff(At.topLeftCorner(5, 5), d.forward.A), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(At.bottomRightCorner(3, 3), d.heading.A), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(Bt.block(0, 0, 5, 1), d.forward.B), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(Bt.block(5, 1, 3, 1), d.heading.B), kIndependentRouteRelTol);
  EXPECT_LT(At.topRightCorner(5, 3).cwiseAbs().maxCoeff(), kIndependentRouteRelTol);
  EXPECT_LT(Bt.block(0, 1, 5, 1).cwiseAbs().maxCoeff(), kIndependentRouteRelTol);
}

TEST(DesignTest, LqryGainsSolveTheirRiccatiEquationsAndAgreeWithIteration) {
  const ControllerDesign d = DesignController();
  EXPECT_LT(d.dare_residual_Fw, kDareResidualTol);
  EXPECT_LT(d.dare_residual_He, kDareResidualTol);
  const LqryInputs& in = d.inputs;
  const DareSolution fw = SolveDareByIteration(d.forward.A, d.forward.B,
                                               in.C_Fw.transpose() * in.Q_Fw * in.C_Fw,
                                               Eigen::MatrixXd::Constant(1, 1, in.R_Fw));
  const DareSolution he = SolveDareByIteration(d.heading.A, d.heading.B,
                                               in.C_He.transpose() * in.Q_He * in.C_He,
                                               Eigen::MatrixXd::Constant(1, 1, in.R_He));
  EXPECT_LT(RelDiff(d.X_Fw, fw.X), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(d.X_He, he.X), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(d.K_Fw, fw.K), kIndependentRouteRelTol);
  EXPECT_LT(RelDiff(d.K_He, he.K), kIndependentRouteRelTol);
}

TEST(DesignTest, ComposedGainStabilizesTheCoupledModel) {
  const ControllerDesign d = DesignController();
  ASSERT_EQ(d.K.rows(), 2);
  ASSERT_EQ(d.K.cols(), 8);
  EXPECT_LT(SpectralRadius(d.ClosedLoop()), 1.0);
  // The thesis remarks (Section 5.4) that the same gain follows from one LQR
  // of the coupled model with the weights transformed: Q = T_cd^T diag(Q_Fw, Q_He) T_cd,
  // R = T_u^T diag(R_Fw, R_He) T_u.
  Eigen::MatrixXd Qb = Eigen::MatrixXd::Zero(8, 8);
  Qb.topLeftCorner(5, 5) = d.inputs.C_Fw.transpose() * d.inputs.Q_Fw * d.inputs.C_Fw;
  Qb.bottomRightCorner(3, 3) = d.inputs.C_He.transpose() * d.inputs.Q_He * d.inputs.C_He;
  const Eigen::MatrixXd Q = d.T_cd.transpose() * Qb * d.T_cd;
  const Eigen::Matrix2d R = d.T_u.transpose() * Eigen::Vector2d(d.inputs.R_Fw, d.inputs.R_He).asDiagonal() * d.T_u;
  const DareSolution full = SolveDare(d.coupled.A, d.coupled.B, Q, R);
  EXPECT_LT(RelDiff(d.K, full.K), kIndependentRouteRelTol);
}

TEST(DesignTest, GainActsOnCdOrderAndSymmetricInputs) {
  // A pure forward error (d) gives equal voltages on both sides, a pure
  // heading error (theta) opposite ones: the symmetric robot.
  const ControllerDesign d = DesignController();
  Eigen::VectorXd e = Eigen::VectorXd::Zero(8);
  e(0) = 0.1;  // d
  Eigen::Vector2d u = d.K * e;
  EXPECT_NEAR(u(0), u(1), kRoundOff);
  e.setZero();
  e(1) = 0.1;  // theta
  u = d.K * e;
  EXPECT_NEAR(u(0), -u(1), kRoundOff);
  // K = T_u^-1 diag(K_Fw, K_He) T_cd: u_R = (u_Fw + u_He) / 2.
  EXPECT_NEAR(d.K(0, 0), 0.5 * d.K_Fw(0), kRoundOff);
  EXPECT_NEAR(d.K(0, 1), 0.5 * d.K_He(0), kRoundOff);
  EXPECT_NEAR(d.K(0, 6), 0.5 * (d.K_Fw(4) + d.K_He(2)), kRoundOff);  // i_R enters i_Fw and i_He
  EXPECT_NEAR(d.K(1, 7), 0.5 * (d.K_Fw(4) + d.K_He(2)), kRoundOff);  // i_L: -(-) in u_L
}

TEST(DesignTest, ComposeErrorInvertsTheStateTransform) {
  const ControllerDesign d = DesignController();
  Eigen::VectorXd x(8);
  x << 0.3, -0.2, 0.05, 0.4, 0.25, -0.1, 0.7, -0.3;
  const Eigen::VectorXd t = d.T_cd * x;
  EXPECT_LT((ComposeError(d, t.head(5), t.tail(3)) - x).cwiseAbs().maxCoeff(), kRoundOff);
}

TEST(DesignTest, RejectsNonPositiveWeights) {
  LqryInputs in;
  in.Q_Fw = 0;
  EXPECT_THROW(DesignController(in), std::invalid_argument);
  in = LqryInputs{};
  in.dt = 0;
  EXPECT_THROW(DesignController(in), std::invalid_argument);
}

}  // namespace
}  // namespace twip::controller
