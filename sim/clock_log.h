// The evidence of the clock parameter estimation (thesis 7.6.1, Figs.
// 7.3-7.5) from a closed-loop run (sim/run.h): the firmware's clock
// parameters (T_m, T_o) over time against the true ones of the simulated
// clocks, and the time conversion error (6.3) of every tracker image.
//
// The firmware's frame (C.1 of 7.2): robot step R_k at R_m,nominal R_k, the
// tracker sample T_k at T_m (T_k - T_o) in the same robot time. With the
// twin's clocks (tick k at true time start + k R_m,true, sim/robot_clock.h;
// image n = T_k - T_o,tracker at true time T_m,tracker n, sim/tracker.h) the
// true parameters in that frame are
//   T_m = T_m,tracker R_m,nominal / R_m,true,   T_o = T_o,tracker + start / T_m,tracker.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/runtime/clock.h"
#include "estimator/runtime/clock_estimator.h"
#include "sim/robot_clock.h"
#include "sim/run.h"
#include "sim/run_observer.h"
#include "sim/tracker.h"

namespace twip::sim {

// The clock parameters of (6.1)-(6.3) that put tracker image T_k at its true
// robot step: the image is taken at t = T_m (T_k - T_o) (sim/tracker.h) and
// robot tick R at t = start + R R_m,true (sim/robot_clock.h), so in the
// firmware's model R = (T_m' / R_m)(T_k - T_o') (estimator/runtime/clock.h,
// R_m nominal) T_m' = T_m R_m / R_m,true and T_o' = T_o + start / T_m.
struct TrueClockParameters {
  double T_m = 0;          // [s] in nominal robot seconds
  double T_o = 0;          // [samples]
  double R_m = 0.005;      // [s] the robot's nominal tick
};
TrueClockParameters TrueClock(const RobotClock& robot, const TrackerConfig& tracker);
// The same in the firmware's split form (estimator/runtime/clock.h), exact in
// robot steps per sample (T_m / R_m = ratio + dT_m / R_m,float).
estimator::rt::ClockParams ToClockParams(const TrueClockParameters& t);
// T_m [s] of the firmware's parameters p: the steps per sample that (6.3)
// uses, ratio + dT_m / R_m,float, times the nominal tick R_m [s]. (The
// firmware's R_m is the float 0.005f, 2.2e-8 below 5 ms: ratio R_m,float +
// dT_m would put T_m 0.45 ns low.)
double SampleTimeOf(const estimator::rt::ClockParams& p, double R_m);

// The robot time (6.3) that parameters p give image im, minus the image's
// true robot time [s] (before rounding to a step).
double TimeConversionError(const estimator::rt::ClockParams& p, const TrackerSample& im,
                           const RobotClock& robot);
// The same for tracker index T_k, from the true parameters (any T_k, e.g. the
// end of a longer run).
double TimeConversionError(const estimator::rt::ClockParams& p, uint32_t T_k,
                           const TrueClockParameters& truth);

// One row per second of robot time: the parameters the firmware uses
// (fw.clock()) and the time conversion error of that second's images; one
// row per finished optimization. Observer of RunClosedLoop; reads only.
class ClockLog : public RunObserver {
 public:
  struct Second {
    double t = 0;              // [s] robot time at the end of the second
    uint32_t optimizations = 0;
    double T_m = 0, T_o = 0;   // [s, samples] the firmware's parameters (0 before the first packet)
    double error_last = 0;     // [s] of the last image converted in this second
    double error_max = 0;      // [s] largest |error| of this second's images
    int images = 0;
  };
  struct Optimization {
    double t = 0;  // [s] robot time it finished
    uint32_t n = 0;
    estimator::rt::ClockParams params;  // its result
    double T_m = 0, T_o = 0;      // [s, samples] the same in double
    double error_now = 0;         // [s] its time error for the image taken now
    int iterations = 0, evaluations = 0;
    float cost = 0;          // (7.9) summed over the structures at its result
    float cost_at_truth = 0; // the same at the true parameters, on the same structures
  };

  void OnStart(const RunScenario& rs, const Twin&, const PcLink&) override { Start(rs); }
  // Only with the thesis firmware as the controller.
  void OnTick(const TickView& v) override {
    if (v.firmware) Record(v.tick, v.firmware->clock(), v.firmware->clock_estimator());
  }
  void OnTrackerImage(const TrackerSample& im) override { pending_.push_back(im); }
  // The same without a closed loop (sim/clock_data.h): Start once, then per
  // robot tick the parameters in use and the estimator, after its Step.
  void Start(const RunScenario& rs);
  void Record(int64_t tick, const estimator::rt::ClockParams& used,
              const estimator::rt::ClockEstimator& est);

  const std::vector<Second>& seconds() const { return seconds_; }
  const std::vector<Optimization>& optimizations() const { return optimizations_; }
  const TrueClockParameters& truth() const { return truth_; }
  // The largest |error| of the images converted at or after robot time t [s].
  double MaxErrorFrom(double t) const;
  double last_error() const { return errors_.empty() ? 0.0 : errors_.back().error; }
  uint32_t last_index() const { return last_index_; }  // T_k of the last image converted
  // The clock estimator's counters at the last tick.
  const estimator::rt::ClockEstimatorStatus& status() const { return status_; }

  // DIR/clock.csv (the seconds) and DIR/optimizations.csv.
  void Write(const std::string& dir) const;

 private:
  RobotClock robot_;
  TrueClockParameters truth_;
  double nominal_period_ = 0.005;
  std::vector<TrackerSample> pending_;
  std::vector<Second> seconds_;
  std::vector<Optimization> optimizations_;
  struct ImageError {
    double t;      // [s] robot time of the conversion
    double error;  // [s]
  };
  std::vector<ImageError> errors_;
  Second cur_;
  int64_t ticks_per_second_ = 200;
  uint32_t last_index_ = 0;
  estimator::rt::ClockEstimatorStatus status_;
  float cost_at_truth_ = 0;
};

// The runs of `twip clock` (docs/estimator.md): the scenario as it is
// (tracker noise as given), the same without noise (tracker x, y and theta
// exact, the gyro's white noise off; its scale, misalignment, K_G and
// quantization stay, as do the other sensors), and the scenario with the
// clock parameters fixed from the first packet (7.6.2).
enum class ClockVariant { kNoisy, kNoiseFree, kFirstPacket };
const char* ClockVariantName(ClockVariant v);  // "noisy", "noise_free", "first_packet"
RunScenario ClockVariantScenario(const RunScenario& rs, ClockVariant v);

}  // namespace twip::sim
