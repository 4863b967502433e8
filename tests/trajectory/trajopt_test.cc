// Tests of trajectory/: the symbolic dynamics against model/, problem files,
// the per-step derivatives and their compilation. The solve of the small
// problem is in solve_test.cc (one ctest test, so the problem is solved once).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "model/integrators.h"
#include "model/energy.h"
#include "model/models.h"
#include "model/variational.h"
#include "trajectory/nlp.h"
#include "trajectory/optimizer.h"
#include "trajectory/problem.h"

namespace twip::trajectory {
namespace {

// The symbolic copy of the dynamics evaluates the same formulas in a
// different order (CasADi's symbolic solve instead of Eigen's LDLT), so the
// two agree to round-off: 1e-12 relative, norm-wise per block of x_dot
// (kinematics and mechanical accelerations, entries 0-6 [m/s, rad/s,
// m/s^2, rad/s^2]; current rates, entries 7-8 [A/s]), with a floor of 1.
// An accelerations entry is a sum of terms as large as the block's largest,
// so its round-off scales with the block, not with the entry (entry-wise
// 1e-12 fails: 9.3e-12 on an entry of 0.82).
constexpr double kSymbolicRelTol = 1e-12;

void ExpectBlockwiseEqual(const Eigen::VectorXd& sym, const Eigen::VectorXd& ref,
                          const std::vector<std::pair<int, int>>& blocks, const std::string& what) {
  ASSERT_EQ(sym.size(), ref.size()) << what;
  for (const auto& [begin, size] : blocks) {
    const double scale = std::max(1.0, ref.segment(begin, size).cwiseAbs().maxCoeff());
    EXPECT_LE((sym.segment(begin, size) - ref.segment(begin, size)).cwiseAbs().maxCoeff(),
              kSymbolicRelTol * scale)
        << what << ", block at " << begin;
  }
}
const std::vector<std::pair<int, int>> kCBlocks = {{0, 7}, {7, 2}};

const std::string kSmallProblem = std::string(TWIP_SOURCE_DIR) + "/trajectory/problems/small.json";

model::CModel::State RandomCState(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  model::CModel::State x;
  x << U(rng), U(rng), 3.0 * U(rng), 0.5 * U(rng), 3.0 * U(rng), 0.5 * U(rng), 2.0 * U(rng),
      3.0 * U(rng), 3.0 * U(rng);
  return x;
}

TEST(TrajectorySymbolicTest, CModelDerivativeEqualsModel) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(-5.0, 5.0);
  for (bool coulomb : {true, false}) {
    model::ModelOptions mo;
    mo.coulomb_friction = coulomb;
    const model::CModel m({}, mo);
    for (int trial = 0; trial < 50; ++trial) {
      const model::CModel::State x = RandomCState(rng);
      const model::Input u(U(rng), U(rng));
      const model::CModel::State ref = m.Derivative(x, u);
      const Eigen::VectorXd sym = EvalSymbolicDerivative(x, u, {}, mo);
      ExpectBlockwiseEqual(sym, ref, kCBlocks,
                           "trial " + std::to_string(trial) + ", coulomb " + std::to_string(coulomb));
    }
  }
}

TEST(TrajectorySymbolicTest, GModelDerivativeEqualsModel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const model::GModel m;
  for (int trial = 0; trial < 50; ++trial) {
    model::GModel::State x;
    x << U(rng), U(rng), 3.0 * U(rng), 0.5 * U(rng), 2.0 * U(rng);
    const model::Input u(5.0 * U(rng), 5.0 * U(rng));
    const model::GModel::State ref = m.Derivative(x, u);
    ExpectBlockwiseEqual(EvalSymbolicDerivative(x, u), ref, {{0, 5}}, "g, trial " + std::to_string(trial));
  }
}

// The optimizer's step function (augmented ODE (4.2), scheme (4.3)) against
// model::RkStep on model::CModel, for each scheme with the thesis's substeps.
TEST(TrajectorySymbolicTest, StepFunctionEqualsModelIntegrator) {
  std::mt19937 rng(3);
  const model::CModel m;
  for (const Discretization d : {Discretization{model::RkScheme::kRk1, 10},
                                 Discretization{model::RkScheme::kRk2, 10},
                                 Discretization{model::RkScheme::kRk4, 7}}) {
    const model::CModel::State x = RandomCState(rng);
    const model::Input u(1.5, -0.7);
    const Eigen::VectorXd z = EvalSymbolicStep(x, u, d, 0.005);
    const model::CModel::State ref = model::RkStepModel(d.scheme, m, x, u, 0.005, d.substeps);
    ExpectBlockwiseEqual(z.head<model::CModel::kStates>(), ref, kCBlocks, SchemeName(d.scheme));
    // The step's energy (4.3f): the same scheme on the augmented ODE (4.2)
    // with model::CModel::InputPower.
    using Aug = Eigen::Matrix<double, model::CModel::kStates + 1, 1>;
    auto f_aug = [&m](const Aug& a, const model::Input& v) {
      Aug da;
      da.head<model::CModel::kStates>() = m.Derivative(a.head<model::CModel::kStates>(), v);
      da(model::CModel::kStates) = m.InputPower(a.head<model::CModel::kStates>(), v);
      return da;
    };
    Aug a0 = Aug::Zero();
    a0.head<model::CModel::kStates>() = x;
    const Aug a1 = model::RkStep(d.scheme, f_aug, a0, u, 0.005, d.substeps);
    EXPECT_NEAR(z(model::CModel::kStates), a1(model::CModel::kStates),
                kSymbolicRelTol * std::max(1.0, std::abs(a1(model::CModel::kStates))));
  }
}

// The optimizer's variational step (implicit equations r(x, u, x_next) = 0,
// the charges and wheel angles eliminated, the constraint forces projected
// out) against model::VariationalIntegrator, which solves the full discrete
// equations in 8 coordinates and 3 multipliers by Newton's method (an
// independent route): at the model's x_next, r vanishes to round-off, and
// the step's energy is the work u . dq of the model's charge increments.
// Also: dr/dx_next is regular there, so r = 0 determines x_next (locally).
TEST(TrajectorySymbolicTest, VariationalStepEqualsModelIntegrator) {
  std::mt19937 rng(7);
  constexpr double kDt = 0.005;
  const model::VariationalIntegrator vi(model::Params{}, model::ModelOptions{}, kDt);
  const casadi::Function step = MakeVariationalStepFunction(model::Params{}, {}, kDt);
  const casadi::SX xs = casadi::SX::sym("x", 9), us = casadi::SX::sym("u", 2),
                   xns = casadi::SX::sym("xn", 9);
  const casadi::Function jac("dr_dx_next", {xs, us, xns},
                             {jacobian(step(std::vector<casadi::SX>{xs, us, xns})[0], xns)});
  auto dm = [](const Eigen::VectorXd& v) {
    return casadi::DM(std::vector<double>(v.data(), v.data() + v.size()));
  };
  for (int trial = 0; trial < 5; ++trial) {
    const model::CModel::State x = RandomCState(rng);
    const model::Input u(2.0 * (trial - 2), 1.5 - trial);
    int newton = 0;
    const model::VariationalIntegrator::DiscreteState s1 = vi.Step(vi.Initialize(x), u, &newton);
    const model::CModel::State xn = vi.ToState(s1);
    const std::vector<casadi::DM> out = step(std::vector<casadi::DM>{dm(x), dm(u), dm(xn)});
    const std::vector<double> r(out[0]);
    ASSERT_EQ(r.size(), 9u);
    // Rows in units of nu (rad/s, m/s, A) and m; the states are O(1), the
    // model's Newton stops at 1e-13 relative.
    for (int i = 0; i < 9; ++i) EXPECT_LE(std::abs(r[i]), 1e-11) << "trial " << trial << " row " << i;
    const double e_model = u(0) * s1.q(model::gq::kQR) + u(1) * s1.q(model::gq::kQL);
    EXPECT_NEAR(static_cast<double>(out[1]), e_model, 1e-14 * std::max(1.0, std::abs(e_model)));
    // Not trivially satisfied: a changed x_next violates it.
    model::CModel::State xw = xn;
    xw(model::CModel::kVD) += 1e-3;
    EXPECT_GT(static_cast<double>(norm_inf(step(std::vector<casadi::DM>{dm(x), dm(u), dm(xw)})[0])),
              1e-5);
    const casadi::DM J = densify(jac(std::vector<casadi::DM>{dm(x), dm(u), dm(xn)})[0]);
    Eigen::Matrix<double, 9, 9> Je;
    for (int i = 0; i < 9; ++i)
      for (int j = 0; j < 9; ++j) Je(i, j) = static_cast<double>(J(i, j));
    // Regular: a singular Jacobian would leave its smallest singular value at
    // round-off, ~1e-16 of the largest (measured: 0.007 to 0.009 of 1.0e4,
    // the rows for the positions carry 1/dt, those of the wheels 1/(dt r_W)).
    const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> svd(Je);
    EXPECT_GT(svd.singularValues()(8), 1e-10 * svd.singularValues()(0)) << "trial " << trial;
  }
}

TEST(TrajectorySolverTest, IpoptPluginLoads) {
  std::string why;
  EXPECT_TRUE(LoadIpoptPlugin(&why)) << why;
}

TEST(TrajectoryProblemTest, SmallProblemParses) {
  const Problem p = LoadProblem(kSmallProblem);
  EXPECT_EQ(p.steps, 1200);
  ASSERT_EQ(p.checkpoints.size(), 2u);
  EXPECT_EQ(p.checkpoints[0].k, 400);
  ASSERT_EQ(p.equality.size(), 1u);
  EXPECT_EQ(p.equality[0].k, (std::vector<int>{300, 900}));
  ASSERT_TRUE(p.repeat.has_value());
  EXPECT_EQ(p.repeat->k_begin, 300);
  EXPECT_EQ(p.c_scheme.scheme, model::RkScheme::kRk1);
  EXPECT_EQ(p.c_scheme.substeps, 10);
  EXPECT_EQ(p.solver.fixed_variable_treatment, "relax_bounds");
  EXPECT_NEAR(p.limits.alpha_max, 15.0 * M_PI / 180.0, 1e-15);
}

void ExpectProblemError(const nlohmann::json& j, const std::string& field) {
  try {
    ParseProblem(j, "bad.json");
    ADD_FAILURE() << "no error for " << j.dump();
  } catch (const ProblemError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.json: " + field), std::string::npos) << msg;
  }
}

// A number beyond double: nlohmann::json's out_of_range escaped the reader
// (the scenario reader's finding of fuzz/scenario.cc, docs/reliability.md).
TEST(TrajectoryProblemTest, NumberBeyondDoubleIsAProblemError) {
  const std::string path = ::testing::TempDir() + "/overflow.json";
  std::ofstream(path) << R"({"duration": 3E750})";
  try {
    LoadProblem(path);
    ADD_FAILURE() << "accepted";
  } catch (const ProblemError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not valid JSON"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryProblemTest, ErrorsNameFileAndField) {
  const nlohmann::json ok = {{"duration", 1.0},
                             {"initial", nlohmann::json::object()},
                             {"final", {{"x_B", 0.1}}}};
  EXPECT_NO_THROW(ParseProblem(ok, "bad.json"));
  nlohmann::json j = ok;
  j.erase("duration");
  ExpectProblemError(j, "duration");
  j = ok;
  j["duration"] = 1.0021;
  ExpectProblemError(j, "duration");
  j = ok;
  j["checkpoints"] = {{{"t", 0.5}, {"x_B", 0.0}, {"y_B", 0.0}}};
  ExpectProblemError(j, "checkpoints[0].theta_deg");
  j = ok;
  j["checkpoints"] = {{{"t", 1.5}, {"x_B", 0.0}, {"y_B", 0.0}, {"theta_deg", 0.0}}};
  ExpectProblemError(j, "checkpoints[0].t");
  j = ok;
  j["equality_points"] = {{{"label", "A"}, {"t", {0.5}}}};
  ExpectProblemError(j, "equality_points[0].t");
  j = ok;
  j["limits"] = {{"u_maxx", 5.0}};
  ExpectProblemError(j, "limits.u_maxx");
  j = ok;
  j["scheme"] = {{"c_model", {{"method", "rk3"}}}};
  ExpectProblemError(j, "scheme.c_model.method");
  j = ok;
  j["scheme"] = {{"c_model", {{"method", "variational"}, {"substeps", 10}}}};
  ExpectProblemError(j, "scheme.c_model.substeps");
  j = ok;
  j["scheme"] = {{"g_model", {{"method", "variational"}}}};
  ExpectProblemError(j, "scheme.g_model.method");
  j = ok;
  j["scheme"] = {{"c_model", {{"method", "variational"}}}};
  EXPECT_TRUE(ParseProblem(j, "ok.json").c_scheme.variational);
  EXPECT_EQ(DiscretizationName(ParseProblem(j, "ok.json").c_scheme), "variational");
  j = ok;
  j["initial"] = {{"alpha_deg", 20.0}};
  ExpectProblemError(j, "initial.alpha_deg");
  j = ok;
  j["repeat"] = {{"from", 0.2}, {"to", 0.4}};
  ExpectProblemError(j, "repeat");
  j = ok;
  j["solver"] = {{"fixed_variable_treatment", "relax"}};
  ExpectProblemError(j, "solver.fixed_variable_treatment");
  j = ok;
  j["solver"] = {{"g_stage", {{"tol", 1e-4}}}};
  ExpectProblemError(j, "solver.g_stage.tol");
  j = ok;
  j["solver"] = {{"c_stage_warm_start", "yes"}};
  ExpectProblemError(j, "solver.c_stage_warm_start");
  EXPECT_THROW(LoadProblem("/nonexistent/problem.json"), ProblemError);
}

// A problem of 10 steps with a checkpoint and an equality pair, for the
// derivative checks (small enough for CasADi's derivatives of the whole graph).
Problem TinyProblem(const std::string& c_method = "rk2") {
  const nlohmann::json j = {
      {"duration", 0.05},
      {"initial", nlohmann::json::object()},
      {"final", {{"x_B", 0.001}}},
      {"checkpoints", {{{"t", 0.02}, {"x_B", 0.0005}, {"y_B", 0.0}, {"theta_deg", 0.1}}}},
      {"equality_points", {{{"label", "A"}, {"t", {0.01, 0.04}}}}},
      {"scheme", {{"c_model", c_method == "variational"
                                  ? nlohmann::json{{"method", c_method}}
                                  : nlohmann::json{{"method", c_method}, {"substeps", 3}}}}}};
  return ParseProblem(j, "tiny");
}

// The g-model guess (GGuessFromCheckpoints) passes through the fixed poses
// and states, and its inputs reproduce its velocities through the g-model's
// Euler step (model::GModel, model::RkStep: an independent route), so only
// the kinematic rows keep the interpolation's O(dt^2) error.
TEST(TrajectoryGuessTest, GGuessMeetsThePosesAndTheVelocityDynamics) {
  using G = model::GModel;
  using C = model::CModel;
  const Problem p = LoadProblem(kSmallProblem);
  Eigen::MatrixXd X0, U0;
  GGuessFromCheckpoints(p, {}, {}, &X0, &U0);
  ASSERT_EQ(X0.rows(), G::kStates);
  ASSERT_EQ(X0.cols(), p.steps + 1);
  ASSERT_EQ(U0.cols(), p.steps);
  for (const auto& [k, xc] : {std::pair{0, p.initial}, std::pair{p.steps, p.final}}) {
    EXPECT_EQ(X0(G::kXB, k), xc(C::kXB));
    EXPECT_EQ(X0(G::kYB, k), xc(C::kYB));
    EXPECT_EQ(X0(G::kTheta, k), xc(C::kTheta));
    EXPECT_NEAR(X0(G::kVD, k), xc(C::kVD), 1e-15);
    EXPECT_NEAR(X0(G::kVTheta, k), xc(C::kVTheta), 1e-15);
  }
  for (const Checkpoint& c : p.checkpoints) {
    EXPECT_NEAR(X0(G::kXB, c.k), c.x_B, 1e-15);
    EXPECT_NEAR(X0(G::kYB, c.k), c.y_B, 1e-15);
    EXPECT_NEAR(X0(G::kTheta, c.k), c.theta, 1e-15);
  }
  const G gm;
  double velocity_residual = 0.0, pose_residual = 0.0;
  for (int k = 0; k < p.steps; ++k) {
    const G::State x1 = model::RkStepModel(model::RkScheme::kRk1, gm, G::State(X0.col(k)),
                                           Eigen::Vector2d(U0.col(k)), p.dt);
    const G::State d = x1 - X0.col(k + 1);
    ASSERT_LE(U0.col(k).cwiseAbs().maxCoeff(), p.limits.u_max);
    if (U0.col(k).cwiseAbs().maxCoeff() < p.limits.u_max) {
      velocity_residual = std::max(velocity_residual, d.tail<2>().cwiseAbs().maxCoeff());
    }
    pose_residual = std::max(pose_residual, d.head<3>().cwiseAbs().maxCoeff());
  }
  EXPECT_LE(velocity_residual, 1e-12);
  // Euler's error of the interpolated pose, dt^2 / 2 times its acceleration
  // (well below 1 m/s^2 and 1 rad/s^2 here), and nothing else.
  EXPECT_LE(pose_residual, 0.5 * p.dt * p.dt);
  EXPECT_GT(pose_residual, 0.0);
  const GuessResiduals r = GGuessResiduals(p, {}, {}, X0, U0);
  EXPECT_GE(r.dynamics, pose_residual);
  EXPECT_LE(r.dynamics, 0.5 * p.dt * p.dt);
  // A moving guess (the checkpoints are not at the start pose).
  EXPECT_GT(X0.row(G::kVD).cwiseAbs().maxCoeff(), 0.01);
}

// An equality point without a checkpoint takes its partner's pose, and both
// take the group's mean speed and heading rate: their g-states are equal.
TEST(TrajectoryGuessTest, GGuessEqualityPartnersHaveEqualStates) {
  const nlohmann::json j = {
      {"duration", 5.0},
      {"initial", nlohmann::json::object()},
      {"final", nlohmann::json::object()},
      {"checkpoints",
       {{{"t", 1.0}, {"x_B", 0.1}, {"y_B", 0.0}, {"theta_deg", 0.0}},
        {{"t", 2.0}, {"x_B", 0.2}, {"y_B", 0.1}, {"theta_deg", 90.0}},
        {{"t", 3.0}, {"x_B", 0.1}, {"y_B", 0.2}, {"theta_deg", 180.0}}}},
      {"equality_points", {{{"label", "A"}, {"t", {1.0, 4.0}}}}}};
  const Problem p = ParseProblem(j, "partners");
  Eigen::MatrixXd X0, U0;
  GGuessFromCheckpoints(p, {}, {}, &X0, &U0);
  const int k0 = p.equality[0].k[0], k1 = p.equality[0].k[1];
  for (int i = 0; i < model::GModel::kStates; ++i) EXPECT_NEAR(X0(i, k0), X0(i, k1), 1e-15) << i;
  // Speeds 0.1 m/s and -0.05 m/s from the neighbours: the mean 0.025 m/s.
  EXPECT_NEAR(X0(model::GModel::kVD, k0), 0.025, 1e-12);
}

// CMultipliersFromG puts each g-stage multiplier at the c-model NLP's
// entry of the same bound or constraint (built by BuildStageNlp), 0 where
// the c-model has no counterpart.
TEST(TrajectoryGuessTest, GMultipliersMapToTheCorrespondingCRows) {
  using G = model::GModel;
  using C = model::CModel;
  const Problem p = TinyProblem("rk1");
  const StageNlp gn = BuildStageNlp(ModelKind::kG, p, {}, {});
  const StageNlp cn = BuildStageNlp(ModelKind::kC, p, {}, {});
  StageResult g;
  for (size_t i = 0; i < gn.lbw.size(); ++i) g.lam_x.push_back(1.0 + static_cast<double>(i));
  for (size_t i = 0; i < gn.lbg.size(); ++i) g.lam_g.push_back(-1.0 - static_cast<double>(i));
  const Multipliers m = CMultipliersFromG(p, g);
  ASSERT_EQ(m.lam_x.size(), cn.lbw.size());
  ASSERT_EQ(m.lam_g.size(), cn.lbg.size());
  const Layout& lg = gn.layout;
  const Layout& lc = cn.layout;
  const int N = p.steps;
  const int gs[] = {G::kXB, G::kYB, G::kTheta, G::kVD, G::kVTheta};
  const int cs[] = {C::kXB, C::kYB, C::kTheta, C::kVD, C::kVTheta};
  for (int k = 0; k <= N; ++k) {
    for (int i = 0; i < 5; ++i) EXPECT_EQ(m.lam_x[lc.X(k, cs[i])], g.lam_x[lg.X(k, gs[i])]);
    for (int i : {C::kAlpha, C::kVAlpha, C::kIR, C::kIL}) EXPECT_EQ(m.lam_x[lc.X(k, i)], 0.0);
    if (k == N) continue;
    for (int j = 0; j < 2; ++j) EXPECT_EQ(m.lam_x[lc.U(k, j)], g.lam_x[lg.U(k, j)]);
    // Dynamics rows: per step the g-model has its 5 states and 2 static currents.
    for (int i = 0; i < 5; ++i) {
      EXPECT_EQ(m.lam_g[k * C::kStates + cs[i]], g.lam_g[k * (G::kStates + gn.n_path) + gs[i]]);
    }
    EXPECT_EQ(m.lam_g[k * C::kStates + C::kAlpha], 0.0);
  }
  // Input rates: the same rows after the per-step blocks.
  const int rate_g = (G::kStates + gn.n_path) * N, rate_c = C::kStates * N, n_rate = 2 * (N + 1);
  for (int r = 0; r < n_rate; ++r) EXPECT_EQ(m.lam_g[rate_c + r], g.lam_g[rate_g + r]);
  // The equality pair's rows.
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(m.lam_g[rate_c + n_rate + cs[i]], g.lam_g[rate_g + n_rate + gs[i]]);
  }
  EXPECT_EQ(m.lam_g[rate_c + n_rate + C::kIR], 0.0);
  g.lam_g.pop_back();
  EXPECT_THROW(CMultipliersFromG(p, g), std::invalid_argument);
}

// The per-step blocks of trajectory/nlp.h against CasADi's own derivatives of
// the NLP's f and g as whole expressions (an independent route), at a random
// point with random multipliers: gradient, constraint Jacobian and the upper
// triangle of the Hessian of the Lagrangian.
// The variational scheme's blocks overlap in x[k+1] (summed by the assembly).
TEST(TrajectoryNlpTest, PerStepDerivativesEqualWholeGraphDerivatives) {
  for (const auto& [kind, method] : {std::pair{ModelKind::kG, std::string("rk2")},
                                     std::pair{ModelKind::kC, std::string("rk2")},
                                     std::pair{ModelKind::kC, std::string("variational")}}) {
    const Problem p = TinyProblem(method);
    const StageNlp nlp = BuildStageNlp(kind, p, {}, {});
    const int nw = nlp.layout.size(), ng = static_cast<int>(nlp.lbg.size());
    ASSERT_EQ(nlp.g.size1(), ng);
    using casadi::DM;
    using casadi::MX;
    const MX lam_f = MX::sym("lam_f"), lam_g = MX::sym("lam_g", ng);
    const casadi::Function ref(
        "ref", {nlp.w, lam_f, lam_g},
        {gradient(nlp.f, nlp.w), jacobian(nlp.g, nlp.w),
         triu(hessian(lam_f * nlp.f + dot(lam_g, nlp.g), nlp.w))});
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> U(-0.5, 0.5);
    std::vector<double> w(nw), lg(ng);
    for (double& v : w) v = U(rng);
    for (double& v : lg) v = U(rng);
    const DM W(w), LG(lg), P = DM(0, 1), LF = 0.7;
    const std::vector<DM> r = ref(std::vector<DM>{W, LF, LG});
    const DM grad = nlp.grad_f(std::vector<DM>{W, P})[1];
    const DM jac = nlp.jac_g(std::vector<DM>{W, P})[1];
    const DM hess = nlp.hess_lag(std::vector<DM>{W, P, LF, LG})[0];
    const std::string what = (kind == ModelKind::kC ? "c-model " : "g-model ") + nlp.scheme;
    auto max_abs = [](const DM& m) { return static_cast<double>(norm_inf(m)); };
    const double scale_g = std::max(1.0, max_abs(r[0]));
    const double scale_j = std::max(1.0, max_abs(r[1]));
    const double scale_h = std::max(1.0, max_abs(r[2]));
    EXPECT_LE(max_abs(densify(grad) - densify(r[0])), 1e-12 * scale_g) << what;
    EXPECT_LE(max_abs(densify(jac) - densify(r[1])), 1e-12 * scale_j) << what;
    EXPECT_LE(max_abs(densify(hess) - densify(r[2])), 1e-12 * scale_h) << what;
    // Upper triangle only (IPOPT takes one triangle of the symmetric matrix).
    EXPECT_EQ(hess.sparsity(), triu(hess).sparsity()) << what;
    EXPECT_GT(hess.nnz(), 0) << what;
  }
}

// The compiled per-step functions give bit-identical results to CasADi's
// virtual machine; the second build finds the library in the cache; a
// failing compiler is reported with its command.
TEST(TrajectoryNlpTest, CompiledFunctionsAreIdenticalAndCached) {
  const Problem p = TinyProblem();
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("twip_jit_test_" + std::to_string(::getpid())))
          .string();
  JitSettings jit;
  jit.dir = dir;
  std::ostringstream log1, log2;
  bool compiled = false;
  const StageNlp vm = BuildStageNlp(ModelKind::kG, p, {}, {});
  const StageNlp cc = BuildStageNlp(ModelKind::kG, p, {}, {}, jit, &compiled, &log1);
  EXPECT_TRUE(compiled);
  EXPECT_NE(log1.str().find("compiled"), std::string::npos) << log1.str();
  BuildStageNlp(ModelKind::kG, p, {}, {}, jit, &compiled, &log2);
  EXPECT_EQ(log2.str(), "") << "the cached library must be reused";
  using casadi::DM;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> w(vm.layout.size()), lg(vm.lbg.size());
  for (double& v : w) v = U(rng);
  for (double& v : lg) v = U(rng);
  const DM W(w), LG(lg), P = DM(0, 1), LF = 1.3;
  EXPECT_EQ(std::vector<double>(vm.jac_g(std::vector<DM>{W, P})[1]),
            std::vector<double>(cc.jac_g(std::vector<DM>{W, P})[1]));
  EXPECT_EQ(std::vector<double>(vm.grad_f(std::vector<DM>{W, P})[1]),
            std::vector<double>(cc.grad_f(std::vector<DM>{W, P})[1]));
  EXPECT_EQ(std::vector<double>(vm.hess_lag(std::vector<DM>{W, P, LF, LG})[0]),
            std::vector<double>(cc.hess_lag(std::vector<DM>{W, P, LF, LG})[0]));
  // f and g themselves (the compiled step values), and their derivatives
  // through the compiled Jacobian of the step values (CasADi can still
  // differentiate the NLP, as nlpsol does for its Lagrangian gradient).
  const casadi::Function fg_vm("fg", {vm.w}, {vm.f, vm.g, jacobian(vm.g, vm.w)});
  const casadi::Function fg_cc("fg", {cc.w}, {cc.f, cc.g, jacobian(cc.g, cc.w)});
  const std::vector<DM> a = fg_vm(std::vector<DM>{W}), b = fg_cc(std::vector<DM>{W});
  EXPECT_EQ(static_cast<double>(a[0]), static_cast<double>(b[0]));
  EXPECT_EQ(std::vector<double>(a[1]), std::vector<double>(b[1]));
  EXPECT_LE(static_cast<double>(norm_inf(densify(a[2]) - densify(b[2]))), 1e-12);
  std::filesystem::remove_all(dir);
  jit.compiler = "/nonexistent/cc";
  try {
    BuildStageNlp(ModelKind::kG, p, {}, {}, jit);
    ADD_FAILURE() << "no error for a missing compiler";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cc"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace twip::trajectory
