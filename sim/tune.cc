#include "sim/tune.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "estimator/codegen.h"
#include "sim/output_file.h"
#include "sim/parallel.h"

namespace twip::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

PatternSearchResult PatternSearch(const BatchCost& cost, const std::vector<double>& x0,
                                  const std::vector<double>& lo, const std::vector<double>& hi,
                                  const PatternSearchOptions& o,
                                  const std::function<void(const PatternSearchIteration&)>& progress) {
  const size_t n = x0.size();
  if (n == 0 || lo.size() != n || hi.size() != n) {
    throw std::invalid_argument("PatternSearch: x0, lo and hi need the same, non-zero size");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!(lo[i] < hi[i]) || !(x0[i] >= lo[i] && x0[i] <= hi[i])) {
      throw std::invalid_argument("PatternSearch: component " + std::to_string(i) +
                                  " needs lo < hi and lo <= x0 <= hi");
    }
  }
  if (!(o.initial_step > 0) || !(o.min_step > 0) || !(o.max_step >= o.initial_step) || o.iterations < 0) {
    throw std::invalid_argument("PatternSearch: needs 0 < initial_step <= max_step, min_step > 0, iterations >= 0");
  }
  PatternSearchResult r;
  r.x = x0;
  {
    const std::vector<double> c = cost({x0});
    if (c.size() != 1) throw std::logic_error("PatternSearch: the cost returned the wrong number of values");
    r.cost = std::isnan(c[0]) ? kInf : c[0];
  }
  r.evaluations = 1;
  double step = o.initial_step;
  auto record = [&](int it, bool improved) {
    PatternSearchIteration h;
    h.iteration = it;
    h.best_cost = r.cost;
    h.step = step;
    h.best_x = r.x;
    h.evaluations = r.evaluations;
    h.improved = improved;
    r.history.push_back(h);
    if (progress) progress(h);
  };
  record(0, false);
  for (int it = 1; it <= o.iterations && step >= o.min_step; ++it) {
    // The poll: +-step along each coordinate, projected onto the box; points
    // that the projection puts back on the incumbent are left out.
    std::vector<std::vector<double>> poll;
    for (size_t i = 0; i < n; ++i) {
      for (double s : {+step, -step}) {
        std::vector<double> p = r.x;
        p[i] = std::clamp(p[i] + s, lo[i], hi[i]);
        if (p[i] != r.x[i]) poll.push_back(std::move(p));
      }
    }
    bool improved = false;
    if (!poll.empty()) {
      const std::vector<double> c = cost(poll);
      if (c.size() != poll.size()) throw std::logic_error("PatternSearch: the cost returned the wrong number of values");
      r.evaluations += poll.size();
      size_t best = poll.size();
      double best_c = r.cost;
      for (size_t k = 0; k < poll.size(); ++k) {
        if (c[k] < best_c) {  // NaN and +inf never win
          best_c = c[k];
          best = k;
        }
      }
      if (best < poll.size()) {
        r.x = poll[best];
        r.cost = best_c;
        improved = true;
      }
    }
    step = improved ? std::min(2.0 * step, o.max_step) : 0.5 * step;
    record(it, improved);
  }
  return r;
}

double RunCost(const RunSummary& s) {
  const auto& e = s.est_rms_settled;
  if (s.fell || s.ticks == 0) return kInf;
  const double c = kQopt[0] * e.x * e.x + kQopt[1] * e.y * e.y + kQopt[2] * e.theta * e.theta +
                   kQopt[3] * e.alpha * e.alpha + kQopt[4] * e.v_alpha * e.v_alpha +
                   kQopt[5] * e.v_d * e.v_d + kQopt[6] * e.v_theta * e.v_theta +
                   (kQopt[7] + kQopt[8]) * e.i * e.i;
  // A run that never armed has all errors 0: no estimate was judged.
  if (c == 0) return kInf;
  return c;
}

TuneEvaluator::TuneEvaluator(const RolloutSpec& spec, const TuneOptions& options)
    : spec_(spec), options_(options) {
  if (options_.robots == 0) throw std::invalid_argument("tune: needs at least one robot");
  if (options_.duration > 0) spec_.nominal.base.duration = options_.duration;
  spec_.nominal.settle_time = 0;  // (6.38) from the first armed tick
  CheckRunModel(spec_, PrepareRun(spec_, 0));
}

std::vector<CandidateStats> TuneEvaluator::Evaluate(const std::vector<estimator::EstimatorInputs>& candidates) {
  const size_t nc = candidates.size();
  const size_t nr = options_.robots;
  std::vector<CandidateStats> out(nc);
  std::vector<std::shared_ptr<const estimator::rt::CqlkfParams>> params(nc);
  for (size_t c = 0; c < nc; ++c) {
    try {
      params[c] = std::make_shared<const estimator::rt::CqlkfParams>(
          estimator::MakeRuntimeParams(estimator::DesignEstimator(candidates[c])));
    } catch (const std::exception& e) {
      out[c].error = e.what();
    }
  }
  std::vector<std::pair<size_t, size_t>> jobs;  // (candidate, robot)
  for (size_t c = 0; c < nc; ++c) {
    if (!params[c]) continue;
    for (size_t r = 0; r < nr; ++r) jobs.emplace_back(c, r);
  }
  std::vector<RunSummary> sums(nc * nr);
  ParallelFor(jobs.size(), std::max(options_.threads, 1), [&](size_t k) {
    const auto [c, r] = jobs[k];
    RolloutRun run = PrepareRun(spec_, r);
    run.scenario.cqlkf = params[c];
    run.scenario.params.cqlkf = params[c].get();
    sums[c * nr + r] = RunClosedLoop(run.scenario, "");
  });

  for (size_t c = 0; c < nc; ++c) {
    CandidateStats& st = out[c];
    if (!params[c]) {
      st.cost = kInf;
      continue;
    }
    double sum = 0;
    for (size_t r = 0; r < nr; ++r) {
      const RunSummary& s = sums[c * nr + r];
      const double j = RunCost(s);
      st.robot_costs.push_back(j);
      sum += j;
      st.fell += s.fell ? 1 : 0;
      const auto& e = s.est_rms_settled;
      st.x += e.x / double(nr);
      st.y += e.y / double(nr);
      st.theta += e.theta / double(nr);
      st.alpha += e.alpha / double(nr);
      st.v_alpha += e.v_alpha / double(nr);
      st.v_d += e.v_d / double(nr);
      st.v_theta += e.v_theta / double(nr);
      st.i += e.i / double(nr);
    }
    st.cost = sum / double(nr);
  }
  sim_time_ += double(jobs.size()) * spec_.nominal.base.duration;
  runs_ += jobs.size();
  return out;
}

TuneResult Tune(const RolloutSpec& spec, const TuneOptions& options,
                const std::function<void(const TuneProgress&)>& progress) {
  if (options.weights.empty()) throw std::invalid_argument("tune: no weights to tune");
  if (!(options.span > 0)) throw std::invalid_argument("tune: span must be positive (decades)");
  const auto wall0 = std::chrono::steady_clock::now();
  TuneResult res;
  res.weights = options.weights;
  res.start = options.start;
  std::vector<double> x0, lo, hi;
  for (const std::string& w : options.weights) {
    const double v = estimator::EstimatorWeight(res.start, w);
    if (!(v > 0)) throw std::invalid_argument("tune: start weight " + w + " must be positive");
    x0.push_back(std::log10(v));
    lo.push_back(x0.back() - options.span);
    hi.push_back(x0.back() + options.span);
    res.lo.push_back(std::pow(10.0, lo.back()));
    res.hi.push_back(std::pow(10.0, hi.back()));
  }
  TuneEvaluator ev(spec, options);
  auto inputs_of = [&](const std::vector<double>& x) {
    estimator::EstimatorInputs in = options.start;
    for (size_t i = 0; i < x.size(); ++i) estimator::EstimatorWeight(in, options.weights[i]) = std::pow(10.0, x[i]);
    return in;
  };
  // Stats of every evaluated point, to report the start's and the best's.
  std::vector<std::pair<std::vector<double>, CandidateStats>> seen;
  BatchCost cost = [&](const std::vector<std::vector<double>>& xs) {
    std::vector<estimator::EstimatorInputs> cands;
    for (const auto& x : xs) cands.push_back(inputs_of(x));
    const std::vector<CandidateStats> st = ev.Evaluate(cands);
    std::vector<double> c;
    for (size_t k = 0; k < xs.size(); ++k) {
      c.push_back(st[k].fell > 0 ? kInf : st[k].cost);
      seen.emplace_back(xs[k], st[k]);
    }
    return c;
  };
  res.search = PatternSearch(cost, x0, lo, hi, options.search, [&](const PatternSearchIteration& h) {
    if (!progress) return;
    TuneProgress p;
    p.iteration = h;
    p.sim_time = ev.sim_time();
    p.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    progress(p);
  });
  res.best = inputs_of(res.search.x);
  for (const auto& [x, st] : seen) {
    if (x == x0) res.start_stats = st;
    if (x == res.search.x) res.best_stats = st;
  }
  res.sim_time = ev.sim_time();
  res.runs = ev.runs();
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

namespace {

nlohmann::json WeightsJson(const estimator::EstimatorInputs& in) {
  nlohmann::json w = nlohmann::json::object();
  estimator::EstimatorInputs copy = in;
  for (const std::string& n : estimator::EstimatorWeightNames()) w[n] = estimator::EstimatorWeight(copy, n);
  return w;
}

nlohmann::json StatsJson(const CandidateStats& s) {
  constexpr double deg = 180.0 / 3.14159265358979323846;
  nlohmann::json j = {{"cost", std::isfinite(s.cost) ? nlohmann::json(s.cost) : nlohmann::json(nullptr)},
                      {"fell", s.fell},
                      {"mean_rms", {{"x_B_mm", s.x * 1e3},
                                    {"y_B_mm", s.y * 1e3},
                                    {"theta_deg", s.theta * deg},
                                    {"alpha_deg", s.alpha * deg},
                                    {"v_alpha_dps", s.v_alpha * deg},
                                    {"v_d_mmps", s.v_d * 1e3},
                                    {"v_theta_dps", s.v_theta * deg},
                                    {"current_mA", s.i * 1e3}}}};
  nlohmann::json rc = nlohmann::json::array();
  for (double c : s.robot_costs) rc.push_back(std::isfinite(c) ? nlohmann::json(c) : nlohmann::json(nullptr));
  j["robot_costs"] = rc;
  if (!s.error.empty()) j["error"] = s.error;
  return j;
}

}  // namespace

void WriteTuneOutputs(const TuneResult& r, const RolloutSpec& spec, const TuneOptions& o, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  nlohmann::json hist = nlohmann::json::array();
  for (const PatternSearchIteration& h : r.search.history) {
    nlohmann::json w = nlohmann::json::object();
    for (size_t i = 0; i < r.weights.size(); ++i) w[r.weights[i]] = std::pow(10.0, h.best_x[i]);
    hist.push_back({{"iteration", h.iteration},
                    {"best_cost", std::isfinite(h.best_cost) ? nlohmann::json(h.best_cost) : nlohmann::json(nullptr)},
                    {"step_decades", h.step},
                    {"improved", h.improved},
                    {"evaluations", h.evaluations},
                    {"weights", w}});
  }
  nlohmann::json bounds = nlohmann::json::object();
  for (size_t i = 0; i < r.weights.size(); ++i) bounds[r.weights[i]] = {r.lo[i], r.hi[i]};
  nlohmann::json j = {
      {"scenario", spec.file},
      {"seed", spec.nominal.base.seed},
      {"robots", o.robots},
      {"duration_s", o.duration > 0 ? o.duration : spec.nominal.base.duration},
      {"cost", "(6.38) per armed tick with Q_opt (C.3), mean over the robots (sim/tune.h)"},
      {"q_opt", kQopt},
      {"free_weights", r.weights},
      {"bounds", bounds},
      {"search", {{"iterations", o.search.iterations},
                  {"initial_step_decades", o.search.initial_step},
                  {"min_step_decades", o.search.min_step},
                  {"max_step_decades", o.search.max_step}}},
      {"history", hist},
      {"start", {{"estimator_weights", WeightsJson(r.start)}, {"stats", StatsJson(r.start_stats)}}},
      {"best", {{"estimator_weights", WeightsJson(r.best)}, {"stats", StatsJson(r.best_stats)}}},
      {"runs", r.runs},
      {"sim_time_s", r.sim_time},
      {"wall_time_s", r.wall_time}};
  WriteFileAtomically(fs::path(dir) / "tune.json", j.dump(2) + "\n");
  std::ofstream f = OpenOutput(fs::path(dir) / "report.md");
  f << "# twip tune: " << spec.file << "\n\n"
    << o.robots << " robots x " << (o.duration > 0 ? o.duration : spec.nominal.base.duration) << " s, "
    << r.search.history.size() - 1 << " iterations, " << r.search.evaluations << " candidates, " << r.runs
    << " runs, " << r.sim_time << " s simulated in " << r.wall_time << " s wall.\n\n"
    << "Cost (6.38) per armed tick, Q_opt (C.3), mean over the robots: start " << r.start_stats.cost
    << ", best " << r.search.cost << " (" << (r.start_stats.cost > 0 ? r.search.cost / r.start_stats.cost : 0)
    << " of the start).\n\n";
  const nlohmann::json s0 = StatsJson(r.start_stats)["mean_rms"], s1 = StatsJson(r.best_stats)["mean_rms"];
  f << "| weights | x_B mm | y_B mm | theta deg | alpha deg | v_alpha deg/s | v_d mm/s | v_theta deg/s | currents mA |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, s] : {std::pair<const char*, const nlohmann::json*>{"start", &s0}, {"best", &s1}}) {
    f << "| " << name;
    for (const char* k : {"x_B_mm", "y_B_mm", "theta_deg", "alpha_deg", "v_alpha_dps", "v_d_mmps", "v_theta_dps",
                          "current_mA"}) {
      f << " | " << (*s)[k].get<double>();
    }
    f << " |\n";
  }
  f << "\n(mean over the robots of each run's RMS error from its first armed tick)\n\nBest weights (`estimator_weights`):\n\n```json\n"
    << WeightsJson(r.best).dump(2) << "\n```\n";
  CloseOutput(f, fs::path(dir) / "report.md");
}

}  // namespace twip::sim
