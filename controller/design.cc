#include "controller/design.h"

#include <stdexcept>

#include "controller/dare.h"

namespace twip::controller {

ControllerDesign DesignController(const LqryInputs& in, const model::Params& p) {
  if (!(in.dt > 0.0 && in.dt <= 0.1)) throw std::invalid_argument("design: dt must be in (0, 0.1] s");
  if (!(in.Q_Fw > 0 && in.R_Fw > 0 && in.Q_He > 0 && in.R_He > 0)) {
    throw std::invalid_argument("design: Q_Fw, R_Fw, Q_He, R_He must be positive");
  }
  ControllerDesign d;
  d.inputs = in;
  d.params = p;
  const model::LinearSystem cont = model::LinearizeUpright(model::ModelKind::kC, p);
  d.coupled = model::DiscretizeZoh(cont, in.dt);
  // Decoupling commutes with the ZOH (T_x is constant), so decouple the
  // continuous model and discretize each part: the parts are then exactly
  // block-diagonal instead of block-diagonal up to the exponential's round-off.
  const model::DecoupledSystem dec = model::Decouple(model::ModelKind::kC, cont);
  d.forward = model::DiscretizeZoh(dec.forward, in.dt);
  d.heading = model::DiscretizeZoh(dec.heading, in.dt);
  d.T_cd = model::DecouplingStateTransform(model::ModelKind::kC);
  d.T_u = model::DecouplingInputTransform();

  const Eigen::MatrixXd Q_Fw = in.C_Fw.transpose() * in.Q_Fw * in.C_Fw;  // (5.22)
  const Eigen::MatrixXd Q_He = in.C_He.transpose() * in.Q_He * in.C_He;  // (5.23)
  const DareSolution fw = SolveDare(d.forward.A, d.forward.B, Q_Fw, Eigen::MatrixXd::Constant(1, 1, in.R_Fw));
  const DareSolution he = SolveDare(d.heading.A, d.heading.B, Q_He, Eigen::MatrixXd::Constant(1, 1, in.R_He));
  d.K_Fw = fw.K;
  d.K_He = he.K;
  d.X_Fw = fw.X;
  d.X_He = he.X;
  d.dare_residual_Fw = fw.scaled_residual;
  d.dare_residual_He = he.scaled_residual;

  Eigen::MatrixXd blk = Eigen::MatrixXd::Zero(2, 8);  // (5.24)
  blk.block(0, 0, 1, 5) = d.K_Fw;
  blk.block(1, 5, 1, 3) = d.K_He;
  d.K = d.T_u.inverse() * blk * d.T_cd;
  return d;
}

Eigen::VectorXd ComposeError(const ControllerDesign& d, const Eigen::VectorXd& e_Fw,
                             const Eigen::VectorXd& e_He) {
  Eigen::VectorXd stacked(8);
  stacked << e_Fw, e_He;
  return d.T_cd.lu().solve(stacked);  // (5.18)
}

double CoulombCompensationVoltage(const model::Params& p) {
  return p.R_M * p.d_C / (p.n_WM * p.k_M);
}

}  // namespace twip::controller
