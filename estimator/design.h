// Design side of the state estimator (thesis Sections 6.3.2-6.3.5 and 7.5.1),
// double precision, offline. What the firmware needs from it is written into
// a generated parameter header (estimator/codegen.h) that estimator/runtime/
// includes.
//
//   Lower, linear part (6.11): the c-d-model (3.98) linearized upright with
//     linear friction (3.3.1), the rows and columns of d and theta removed
//     (no remaining state depends on them), ZOH at dt = 5 ms:
//       x_l = (alpha, v_alpha, v_d, v_theta, i_R, i_L),
//       x_l[k] = A_l x_l[k-1] + B_l u_O[k-1],  u_O = u - u_F(x_hat)  (6.10).
//   Local measurements (6.15)-(6.18), Table C.1, in LSB / counts:
//       y_l = (y_E,delta, y_G,x, y_G,y, y_S,z) = C_l x_l.
//   Gain M_l of x_l+ = x_l- + M_l (y_l - C_l x_l-) (6.16): the stationary
//     Kalman gain by duality with the LQR (6.25): P = DARE(A_l^T, C_l^T, Q_l,
//     R_l) is the a priori error covariance, M_l = P C_l^T (C_l P C_l^T +
//     R_l)^-1, with Q_l = T_w,l^T diag(q_alpha, q_valpha, q_w, q_w, q_i, q_i)
//     T_w,l (6.26)-(6.27) and R_l = diag(r_Ed, r_Gx, r_Gy, r_Sz) (6.28).
//   Upper part (6.29)-(6.36): scalar DAREs with a = 1,
//       p = (q + sqrt(q^2 + 4 q r / c^2)) / 2,   m = p c / (c^2 p + r),
//     q_x(theta) = q_xy + |q_vd cos theta|, q_y(theta) = q_xy + |q_vd sin theta|
//     (6.32)-(6.33), and a constant m_theta from q_theta, r_theta.
//   Savitzky-Golay coefficients (7.5.1): least-squares polynomial of degree
//     `degree` through `length` equally spaced samples, evaluated (or
//     differentiated) at the middle sample.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "model/linearize.h"
#include "model/params.h"

namespace twip::estimator {

// Inputs of the design, one place. Defaults: thesis Tables C.1 and C.2.
struct EstimatorInputs {
  double dt = 0.005;  // [s] R_m, sample time of the MCU loop, range (0, 0.1]
  // Table C.1 (conversion factors of the measurement matrices).
  double c_T_xy =
      1.00e3;  // [mm/m] tracker position units (the runtime takes metres, see runtime/cqlkf.h)
  double c_T_theta = 1.0;                                // [-] tracker heading
  double c_E = 3600.0 / (2.0 * 3.14159265358979323846);  // [counts/rad] encoder (900 CPR, 4x)
  double c_G = 16.4 * 180.0 / 3.14159265358979323846;  // [LSB/(rad/s)] ITG-3050 (Table C.1: 9.40e2)
  double c_S = 256.0;  // [LSB/rad] ADXL345, g c_S with c_S = 1/(3.9 mg) (Table C.1: 2.56e2)
  // Table C.2: lower part (6.27), (6.28).
  double q_alpha = 1.0;
  double q_valpha = 8.6756e-28;
  double q_omega = 1.4464e-17;
  double q_i = 5.0793e12;
  double r_Ed = 3.4009e5;
  double r_Gx = 8.3330e3;
  double r_Gy = 4.3985e-27;
  double r_Sz = 6.5133e13;
  // Table C.2: upper part (6.29)-(6.33).
  double q_xy = 1.0;
  double q_vd = 1.3116e3;
  double r_xy = 9.4493e10;
  double q_theta = 1.0;
  double r_theta = 2.2439;
  // Savitzky-Golay filters of the clock estimation (7.5.1).
  int sg_length = 15;  // N_G = N_T, odd
  int sg_degree = 5;
};

// The weights the firmware runs with (the generated header; scenario preset
// "twin"): the lower part's weights of Table C.2 replaced by weights in the
// scale (6.27) gives them (Q_l = T^T diag(q) T is the process-noise
// covariance in x_l, so q_omega = 6e-10 means 1.05 mm/s of v_d per step),
// set from the lower model's one-step prediction residual on the twin, the
// encoder sum's quantization, the chips' noise and a loose accelerometer;
// the upper part is Table C.2's. Table C.2's own lower weights (scenario
// preset "table_c2") trust the model further: with the DARE solved in quad
// precision they balance the twin and meet Tables 6.1/6.2 more closely, but
// a 1 N push for 0.3 s makes the robot fall, and a fall the model does not
// explain (the wheels held) is not seen by the tilt estimate, which the fall
// detector uses. docs/decisions.md, measured in docs/estimator.md.
EstimatorInputs TwinTunedInputs();

// The weights of Table C.2 by name (a scenario's "estimator_weights", the
// tuning of sim/tune.h), in the table's order; EstimatorWeight throws
// std::invalid_argument naming the known ones for another name.
const std::vector<std::string>& EstimatorWeightNames();
double& EstimatorWeight(EstimatorInputs& in, const std::string& name);

struct ScalarDareSolution {
  double p = 0;  // a priori error variance (6.34)
  double m = 0;  // gain (6.35): p c (c p c + r)^-1
};

// (6.34) for a = 1 in closed form. Requires q > 0, r > 0, c != 0.
ScalarDareSolution SolveScalarDare(double q, double c, double r);

struct EstimatorDesign {
  EstimatorInputs inputs;
  model::Params params;
  model::LinearSystem lower;      // discrete (6.11): 6 states, inputs (u_R, u_L)
  Eigen::MatrixXd A_c, B_c;       // the continuous lower model before the ZOH
  Eigen::MatrixXd C_l;            // 4 x 6 (6.15)
  Eigen::MatrixXd T_omega_l;      // 6 x 6 (6.26)
  Eigen::MatrixXd Q_l, R_l;       // (6.27), (6.28)
  Eigen::MatrixXd P_l;            // a priori error covariance (DARE solution)
  Eigen::MatrixXd M_l;            // 6 x 4 local update gain (6.16)
  double dare_residual = 0;       // the dual DARE's scaled residual (controller::FilterDareSolution)
  ScalarDareSolution theta;       // m_u,theta
  Eigen::VectorXd sg_smooth;      // length sg_length: smoothed value at the middle
  Eigen::VectorXd sg_derivative;  // first derivative at the middle [1/sample]
};

// Throws std::invalid_argument for inputs outside their ranges.
EstimatorDesign DesignEstimator(const EstimatorInputs& in = EstimatorInputs{},
                                const model::Params& p = model::Params{});

// Savitzky-Golay convolution weights h (oldest sample first): the
// `derivative`-th derivative (0 or 1) at the middle of the least-squares
// polynomial of degree `degree` through `length` samples, per sample^derivative.
Eigen::VectorXd SavitzkyGolayWeights(int length, int degree, int derivative);

// The estimator's state order (6.8) and the index of x_l's states in the
// c-d-model's order (d, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L).
inline constexpr int kLowerStates = 6;
inline constexpr int kLowerMeasurements = 4;
inline constexpr int kLowerInCd[kLowerStates] = {2, 3, 4, 5, 6, 7};

}  // namespace twip::estimator
