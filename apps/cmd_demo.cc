// twip demo: the default maneuver through the firmware (issue 7);
// twip bench-loop: whole closed-loop throughput (physics, plugins, sensors,
// tracker, link, firmware) without file output (docs/performance.md).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace twip::apps {
namespace {

std::string SourceScenario(const std::string& name) {
  return std::string(TWIP_SOURCE_DIR) + "/scenarios/" + name;
}

void PrintSummary(const char* what, const sim::RunScenario& rs, const sim::RunSummary& r,
                  const std::string& dir) {
  const auto& e = r.est_rms_settled;
  std::cerr << what << ": " << rs.base.duration << " s, " << r.ticks << " ticks: "
            << (r.fell ? "FELL" : "no fall") << ", max |alpha| " << r.max_abs_alpha * 180 / M_PI
            << " deg";
  if (r.setpoint_error >= 0) std::cerr << ", final distance to the last set point " << r.setpoint_error * 1e3 << " mm";
  std::cerr << "; estimate - truth rms after " << rs.settle_time << " s: position "
            << e.pos * 1e3 << " mm, heading " << e.theta * 180 / M_PI << " deg, tilt "
            << e.alpha * 180 / M_PI << " deg; " << r.counters.tracker_samples
            << " tracker samples; " << r.real_time_factor << "x real time"
            << (dir.empty() ? "" : " -> " + dir) << "\n";
}

}  // namespace

void AddDemoCommands(CLI::App& app) {
  {
    auto* cmd = app.add_subcommand(
        "demo", "The default maneuver: the firmware drives the twin around a 2 m square of set "
                "points (scenarios/square_2m.json) with full sensor and link models");
    auto dir = std::make_shared<std::string>("out/demo");
    auto speed = std::make_shared<double>(0.0);
    cmd->add_option("--out", *dir, "Output directory (summary.json, run.csv, telemetry.csv)")
        ->capture_default_str();
    cmd->add_option("--speed", *speed,
                    "Simulated seconds per wall second (1 = real time for viewing; 0 = as fast "
                    "as possible)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1e6));
    cmd->callback([=] {
      sim::RunScenario rs = sim::LoadRunScenario(SourceScenario("square_2m.json"), DefaultScene(),
                                                 TWIP_MJCF_DIR);
      rs.speed = *speed;
      const sim::RunSummary r = sim::RunClosedLoop(rs, *dir);
      PrintSummary("twip demo", rs, r, *dir);
      if (r.fell) throw ExitStatus{1};
    });
  }
  {
    auto* cmd = app.add_subcommand(
        "bench-loop", "Closed-loop throughput: physics, plugins, sensors, tracker, link and "
                      "firmware in lockstep, no file output; median of the repeats");
    auto scenario = std::make_shared<std::string>(SourceScenario("balance_5deg.json"));
    auto model = std::make_shared<std::string>();
    auto repeats = std::make_shared<int>(5);
    cmd->add_option("--scenario", *scenario, "Scenario file")->capture_default_str();
    cmd->add_option("--model", *model, "Override the scenario's MJCF scene (e.g. mjcf/scene_fast.xml)");
    cmd->add_option("--repeats", *repeats, "Repeats (median reported)")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    cmd->callback([=] {
      sim::RunScenario rs = sim::LoadRunScenario(*scenario, DefaultScene(), TWIP_MJCF_DIR);
      if (!model->empty()) rs.base.model = *model;
      std::vector<double> rtf;
      sim::RunSummary last;
      for (int i = 0; i < *repeats; ++i) {
        last = sim::RunClosedLoop(rs, "");
        rtf.push_back(last.real_time_factor);
      }
      std::sort(rtf.begin(), rtf.end());
      PrintSummary("twip bench-loop (last repeat)", rs, last, "");
      std::cout << "closed loop " << rs.base.model << ", " << rs.base.duration << " s x "
                << *repeats << ": median " << rtf[rtf.size() / 2] << "x real time (min "
                << rtf.front() << ", max " << rtf.back() << ")\n";
    });
  }
}

}  // namespace twip::apps
