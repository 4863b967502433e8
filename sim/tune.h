// `twip tune`: the estimator's weights tuned as in thesis Section 6.3.6, on
// the batch-rollout machinery (sim/rollout.h).
//
//   A pattern search (generalized pattern search with the coordinate
//   directions, Audet and Dennis) over the base-10 logarithms of the chosen
//   weights of EstimatorInputs, inside a box. Each iteration polls x +- step
//   e_i (projected onto the box), evaluates the whole poll as one batch,
//   moves to the best point if it is strictly better than the incumbent and
//   doubles the step, else halves it. The best cost never rises.
//
//   A candidate's cost is (6.38) with Q_opt of (C.3), divided by the number
//   of armed ticks of each run (a mean per 5 ms step, so that runs of
//   different length weigh alike) and averaged over N randomized robots:
//     J = 1/N sum_r 1/K_r sum_k e^T Q_opt e,  e = x - x_hat,
//     x = (x_B, y_B, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L) (6.8), SI units.
//   Robot r is run r of the rollout (PrepareRun: its masses, inertias,
//   friction, motor constants, wheel radius, sensor errors, random start
//   state, clock and link from RunSeed(seed, r)); every candidate runs on
//   the same N robots (common random numbers), so candidates are compared on
//   equal terms and the result does not depend on the thread count. A
//   candidate with which any robot falls, or whose design fails, costs +inf
//   (an extreme barrier). The error is summed from the first armed tick (the
//   tuning run's settle_time is set to 0): the initial error's decay counts,
//   as in 6.3.6.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "estimator/design.h"
#include "sim/rollout.h"

namespace twip::sim {

// ---- the pattern search, on any cost -------------------------------------
struct PatternSearchOptions {
  int iterations = 10;       // poll steps after the start point's evaluation
  double initial_step = 1.0; // in the units of x (the tool: decades)
  double min_step = 1e-3;    // stop when the step falls below
  double max_step = 4.0;     // the step doubles on success up to this
};
struct PatternSearchIteration {
  int iteration = 0;         // 0: the start point
  double best_cost = 0;
  double step = 0;           // the step of the next poll
  std::vector<double> best_x;
  size_t evaluations = 0;    // cumulative
  bool improved = false;
};
struct PatternSearchResult {
  std::vector<double> x;
  double cost = 0;
  std::vector<PatternSearchIteration> history;
  size_t evaluations = 0;
};
// Evaluates a batch of points, returning one cost each (+inf: infeasible).
using BatchCost = std::function<std::vector<double>(const std::vector<std::vector<double>>&)>;
// x0 must lie in [lo, hi] (componentwise, lo < hi); throws std::invalid_argument otherwise.
PatternSearchResult PatternSearch(const BatchCost& cost, const std::vector<double>& x0,
                                  const std::vector<double>& lo, const std::vector<double>& hi,
                                  const PatternSearchOptions& options,
                                  const std::function<void(const PatternSearchIteration&)>& progress = {});

// ---- the cost (6.38) ------------------------------------------------------
// (C.3), in the order of (6.8).
inline constexpr double kQopt[9] = {1.000e2, 1.000e2, 1.146e1, 2.230e1, 4.460,
                                    3.048,   4.775e-1, 5.081,  5.081};
// 1/K sum_k e^T Q_opt e of one run from its RMS errors over the ticks from
// settle_time on (RunSummary::est_rms_settled; i is the rms over both
// wheels, so the two current terms give 2 Q_i i^2). +inf for a run that
// fell or had no armed tick.
double RunCost(const RunSummary& s);

// ---- the tuning of EstimatorInputs ---------------------------------------
// The weights by name: estimator::EstimatorWeight (estimator/design.h).
struct TuneOptions {
  uint64_t robots = 8;
  double duration = -1;   // [s] < 0: the scenario's
  int threads = 1;
  PatternSearchOptions search;
  double span = 4;        // bounds: start weight x 10^(+-span)
  // Free weights. Default the lower part's seven of 6.3.6 (q_alpha fixed).
  std::vector<std::string> weights = {"q_valpha", "q_omega", "q_i", "r_Ed", "r_Gx", "r_Gy", "r_Sz"};
  estimator::EstimatorInputs start = estimator::TwinTunedInputs();
};

// The mean errors of a candidate over the robots (RMS per robot, then mean).
struct CandidateStats {
  double cost = 0;       // J, +inf if infeasible
  int fell = 0;          // robots that fell
  std::vector<double> robot_costs;
  // mean over the robots of the RMS errors [m, m, rad, rad, rad/s, m/s, rad/s, A]
  double x = 0, y = 0, theta = 0, alpha = 0, v_alpha = 0, v_d = 0, v_theta = 0, i = 0;
  std::string error;     // why the design failed, if it did
};

struct TuneProgress {
  PatternSearchIteration iteration;
  double sim_time = 0, elapsed = 0;  // [s] cumulative
};

struct TuneResult {
  std::vector<std::string> weights;        // the free ones
  std::vector<double> lo, hi;              // bounds (weights, not logs)
  estimator::EstimatorInputs start, best;
  CandidateStats start_stats, best_stats;
  PatternSearchResult search;              // in log10 of the free weights
  double sim_time = 0, wall_time = 0;      // [s]
  uint64_t runs = 0;
};

// Evaluates candidates on the spec's first `robots` runs (common random numbers).
class TuneEvaluator {
 public:
  TuneEvaluator(const RolloutSpec& spec, const TuneOptions& options);
  std::vector<CandidateStats> Evaluate(const std::vector<estimator::EstimatorInputs>& candidates);
  double sim_time() const { return sim_time_; }
  uint64_t runs() const { return runs_; }

 private:
  RolloutSpec spec_;
  TuneOptions options_;
  double sim_time_ = 0;
  uint64_t runs_ = 0;
};

TuneResult Tune(const RolloutSpec& spec, const TuneOptions& options,
                const std::function<void(const TuneProgress&)>& progress = {});

// DIR/tune.json and DIR/report.md.
void WriteTuneOutputs(const TuneResult& r, const RolloutSpec& spec, const TuneOptions& o, const std::string& dir);

}  // namespace twip::sim
