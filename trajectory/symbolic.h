// The c- and g-model dynamics as CasADi SX expressions, for exact sparse
// derivatives in the optimizer (Section 4.2).
//
// These are written from the same equations as model/lagrange.cc and
// model/models.cc (M, dM/dtheta, dM/dalpha, K, P, F of (3.2a), S and Sdot of
// (3.55), the projection (3.5)); tests/trajectory checks them against
// model::CModel::Derivative and model::GModel::Derivative at random states,
// so the two copies cannot drift apart.
//
// State orders are those of model/models.h:
//   c (3.57): x_B, y_B, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L
//   g (3.88): x_B, y_B, theta, v_d, v_theta
// Only trajectory/*.cc and tests include this header (CasADi is heavy).
#pragma once

#include <casadi/casadi.hpp>

#include "model/integrators.h"
#include "model/models.h"

namespace twip::trajectory {

// (3.60) x_dot = f_c(x) + G_c u; x is 9 x 1, u = (u_R, u_L) 2 x 1.
casadi::SX CDerivativeSx(const model::Params& p, const model::ModelOptions& o, const casadi::SX& x,
                         const casadi::SX& u);
// (3.91) for the g-model; x is 5 x 1.
casadi::SX GDerivativeSx(const model::Params& p, const model::ModelOptions& o, const casadi::SX& x,
                         const casadi::SX& u);
// Electrical input power u_R i_R + u_L i_L (3.99) [W]: with the state's
// currents for the c-model, with the static currents (3.68) for the g-model.
casadi::SX CInputPowerSx(const casadi::SX& x, const casadi::SX& u);
casadi::SX GInputPowerSx(const model::Params& p, const casadi::SX& x, const casadi::SX& u);
// Static currents (3.68) of the g-model, 2 x 1 [A].
casadi::SX GStaticCurrentsSx(const model::Params& p, const casadi::SX& x, const casadi::SX& u);

enum class ModelKind { kC, kG };

// One discretization step of length dt of the augmented ODE (4.2)
// (x, e)_dot = (f(x) + G u, P_in(x, u)) with `substeps` RK substeps and u
// held: Function (x, u) -> (x_next, e), e the input energy over the step
// (4.3f) [J]. An SX function, so CasADi derives its sparse Jacobians and
// Hessians symbolically.
casadi::Function MakeStepFunction(ModelKind kind, const model::Params& p,
                                  const model::ModelOptions& o, model::RkScheme scheme,
                                  int substeps, double dt);

// One step of length dt of the variational integrator (VarInt, Section 4.2;
// the same discrete mechanics as model::VariationalIntegrator, see
// model/variational.h) for the c-model, as implicit equations:
// Function (x, u, x_next) -> (r, e) with r = 0 (9 x 1) exactly when x_next is
// the integrator's step from x under the held input u, and e the input
// energy over the step [J].
//
// Coordinates q (3.46) at t_k are (x_B, y_B, theta, alpha) of x[k] with wheel
// angles and charges 0 (they are cyclic: the Lagrangian (3.1) depends on the
// charges only through V_M, linearly, and not on the wheel angles, since
// I_Wxx = I_Wzz), at t_k+1 the pose of x[k+1] and the increments:
//   phi_R,L from the discrete nonholonomic constraints (3.52) at the midpoint
//     heading, r_W dphi = (cos dx + sin dy) +- d_W dtheta;
//   charges dq_R,L = dt (i[k] + i[k+1]) / 2.
// The discrete Lagrangian is the midpoint rule L_d = dt L(q_mid, dq/dt),
// the forcing (friction (3.37), resistance (3.38), voltages (3.51)) is
// F^- = F^+ = dt/2 F(dq/dt, u) (Lagrange-d'Alembert). Rows of r:
//   0-4  the discrete Euler-Lagrange equations projected on the admissible
//        velocities, S(theta_k)^T (p_k + D1 L_d + F^-) = 0, which removes the
//        constraint forces A^T lambda; p_k = dL/dqdot at (q_k, S nu_k);
//   5-7  the discrete Legendre transform at t_k+1 for v_alpha, v_d, v_theta:
//        S(theta_k+1)^T (dL/dqdot(q_k+1, S nu_k+1) - D2 L_d - F^+) = 0 (its
//        current rows follow from rows 3-4 and the charge increments above);
//   8    the lateral constraint of (3.52), -sin dx + cos dy = 0 at the midpoint.
// Rows 0-7 are scaled by the inverse of S^T M S at alpha = 0, so they are in
// units of the velocities nu (rad/s, m/s, A). The currents therefore follow
// the implicit midpoint rule, which is A-stable, so one 5 ms step suffices
// for the electrical mode lambda_8 that forces 10 RK substeps.
// e = u_R dq_R + u_L dq_L: the work of the discrete voltage forces, the
// discrete counterpart of (4.1).
casadi::Function MakeVariationalStepFunction(const model::Params& p, const model::ModelOptions& o,
                                             double dt);

}  // namespace twip::trajectory
