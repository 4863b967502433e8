// The estimator tuning of thesis 6.3.6 (sim/tune.h): the pattern search on
// functions with known minima, the cost (6.38) against the run's own log,
// determinism over thread counts, and a small real tuning.
#include "sim/tune.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "estimator/generated/runtime_params.h"
#include "model/params.h"

namespace twip::sim {
namespace {

namespace fs = std::filesystem;

const std::string kScenario = std::string(TWIP_SOURCE_DIR) + "/scenarios/figure_eight.json";

RolloutSpec Spec() { return LoadRolloutSpec(kScenario, std::string(TWIP_MJCF_DIR) + "/scene.xml", TWIP_MJCF_DIR); }

BatchCost Each(const std::function<double(const std::vector<double>&)>& f) {
  return [f](const std::vector<std::vector<double>>& xs) {
    std::vector<double> c;
    for (const auto& x : xs) c.push_back(f(x));
    return c;
  };
}

// A separable quadratic in log10 of three weights: the search must end within
// its final step of the minimum (at a failed poll with step s, f(x +- s e_i)
// >= f(x) puts each x_i within s/2 of its minimum, and s < 2 min_step).
TEST(PatternSearch, FindsTheMinimumOfAQuadraticInLogSpace) {
  const std::vector<double> w_star = {1e-3, 4.2e5, 2.0};
  std::vector<double> x_star;
  for (double w : w_star) x_star.push_back(std::log10(w));
  const std::vector<double> a = {1.0, 0.3, 7.0};
  auto f = [&](const std::vector<double>& x) {
    double s = 0;
    for (size_t i = 0; i < x.size(); ++i) s += a[i] * (x[i] - x_star[i]) * (x[i] - x_star[i]);
    return s;
  };
  PatternSearchOptions o;
  o.iterations = 1000;
  o.initial_step = 1.0;
  o.min_step = 1e-4;
  const PatternSearchResult r = PatternSearch(Each(f), {0, 0, 0}, {-8, -8, -8}, {8, 8, 8}, o);
  EXPECT_LT(r.history.back().step, o.min_step);  // stopped by the step, not the iteration limit
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.x[i], x_star[i], o.min_step) << i;
    EXPECT_NEAR(std::pow(10.0, r.x[i]) / w_star[i], 1.0, 2.4 * o.min_step) << i;  // ln(10) min_step
  }
  EXPECT_DOUBLE_EQ(r.cost, f(r.x));
}

TEST(PatternSearch, FindsTheMinimumOfRosenbrock) {
  auto f = [](const std::vector<double>& x) {
    return (1 - x[0]) * (1 - x[0]) + 100 * (x[1] - x[0] * x[0]) * (x[1] - x[0] * x[0]);
  };
  PatternSearchOptions o;
  o.iterations = 100000;
  o.initial_step = 0.5;
  o.min_step = 1e-9;
  const PatternSearchResult r = PatternSearch(Each(f), {-1.2, 1.0}, {-5, -5}, {5, 5}, o);
  EXPECT_LT(r.history.back().step, o.min_step);
  EXPECT_NEAR(r.x[0], 1.0, 1e-3);
  EXPECT_NEAR(r.x[1], 1.0, 2e-3);
  EXPECT_LT(r.cost, 1e-6);
  std::printf("Rosenbrock from (-1.2, 1): (%.6f, %.6f), f %.3g, %zu evaluations, %zu iterations\n", r.x[0],
              r.x[1], r.cost, r.evaluations, r.history.size() - 1);
}

// The minimum lies outside the box in x_0: the search ends on that bound,
// x_1 at its free minimum, and no point outside the box is ever evaluated.
TEST(PatternSearch, RespectsTheBoundsAndNeverRaisesTheBestCost) {
  bool outside = false;
  auto f = [&](const std::vector<double>& x) {
    if (x[0] < -1 || x[0] > 0.5 || x[1] < -2 || x[1] > 2) outside = true;
    // The minimum at (2, 0.3) with a wavy term: local structure for the poll.
    return (x[0] - 2) * (x[0] - 2) + 3 * (x[1] - 0.3) * (x[1] - 0.3) + 0.05 * std::sin(9 * x[0]) * std::sin(7 * x[1]);
  };
  PatternSearchOptions o;
  o.iterations = 500;
  o.initial_step = 0.7;
  o.min_step = 1e-6;
  const PatternSearchResult r = PatternSearch(Each(f), {-0.9, 1.9}, {-1, -2}, {0.5, 2}, o);
  EXPECT_FALSE(outside);
  // On the bound, to the cost's resolution (a point 1 ulp inside costs the same in double).
  EXPECT_LE(r.x[0], 0.5);
  EXPECT_NEAR(r.x[0], 0.5, 1e-12);
  // At x_0 = 0.5 the free minimum in x_1 of 3 (x_1 - 0.3)^2 + 0.05 sin(4.5) sin(7 x_1): solve by bisection.
  auto g = [](double x1) { return 6 * (x1 - 0.3) + 0.35 * std::sin(4.5) * std::cos(7 * x1); };
  double a = 0, b = 0.6;
  for (int k = 0; k < 100; ++k) (g(0.5 * (a + b)) > 0 ? b : a) = 0.5 * (a + b);
  EXPECT_NEAR(r.x[1], 0.5 * (a + b), 2e-6);
  for (size_t k = 1; k < r.history.size(); ++k) {
    EXPECT_LE(r.history[k].best_cost, r.history[k - 1].best_cost) << k;
    EXPECT_EQ(r.history[k].improved, r.history[k].best_cost < r.history[k - 1].best_cost) << k;
  }
}

// +inf (a robot fell) is never accepted; NaN neither; bad input is refused.
TEST(PatternSearch, InfeasiblePointsAreNeverAcceptedAndBadInputIsRefused) {
  auto f = [](const std::vector<double>& x) {
    if (x[0] > 0.25) return std::numeric_limits<double>::infinity();
    if (x[0] < -3) return std::numeric_limits<double>::quiet_NaN();
    return (x[0] - 1) * (x[0] - 1);
  };
  PatternSearchOptions o;
  o.iterations = 200;
  o.min_step = 1e-6;
  const PatternSearchResult r = PatternSearch(Each(f), {-2}, {-10}, {10}, o);
  EXPECT_LE(r.x[0], 0.25);
  EXPECT_GT(r.x[0], 0.25 - 2e-6);
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_THROW(PatternSearch(Each(f), {11}, {-10}, {10}, o), std::invalid_argument);
  EXPECT_THROW(PatternSearch(Each(f), {0}, {1}, {-1}, o), std::invalid_argument);
  EXPECT_THROW(PatternSearch(Each(f), {0, 0}, {-1}, {1}, o), std::invalid_argument);
}

// Every name of Table C.2 reaches its own field of EstimatorInputs; others are refused.
TEST(TuneWeights, EveryNameIsItsOwnFieldOfTheInputs) {
  const auto& names = estimator::EstimatorWeightNames();
  ASSERT_EQ(names.size(), 13u);
  for (size_t k = 0; k < names.size(); ++k) {
    estimator::EstimatorInputs in, ref;
    estimator::EstimatorWeight(in, names[k]) = 12345.0;
    for (size_t m = 0; m < names.size(); ++m) {
      if (m == k) EXPECT_EQ(estimator::EstimatorWeight(in, names[m]), 12345.0);
      else EXPECT_EQ(estimator::EstimatorWeight(in, names[m]), estimator::EstimatorWeight(ref, names[m])) << names[m];
    }
  }
  estimator::EstimatorInputs in;
  EXPECT_EQ(&estimator::EstimatorWeight(in, "r_Sz"), &in.r_Sz);
  EXPECT_EQ(&estimator::EstimatorWeight(in, "q_vd"), &in.q_vd);
  EXPECT_THROW(estimator::EstimatorWeight(in, "q_x"), std::invalid_argument);
}

bool Armed(int mode) {
  return mode == int(firmware::Mode::kBalancing) || mode == int(firmware::Mode::kSetpoint) ||
         mode == int(firmware::Mode::kTrajectory);
}

// (6.38) per armed tick from run.csv (truth and estimate of every tick),
// summed tick by tick with Q_opt of (C.3), against RunCost of the run's
// summary (component RMS values recombined) and the evaluator's cost.
TEST(TuneCost, MatchesTheSumOverTheLoggedEstimationErrors) {
  RolloutSpec spec = Spec();
  spec.nominal.base.duration = 4.0;
  spec.nominal.settle_time = 0;
  const RolloutRun run = PrepareRun(spec, 3);
  const fs::path dir = fs::temp_directory_path() / ("twip_tune_cost_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const RunSummary s = RunClosedLoop(run.scenario, dir.string());
  ASSERT_FALSE(s.fell);

  std::ifstream in(dir / "run.csv");
  std::string line;
  std::getline(in, line);
  std::map<std::string, size_t> col;
  {
    std::stringstream h(line);
    std::string name;
    for (size_t k = 0; std::getline(h, name, ','); ++k) col[name] = k;
  }
  const model::Params p;
  const auto& kp = estimator::gen::kCqlkf;
  double sum = 0;
  size_t n = 0;
  double wR = 0, wL = 0;  // [rad/s] estimated wheel speeds of the row before
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) v.push_back(std::stod(cell));
    auto c = [&](const char* name) { return v.at(col.at(name)); };
    // The friction compensation's share of the current: u_F of the voltage
    // applied since the last tick, at the last tick's estimated wheel speeds.
    const double wR_prev = wR, wL_prev = wL;
    wR = c("est_v_d") / p.r_W + p.d_W / p.r_W * c("est_v_theta") - c("est_v_alpha");
    wL = c("est_v_d") / p.r_W - p.d_W / p.r_W * c("est_v_theta") - c("est_v_alpha");
    if (!Armed(static_cast<int>(c("mode")))) continue;
    const double dth = std::remainder(c("est_theta") - c("theta"), 2 * M_PI);
    const double iR = c("est_i_R") + kp.u_coulomb * std::tanh(kp.d_0 * wR_prev) / p.R_M;
    const double iL = c("est_i_L") + kp.u_coulomb * std::tanh(kp.d_0 * wL_prev) / p.R_M;
    const double e[9] = {c("est_x") - c("x"),         c("est_y") - c("y"),     dth,
                         c("est_alpha") - c("alpha"), c("est_v_alpha") - c("v_alpha"),
                         c("est_v_d") - c("v_d"),     c("est_v_theta") - c("v_theta"),
                         iR - c("i_R"),               iL - c("i_L")};
    for (int k = 0; k < 9; ++k) sum += kQopt[k] * e[k] * e[k];
    ++n;
  }
  fs::remove_all(dir);
  ASSERT_GT(n, 600u);
  const double from_log = sum / double(n);
  const double from_summary = RunCost(s);
  std::printf("cost per armed tick over %zu ticks: from run.csv %.9g, RunCost %.9g\n", n, from_log, from_summary);
  EXPECT_NEAR(from_summary / from_log, 1.0, 1e-5);

  TuneOptions o;
  o.robots = 4;
  o.duration = 4.0;
  TuneEvaluator ev(Spec(), o);
  const std::vector<CandidateStats> st = ev.Evaluate({estimator::TwinTunedInputs()});
  ASSERT_EQ(st[0].robot_costs.size(), 4u);
  EXPECT_DOUBLE_EQ(st[0].robot_costs[3], from_summary);  // robot 3 is run 3 of the rollout
  EXPECT_DOUBLE_EQ(st[0].cost, (st[0].robot_costs[0] + st[0].robot_costs[1] + st[0].robot_costs[2] +
                                st[0].robot_costs[3]) / 4);
}

// Common random numbers: the same robots for every candidate, whatever the
// thread count; the same candidate twice in a batch costs the same.
TEST(TuneCost, IsTheSameOnOneAndTwoThreads) {
  estimator::EstimatorInputs a = estimator::TwinTunedInputs(), b = a;
  b.r_Sz *= 10;
  std::vector<std::vector<CandidateStats>> out;
  for (int threads : {1, 2}) {
    TuneOptions o;
    o.robots = 3;
    o.duration = 2.0;
    o.threads = threads;
    TuneEvaluator ev(Spec(), o);
    out.push_back(ev.Evaluate({a, b, a}));
  }
  for (size_t c = 0; c < 3; ++c) {
    ASSERT_EQ(out[0][c].robot_costs.size(), 3u);
    for (size_t r = 0; r < 3; ++r) {
      EXPECT_EQ(out[0][c].robot_costs[r], out[1][c].robot_costs[r]) << c << " " << r;
      EXPECT_TRUE(std::isfinite(out[0][c].robot_costs[r]));
    }
  }
  for (size_t r = 0; r < 3; ++r) EXPECT_EQ(out[0][0].robot_costs[r], out[0][2].robot_costs[r]);
  EXPECT_NE(out[0][0].cost, out[0][1].cost);
  // The robots differ (randomized), so do their costs.
  EXPECT_NE(out[0][0].robot_costs[0], out[0][0].robot_costs[1]);
}

// A real tuning, small: from a start whose accelerometer weight is 1000
// times too high (the tilt barely corrected), two iterations over r_Sz and
// q_valpha lower the cost; tune.json records it.
TEST(Tune, ASmallTuningLowersTheCostFromItsStart) {
  TuneOptions o;
  o.robots = 2;
  o.duration = 4.0;
  o.threads = 2;
  o.search.iterations = 2;
  o.search.initial_step = 1.0;
  o.weights = {"r_Sz", "q_valpha"};
  o.start = estimator::TwinTunedInputs();
  o.start.r_Sz *= 1e3;
  const RolloutSpec spec = Spec();
  std::vector<double> costs;
  const TuneResult r = Tune(spec, o, [&](const TuneProgress& p) { costs.push_back(p.iteration.best_cost); });
  ASSERT_EQ(costs.size(), 3u);
  EXPECT_LT(r.search.cost, r.start_stats.cost);
  EXPECT_LE(costs[2], costs[1]);
  EXPECT_LE(costs[1], costs[0]);
  EXPECT_DOUBLE_EQ(costs[0], r.start_stats.cost);
  EXPECT_DOUBLE_EQ(r.best_stats.cost, r.search.cost);
  EXPECT_TRUE(r.best.r_Sz != o.start.r_Sz || r.best.q_valpha != o.start.q_valpha);
  EXPECT_EQ(r.best.q_alpha, o.start.q_alpha);  // not free
  std::printf("small tuning: cost %.6g -> %.6g, r_Sz %.3g -> %.3g, q_valpha %.3g -> %.3g\n", r.start_stats.cost,
              r.search.cost, o.start.r_Sz, r.best.r_Sz, o.start.q_valpha, r.best.q_valpha);

  const fs::path dir = fs::temp_directory_path() / ("twip_tune_out_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteTuneOutputs(r, spec, o, dir.string());
  std::ifstream f(dir / "tune.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["history"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["best"]["estimator_weights"]["r_Sz"].get<double>(), r.best.r_Sz);
  EXPECT_EQ(j["best"]["estimator_weights"].size(), estimator::EstimatorWeightNames().size());
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace twip::sim

namespace twip::sim {
namespace {

// A drawn start heading turns the scenario's trajectory with the robot about
// its start point: point 0 keeps the robot's pose, and every pose is the
// nominal one rotated by the drawn heading (distances to the start kept).
TEST(RolloutTrajectory, TurnsWithTheDrawnStartHeading) {
  const RolloutSpec spec = LoadRolloutSpec(std::string(TWIP_SOURCE_DIR) + "/scenarios/figure_eight.json",
                                           std::string(TWIP_MJCF_DIR) + "/scene.xml", TWIP_MJCF_DIR);
  ASSERT_TRUE(spec.nominal.has_trajectory);
  const trajectory::Trajectory& nominal = *spec.nominal.trajectory;
  int turned = 0;
  for (uint64_t i = 0; i < 4; ++i) {
    const RolloutRun r = PrepareRun(spec, i);
    const double turn = r.scenario.base.theta0 - spec.nominal.base.theta0;
    const trajectory::Trajectory& t = *r.scenario.trajectory;
    ASSERT_EQ(t.rows(), nominal.rows());
    if (std::abs(turn) > 1e-3) ++turned;
    EXPECT_NEAR(std::remainder(t.X(2, 0) - r.scenario.base.theta0, 2 * M_PI),
                std::remainder(nominal.X(2, 0) - spec.nominal.base.theta0, 2 * M_PI), 1e-12);
    for (int k = 0; k < t.rows(); k += 997) {
      const double c = std::cos(turn), s = std::sin(turn);
      EXPECT_NEAR(t.X(0, k), c * nominal.X(0, k) - s * nominal.X(1, k), 1e-9) << k;
      EXPECT_NEAR(t.X(1, k), s * nominal.X(0, k) + c * nominal.X(1, k), 1e-9) << k;
    }
  }
  EXPECT_GT(turned, 0);  // the default spread of start.theta_deg does turn some
}

}  // namespace
}  // namespace twip::sim
