// twip clock: the clock parameter estimation of thesis 7.6.1 through the
// firmware on the twin (Figs. 7.3-7.5), with and without tracker noise and
// against the parameters fixed from the first packet (sim/clock_log.h,
// docs/estimator.md).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "apps/run_progress.h"
#include "sim/output_file.h"
#include "sim/clock_data.h"
#include "sim/clock_log.h"
#include "sim/parallel.h"
#include "sim/run.h"

namespace twip::apps {
namespace {

using nlohmann::json;

struct VariantRun {
  sim::ClockVariant variant;
  sim::ClockLog log;
  bool data = false;         // --source data: no closed loop (sim/clock_data.h)
  sim::RunSummary summary;   // closed loop
  sim::ClockDataSummary data_summary;
};

json Stats(const VariantRun& r) {
  const sim::ClockLog& log = r.log;
  const sim::TrueClockParameters& truth = log.truth();
  const auto& opt = log.optimizations();
  const auto& st = log.status();
  json j = {{"variant", sim::ClockVariantName(r.variant)},
            {"optimizations", st.optimizations},
            {"structures_kept", st.kept},
            {"structures_rejected", st.rejected},
            {"tracker_filter_restarts", st.tracker_restarts},
            {"tracker_gaps_filled", st.tracker_filled},
            {"error_final_ms", log.last_error() * 1e3},
            {"error_max_ms", log.MaxErrorFrom(0) * 1e3},
            {"T_m_true_ms", truth.T_m * 1e3},
            {"T_o_true", truth.T_o}};
  if (r.data) {
    j["wall_time_s"] = r.data_summary.wall_time;
    j["packets"] = {{"sent", r.data_summary.packets_sent},
                    {"received", r.data_summary.packets_received},
                    {"crc_errors", r.data_summary.crc_errors}};
  } else {
    j["fell"] = r.summary.fell;
    j["real_time_factor"] = r.summary.real_time_factor;
    j["wall_time_s"] = r.summary.wall_time;
  }
  // The run's last image.
  const uint32_t T_k_end = log.last_index();
  for (size_t i = 0; i < opt.size() && i < 2; ++i) {
    const auto& o = opt[i];
    json e = {{"t_s", o.t},
              {"T_m_ms", o.T_m * 1e3},
              {"T_o", o.T_o},
              {"T_m_minus_true_ns", (o.T_m - truth.T_m) * 1e9},
              {"T_o_minus_true", o.T_o - truth.T_o},
              {"iterations", o.iterations},
              {"cost", o.cost},
              {"cost_at_truth", o.cost_at_truth},
              {"error_of_these_parameters_at_4700_s_ms",
               sim::TimeConversionError(
                   o.params, static_cast<uint32_t>(std::lround(truth.T_o + 4700.0 / truth.T_m)), truth) *
                   1e3},
              {"error_then_ms", o.error_now * 1e3},
              {"error_of_these_parameters_at_run_end_ms",
               sim::TimeConversionError(o.params, T_k_end, truth) * 1e3},
              {"max_error_after_ms", log.MaxErrorFrom(o.t) * 1e3}};
    j[i == 0 ? "first_optimization" : "second_optimization"] = e;
  }
  return j;
}

}  // namespace

void AddClockCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "clock",
      "Clock parameter estimation (thesis 7.6.1, Figs. 7.3-7.5): the scenario with and without "
      "tracker noise and with first-packet parameters, through the firmware on the twin or on "
      "data sets generated from the scenario's trajectory");
  auto scenario = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(-1);
  auto threads = std::make_shared<int>(1);
  auto variants = std::make_shared<std::vector<std::string>>(
      std::vector<std::string>{"noisy", "noise_free", "first_packet"});
  auto no_plots = std::make_shared<bool>(false);
  auto source = std::make_shared<std::string>("firmware");
  cmd->add_option("--scenario", *scenario, "Scenario file (e.g. scenarios/clock_761.json)")->required();
  cmd->add_option("--out", *dir,
                  "Output directory: clock.json, VARIANT/clock.csv, VARIANT/optimizations.csv, "
                  "clock_T_m.png, clock_T_o.png, clock_error.png")
      ->required();
  cmd->add_option("--duration", *duration, "Override the scenario's duration [s]")->check(PositiveSeconds(1e6));
  cmd->add_option("--threads", *threads, "Runs at a time (results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 3));
  cmd->add_option("--variants", *variants, "Which runs (noisy, noise_free, first_packet)")
      ->delimiter(',')
      ->check(CLI::IsMember({"noisy", "noise_free", "first_packet"}));
  cmd->add_option("--source", *source,
                  "firmware: the firmware in closed loop on the twin; data: the firmware's clock "
                  "estimator alone, fed with data sets generated from the scenario's trajectory "
                  "through its tracker and link models (the thesis's 7.6.1, sim/clock_data.h)")
      ->capture_default_str()
      ->check(CLI::IsMember({"firmware", "data"}));
  cmd->add_flag("--no-plots", *no_plots, "Do not write the plots (scripts/plot_clock.py)");
  cmd->callback([=] {
    sim::RunScenario rs = sim::LoadRunScenario(*scenario, DefaultScene(), MjcfDir());
    if (*duration > 0) rs.base.duration = *duration;
    PrepareOutputDir("--out", *dir);
    std::vector<std::unique_ptr<VariantRun>> runs;
    for (const std::string& name : *variants) {
      auto r = std::make_unique<VariantRun>();
      r->variant = name == "noisy"        ? sim::ClockVariant::kNoisy
                   : name == "noise_free" ? sim::ClockVariant::kNoiseFree
                                          : sim::ClockVariant::kFirstPacket;
      r->data = *source == "data";
      runs.push_back(std::move(r));
    }
    if (*source == "data" && !rs.has_trajectory) {
      throw std::invalid_argument(*scenario + ": trajectory: --source data generates its data sets "
                                  "from the scenario's trajectory; add a \"trajectory\" section "
                                  "(docs/scenarios.md) or use --source firmware");
    }
    std::cerr << "twip clock: " << runs.size() << " runs of " << rs.base.duration << " s ("
              << (*source == "data" ? "data sets from the trajectory" : rs.base.model) << ") on "
              << *threads << " thread(s)\n";
    // Simulated seconds of all runs; a data-set run counts when it is done.
    Progress progress("twip clock", double(runs.size()) * rs.base.duration, "s");
    sim::ParallelFor(runs.size(), *threads, [&](size_t i) {
      VariantRun* r = runs[i].get();
      if (r->data) {
        r->data_summary = sim::RunClockData(rs, r->variant, &r->log);
        progress.Add(rs.base.duration);
      } else {
        RunProgress ticks(progress);
        r->summary = sim::RunClosedLoop(sim::ClockVariantScenario(rs, r->variant), "", {&r->log, &ticks});
      }
      std::ostringstream line;
      line << "twip clock: " << sim::ClockVariantName(r->variant) << " done, " << r->log.status().optimizations
           << " optimizations, final time error " << r->log.last_error() * 1e3 << " ms";
      progress.Log(line.str());
    });
    progress.Finish();

    json out = {{"scenario", *scenario}, {"source", *source},
                {"model", *source == "data" ? "" : rs.base.model}, {"duration_s", rs.base.duration},
                {"robot_clock_ppm", rs.base.clock.ppm},
                {"tracker", {{"sample_time_s", rs.base.tracker.sample_time},
                             {"offset", rs.base.tracker.offset},
                             {"noise_theta_deg", rs.base.tracker.noise_theta * 180 / M_PI}}},
                {"runs", json::object()}};
    const VariantRun* noisy = nullptr;
    const VariantRun* fixed = nullptr;
    for (const auto& r : runs) {
      r->log.Write((std::filesystem::path(*dir) / sim::ClockVariantName(r->variant)).string());
      out["runs"][sim::ClockVariantName(r->variant)] = Stats(*r);
      if (r->variant == sim::ClockVariant::kNoisy) noisy = r.get();
      if (r->variant == sim::ClockVariant::kFirstPacket) fixed = r.get();
    }
    // The reduction against the first-packet parameters (7.6.2: "less than
    // 3.9 %" of the fixed parameters' error), over the same interval: from
    // the estimated run's first optimization on.
    if (noisy && fixed && !noisy->log.optimizations().empty()) {
      const double t1 = noisy->log.optimizations().front().t;
      const double e_est = noisy->log.MaxErrorFrom(t1), e_fix = fixed->log.MaxErrorFrom(t1);
      const double f_est = std::abs(noisy->log.last_error()), f_fix = std::abs(fixed->log.last_error());
      out["reduction"] = {{"from_s", t1},
                          {"max_error_estimated_ms", e_est * 1e3},
                          {"max_error_first_packet_ms", e_fix * 1e3},
                          {"max_error_ratio", e_fix > 0 ? e_est / e_fix : 0.0},
                          {"final_error_estimated_ms", f_est * 1e3},
                          {"final_error_first_packet_ms", f_fix * 1e3},
                          {"final_error_ratio", f_fix > 0 ? f_est / f_fix : 0.0}};
    }
    std::filesystem::create_directories(*dir);
    sim::WriteFileAtomically(std::filesystem::path(*dir) / "clock.json", out.dump(2) + "\n");
    std::cout << out.dump(2) << "\n";
    if (!*no_plots) RunPlotScript("twip clock", "plot_clock.py", {*dir});
  });
}

}  // namespace twip::apps
