// Online clock parameter estimation of the thesis's Chapter 7 (runtime,
// float and int32, fixed memory, no heap, no exceptions, bounded work per
// 5 ms step).
//
// Filter (7.3.1, 7.5.1): Savitzky-Golay filters of 15 samples, degree 5, on
//   the gyro heading rate every step (smoothed value) and on the tracker
//   heading every packet (first derivative, per nominal T_m); outputs
//   N_D = 7 samples behind, so the robot step of the gyro sample is
//   k - 7, the tracker index T_k - 7, and the receive step of the tracker
//   sample comes out of a 7-deep FIFO. The tracker heading is unwrapped
//   before filtering. The filter assumes equally spaced samples: a gap of up
//   to tracker_fill_max lost packets is filled by linear interpolation of the
//   heading, a longer one restarts the tracker filter.
// Storage (7.3.2, 7.5.2): N_S = 8 structures, each 100 gyro sets (every
//   second filter output) and 50 tracker sets; Welford's variance of the
//   stored gyro rates; a full structure is kept if the variance exceeds
//   sigma^2_min = 1 (rad/s)^2, else cleared and refilled. Tracker sets are
//   stored from 65 ms after the start of a structure. Between the last set
//   of a kept structure and the start of the next there is a 12 s break.
// Optimization (7.3.3, 7.5.3): once all structures are full, Nelder-Mead
//   over (T_m, T_o) on the cost (7.3)-(7.9) (Algorithm 3), one structure's
//   cost for one point per step, stopping after 40 iterations or a simplex
//   area below 1e-7 (in ms x samples); then the oldest structure is cleared
//   and recording resumes (Algorithm 1). The result feeds (6.3).
// While the optimization runs, nothing is recorded (Algorithm 1).
#pragma once

#include <cstdint>

#include "estimator/runtime/clock.h"
#include "estimator/runtime/filters.h"
#include "estimator/runtime/nelder_mead.h"

namespace twip::estimator::rt {

inline constexpr int kSgLength = 15;                   // N_G = N_T (7.5.1)
inline constexpr int kStructures = 8;                  // N_S (7.5.2)
inline constexpr int kGyroSets = 100;                  // N_BG
inline constexpr int kTrackerSets = 50;                // N_BT
inline constexpr int kStorageBudgetBytes = 24 * 1024;  // 7.5.2: 23.6 kB in the thesis

struct ClockEstimatorConfig {
  ClockModel clock;
  float sigma2_min = 1.0f;            // [(rad/s)^2] variance threshold (7.5.2)
  int32_t break_steps = 2400;         // 12 s at 5 ms (7.5.2)
  int32_t start_delay_steps = 13;     // 65 ms at 5 ms (7.5.2)
  int32_t tracker_grace_steps = 50;   // [steps] after the gyro buffer is full, the tracker one may
                                      // take this much longer (lost packets), then the structure
                                      // is judged with what it has (an implementation choice)
  int32_t tracker_fill_max = 3;       // [samples] a gap of at most this many lost tracker samples
                                      // is filled by linear interpolation of the heading instead of
                                      // restarting the tracker filter (an implementation choice)
  float alpha_p = 0.05f;              // [1/s^2 -> rad/s per s] penalty weight (7.9)
  NelderMeadOptions nm;               // 40 iterations, area 1e-7 (7.5.3)
  float simplex_step_T_m_ms = 1e-3f;  // [ms] initial simplex edge in T_m (an implementation choice)
  float simplex_step_T_o = 1.0f;      // [samples] initial simplex edge in T_o
  float first_packet_delay = 0.064f;  // [s] assumed delay of the first packet (7.6.2: mean 64 ms)
  float no_overlap_cost = 10.0f;      // [rad/s] J_eps of a structure without any overlap
};

struct GyroSet {  // D_G (7.1)
  int32_t k;      // robot step of the filtered sample
  float v;        // [rad/s] smoothed heading rate
};
struct TrackerSet {  // D_T (7.2)
  int32_t k_R;       // robot step the sample was received in
  uint32_t T_k;      // tracker index of the filtered sample
  float v;           // [rad/s] heading rate from the derivative filter
};
struct ClockStorage {
  GyroSet g[kGyroSets];
  TrackerSet t[kTrackerSets];
  Welford var;
  int32_t start_step;
  int32_t gyro_full_step;
  int32_t last_step;
  uint32_t sequence;  // order of completion (oldest = smallest)
  int16_t n_g, n_t;
  uint8_t state;  // 0 free, 1 recording, 2 kept
};

struct ClockEstimatorStatus {
  uint32_t optimizations = 0;     // finished
  uint32_t rejected = 0;          // structures cleared for low variance
  uint32_t kept = 0;              // structures kept
  uint32_t tracker_restarts = 0;  // tracker filter restarts (gaps longer than tracker_fill_max)
  uint32_t tracker_filled = 0;    // gaps of at most tracker_fill_max samples interpolated
  int last_iterations = 0;        // of the last optimization
  int last_evaluations = 0;
  float last_cost = 0.0f;
  bool optimizing = false;
};

class ClockEstimator {
 public:
  ClockEstimator(const ClockEstimatorConfig& c, const float (&sg_smooth)[kSgLength],
                 const float (&sg_derivative)[kSgLength]);
  void Reset();

  // The tracker samples received in robot step k (any number, before
  // Step(k)): index T_k and heading theta [rad] (any branch; unwrapped here).
  // The first one sets the clock parameters "from the first packet".
  void AddTrackerSample(int32_t k, uint32_t T_k, float theta);
  // Algorithm 1 for robot step k with the gyro heading rate [rad/s] of this
  // step. Returns the current clock parameters.
  const ClockParams& Step(int32_t k, float gyro_rate);

  const ClockParams& params() const { return params_; }
  const ClockEstimatorStatus& status() const { return status_; }
  const ClockStorage& storage(int i) const { return storage_[i]; }
  const ClockEstimatorConfig& config() const { return c_; }

  // Algorithm 3: the cost (7.9) of one structure at (T_m, T_o).
  float Cost(const ClockStorage& s, const ClockParams& p) const;
  // The summed cost of all kept structures (what the optimization minimizes).
  float TotalCost(const ClockParams& p) const;

  // T_m [s] and T_o [samples] of p, in double for reports (not used inside).
  static double SampleTime(const ClockModel& m, const ClockParams& p);
  static double Offset(const ClockParams& p);

 private:
  void Record(int32_t k, float gyro_rate);
  // Tracker filter and storage of one (received or interpolated) sample.
  void FilterTracker(int32_t k, uint32_t T_k, float theta_unwrapped);
  void StartOptimization();
  void OptimizationStep();
  ClockParams FromSimplex(const float x[2]) const;
  int FreeStructure() const;
  void ResetFilters();

  ClockEstimatorConfig c_;
  SavitzkyGolay<kSgLength> sg_gyro_, sg_tracker_;
  IndexDelay<(kSgLength - 1) / 2> k_R_delay_;
  ClockStorage storage_[kStructures];
  ClockParams params_{};
  ClockEstimatorStatus status_{};
  bool recording_ = true;
  int cur_ = 0;            // structure being recorded
  int32_t break_end_ = 0;  // no new structure before this step
  uint32_t sequence_ = 0;
  bool have_tracker_ = false;
  uint32_t last_T_k_ = 0;
  float last_theta_raw_ = 0.0f, theta_unwrapped_ = 0.0f;
  // Optimization state.
  NelderMead2 nm_;
  int32_t T_o_ref_ = 0;
  int eval_struct_ = 0;
  float eval_sum_ = 0.0f;
};

static_assert(sizeof(ClockStorage) * kStructures <= kStorageBudgetBytes,
              "clock storage exceeds the 24 kB of 7.5.2");

}  // namespace twip::estimator::rt
