// The clock parameter estimation in the thesis's own setting of 7.6.1: "A
// trajectory optimization using a model of the TWIP to compute a trajectory
// of over 4700 s is utilized to generate measurement data sets", i.e. the
// estimator is fed with data generated from a trajectory, not from a closed
// loop. The firmware's ClockEstimator (estimator/runtime/clock_estimator.h)
// gets, at every robot tick k (true time from the scenario's robot clock):
//   - the gyro heading rate: the trajectory's v_theta, linearly interpolated
//     between its 5 ms rows, at the tick's true time (no chip model: the
//     thesis's "data sets with no noise");
//   - the tracker samples whose packets are complete by the tick: image n
//     at true time T_m n (sim/tracker.h, the scenario's T_m and T_o) with
//     the heading of the same motion, the exact integral of that rate, so
//     heading and rate agree to rounding (the RK1 x10 rows' own theta lags
//     the integral of their v_theta by 0.22 ms, about half a 0.5 ms
//     substep, which the estimator would take for a clock offset), plus the
//     scenario's tracker noise in the noisy variant; sent `latency` after
//     the image through the scenario's PC link (sim/pc_link.h: holds and
//     clumps, drops, bit errors) and parsed by the frame parser, so losses
//     and corrupted frames reach the estimator as in the closed loop.
// Before the trajectory starts and after it ends the robot stands still.
// The same ClockLog as the closed loop records the parameters and errors.
#pragma once

#include <cstdint>

#include "sim/clock_log.h"
#include "sim/run.h"

namespace twip::sim {

// The heading motion of a trajectory: rate v(t) linear between the rows
// (row 0 at t0), heading its exact integral from the first row's theta.
class HeadingMotion {
 public:
  HeadingMotion(const trajectory::Trajectory& t, double t0);
  double Rate(double t) const;     // [rad/s]
  double Heading(double t) const;  // [rad], unwrapped

 private:
  double t0_ = 0, dt_ = 0.005;
  std::vector<double> v_, integral_;  // v at the rows; heading at the rows
};

struct ClockDataSummary {
  int64_t ticks = 0;
  uint64_t packets_sent = 0, packets_received = 0, crc_errors = 0;
  double wall_time = 0;  // [s]
};

// Runs variant v of rs (ClockVariantScenario(rs, v): its tracker noise and
// clock_estimation) on data from rs.trajectory, logging into *log. Throws
// std::invalid_argument if the scenario has no trajectory.
ClockDataSummary RunClockData(const RunScenario& rs, ClockVariant v, ClockLog* log);

}  // namespace twip::sim
