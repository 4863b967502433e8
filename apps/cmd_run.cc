// twip run: one closed-loop run of the firmware against the twin (issue 7).
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace twip::apps {

void AddRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "run", "Closed loop: the robot's firmware in lockstep with the twin, sensors and PC link");
  auto scenario = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto seed = std::make_shared<int64_t>(-1);
  auto duration = std::make_shared<double>(-1);
  cmd->add_option("--scenario", *scenario, "Scenario file (JSON, docs/scenarios.md)")->required();
  cmd->add_option("--out", *dir, "Output directory (summary.json, run.csv, telemetry.csv)")->required();
  cmd->add_option("--seed", *seed, "Override the scenario's master seed (and the seeds derived from it)");
  cmd->add_option("--duration", *duration, "Override the scenario's duration [s]");
  auto no_report = std::make_shared<bool>(false);
  cmd->add_flag("--no-report", *no_report, "Do not write DIR/report.md and its plots");
  const std::shared_ptr<RunVideoCli> video = AddRunVideoOptions(cmd);  // --video (cmd_render.cc)
  cmd->callback([=] {
    std::string text;
    {
      std::ifstream in(*scenario);
      if (!in) throw sim::ScenarioError(*scenario + ": cannot read the scenario file");
      std::stringstream s;
      s << in.rdbuf();
      text = s.str();
    }
    if (*seed >= 0 || *duration > 0) {
      auto j = nlohmann::json::parse(text, nullptr, false);
      if (!j.is_discarded() && j.is_object()) {
        if (*seed >= 0) j["seed"] = *seed;
        if (*duration > 0) j["duration"] = *duration;
        text = j.dump();
      }
    }
    const sim::RunScenario rs = sim::ParseRunScenario(text, *scenario, DefaultScene(), MjcfDir());
    std::vector<sim::RunObserver*> observers;
    if (sim::RunObserver* v = video->Start(*dir)) observers.push_back(v);
    const sim::RunSummary r = sim::RunClosedLoop(rs, *dir, observers);
    std::cerr << "twip run: " << rs.base.duration << " s, " << r.ticks << " ticks: "
              << (r.fell ? "FELL" : "balanced") << ", max |alpha| "
              << r.max_abs_alpha * 180 / M_PI << " deg, hold after " << rs.settle_time
              << " s: max " << r.hold_max * 1e3 << " mm, rms " << r.hold_rms * 1e3
              << " mm; tilt estimate rms " << r.est_alpha_rms * 180 / M_PI << " deg; "
              << r.counters.tracker_samples << " tracker samples, " << r.counters.crc_errors
              << " bad checksums; " << r.real_time_factor << "x real time -> " << *dir << "\n";
    video->Finish();
    if (!*no_report) WriteRunReport("twip run", *dir);
  });
}

}  // namespace twip::apps
