// Estimated domain of attraction (EDoA) of the closed loop, thesis Section 5.5.
//
// For the discrete closed loop e_C[k+1] = A_cl e_C[k] (A_cl = A - B K, see
// design.h for the sign) find the quadratic Lyapunov function
// V = e_C^T P e_C (5.25) whose level set V <= eta0 = 1 is as large as
// possible while
//   - V decays at least at rate beta: A_cl^T P A_cl <= (1 - beta) P   (5.29b)
//   - inside it no input and no limited state leaves its limit:
//       k_i^T P^-1 k_i <= u_C,i^2  (i = R, L)                        (5.31a)
//       g_j^T P^-1 g_j <= e_C,j^2  (j = alpha, i_R, i_L)             (5.31b)
// With Q = P^-1 this is the convex problem (5.33):
//   max log det Q  s.t.  [(1-beta) Q, Q A_cl^T; A_cl Q, Q] >= 0,
//                        k_i^T Q k_i <= u_C,i^2,  Q_jj <= e_C,j^2.
// log det Q is maximized through (det Q)^(1/8), which has the same
// maximizer and is SDP-representable (Ben-Tal and Nemirovski, Lectures on
// Modern Convex Optimization, Sec. 4.2): [Q, D; D^T, diag(D)] >= 0 with D
// lower triangular, and t <= (prod D_ii)^(1/8) by a binary tree of 2 x 2
// LMIs [[a, s], [s, b]] >= 0 (s^2 <= a b). Solver: SDPA (sdp.h).
//
// From P: L = N (N^T P N)^-1 N^T P of (5.42), N = (e_d, e_theta) (5.35),
// and L_d with N = e_d only (the default of Section 5.6: theta's degree of
// freedom removed).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "controller/design.h"
#include "controller/sdp.h"

namespace twip::controller {

// The parameters of one DoA estimate (Tables 5.3, 5.4).
struct DoaLimits {
  std::string name;  // identifier-like: setpoint, trajectory_static, trajectory_dynamic
  double u_C = 7.14;        // [V] u_C,R,eta0 = u_C,L,eta0: input available to the controller
  double e_alpha = 0.5236;  // [rad] e_C,alpha,eta0
  double e_i = 2.82;        // [A] e_C,iR,eta0 = e_C,iL,eta0
  double beta = 4e-3;       // [-] minimum decay rate per sample (5.26), (0, 1)
  double k_S = 2.0 / 3.0;   // [-] safe level eta_S = k_S eta0 of the command governor, (0, 1]
};

DoaLimits SetpointDoaLimits();           // Table 5.3
DoaLimits TrajectoryStaticDoaLimits();   // Table 5.4, static allocation
DoaLimits TrajectoryDynamicDoaLimits();  // Table 5.4, dynamic allocation
std::vector<DoaLimits> ThesisDoaLimits();  // the three above

struct DoaResult {
  DoaLimits limits;
  Eigen::MatrixXd P, Q;  // 8 x 8, c-d state order; P = Q^-1
  double eta0 = 1.0;     // limiting level set (5.30)
  Eigen::MatrixXd L;     // (5.42), two degrees of freedom (d, theta)
  Eigen::MatrixXd L_d;   // (5.42) with N = e_d: one degree of freedom (d)
  double log_det_Q = 0;
  SdpResult sdp;
  // Independent checks in Eigen (relative to the size of the matrices):
  double decay_lmi_min_eig = 0;   // min eig of (5.33c) / ||(5.33c)||
  double decay_max_ratio = 0;     // max eig of P^-1/2 A_cl^T P A_cl P^-1/2: <= 1 - beta
  double limit_max_ratio = 0;     // max over (5.33d), (5.33e) of lhs / limit^2: <= 1
};

// Throws std::invalid_argument on limits out of range, std::runtime_error if
// SDPA does not reach an optimal solution.
DoaResult EstimateDoa(const ControllerDesign& d, const DoaLimits& limits,
                      const SdpOptions& options = SdpOptions{});

// (5.57)-(5.59): the share nu[k] in [0, 1] of the tightest limit that a
// trajectory takes at step k, from its feedforward voltages and desired tilt
// and currents (each a sequence of equal length).
std::vector<double> AllocationShare(const DoaLimits& l, const std::vector<double>& u_R,
                                    const std::vector<double>& u_L,
                                    const std::vector<double>& alpha,
                                    const std::vector<double>& i_R,
                                    const std::vector<double>& i_L);

// (5.71): the smallest decay rate beta for which dynamic allocation is safe
// along nu[k]: max over k of (2 (1 - nu) dnu - dnu^2) / (1 - nu)^2 with
// dnu = nu[k+1] - nu[k] (0 if nu never grows). Returns 1 or more when a
// step leaves nothing for the controller (nu[k+1] = 1): no beta < 1 works.
double RequiredDecayRate(const std::vector<double>& nu);
// The same, and the step k whose growth nu[k] -> nu[k+1] sets it (-1 if nu
// never grows) in *step.
double RequiredDecayRate(const std::vector<double>& nu, int* step);

// (5.42): L = N (N^T P N)^-1 N^T P for the columns `dofs` of the identity.
Eigen::MatrixXd ReferenceProjection(const Eigen::MatrixXd& P, const std::vector<int>& dofs);

}  // namespace twip::controller
