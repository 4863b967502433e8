// `twip run`: one closed-loop run of the robot program (firmware/) against
// the MuJoCo twin in lockstep. Between the 5 ms ticks of the robot clock
// (with its crystal error) physics steps; at each tick the firmware reads
// the sensor registers of that instant and the UART bytes the PC link has
// delivered, and its PWM duty drives the motors until the next tick. The PC
// side (Fig. 2.8) sends tracker samples, set points and commands through the
// link (set points and commands re-sent until the telemetry acknowledges
// them, sim/control_sender.h) and decodes the telemetry. Ground truth is logged beside, never given
// to the firmware. Scenario fields and outputs: docs/scenarios.md,
// docs/firmware.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "firmware/firmware.h"
#include "sim/load.h"
#include "sim/robot.h"
#include "sim/run_observer.h"
#include "sim/scenario.h"
#include "sim/trajectory_ref.h"

namespace twip::sim {

struct TimedSetpoint {
  double t = 0;                    // [s] the PC sends it (ready for its software) at t
  double x = 0, y = 0, theta = 0;  // [m, m, rad]
};
// Issue 5's acceptance of a set point (Section 5.7.2): position within 1 cm,
// heading within 1 deg (RunSummary::setpoint_settled_after).
inline constexpr double kArrivePosition = 0.01;            // [m]
inline constexpr double kArriveHeading = 3.14159265358979323846 / 180.0;  // [rad]
// Caught up with a shifted trajectory (5.8.5): within Table 5.1's maxima of
// the position (2 cm, above its 17 mm) and heading (6 deg, above 5.4 deg).
inline constexpr double kTable51Position = 0.02;                             // [m]
// Radians to degrees for every reported figure: summary.json and the rollout's
// summary.csv must give the same double for the same run.
inline constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
inline constexpr double kTable51Heading = 6.0 * 3.14159265358979323846 / 180.0;  // [rad]
struct TimedCommand {
  double t = 0;     // [s]
  uint8_t command;  // firmware::Command
};

// A push: a horizontal force on the body's centre of mass (world frame).
struct Push {
  double t = 0, duration = 0;  // [s]
  double f_x = 0, f_y = 0;     // [N]
};

struct RunScenario {
  Scenario base;  // model, duration, start, seeds, clock, tracker, link (sim/scenario.h)
  firmware::Boot boot = firmware::Boot::kBalance;  // "mode"
  std::vector<TimedSetpoint> setpoints;
  std::vector<TimedCommand> commands;
  std::vector<Push> pushes;
  double settle_time = 5.0;  // [s] metrics of holding and of the settled estimate start here
  // [s] trajectory tracking (RunSummary::tracking) counts ticks from here,
  // e.g. one loop of a repeated trajectory, as the thesis's Tables 5.1/5.2.
  double tracking_from = 0.0;
  // "trajectory": a trajectory file or the analytic figure eight, sent by the
  // PC as 0x02 points from trajectory_source.t on (sim/trajectory_ref.h);
  // loaded (offset, repeated) when the scenario is read.
  bool has_trajectory = false;
  TrajectorySource trajectory_source;
  std::shared_ptr<const trajectory::Trajectory> trajectory;
  double speed = 0.0;  // [-] simulated per wall second: 1 = real time (viewing); 0 = as fast as possible
  firmware::FirmwareParams params;  // with the scenario's "firmware" overrides
  // "robot": the scenario's robot parameters over the model file's
  // (sim/robot.h); `twip rollout` draws around them.
  RobotValues robot;
  // The robot's model is base.model with these attributes set (the "robot"
  // section, a perturbed robot of `twip rollout`, sim/rollout.h); the
  // firmware's parameters stay nominal: the robot's program does not know
  // how its robot differs.
  std::vector<MjcfAttribute> mjcf_attributes;
  // Text edits of the model's files before the attributes (sim/load.h), e.g.
  // the noise-free gyro of `twip clock` (sim/clock_log.h).
  std::vector<MjcfEdit> mjcf_edits;
  // "estimator_weights": the CQLKF designed from these weights (Table C.2
  // overridden) instead of the generated header; params.cqlkf points here.
  std::shared_ptr<const estimator::rt::CqlkfParams> cqlkf;
  // The physics step after a tick is a plain mj_step (position and velocity
  // stages recomputed) instead of Twin::StepAfterForward. Same bits, slower:
  // for the test that the two agree (tests/firmware/closed_loop_test.cc).
  bool full_step_at_ticks = false;
  // "firmware": {"clock": "exact"}: the firmware gets the true clock
  // parameters of the robot this run simulates (ToClockParams(TrueClock(
  // base.clock, base.tracker)), sim/clock_log.h) instead of estimating them:
  // the comparison setting of the thesis's simulation (6.4), not something a
  // robot can do.
  bool clock_exact = false;
};

// The physics step of a run: the scene's `step` changed to the nearest
// divisor of the robot's true tick R_m,true (sim/robot_clock.h), 0.999975 ms
// for 1 ms and a 25 ppm crystal. With the scene's step the tick instants slide
// along the physics grid: each tick read its registers at the next grid
// instant, up to one step late, and once every step / (ppm 1e-6 R_m) ticks
// (40 s at 1 ms and 25 ppm) the interval between two reads was a step shorter
// (or longer): the encoder increments of that tick 20 % off, a 37 mm/s spike
// in v_d at 0.2 m/s. Tick k then falls on a physics instant when
// robot_clock.start is a multiple of the step (0 by default); otherwise every
// tick reads the same fraction of a step late.
double PhysicsStepForTicks(double step, const RobotClock& clock);

// [s] Where the hold metrics (RunSummary::hold_max ...) start: settle_time,
// or settle_time after the last set point in a run with set points (the robot
// is given settle_time to get there). They measure the axle's distance from
// the last set point (from its start in a run without set points).
double HoldFrom(const RunScenario& rs);
// [s] The shortest window a scenario may leave after settle_time (and, when
// rollout checks success.hold_max, after HoldFrom): 100 ticks of 5 ms, so
// that a settled metric is never a maximum over no samples at all.
constexpr double kMinHoldWindow = 0.5;

// Reads `path`: the fields of sim/scenario.h plus mode, setpoints, commands,
// pushes, settle_time and firmware; every field checked, errors name file and field
// (ScenarioError). "input" (open-loop voltages) is rejected.
RunScenario LoadRunScenario(const std::string& path, const std::string& default_model,
                            const std::string& mjcf_dir);
RunScenario ParseRunScenario(const std::string& text, const std::string& path,
                             const std::string& default_model, const std::string& mjcf_dir);

struct RunSummary {
  size_t ticks = 0;
  bool fell = false;            // the true tilt passed the fall limit, or the firmware reported a fall
  bool firmware_fall = false;   // the firmware's fall detector fired
  double t_fall = -1;           // [s] first tick in mode kFallen
  double alpha_at_fall = 0;     // [rad] true tilt at that tick
  firmware::Mode final_mode = firmware::Mode::kIdle;
  double max_abs_alpha = 0;           // [rad] true, whole run
  // [m] axle distance from its start or the last set point, t >= HoldFrom;
  // hold_ticks = 0: the run ended before HoldFrom (summary.json: null)
  double hold_max = 0, hold_rms = 0;
  size_t hold_ticks = 0;
  double alpha_max_settled = 0, alpha_rms_settled = 0;  // [rad] true tilt, t >= HoldFrom
  double est_alpha_rms = 0, est_alpha_max = 0;  // [rad] estimate - truth, armed ticks
  double est_d_rms = 0, est_v_d_rms = 0;        // [m, m/s]
  // Estimate - truth over armed ticks at t >= settle_time (Tables 6.1, 6.2):
  struct {
    double x = 0, y = 0, pos = 0, theta = 0;  // [m, m, m (planar distance), rad]
    double alpha = 0, v_alpha = 0, v_d = 0;   // [rad, rad/s, m/s]
    double v_theta = 0, i = 0;                // [rad/s, A (both wheels)]
  } est_rms_settled;
  double est_pos_max_settled = 0;  // [m]
  estimator::rt::CqlkfCounters cqlkf;  // the firmware's CQLKF counters at the end
  // Time conversion (6.3) with the firmware's clock parameters of the moment,
  // for every image taken after settle_time: the robot time it gives the
  // image minus the true robot time of the image [s].
  double clock_error_rms = 0, clock_error_max = 0, clock_error_last = 0;
  // Trajectory tracking (true - the firmware's desired point), ticks in
  // trajectory mode: Tables 5.1 (pose, tilt) and 5.2 (rates, currents).
  struct {
    double x_max = 0, y_max = 0, theta_max = 0, alpha_max = 0;  // [m, m, rad, rad]
    double x_rms = 0, y_rms = 0, theta_rms = 0, alpha_rms = 0;
    double v_alpha_max = 0, v_d_max = 0, v_theta_max = 0;  // [rad/s, m/s, rad/s]
    double v_alpha_rms = 0, v_d_rms = 0, v_theta_rms = 0;
    double i_R_max = 0, i_L_max = 0, i_R_rms = 0, i_L_rms = 0;  // [A]
    size_t ticks = 0;
  } tracking;
  // The trajectory shift of thesis 5.8.5 (trajectory.shift), from the first
  // tick whose desired point is a shifted one (t) on: when the command
  // governor lets go for good and when the true pose is back within Table
  // 5.1's 2 cm / 6 deg of the desired point for good ([s] after t; -1 if not
  // by the end), and the largest control error in d after the governor, V(e_C)
  // over the limiting level set of the allocation used, true tilt and the
  // number of saturated ticks over that time.
  struct {
    double t = -1;
    double released_after = -1, caught_up_after = -1;
    double max_e_d = 0;  // [m] the tracking error in d before the governor (3 sqrt(2)/2 m at the shift)
    double max_e_C_d = 0, max_V_over_eta_L = 0, max_alpha = 0;  // [m, -, rad]
    size_t active_ticks = 0, saturated_ticks = 0;
  } shift;
  uint32_t clock_optimizations = 0;
  double setpoint_error = -1;  // [m] final distance to the last set point (if any)
  double setpoint_heading_error = 0;  // [rad] final true heading - the last set point's, wrapped
  // [s] after the last set point was sent, from when the true pose stays
  // within kArrivePosition and kArriveHeading of it to the end; -1 if it is
  // outside at the end (or there is no set point).
  double setpoint_settled_after = -1;
  size_t telemetry_frames = 0;
  // The PC's control channel (set points, commands; sim/control_sender.h).
  struct {
    size_t packets = 0, sends = 0, acked = 0;
    size_t given_up = 0;        // re-sent max_sends times without an acknowledgement
    size_t unacknowledged = 0;  // still waiting at the end of the run
    double max_ack_delay = 0;   // [s] first copy -> acknowledgement
  } control;
  firmware::Counters counters;
  double wall_time = 0, real_time_factor = 0;  // [s], simulated / wall
};

// Runs the scenario; writes DIR/run.csv (one row per tick: truth, what the
// firmware applied and estimated), DIR/telemetry.csv (the 0x81 frames as the
// PC decoded them), DIR/summary.json and the trace (DIR/trace.json,
// trace.csv, tracker.csv: sim/run_trace.h). dir empty: no files. Observers
// (e.g. the live video, render/run_video.h) are called as the run goes.
RunSummary RunClosedLoop(const RunScenario& scenario, const std::string& dir,
                         const std::vector<RunObserver*>& observers = {});

}  // namespace twip::sim
