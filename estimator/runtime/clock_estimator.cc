#include "estimator/runtime/clock_estimator.h"

#include <cmath>

namespace twip::estimator::rt {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr int kNd = (kSgLength - 1) / 2;

float Wrap(float a) {
  if (a >= -kPi && a < kPi) return a;
  float r = std::fmod(a + kPi, 2.0f * kPi);
  if (r < 0.0f) r += 2.0f * kPi;
  return r - kPi;
}

void Clear(ClockStorage& s) {
  s.n_g = 0;
  s.n_t = 0;
  s.var.Reset();
  s.start_step = 0;
  s.gyro_full_step = 0;
  s.last_step = 0;
  s.state = 0;
}

}  // namespace

ClockEstimator::ClockEstimator(const ClockEstimatorConfig& c, const float (&sg_smooth)[kSgLength],
                               const float (&sg_derivative)[kSgLength])
    : c_(c), sg_gyro_(sg_smooth), sg_tracker_(sg_derivative) {
  Reset();
}

void ClockEstimator::Reset() {
  for (ClockStorage& s : storage_) Clear(s);
  params_ = ClockParams{};
  status_ = ClockEstimatorStatus{};
  recording_ = true;
  cur_ = 0;
  break_end_ = 0;
  sequence_ = 0;
  ResetFilters();
}

void ClockEstimator::ResetFilters() {
  sg_gyro_.Reset();
  sg_tracker_.Reset();
  k_R_delay_.Reset();
  have_tracker_ = false;
}

double ClockEstimator::SampleTime(const ClockModel& m, const ClockParams& p) {
  return static_cast<double>(m.ratio) * m.R_m + static_cast<double>(p.dT_m);
}
double ClockEstimator::Offset(const ClockParams& p) {
  return static_cast<double>(p.T_o_int) + static_cast<double>(p.T_o_frac);
}

const ClockParams& ClockEstimator::Step(int32_t k, float gyro_rate) {
  if (recording_) {
    Record(k, gyro_rate);  // Algorithm 1, line 3
  } else {
    OptimizationStep();  // lines 5-12
  }
  return params_;
}

int ClockEstimator::FreeStructure() const {
  for (int i = 0; i < kStructures; ++i) {
    if (storage_[i].state != 2) return i;
  }
  return -1;
}

// Algorithm 2, lines 3-5 and 8-10: a tracker sample received in step k.
void ClockEstimator::AddTrackerSample(int32_t k, uint32_t T_k, float theta) {
  if (!params_.valid) params_ = ClockFromFirstPacket(c_.clock, T_k, k, c_.first_packet_delay);
  if (!recording_) return;  // Algorithm 1: no recording while optimizing
  // An old or repeated tracker index is not for the filter (it needs time order).
  if (have_tracker_ && static_cast<int32_t>(T_k - last_T_k_) <= 0) return;
  const float th = have_tracker_ ? theta_unwrapped_ + Wrap(theta - last_theta_raw_) : theta;
  if (have_tracker_ && T_k != last_T_k_ + 1u) {
    const uint32_t missing = T_k - last_T_k_ - 1u;
    if (missing <= static_cast<uint32_t>(c_.tracker_fill_max)) {
      // A few lost packets: the filter gets the heading interpolated linearly
      // over the gap (received, for the penalty (7.8), in this step).
      ++status_.tracker_filled;
      const float th0 = theta_unwrapped_;
      for (uint32_t j = 1; j <= missing; ++j) {
        FilterTracker(k, last_T_k_ + j,
                      th0 + (th - th0) * static_cast<float>(j) / static_cast<float>(missing + 1u));
      }
    } else {
      ++status_.tracker_restarts;
      sg_tracker_.Reset();
      k_R_delay_.Reset();
    }
  }
  theta_unwrapped_ = th;
  last_theta_raw_ = theta;
  last_T_k_ = T_k;
  have_tracker_ = true;
  FilterTracker(k, T_k, th);
}

void ClockEstimator::FilterTracker(int32_t k, uint32_t T_k, float theta_unwrapped) {
  float d = 0.0f;
  int32_t k_R = 0;
  const bool delayed = k_R_delay_.Push(k, &k_R);
  if (!(sg_tracker_.Push(theta_unwrapped, &d) && delayed)) return;
  if (k < break_end_) return;
  ClockStorage& s = storage_[cur_];
  if (s.state != 1 || s.n_t >= kTrackerSets || k - s.start_step < c_.start_delay_steps) return;
  TrackerSet& dt = s.t[s.n_t++];
  dt.v = d / c_.clock.T_m_nominal();  // 7.5.1: T_m's deviation neglected in the derivative
  dt.T_k = T_k - kNd;
  dt.k_R = k_R;
}

// Algorithm 2, lines 2, 6-7 and 11-18, with the start delay and the break of 7.5.2.
void ClockEstimator::Record(int32_t k, float gyro_rate) {
  GyroSet dg{};
  const bool have_g = sg_gyro_.Push(gyro_rate, &dg.v);  // line 2
  dg.k = k - kNd;
  if (k < break_end_) return;
  ClockStorage& s = storage_[cur_];
  if (s.state == 0) {
    s.state = 1;
    s.start_step = k;
  }
  if (have_g && s.n_g < kGyroSets && ((k - s.start_step) % 2 == 0)) {  // every second sample
    s.g[s.n_g++] = dg;                                                 // line 6
    s.var.Add(dg.v);                                                   // line 7
    if (s.n_g == kGyroSets) s.gyro_full_step = k;
  }
  const bool gyro_full = s.n_g == kGyroSets;
  const bool complete =
      gyro_full && (s.n_t == kTrackerSets || k - s.gyro_full_step >= c_.tracker_grace_steps);
  if (!complete) return;                                 // line 11
  if (s.var.variance() > c_.sigma2_min && s.n_t >= 2) {  // line 12
    s.state = 2;
    s.last_step = k;
    s.sequence = ++sequence_;
    ++status_.kept;
    break_end_ = k + c_.break_steps;
    const int next = FreeStructure();
    if (next < 0) {
      StartOptimization();  // line 13: all structures are full
    } else {
      cur_ = next;
    }
  } else {  // lines 15-16
    ++status_.rejected;
    Clear(s);
  }
}

ClockParams ClockEstimator::FromSimplex(const float x[2]) const {
  return MakeClockParams(x[0] * 1e-3f, T_o_ref_, x[1]);  // x = (dT_m [ms], T_o - T_o_ref [samples])
}

void ClockEstimator::StartOptimization() {
  recording_ = false;
  status_.optimizing = true;
  T_o_ref_ = params_.T_o_int;
  const float x0[2] = {params_.dT_m * 1e3f, params_.T_o_frac};
  const float step[2] = {c_.simplex_step_T_m_ms, c_.simplex_step_T_o};
  nm_.Start(x0, step, c_.nm);
  eval_struct_ = 0;
  eval_sum_ = 0.0f;
}

void ClockEstimator::OptimizationStep() {
  // One structure's cost for one point per call (7.5.3).
  const ClockParams p = FromSimplex(nm_.point());
  eval_sum_ += Cost(storage_[eval_struct_], p);
  if (++eval_struct_ < kStructures) return;
  nm_.Tell(eval_sum_);
  eval_struct_ = 0;
  eval_sum_ = 0.0f;
  if (!nm_.done()) return;
  // Algorithm 1, lines 7-11.
  params_ = FromSimplex(nm_.best());
  status_.last_iterations = nm_.iterations();
  status_.last_evaluations = nm_.evaluations();
  status_.last_cost = nm_.best_cost();
  ++status_.optimizations;
  status_.optimizing = false;
  int oldest = 0;
  for (int i = 1; i < kStructures; ++i) {
    if (storage_[i].sequence < storage_[oldest].sequence) oldest = i;
  }
  Clear(storage_[oldest]);
  cur_ = oldest;
  recording_ = true;
  ResetFilters();  // the filters restart on fresh samples
}

// Algorithm 3, times in robot steps relative to the structure's first gyro
// set (exact integer parts, see clock.h).
float ClockEstimator::Cost(const ClockStorage& s, const ClockParams& p) const {
  if (s.state != 2 || s.n_g == 0 || s.n_t < 2) return 0.0f;
  const int32_t a = s.g[0].k;
  float t_T[kTrackerSets];
  float pen = 0.0f;
  for (int i = 0; i < s.n_t; ++i) {  // lines 5-7 and 17-22
    int32_t whole = 0;
    const float rest = TrackerSampleInRobotSteps(c_.clock, p, s.t[i].T_k, &whole);
    t_T[i] = static_cast<float>(whole - a) + rest;
    const float dt = c_.clock.R_m * (static_cast<float>(s.t[i].k_R - whole) - rest);  // (7.8)
    if (dt < c_.clock.R_m) pen += c_.alpha_p * (c_.clock.R_m - dt);                   // (7.9)
  }
  float sum = 0.0f;
  int n = 0;
  int j = 0;
  for (int i = 0; i < s.n_g; ++i) {  // lines 8-16
    const float t_G = static_cast<float>(s.g[i].k - a);
    while (j + 1 < s.n_t && t_T[j + 1] < t_G) ++j;
    if (j + 1 >= s.n_t || t_G < t_T[j] || t_G > t_T[j + 1]) continue;  // no extrapolation
    const float w = (t_G - t_T[j]) / (t_T[j + 1] - t_T[j]);
    const float v_T = s.t[j].v + w * (s.t[j + 1].v - s.t[j].v);  // (7.5)
    sum += std::fabs(s.g[i].v - v_T);                            // (7.6), (7.7)
    ++n;
  }
  const float j_eps = n > 0 ? sum / static_cast<float>(n) : c_.no_overlap_cost;
  return j_eps + pen;
}

float ClockEstimator::TotalCost(const ClockParams& p) const {
  float sum = 0.0f;
  for (const ClockStorage& s : storage_) sum += Cost(s, p);
  return sum;
}

}  // namespace twip::estimator::rt
