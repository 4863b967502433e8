// twip._twip's rollouts (python/twip/_rollout.py, docs/python.md): the batch
// of `twip rollout` (sim/rollout.h) run in memory, one shard at a time, so
// that Python can hand the shards to any executor and merge their rows.
#include <nanobind/nanobind.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bindings.h"
#include "sim/rollout.h"
#include "sim/run_scenario.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace twip::python {

sim::RolloutSpec Spec(const std::string& text, const std::string& path, const std::string& data_dir,
                      int64_t seed) {
  const std::string mjcf = data_dir + "/mjcf";
  return sim::ParseRolloutSpec(sim::OverrideScenarioText(text, path, seed, -1), path, mjcf + "/scene.xml", mjcf);
}

namespace {

sim::BatchOptions Options(uint64_t count, uint64_t shard_index, uint64_t shard_count, int threads) {
  sim::BatchOptions o;
  o.count = count;
  o.shard = {shard_index, shard_count};
  o.threads = threads;
  return o;
}

// rollout.json of the whole (merged) batch, with its columns (name, unit, type).
std::string Manifest(const std::string& text, const std::string& path, const std::string& data_dir, int64_t seed,
                     uint64_t count) {
  return sim::BatchManifestText(Spec(text, path, data_dir, seed), Options(count, 0, 1, 1));
}

// The runs i with i % shard_count == shard_index of a batch of `count`, on
// `threads` threads (<= 0: one per core): (index, cells in column order; NaN
// where not applicable), by index. Ctrl-C stops it after the runs in flight.
std::vector<std::pair<uint64_t, std::vector<double>>> RunShard(const std::string& text, const std::string& path,
                                                               const std::string& data_dir, int64_t seed,
                                                               uint64_t count, uint64_t shard_index,
                                                               uint64_t shard_count, int threads) {
  const sim::RolloutSpec spec = Spec(text, path, data_dir, seed);
  sim::BatchOptions o = Options(count, shard_index, shard_count, threads);
  o.progress = [](const sim::BatchProgress&) {
    nb::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw nb::python_error();
  };
  sim::BatchResult r;
  {
    nb::gil_scoped_release nogil;
    r = sim::RunBatch(spec, o);
  }
  std::vector<std::pair<uint64_t, std::vector<double>>> rows;
  rows.reserve(r.rows.size());
  for (sim::ResultRow& row : r.rows) rows.emplace_back(row.index, std::move(row.cells));
  return rows;
}

}  // namespace

void BindRollout(nb::module_& m) {
  m.def("rollout_manifest", &Manifest, "text"_a, "path"_a, "data_dir"_a, "seed"_a, "count"_a);
  m.def("rollout_shard", &RunShard, "text"_a, "path"_a, "data_dir"_a, "seed"_a, "count"_a, "shard_index"_a,
        "shard_count"_a, "threads"_a);
}

}  // namespace twip::python
