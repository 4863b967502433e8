// The nonlinear state-space models of the TWIP, thesis Sections 3.1.6-3.1.10.
//
//   CModel  (3.60)  x_c = (x_B, y_B, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L)
//   NModel  (3.78)  x_n = (x_B, y_B, theta, alpha, v_alpha, v_d, v_theta)
//   GModel  (3.91)  x_g = (x_B, y_B, theta, v_d, v_theta)        (lying on the ground)
//   CdModel, NdModel, GdModel (3.98): x_B, y_B replaced by the distance d driven
//     along A_x (d_dot = v_d), the order of the linearize contract (docs/model.md):
//     c: (d, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L)
//     n: (d, theta, alpha, v_alpha, v_d, v_theta)
//     g: (d, theta, v_d, v_theta)
//   OmegaForm<Model> (3.92)-(3.95): v_d, v_theta replaced by omega_delta_R,
//     omega_delta_L (3.29)-(3.30) by the constant similarity transform T_omega.
//
// Units: m, rad, m/s, rad/s, A; inputs u = (u_R, u_L) terminal voltages [V].
// All models are const after construction and safe to call from many threads.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

#include "model/params.h"

namespace twip::model {

using Input = Eigen::Vector2d;  // (u_R, u_L) [V]

struct ModelOptions {
  // (3.37) with the Coulomb term d_C tanh(d_0 w). false: linear (viscous)
  // friction only, as Section 3.3.1 assumes for linearization (the nonlinear
  // part is compensated through the input, Section 5.2).
  bool coulomb_friction = true;
};

// Velocities nu and the relative wheel speeds (3.116).
double OmegaDeltaR(const Params& p, double v_alpha, double v_d, double v_theta);  // (3.29)
double OmegaDeltaL(const Params& p, double v_alpha, double v_d, double v_theta);  // (3.30)

// (3.68) static motor current of the models without current dynamics [A].
double StaticCurrent(const Params& p, double u, double omega_delta);

class CModel {
 public:
  static constexpr int kStates = 9;
  enum Index : int { kXB, kYB, kTheta, kAlpha, kVAlpha, kVD, kVTheta, kIR, kIL };
  using State = Eigen::Matrix<double, kStates, 1>;

  explicit CModel(const Params& p = Params{}, const ModelOptions& o = ModelOptions{});

  // (3.60): x_dot = f_c(x) + G_c u; f_body: a horizontal force [N] (world x,
  // y) on the body's centre of gravity, e.g. a push, through its generalized
  // force in (3.5).
  State Derivative(const State& x, const Input& u,
                   const Eigen::Vector2d& f_body = Eigen::Vector2d::Zero()) const;
  State Drift(const State& x) const;                      // f_c(x)
  Eigen::Matrix<double, kStates, 2> InputMatrix() const;  // G_c, constant (3.59)
  // (3.92) T_omega,c.
  Eigen::Matrix<double, kStates, kStates> OmegaTransform() const;
  // Input power u_R i_R + u_L i_L (3.99), friction loss (3.100), resistive loss (3.101) [W].
  double InputPower(const State& x, const Input& u) const;
  double FrictionLoss(const State& x) const;
  double ResistiveLoss(const State& x) const;
  // Stored energy T + V_B (3.48), (3.34) [J]: the energy function of the
  // Lagrangian (3.1) (V_M is linear in the velocities and drops out of it).
  double StoredEnergy(const State& x) const;
  static std::vector<std::string> StateNames();

  const Params& params() const { return p_; }
  const ModelOptions& options() const { return o_; }

 private:
  Params p_;
  ModelOptions o_;
};

class NModel {
 public:
  static constexpr int kStates = 7;
  enum Index : int { kXB, kYB, kTheta, kAlpha, kVAlpha, kVD, kVTheta };
  using State = Eigen::Matrix<double, kStates, 1>;

  explicit NModel(const Params& p = Params{}, const ModelOptions& o = ModelOptions{});

  // (3.78): x_dot = f_n(x) + g_n(x) u.
  State Derivative(const State& x, const Input& u) const;
  State Drift(const State& x) const;
  Eigen::Matrix<double, kStates, 2> InputMatrix(const State& x) const;  // g_n(x) (3.77)
  Eigen::Matrix<double, kStates, kStates> OmegaTransform() const;       // (3.93)
  // Static currents (3.68) and the power terms with them.
  Eigen::Vector2d Currents(const State& x, const Input& u) const;
  double InputPower(const State& x, const Input& u) const;
  double FrictionLoss(const State& x) const;
  double ResistiveLoss(const State& x, const Input& u) const;
  double StoredEnergy(const State& x) const;  // T + V_B of (3.63)-(3.64) [J]
  static std::vector<std::string> StateNames();

  const Params& params() const { return p_; }
  const ModelOptions& options() const { return o_; }

 private:
  Params p_;
  ModelOptions o_;
};

class GModel {
 public:
  static constexpr int kStates = 5;
  enum Index : int { kXB, kYB, kTheta, kVD, kVTheta };
  using State = Eigen::Matrix<double, kStates, 1>;

  explicit GModel(const Params& p = Params{}, const ModelOptions& o = ModelOptions{});

  // (3.91): x_dot = f_g(x) + G_g u with constant G_g (3.90).
  State Derivative(const State& x, const Input& u) const;
  State Drift(const State& x) const;
  Eigen::Matrix<double, kStates, 2> InputMatrix() const;
  Eigen::Matrix<double, kStates, kStates> OmegaTransform() const;  // (3.94)
  Eigen::Vector2d Currents(const State& x, const Input& u) const;
  double InputPower(const State& x, const Input& u) const;
  double FrictionLoss(const State& x) const;
  double ResistiveLoss(const State& x, const Input& u) const;
  double StoredEnergy(const State& x) const;  // T of (3.81) [J] (V_g constant, dropped)
  static std::vector<std::string> StateNames();

  const Params& params() const { return p_; }
  const ModelOptions& options() const { return o_; }

 private:
  Params p_;
  ModelOptions o_;
};

// d-forms (3.98): the same dynamics with (x_B, y_B) replaced by d, the
// distance driven: state (d, the full model's states from theta on), so
// index i of the d-form is index i + 1 of the full model from theta on.
// Each d-form names its indices; the dynamics are the full model's.
template <class Full>
class DForm {
 public:
  static constexpr int kStates = Full::kStates - 1;
  using State = Eigen::Matrix<double, kStates, 1>;
  explicit DForm(const Params& p = Params{}, const ModelOptions& o = ModelOptions{}) : full_(p, o) {}
  State Derivative(const State& x, const Input& u) const {
    constexpr int kRest = kStates - 1;  // theta and after
    typename Full::State xf;
    xf << 0.0, 0.0, x.template tail<kRest>();  // the pose does not enter the dynamics
    const typename Full::State dxf = full_.Derivative(xf, u);
    State dx;
    dx(0) = x(Full::kVD - 1);  // d_dot = v_d
    dx.template tail<kRest>() = dxf.template tail<kRest>();
    return dx;
  }
  static std::vector<std::string> StateNames() {
    std::vector<std::string> n = Full::StateNames();
    n.erase(n.begin(), n.begin() + 2);
    n.insert(n.begin(), "d");
    return n;
  }
  const Full& full() const { return full_; }

 private:
  Full full_;
};

class CdModel : public DForm<CModel> {
 public:
  enum Index : int { kD, kTheta, kAlpha, kVAlpha, kVD, kVTheta, kIR, kIL };
  using DForm::DForm;
};

class NdModel : public DForm<NModel> {
 public:
  enum Index : int { kD, kTheta, kAlpha, kVAlpha, kVD, kVTheta };
  using DForm::DForm;
};

class GdModel : public DForm<GModel> {
 public:
  enum Index : int { kD, kTheta, kVD, kVTheta };
  using DForm::DForm;
};
static_assert(CdModel::kVD == CModel::kVD - 1 && NdModel::kVD == NModel::kVD - 1 &&
              GdModel::kVD == GModel::kVD - 1 && CdModel::kIL == CdModel::kStates - 1 &&
              NdModel::kVTheta == NdModel::kStates - 1 && GdModel::kVTheta == GdModel::kStates - 1);

// omega-form (3.92)-(3.95) of a model with a constant OmegaTransform():
// x_omega = T x, x_omega_dot = T f(T^-1 x_omega, u).
template <class Model>
class OmegaForm {
 public:
  static constexpr int kStates = Model::kStates;
  using State = typename Model::State;
  explicit OmegaForm(const Model& m) : model_(m), T_(m.OmegaTransform()), T_inv_(T_.inverse()) {}
  State ToOmega(const State& x) const { return T_ * x; }
  State FromOmega(const State& x_omega) const { return T_inv_ * x_omega; }
  State Derivative(const State& x_omega, const Input& u) const {
    return T_ * model_.Derivative(T_inv_ * x_omega, u);
  }

 private:
  Model model_;
  Eigen::Matrix<double, kStates, kStates> T_, T_inv_;
};

}  // namespace twip::model
