// twip sensors: raw sensor registers and link packets of a scenario, with ground truth.
// twip delays:  the delay study of the tracker link (thesis 6.1.3, Fig. 6.2).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "sim/delay_stats.h"
#include "sim/link_study.h"
#include "sim/output_file.h"
#include "sim/scenario.h"
#include "sim/sensor_run.h"

namespace twip::apps {

void AddSensorsCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sensors", "Open-loop scenario: sensor registers, tracker packets and serial bytes with ground truth");
  auto scenario = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto seed = std::make_shared<int64_t>(-1);
  cmd->add_option("--scenario", *scenario, "Scenario file (JSON, docs/scenarios.md)")->required();
  cmd->add_option("--csv", *dir, "Output directory")->required();
  cmd->add_option("--seed", *seed, "Override the scenario's master seed (and the seeds derived from it)")
      ->check(SeedValidator());
  cmd->callback([=] {
    const std::string text = ReadScenarioText(*scenario, *seed, -1);
    const sim::Scenario sc = sim::ParseScenario(text, *scenario, DefaultScene(), MjcfDir());
    PrepareOutputDir("--csv", *dir);
    const sim::SensorRunSummary r = sim::RunSensorScenario(sc, *dir);
    std::cerr << "twip sensors: " << sc.duration << " s of " << sc.model << ": " << r.ticks
              << " ticks, " << r.images << " images, " << r.packets_received << " packets received ("
              << r.packets_lost << " lost, " << r.crc_errors << " bad checksums), mean delay "
              << r.delay.mean * 1e3 << " ms, max " << r.delay.max * 1e3 << " ms -> " << *dir << "\n";
  });
}

void AddDelaysCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "delays", "Delay study of the tracker -> PC -> Bluetooth link: CSV of delays, distribution and fits");
  auto scenario = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(4700.0);
  auto seed = std::make_shared<int64_t>(-1);
  auto lags = std::make_shared<int>(20);
  cmd->add_option("--scenario", *scenario, "Take tracker, link and clock settings from this scenario");
  cmd->add_option("--duration", *duration, "Simulated time [s] (thesis 7.6.2: 4700 s)")
      ->capture_default_str()->check(PositiveSeconds(1e7));
  cmd->add_option("--seed", *seed, "Link seed (default: the scenario's or 1)")->check(SeedValidator());
  cmd->add_option("--lags", *lags, "Ljung-Box lags")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--csv", *dir, "Output directory (delays.csv, distribution.csv, delays.json)")->required();
  cmd->callback([=] {
    sim::LinkStudySpec spec;
    if (!scenario->empty()) {
      const sim::Scenario sc = sim::LoadScenario(*scenario, DefaultScene(), MjcfDir());
      spec.tracker = sc.tracker;
      spec.link = sc.link;
      spec.clock = sc.clock;
    }
    spec.duration = *duration;
    if (*seed >= 0) spec.link.seed = static_cast<uint64_t>(*seed);
    PrepareOutputDir("--csv", *dir);
    const sim::LinkStudy r = sim::RunLinkStudy(spec);
    if (r.delay_tick.size() < 2) throw std::runtime_error("too few packets delivered for statistics");
    const sim::DelaySummary s = sim::Summarize(r.delay_tick);
    const sim::DelaySummary raw = sim::Summarize(r.delay);
    const sim::GammaFit g = sim::FitGamma(r.delay_tick);
    const sim::LogNormalFit ln = sim::FitLogNormal(r.delay_tick);
    const auto iid = sim::IidGammaDelays(r.delay_tick.size(), g.shape, g.scale, spec.link.seed);
    const sim::LjungBox lb = sim::LjungBoxTest(r.delay_tick, *lags);
    const sim::LjungBox lb_iid = sim::LjungBoxTest(iid, *lags);

    namespace fs = std::filesystem;
    std::ofstream d = sim::OpenOutput(fs::path(*dir) / "delays.csv");
    d << std::setprecision(9) << "t_image,delay,delay_tick,burst_position,iid_gamma\n";
    for (size_t i = 0; i < r.delay_tick.size(); ++i) {
      d << r.t_image[i] << ',' << r.delay[i] << ',' << r.delay_tick[i] << ','
        << r.burst_position[i] << ',' << iid[i] << '\n';
    }
    sim::CloseOutput(d, fs::path(*dir) / "delays.csv");
    // Histogram (1 ms bins) and the fitted densities and CDFs at the bin centres.
    std::ofstream h = sim::OpenOutput(fs::path(*dir) / "distribution.csv");
    h << std::setprecision(9) << "delay,pdf,cdf,gamma_pdf,gamma_cdf,lognormal_pdf,lognormal_cdf\n";
    const double bin = 1e-3;
    const int nbins = static_cast<int>(std::ceil(s.max / bin)) + 10;
    std::vector<double> count(nbins, 0);
    for (double x : r.delay_tick) count[std::min(nbins - 1, static_cast<int>(x / bin))] += 1;
    double cum = 0;
    for (int b = 0; b < nbins; ++b) {
      const double c = (b + 0.5) * bin;
      cum += count[b];
      h << c << ',' << count[b] / (r.delay_tick.size() * bin) << ','
        << cum / r.delay_tick.size() << ',' << g.Pdf(c) << ',' << g.Cdf((b + 1) * bin) << ','
        << ln.Pdf(c) << ',' << ln.Cdf((b + 1) * bin) << '\n';
    }
    sim::CloseOutput(h, fs::path(*dir) / "distribution.csv");
    std::map<int, int> sizes;
    for (int c : r.clump_sizes) ++sizes[c];
    nlohmann::json clumps;
    for (const auto& [k, v] : sizes) clumps[std::to_string(k)] = v;
    // Kolmogorov-Smirnov distances of the fits: max |F_empirical - F_fit|.
    std::vector<double> sorted = r.delay_tick;
    std::sort(sorted.begin(), sorted.end());
    double ks_gamma = 0, ks_lognormal = 0;
    for (size_t i = 0; i < sorted.size(); ++i) {
      const double lo = static_cast<double>(i) / sorted.size(), hi = (i + 1.0) / sorted.size();
      const double fg = g.Cdf(sorted[i]), fl = ln.Cdf(sorted[i]);
      ks_gamma = std::max({ks_gamma, std::abs(fg - lo), std::abs(fg - hi)});
      ks_lognormal = std::max({ks_lognormal, std::abs(fl - lo), std::abs(fl - hi)});
    }
    std::vector<double> acf;
    for (int k = 1; k <= 5; ++k) acf.push_back(sim::Autocorrelation(r.delay_tick, k));
    nlohmann::json j = {
        {"duration_s", spec.duration},
        {"link_seed", spec.link.seed},
        {"images", r.sent},
        {"lost", r.lost},
        {"delivered", r.delay_tick.size()},
        {"delay_at_tick_s", {{"mean", s.mean}, {"sd", s.sd}, {"min", s.min}, {"p50", s.p50},
                             {"p95", s.p95}, {"p99", s.p99}, {"max", s.max}}},
        {"delay_at_byte_s", {{"mean", raw.mean}, {"max", raw.max}}},
        {"clump_sizes", clumps},
        {"clumps", r.clump_sizes.size()},
        {"first_of_clump_latest", r.first_is_latest},
        {"autocorrelation_lag1to5", acf},
        {"ljung_box", {{"lags", lb.lags}, {"q", lb.q}, {"p", lb.p}}},
        {"ljung_box_iid_gamma", {{"lags", lb_iid.lags}, {"q", lb_iid.q}, {"p", lb_iid.p}}},
        {"gamma_fit", {{"shape", g.shape}, {"scale_s", g.scale}, {"ks_distance", ks_gamma}}},
        {"lognormal_fit", {{"mu", ln.mu}, {"sigma", ln.sigma}, {"ks_distance", ks_lognormal}}},
    };
    sim::WriteFileAtomically(fs::path(*dir) / "delays.json", j.dump(2) + "\n");
    std::cout << j.dump(2) << "\n";
  });
}

}  // namespace twip::apps
