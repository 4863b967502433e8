// twip tune: the estimator's weights by pattern search over randomized
// robots, thesis Section 6.3.6 (sim/tune.h, docs/estimator.md).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/progress.h"
#include "sim/tune.h"

namespace twip::apps {

void AddTuneCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "tune", "Tune the CQLKF's weights (thesis 6.3.6): pattern search over randomized robots, cost (6.38)");
  auto scenario = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto o = std::make_shared<sim::TuneOptions>();
  auto weights = std::make_shared<std::string>();
  cmd->add_option("--scenario", *scenario, "Scenario file (a `twip rollout` scenario: \"randomize\" draws the robots)")
      ->required();
  cmd->add_option("--out", *out, "Output directory: tune.json, report.md")->required();
  cmd->add_option("--robots", o->robots, "Randomized robots N (runs 0..N-1 of the rollout; thesis: 168)")
      ->check(CLI::Range(uint64_t{1}, uint64_t{100000}));
  cmd->add_option("--duration", o->duration, "Simulated seconds per robot (default: the scenario's; thesis: 300)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--iterations", o->search.iterations, "Pattern-search iterations (polls)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--threads", o->threads, "Worker threads (results do not depend on it)")->check(CLI::Range(1, 1024));
  cmd->add_option("--step", o->search.initial_step, "Initial step [decades]")->check(CLI::PositiveNumber);
  cmd->add_option("--min-step", o->search.min_step, "Stop below this step [decades]")->check(CLI::PositiveNumber);
  cmd->add_option("--span", o->span, "Bounds: start weight x 10^(+-span)")->check(CLI::PositiveNumber);
  cmd->add_option("--weights", *weights,
                  "Free weights, comma separated (default: q_valpha,q_omega,q_i,r_Ed,r_Gx,r_Gy,r_Sz; the "
                  "upper part: q_vd,r_xy,r_theta)");
  cmd->callback([=] {
    sim::TuneOptions opt = *o;
    if (!weights->empty()) {
      opt.weights.clear();
      std::stringstream s(*weights);
      std::string w;
      while (std::getline(s, w, ',')) {
        if (w.empty()) continue;
        estimator::EstimatorInputs probe;
        try {
          estimator::EstimatorWeight(probe, w);
        } catch (const std::invalid_argument& e) {
          throw CLI::ValidationError("--weights", e.what());
        }
        opt.weights.push_back(w);
      }
      if (opt.weights.empty()) throw CLI::ValidationError("--weights", "names no weight");
    }
    opt.search.max_step = std::max(opt.search.max_step, opt.search.initial_step);
    const sim::RolloutSpec spec = sim::LoadRolloutSpec(*scenario, DefaultScene(), MjcfDir());
    PrepareOutputDir("--out", *out);
    const double dur = opt.duration > 0 ? opt.duration : spec.nominal.base.duration;
    std::cerr << "twip tune: " << opt.robots << " robots x " << dur << " s, " << opt.weights.size()
              << " weights, up to " << opt.search.iterations << " iterations of up to " << 2 * opt.weights.size()
              << " candidates (" << double(opt.robots) * dur * double(2 * opt.weights.size())
              << " simulated s per iteration)\n";
    // Candidates: the start, then up to 2 per weight and iteration (the
    // search may stop sooner, when its step falls below --min-step).
    Progress progress("twip tune", double(1 + size_t(opt.search.iterations) * 2 * opt.weights.size()),
                      "candidates");
    const sim::TuneResult r = sim::Tune(spec, opt, [&](const sim::TuneProgress& p) {
      const auto& h = p.iteration;
      std::ostringstream line;
      line << "iteration " << h.iteration << ": best cost " << h.best_cost << (h.improved ? " (improved)" : "")
           << ", step " << h.step << " decades, " << h.evaluations << " candidates, " << p.sim_time
           << " s simulated in " << p.elapsed << " s (" << (p.elapsed > 0 ? p.sim_time / p.elapsed : 0)
           << " sim-s/s); weights";
      for (size_t i = 0; i < opt.weights.size(); ++i) {
        line << " " << opt.weights[i] << "=" << std::pow(10.0, h.best_x[i]);
      }
      progress.Update(double(h.evaluations));
      progress.Log(line.str());
    });
    progress.Finish();
    sim::WriteTuneOutputs(r, spec, opt, *out);
    std::cerr << "twip tune: cost " << r.start_stats.cost << " -> " << r.search.cost << " ("
              << r.search.evaluations << " candidates, " << r.runs << " runs, " << r.wall_time << " s wall) -> "
              << *out << "/tune.json, " << *out << "/report.md\n";
  });
}

}  // namespace twip::apps
