// Linear controller design of the thesis's Section 5.4 (double precision,
// offline).
//
//   1. c-d-model linearized upright (3.98), linear friction only (Section 5.2:
//      the Coulomb part is compensated through the input), discretized with a
//      zero-order hold at dt = 5 ms (5.16).
//   2. Decoupled into forward e_C,Fw = (d, alpha, v_d, v_alpha, i_Fw) and
//      heading e_C,He = (theta, v_theta, i_He) (5.17) by T_c-d and
//      T_u (3.118)-(3.122).
//   3. One LQRY per subsystem (5.20)-(5.23): state weight C^T Q_y C, input
//      weight R, solved by SolveDare.
//   4. K = T_u^-1 diag(K_Fw, K_He) T_c-d (5.24), 2 x 8 in the c-d state
//      order (d, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L), inputs
//      (u_R, u_L).
//
// Sign convention. The thesis's errors are e = x_desired - x (5.7) and the
// law is u_C = K e_C (5.19). The LQR of x[k+1] = A x + B u is u = -K_lqr x
// = K_lqr (0 - x), so K here is the plain LQR gain. With e = x_desired - x
// about an equilibrium the error moves as e[k+1] = A e[k] - B u_C[k], so
// the closed loop is A_cl = A - B K; (5.27) writes A + B K for the opposite
// sign of e. ClosedLoop() returns A - B K.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "model/linearize.h"
#include "model/params.h"

namespace twip::controller {

// Inputs of the design, one place. Defaults: thesis Section 5.4.
struct LqryInputs {
  double dt = 0.005;  // [s] sample time of the MCU loop (Section 5.4), range (0, 0.1]
  // (5.20): forward output y_Fw = d + l_O alpha with the flat-output length
  // l_O = 0.0644 m of (3.130).
  Eigen::Matrix<double, 1, 5> C_Fw = (Eigen::Matrix<double, 1, 5>() << 1, 0.0644, 0, 0, 0).finished();
  double Q_Fw = 3000.0;  // [1/m^2] output weight (5.22), range > 0
  double R_Fw = 1.0;     // [1/V^2] input weight (5.22), range > 0
  // (5.21): heading output y_He = theta.
  Eigen::Matrix<double, 1, 3> C_He = (Eigen::Matrix<double, 1, 3>() << 1, 0, 0).finished();
  double Q_He = 150.0;  // [1/rad^2] (5.23), range > 0
  double R_He = 1.0;    // [1/V^2] (5.23), range > 0
};

struct ControllerDesign {
  LqryInputs inputs;
  model::Params params;
  // Discrete-time models (dt = inputs.dt): coupled c-d (8 states) and its
  // decoupled forward (5 states) and heading (3 states) parts (5.16).
  model::LinearSystem coupled, forward, heading;
  Eigen::MatrixXd T_cd;  // 8 x 8: (e_C,Fw, e_C,He) = T_cd e_C (A.8)
  Eigen::Matrix2d T_u;   // (u_Fw, u_He) = T_u (u_R, u_L) (A.7)
  Eigen::RowVectorXd K_Fw, K_He;  // 1 x 5, 1 x 3: u_Fw = K_Fw e_C,Fw
  Eigen::MatrixXd X_Fw, X_He;     // DARE solutions of the two LQRYs
  Eigen::MatrixXd K;              // 2 x 8 (5.24): u_C = K e_C
  double dare_residual_Fw = 0, dare_residual_He = 0;

  Eigen::MatrixXd ClosedLoop() const { return coupled.A - coupled.B * K; }
};

// Throws std::invalid_argument for weights or dt outside their ranges.
ControllerDesign DesignController(const LqryInputs& in = LqryInputs{},
                                  const model::Params& p = model::Params{});

// (5.18): e_C = T_cd^-1 (e_C,Fw, e_C,He).
Eigen::VectorXd ComposeError(const ControllerDesign& d, const Eigen::VectorXd& e_Fw,
                             const Eigen::VectorXd& e_He);

// (5.6): the friction compensation's voltage amplitude u_C = R_M d_C / (n_WM k_M)
// (u_F = u_C tanh(d_0 omega_delta)).
double CoulombCompensationVoltage(const model::Params& p);

}  // namespace twip::controller
