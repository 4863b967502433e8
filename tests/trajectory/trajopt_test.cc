// Tests of trajectory/: the symbolic dynamics against model/, problem files,
// the two-stage solve of a small problem (4.4) and its checks, trajectory
// files, repeat/slice and the power analysis.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "model/integrators.h"
#include "model/models.h"
#include "trajectory/optimizer.h"
#include "trajectory/problem.h"
#include "trajectory/trajectory_file.h"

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
// Every constraint of (4.4) must hold to this in the solution (issue 9).
constexpr double kConstraintTol = 1e-6;
// Pointwise power balance relative to the peak input power: docs/model.md
// measures it to 1e-9 relative (model_dynamics_test).
constexpr double kPowerBalanceTol = 1e-9;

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
  j["initial"] = {{"alpha_deg", 20.0}};
  ExpectProblemError(j, "initial.alpha_deg");
  j = ok;
  j["repeat"] = {{"from", 0.2}, {"to", 0.4}};
  ExpectProblemError(j, "repeat");
  j = ok;
  j["solver"] = {{"fixed_variable_treatment", "relax"}};
  ExpectProblemError(j, "solver.fixed_variable_treatment");
  EXPECT_THROW(LoadProblem("/nonexistent/problem.json"), ProblemError);
}

// One two-stage solve and one zero-start solve of the small problem, shared
// by the tests below.
class SmallSolveTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    problem_ = new Problem(LoadProblem(kSmallProblem));
    solution_ = new Solution(Solve(*problem_, SolveOptions{}));
    SolveOptions zero;
    zero.init = Initialization::kZero;
    zero_ = new Solution(Solve(*problem_, zero));
  }
  static void TearDownTestSuite() {
    delete problem_;
    delete solution_;
    delete zero_;
  }
  static Problem* problem_;
  static Solution* solution_;
  static Solution* zero_;
};
Problem* SmallSolveTest::problem_ = nullptr;
Solution* SmallSolveTest::solution_ = nullptr;
Solution* SmallSolveTest::zero_ = nullptr;

TEST_F(SmallSolveTest, BothStagesSucceedAtAKktPoint) {
  ASSERT_EQ(solution_->stages.size(), 2u);
  for (const StageReport& s : solution_->stages) {
    EXPECT_TRUE(s.success) << s.model << ": " << s.status;
    EXPECT_EQ(s.status, "Solve_Succeeded") << s.model;
    // IPOPT's inf_pr is the unscaled constraint violation, which success bounds.
    EXPECT_LE(s.primal_infeasibility, problem_->solver.constr_viol_tol) << s.model;
    EXPECT_GT(s.objective, 0.0) << s.model;  // friction and resistance cost energy
  }
  EXPECT_EQ(solution_->stages[0].model, "g");
  EXPECT_EQ(solution_->stages[1].model, "c");
  EXPECT_EQ(solution_->stages[1].initialization, "g-model");
  EXPECT_EQ(solution_->solver_options.at("ipopt.fixed_variable_treatment"), "relax_bounds");
}

TEST_F(SmallSolveTest, AllConstraintsHoldInTheModel) {
  const Residuals r = CheckSolution(*problem_, solution_->X, solution_->U);
  EXPECT_LE(r.dynamics, kConstraintTol);
  EXPECT_LE(r.input, kConstraintTol);
  EXPECT_LE(r.input_rate, kConstraintTol);
  EXPECT_LE(r.current, kConstraintTol);
  EXPECT_LE(r.tilt, kConstraintTol);
  EXPECT_LE(r.heading_rate, kConstraintTol);
  EXPECT_LE(r.boundary, kConstraintTol);
  EXPECT_LE(r.checkpoints, kConstraintTol);
  EXPECT_LE(r.equality, kConstraintTol);
  // The objective IPOPT reports is the energy the model integrates (4.3f).
  EXPECT_NEAR(r.energy_J, solution_->stages[1].objective, kConstraintTol);
}

TEST_F(SmallSolveTest, CheckpointsAndEqualityPointsExplicitly) {
  using C = model::CModel;
  for (const Checkpoint& c : problem_->checkpoints) {
    EXPECT_NEAR(solution_->X(C::kXB, c.k), c.x_B, kConstraintTol);
    EXPECT_NEAR(solution_->X(C::kYB, c.k), c.y_B, kConstraintTol);
    EXPECT_NEAR(solution_->X(C::kTheta, c.k), c.theta, kConstraintTol);
  }
  const EqualityGroup& g = problem_->equality.at(0);
  for (int i = 0; i < C::kStates; ++i) {
    EXPECT_NEAR(solution_->X(i, g.k[0]), solution_->X(i, g.k[1]), kConstraintTol) << i;
  }
  // Not trivially at rest: the robot moves through the section.
  EXPECT_GT(solution_->X.row(C::kVD).cwiseAbs().maxCoeff(), 0.01);
}

TEST_F(SmallSolveTest, GModelInitializationReducesIterations) {
  ASSERT_EQ(zero_->stages.size(), 1u);
  const StageReport& from_g = solution_->stages[1];
  const StageReport& from_zero = zero_->stages[0];
  EXPECT_LT(from_g.iterations, from_zero.iterations)
      << "g-model start " << from_g.iterations << ", zero start " << from_zero.iterations << " ("
      << from_zero.status << ")";
  if (from_zero.success) {
    // The same local optimum from either start (the problem is smooth and small).
    EXPECT_NEAR(from_zero.objective, from_g.objective, 1e-4 * from_g.objective);
  }
}

TEST_F(SmallSolveTest, TrajectoryFileRoundTripsAndRepeats) {
  const Trajectory t = MakeTrajectory(*problem_, solution_->X, solution_->U);
  const std::string path =
      (std::filesystem::temp_directory_path() / "twip_trajopt_test.csv").string();
  WriteTrajectoryCsv(t, path);
  const Trajectory back = ReadTrajectoryCsv(path);
  std::remove(path.c_str());
  ASSERT_EQ(back.rows(), problem_->steps + 1);
  EXPECT_EQ((back.X - t.X).cwiseAbs().maxCoeff(), 0.0);  // 17 digits: exact
  EXPECT_EQ((back.U - t.U).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_TRUE(back.repeat.has_value());
  const int kb = 300, ke = 900, len = ke - kb, tail = problem_->steps + 1 - ke;
  EXPECT_EQ(back.repeat->k_begin, kb);
  EXPECT_EQ(back.repeat->k_end, ke);
  EXPECT_EQ(back.U.col(problem_->steps).norm(), 0.0);  // rest input after the end

  const Trajectory rep = RepeatSlice(back, kb, ke, 3, /*keep_ends=*/true, kConstraintTol);
  EXPECT_EQ(rep.rows(), kb + 3 * len + tail);
  EXPECT_EQ((rep.X.col(kb + len) - back.X.col(kb)).norm(), 0.0);
  EXPECT_EQ((rep.X.rightCols(tail) - back.X.rightCols(tail)).norm(), 0.0);
  // At a join (last row of one copy, first of the next) the state changes by
  // what one step of the original changes it at the section's end.
  const double step_change = (back.X.col(ke) - back.X.col(ke - 1)).cwiseAbs().maxCoeff();
  EXPECT_NEAR((rep.X.col(ke) - rep.X.col(ke - 1)).cwiseAbs().maxCoeff(), step_change,
              kConstraintTol);
  const Trajectory section = RepeatSlice(back, kb, ke, 2, /*keep_ends=*/false, kConstraintTol);
  EXPECT_EQ(section.rows(), 2 * len + 1);
  // A section whose ends are not equal states cannot repeat.
  EXPECT_THROW(RepeatSlice(back, kb + 100, ke, 2, true, kConstraintTol), std::invalid_argument);
}

TEST_F(SmallSolveTest, PowerAnalysisBalances) {
  const Trajectory t = MakeTrajectory(*problem_, solution_->X, solution_->U);
  const PowerAnalysisResult a = PowerAnalysis(t);
  const std::vector<PowerTerm>& terms = a.terms;
  ASSERT_EQ(terms.size(), 14u);
  EXPECT_EQ(terms[0].term, "P_in");
  // Integral of P_in over the samples approximates the energy J (RK1: the
  // same rectangle rule on the 0.5 ms substeps; at 5 ms within a few %).
  double e_in = 0.0;
  const model::CModel m;
  for (int k = 0; k < problem_->steps; ++k) {
    e_in += m.InputPower(t.X.col(k), t.U.col(k)) * problem_->dt;
  }
  EXPECT_NEAR(e_in, solution_->stages[1].objective, 0.05 * solution_->stages[1].objective);
  for (const PowerTerm& p : terms) {
    EXPECT_GE(p.max, p.rms) << p.term << " " << p.component;
    EXPECT_TRUE(std::isfinite(p.rms));
  }
  // The power balance of docs/model.md at every sample: P_in - P_fric - P_res
  // = d/dt(T + V_B), with the energy rates by dual numbers along x_dot.
  EXPECT_LE(a.balance_residual, kPowerBalanceTol * terms[0].max);
}

}  // namespace
}  // namespace twip::trajectory
