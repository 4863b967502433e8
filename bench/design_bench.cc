// Cost of the estimator's design (the dual DARE in quad precision, M_l, the
// scalar DAREs, the Savitzky-Golay weights): what a scenario with its own
// "estimator_weights" pays once at load time, and each candidate of
// `twip tune` per robot. docs/performance.md records the medians.
//   build/bench/design_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include "estimator/design.h"

namespace {

void BM_EstimatorDesign(benchmark::State& state, bool table_c2) {
  const twip::estimator::EstimatorInputs in =
      table_c2 ? twip::estimator::EstimatorInputs{} : twip::estimator::TwinTunedInputs();
  for (auto _ : state) {
    benchmark::DoNotOptimize(twip::estimator::DesignEstimator(in));
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_EstimatorDesign, table_c2, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EstimatorDesign, twin, false)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
