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

}  // namespace twip::trajectory
