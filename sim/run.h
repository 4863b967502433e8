// `twip run`: one closed-loop run of a controller (the thesis firmware by
// default) against the MuJoCo twin in lockstep (sim/closed_loop.h), with its
// summary metrics (sim/run_metrics.h) and, with an output folder, its files
// (sim/run_files.h, sim/run_trace.h). Scenario fields and outputs:
// docs/scenarios.md, docs/firmware.md.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/closed_loop.h"
#include "sim/run_metrics.h"
#include "sim/run_observer.h"
#include "sim/run_scenario.h"

namespace twip::sim {

// Runs the scenario; with `dir` not empty writes DIR/run.csv,
// DIR/telemetry.csv, DIR/summary.json (sim/run_files.h) and the trace
// (DIR/trace.json, trace.csv, tracker.csv: sim/run_trace.h). Observers (e.g.
// the live video, render/run_video.h) are called as the run goes, after
// those. `summary_json`, if given, receives the content of summary.json
// (sim/run_files.h), with or without `dir`. A run that throws (an output
// that cannot be written, a controller's exception) leaves none of the files
// of sim/run_files.h behind in `dir`: the exception goes on unchanged.
RunSummary RunClosedLoop(const RunScenario& scenario, const std::string& dir,
                         const std::vector<RunObserver*>& observers = {},
                         nlohmann::json* summary_json = nullptr);

}  // namespace twip::sim
