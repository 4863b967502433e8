#include "sim/clock_log.h"

#include "sim/output_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>


namespace twip::sim {

namespace ert = estimator::rt;

TrueClockParameters TrueClock(const RobotClock& robot, const TrackerConfig& tracker) {
  TrueClockParameters p;
  p.T_m = tracker.sample_time * robot.nominal_period / robot.true_period();
  p.T_o = static_cast<double>(tracker.offset) + robot.start / tracker.sample_time;
  p.R_m = robot.nominal_period;
  return p;
}

ert::ClockParams ToClockParams(const TrueClockParameters& t) {
  const ert::ClockModel m;
  const double fl = std::floor(t.T_o);
  const double dT_m = static_cast<double>(m.R_m) * (t.T_m / t.R_m - m.ratio);
  return ert::MakeClockParams(static_cast<float>(dT_m), static_cast<int32_t>(fl),
                              static_cast<float>(t.T_o - fl));
}

double SampleTimeOf(const ert::ClockParams& p, double R_m) {
  const ert::ClockModel m;
  return R_m * (m.ratio + static_cast<double>(p.dT_m) / static_cast<double>(m.R_m));
}

double TimeConversionError(const ert::ClockParams& p, const TrackerSample& im,
                           const RobotClock& robot) {
  int32_t whole = 0;
  const double rest = ert::TrackerSampleInRobotSteps(ert::ClockModel{}, p, im.index, &whole);
  const double truth = (im.t - robot.start) / robot.true_period();  // [steps]
  return (static_cast<double>(whole) + rest - truth) * robot.nominal_period;
}

double TimeConversionError(const ert::ClockParams& p, uint32_t T_k, const TrueClockParameters& truth) {
  const double est = SampleTimeOf(p, truth.R_m) *
                     (static_cast<double>(T_k) - ert::ClockEstimator::Offset(p));
  return est - truth.T_m * (static_cast<double>(T_k) - truth.T_o);
}

void ClockLog::Start(const RunScenario& rs) {
  robot_ = rs.base.clock;
  truth_ = TrueClock(rs.base.clock, rs.base.tracker);
  nominal_period_ = rs.base.clock.nominal_period;
  ticks_per_second_ = std::max<int64_t>(1, std::llround(1.0 / nominal_period_));
  pending_.clear();
  seconds_.clear();
  optimizations_.clear();
  errors_.clear();
  cur_ = Second{};
  status_ = ert::ClockEstimatorStatus{};
}

void ClockLog::Record(int64_t tick, const ert::ClockParams& p, const ert::ClockEstimator& est) {
  const double t = static_cast<double>(tick) * nominal_period_;  // robot time
  if (p.valid) {
    for (const TrackerSample& im : pending_) {  // the images taken by now (as sim/run_metrics.cc checks)
      const double e = TimeConversionError(p, im, robot_);
      errors_.push_back({t, e});
      cur_.error_last = e;
      cur_.error_max = std::max(cur_.error_max, std::abs(e));
      ++cur_.images;
      last_index_ = im.index;
    }
    pending_.clear();
  } else {
    pending_.clear();  // nothing to convert with yet
  }
  const ert::ClockEstimatorStatus& st = est.status();
  if (st.optimizing && !status_.optimizing) {  // all structures full: the cost at the truth
    cost_at_truth_ = est.TotalCost(ToClockParams(truth_));
  }
  status_ = st;
  if (st.optimizations > (optimizations_.empty() ? 0u : optimizations_.back().n)) {
    Optimization o;
    o.t = t;
    o.n = st.optimizations;
    o.params = est.params();
    o.T_m = SampleTimeOf(est.params(), nominal_period_);
    o.T_o = ert::ClockEstimator::Offset(est.params());
    o.error_now = TimeConversionError(est.params(), last_index_, truth_);
    o.iterations = st.last_iterations;
    o.evaluations = st.last_evaluations;
    o.cost = st.last_cost;
    o.cost_at_truth = cost_at_truth_;
    optimizations_.push_back(o);
  }
  if ((tick + 1) % ticks_per_second_ == 0) {
    cur_.t = t + nominal_period_;
    cur_.optimizations = st.optimizations;
    if (p.valid) {
      cur_.T_m = SampleTimeOf(p, nominal_period_);
      cur_.T_o = ert::ClockEstimator::Offset(p);
    }
    seconds_.push_back(cur_);
    cur_ = Second{};
  }
}

double ClockLog::MaxErrorFrom(double t) const {
  double m = 0;
  for (const ImageError& e : errors_) {
    if (e.t >= t) m = std::max(m, std::abs(e.error));
  }
  return m;
}

void ClockLog::Write(const std::string& dir) const {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  auto open = [&](const char* name) {
    std::ofstream f = OpenOutput(fs::path(dir) / name);
    f.precision(12);
    return f;
  };
  std::ofstream s = open("clock.csv");
  s << "t,optimizations,T_m_ms,T_o,T_m_true_ms,T_o_true,error_last_ms,error_max_ms,images\n";
  for (const Second& r : seconds_) {
    s << r.t << ',' << r.optimizations << ',' << r.T_m * 1e3 << ',' << r.T_o << ','
      << truth_.T_m * 1e3 << ',' << truth_.T_o << ',' << r.error_last * 1e3 << ','
      << r.error_max * 1e3 << ',' << r.images << '\n';
  }
  std::ofstream o = open("optimizations.csv");
  o << "t,n,T_m_ms,T_o,error_now_ms,iterations,evaluations,cost,cost_at_truth\n";
  for (const Optimization& r : optimizations_) {
    o << r.t << ',' << r.n << ',' << r.T_m * 1e3 << ',' << r.T_o << ',' << r.error_now * 1e3
      << ',' << r.iterations << ',' << r.evaluations << ',' << r.cost << ',' << r.cost_at_truth
      << '\n';
  }
  CloseOutput(s, fs::path(dir) / "clock.csv");
  CloseOutput(o, fs::path(dir) / "optimizations.csv");
}

}  // namespace twip::sim

namespace twip::sim {

const char* ClockVariantName(ClockVariant v) {
  switch (v) {
    case ClockVariant::kNoisy:
      return "noisy";
    case ClockVariant::kNoiseFree:
      return "noise_free";
    case ClockVariant::kFirstPacket:
      return "first_packet";
  }
  return "?";
}

RunScenario ClockVariantScenario(const RunScenario& rs, ClockVariant v) {
  RunScenario r = rs;
  switch (v) {
    case ClockVariant::kNoisy:
      r.params.clock_estimation = true;
      break;
    case ClockVariant::kNoiseFree:
      r.params.clock_estimation = true;
      r.base.tracker.noise_theta = 0;
      r.base.tracker.noise_xy = 0;
      // and the gyro's white noise off (its scale, misalignment, K_G and
      // quantization stay: errors of the robot, not noise)
      r.variant["gyro.noise"] = {0, 0, 0};
      break;
    case ClockVariant::kFirstPacket:
      r.params.clock_estimation = false;
      break;
  }
  return r;
}

}  // namespace twip::sim
