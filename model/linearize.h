// Linearization and analysis of the TWIP models, thesis Section 3.3.
//
// LinearizeUpright: the d-form models (3.98) linearized at the equilibrium
// (upright and at rest for c and n; at rest on the ground for g), with linear
// friction (Coulomb term off, Section 3.3.1) unless the options say otherwise.
// Decouple: forward and heading subsystems (3.118)-(3.124) with inputs
// u_Fw = u_R + u_L (3.120), u_He = u_R - u_L (3.121).
// DiscretizeZoh: zero-order hold via the matrix exponential of [A B; 0 0] h.
// TransmissionZeros, IsControllable (PBH, Theorem 3.1), FlatOutput (3.128)-(3.130).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "model/models.h"
#include "model/params.h"

namespace twip::model {

enum class ModelKind { kC, kN, kG };

// "c", "n", "g"; throws std::invalid_argument otherwise.
ModelKind ParseModelKind(std::string_view name);
std::string ModelKindName(ModelKind kind);

struct LinearSystem {
  Eigen::MatrixXd A, B;
  std::vector<std::string> states, inputs;
  double dt = 0.0;  // [s] 0: continuous time; > 0: ZOH sample time
};

// Options for linearization: linear friction only by default (3.3.1). With
// coulomb_friction = true the tanh term enters with its slope d_C d_0 at zero
// speed (the "too high damping" linearization Section 3.3.1 warns about).
ModelOptions LinearizationDefaults();

// d-form A, B at the equilibrium, state orders of docs/model.md (CdModel,
// NdModel, GdModel::StateNames()), inputs (u_R, u_L). Exact (closed form):
// at the equilibrium the velocity-quadratic terms (M Sdot nu, K) and the
// derivative of (S^T M S)^-1 multiply zero, so A = M_nu^-1 S^T dQ/dx with Q
// the generalized forces (gravity, back-EMF, friction, resistance, inputs).
LinearSystem LinearizeUpright(ModelKind kind, const Params& p,
                              const ModelOptions& o = LinearizationDefaults());

// Decoupling transform T_x (rows: forward states, then heading states) for
// the d-form state order of `kind`, and T_u with (u_Fw, u_He) = T_u (u_R, u_L).
Eigen::MatrixXd DecouplingStateTransform(ModelKind kind);
Eigen::Matrix2d DecouplingInputTransform();

struct DecoupledSystem {
  LinearSystem forward, heading;
  // max |entry| of the off-diagonal blocks of T_x A T_x^-1 and T_x B T_u^-1,
  // relative to the largest entry of the matrix: zero up to round-off for the
  // symmetric robot.
  double coupling_residual = 0.0;
};
DecoupledSystem Decouple(ModelKind kind, const LinearSystem& coupled);

// ZOH: exp([A B; 0 0] dt) = [A_d B_d; 0 I].
LinearSystem DiscretizeZoh(const LinearSystem& sys, double dt);

// Eigenvalues sorted by real part, then imaginary part.
Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A);

// Finite invariant zeros of (A, B, C, D): the finite generalized eigenvalues
// of the Rosenbrock pencil ([A B; C D], [I 0; 0 0]) (square systems).
Eigen::VectorXcd TransmissionZeros(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                   const Eigen::MatrixXd& C, const Eigen::MatrixXd& D);

// Forward-dynamics output y = d + l_O alpha (3.125) for a forward subsystem
// whose states start with (d, alpha) (c and n models).
Eigen::RowVectorXd ForwardOutputRow(int n_states, double l_O);

// (3.126) Q_C = [B, AB, ..., A^(n-1) B].
Eigen::MatrixXd ControllabilityMatrix(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);
// Theorem 3.1 checked with the PBH test rank [A - lambda I, B] = n at every
// eigenvalue, which is far better conditioned than rank(Q_C) for the c-model
// (eigenvalues from 0 to -3721).
bool IsControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

// (3.128)-(3.129): the row t^T with t^T Q_C = (0, ..., 0, 1), for a
// single-input system: t is orthogonal to span{b, Ab, ..., A^(n-2) b},
// computed from an orthonormal (Arnoldi) basis of that Krylov space and
// scaled so that t^T A^(n-1) b = 1. Inverting Q_C literally is hopeless for
// the c-model in double precision (condition ~1e19: eigenvalues 0 ... -3720).
Eigen::RowVectorXd FlatOutputRow(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);
// (3.130) l_O = t(2) / t(1) of a forward subsystem with states (d, alpha, ...).
double FlatOutputLength(const LinearSystem& forward);

// Qiu and Davison's lower bound on the cheap-LQR ISE for a unit step,
// 2 sum 1/z over the real right-half-plane zeros (Section 3.3.4, Table 3.3).
double CheapLqrIseLowerBound(const Eigen::VectorXcd& zeros);

}  // namespace twip::model
