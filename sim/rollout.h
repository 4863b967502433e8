// Batch rollouts (`twip rollout`): N closed-loop runs of one scenario
// (sim/run.h), each a differently built robot in different surroundings.
// Run i draws its robot (masses, inertias, centre of gravity, friction, motor
// constants, wheel radius), sensor errors (a sensor seed of its own), start
// state, robot clock and link behaviour from its own seed, a pure function of
// the scenario's master seed and i: the same whatever the thread count or
// the shard that runs it. The perturbed quantities of the robot go into the
// MuJoCo model (sim/robot.h LoadRobotVariant); the firmware's model parameters
// stay nominal, as the robot's program does not know how its robot differs.
// Scenario section "randomize" and "success": docs/scenarios.md; outputs,
// resume, shards and cluster jobs: docs/rollout.md.
//
// Library use (e.g. the estimator tuning of thesis 6.3.6): load a spec, change
// spec.nominal (say, the firmware's parameters), RunBatch with an empty
// out_dir, read the rows.
#pragma once

#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "sim/run.h"

namespace twip::sim {

// How one parameter is drawn around its nominal value x0.
struct Distribution {
  enum class Kind { kNone, kUniform, kNormal };
  enum class Mode { kRelative, kAbsolute, kRange };
  Kind kind = Kind::kNone;
  Mode mode = Mode::kRelative;
  double spread = 0;      // rel: x0 (1 + s u); abs: x0 + s u (u uniform in [-1, 1], or normal cut at 3)
  double lo = 0, hi = 0;  // range: uniform in [lo, hi]
};

struct RandomParameter {
  std::string name;   // as in the scenario, e.g. "body.mass"; column "p_body_mass"
  std::string unit;
  double nominal = 0; // from the MJCF model or the scenario
  Distribution dist;
};

struct SuccessCriteria {
  double setpoint_error_max = 0.02;  // [m] final distance to the last set point (if there is one)
  double hold_max = -1;              // [m] hold metric limit after settle_time; < 0: not checked
};

struct RolloutSpec {
  std::string file;
  uint64_t hash = 0;      // of the scenario file's text: resume and merge refuse other batches
  RunScenario nominal;    // the nominal robot and scenario; a library user may change it
  std::vector<RandomParameter> parameters;  // the ones drawn, in the order of the table in rollout.cc
  SuccessCriteria success;
};

// Reads the scenario (fields of `twip run`, plus "randomize" and "success"),
// compiles the nominal model for the nominal values and checks every
// distribution against the parameter's bounds. ScenarioError names file and field.
RolloutSpec LoadRolloutSpec(const std::string& path, const std::string& default_model,
                            const std::string& mjcf_dir);
RolloutSpec ParseRolloutSpec(const std::string& text, const std::string& path,
                             const std::string& default_model, const std::string& mjcf_dir);

// The seed of run `index` (53 bits, exact in a double and in JSON).
uint64_t RunSeed(uint64_t master_seed, uint64_t index);

// Run `index`: its seed, the drawn values (spec.parameters order) and the
// scenario to run (seeds derived from the run's seed, model attributes set).
struct RolloutRun {
  uint64_t index = 0, seed = 0;
  std::vector<double> values;
  RunScenario scenario;
};
RolloutRun PrepareRun(const RolloutSpec& spec, uint64_t index);

// The summary.csv column of a randomized parameter ("p_body_mass" for body.mass).
std::string ParameterColumn(const std::string& param);
// A double as the batch files write it (%.17g: it reads back to the same bits).
std::string CellText(double x);

// Compiles the run's robot: LoadError if the model file or the drawn values
// make no model (e.g. an MJCF without the names of mjcf/twip.xml). RunBatch
// and the tuner call it for the first run, before their threads start.
void CheckRunModel(const RolloutSpec& spec, const RolloutRun& run);

// One column of the summary table.
struct Column {
  enum class Type { kInt, kBool, kDouble };
  std::string name, unit;
  Type type = Type::kDouble;
};
// index, seed, success, the drawn parameters, then the metrics of RunSummary
// (the list in rollout.cc, kMetrics, is the one place to add a metric).
std::vector<Column> SummaryColumns(const RolloutSpec& spec);

// One finished run: its cells in SummaryColumns order (NaN: not applicable,
// e.g. the fall time of a run that did not fall).
struct ResultRow {
  uint64_t index = 0;
  std::vector<double> cells;
  double wall_time = 0;  // [s] not part of the results (differs between machines)
};
bool Succeeded(const SuccessCriteria& c, const RunScenario& rs, const RunSummary& s);
ResultRow MakeRow(const RolloutSpec& spec, const RolloutRun& run, const RunSummary& s);

struct Shard {
  uint64_t index = 0, count = 1;  // runs i with i % count == index
};
struct BatchProgress {
  uint64_t done = 0, total = 0, resumed = 0;  // runs of this shard
  double sim_time = 0;                        // [s] simulated by this invocation
  double elapsed = 0;                         // [s] wall time of this invocation
};
// The largest batch: the pending run indices alone take 8 bytes each, and
// ten million runs of even one simulated second are weeks of CPU time.
constexpr uint64_t kMaxRuns = 10'000'000;

struct BatchOptions {
  uint64_t count = 0;  // in [1, kMaxRuns]
  int threads = 1;
  Shard shard;
  std::set<uint64_t> keep_logs;  // full logs (run.csv, telemetry.csv, summary.json) in out_dir/logs/run_NNNNNN
  std::string out_dir;           // empty: in memory only (no resume)
  std::function<void(const BatchProgress&)> progress;  // called at the start and after each finished run
};
struct BatchResult {
  std::vector<Column> columns;
  std::vector<ResultRow> rows;   // every run of the shard, sorted by index
  uint64_t resumed = 0, ran = 0;
  double sim_time = 0, wall_time = 0;  // of the runs done by this invocation
  double cpu_time = 0;  // [s] user + system CPU time of the process during RunBatch (all threads)
};
// Runs the shard's runs on `threads` workers, each with its own model and
// data. With out_dir: writes out_dir/rollout.json (what the batch is), appends
// each finished run to out_dir/runs.jsonl at once (a killed batch loses only
// the runs in flight), skips runs found there (resume; a different batch in
// out_dir is refused), and at the end writes summary.csv and aggregate.json.
BatchResult RunBatch(const RolloutSpec& spec, const BatchOptions& options);

// The text of the batch's rollout.json (what RunBatch writes for these
// options; with shard 0/1 that of a merged batch), e.g. for a caller that
// runs the shards itself and merges their rows.
std::string BatchManifestText(const RolloutSpec& spec, const BatchOptions& options);

// Combines the shards in `dirs` (the same scenario and count, every run once)
// into out_dir as one batch: rollout.json, runs.jsonl, summary.csv, aggregate.json.
BatchResult MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir);

// Percentile q in [0, 1] of sorted values, linear between closest ranks (numpy's default).
double Percentile(const std::vector<double>& sorted, double q);

}  // namespace twip::sim
