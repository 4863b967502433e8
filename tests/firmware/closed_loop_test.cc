// Evidence of issue 7: the robot program balances the twin from a 5 degree
// tilt with the full sensor and link models (registers of the IMU and
// encoder plugins, 25 ppm robot clock, tracker packets over the delayed,
// lossy PC link with bit errors), and the scenario format of `twip run`.
#include "sim/run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "estimator/generated/runtime_params.h"
#include "model/params.h"
#include "trajectory/trajectory_file.h"
#include "sim/clock_log.h"
#include "sim/run_observer.h"

namespace twip::sim {
namespace {

const std::string kScenario = std::string(TWIP_SOURCE_DIR) + "/scenarios/balance_5deg.json";
const std::string kScene = std::string(TWIP_MJCF_DIR) + "/scene.xml";

constexpr double kRefSeconds = 15.0;  // [s] of the reference trajectory in the suite

// Issue 7's evidence: "position held within 1 cm after settling".
constexpr double kHoldLimit = 0.01;  // [m]

TEST(FirmwareClosedLoop, BalancesFromFiveDegreesWithFullSensorAndLinkModels) {
  RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  ASSERT_NEAR(rs.base.alpha0, 5.0 * M_PI / 180.0, 1e-12);
  rs.base.duration = 15.0;  // the suite's share; the 60 s run: docs/firmware.md
  const RunSummary r = RunClosedLoop(rs, "");
  EXPECT_FALSE(r.fell);
  EXPECT_FALSE(r.firmware_fall);
  EXPECT_EQ(r.final_mode, firmware::Mode::kBalancing);
  EXPECT_LT(r.hold_max, kHoldLimit);
  EXPECT_NEAR(static_cast<double>(r.ticks), 15.0 / rs.base.clock.true_period(), 1.0);
  // The link really delivered (and damaged) packets: 1 % loss, bit errors.
  EXPECT_GT(r.counters.tracker_samples, 600u);  // 750 images in 15 s
  EXPECT_GT(r.counters.crc_errors, 0u);
  EXPECT_EQ(r.telemetry_frames, r.ticks / rs.params.telemetry_every);  // robot -> PC is not lossy
}

// A push of 1 N for 0.1 s is rejected; 3 N for 0.3 s makes it fall, and the
// fall detector cuts the motors and reports it. Disarming lets it fall
// without a fall being reported.
// Which copies of the set point the link lost (from the packets' fates).
class SetpointFates : public RunObserver {
 public:
  void OnSend(uint64_t id, double, const std::vector<uint8_t>& frame) override {
    if (frame.size() > 2 && frame[2] == firmware::kPacketSetpoint) ids_.push_back(id);
  }
  void OnEnd(const Twin&, const PcLink& link) override {
    for (uint64_t id : ids_) lost.push_back(link.fates()[id].dropped);
  }
  std::vector<bool> lost;  // per copy, in the order sent

 private:
  std::vector<uint64_t> ids_;
};

// The failure the 100-robot Monte Carlo found (docs/rollout.md): the link
// loses the set point. With half the packets lost and a link seed whose
// first two copies of the set point are lost, the PC's re-sends still get it
// through, the robot drives once to it, and summary counts say so.
TEST(FirmwareClosedLoop, SetpointArrivesAlthoughTheLinkLosesItsFirstCopies) {
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/setpoint_0p3m.json",
                                   kScene, TWIP_MJCF_DIR);
  rs.base.duration = 9.0;
  rs.base.link.drop_probability = 0.5;
  rs.base.link.seed = 15;  // loses the first copies (found by trying seeds 1-39)
  SetpointFates fates;
  const RunSummary r = RunClosedLoop(rs, "", {&fates});
  ASSERT_GE(fates.lost.size(), 3u);
  EXPECT_TRUE(fates.lost[0]);
  EXPECT_TRUE(fates.lost[1]);
  EXPECT_FALSE(fates.lost.back());  // the copy that was acknowledged
  EXPECT_EQ(r.control.packets, 1u);
  EXPECT_EQ(r.control.sends, fates.lost.size());
  EXPECT_EQ(r.control.acked, 1u);
  EXPECT_EQ(r.control.given_up, 0u);
  EXPECT_EQ(r.counters.setpoints, 1u);
  EXPECT_FALSE(r.fell);
  EXPECT_LT(r.setpoint_error, 0.02);  // rollout's success criterion
}

// Issue 5's 5.7.2 acceptance through the firmware (issue 7): from rest, the
// set point 1.5 m in x and y at 3.5 s, full sensor and link models, CQLKF
// state with the thesis's weights (the scenario's "table_c2"): the set-point
// default (the final approach with its latched turn in place) settles
// within 1 cm and 1 deg within 6 s of the command and stays there to the end
// (40 of 40 draws, median 5.30 s, docs/controller.md); the thesis's near
// regime, selectable, stops beside the point (its equilibrium,
// docs/decisions.md), more than 1 cm off but inside R.
TEST(FirmwareClosedLoop, Setpoint572SettlesWithinOneCentimetreAndOneDegree) {
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/setpoint_5_7_2.json",
                                   kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.params.setpoint_final_approach);  // the default
  ASSERT_EQ(rs.setpoints.size(), 1u);
  ASSERT_EQ(rs.setpoints[0].t, 3.5);
  const RunSummary r = RunClosedLoop(rs, "");
  std::printf("5.7.2, final approach: settled %.2f s after the command, final %.1f mm, %.2f deg\n",
              r.setpoint_settled_after, r.setpoint_error * 1e3, r.setpoint_heading_error * 180 / M_PI);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.counters.saturated_ticks, 0u);
  ASSERT_GE(r.setpoint_settled_after, 0.0) << "not within 1 cm / 1 deg at the end";
  EXPECT_LE(r.setpoint_settled_after, 6.0) << "issue 5: within 6 s of the command";
  EXPECT_LT(r.setpoint_error, kArrivePosition);
  EXPECT_LT(std::abs(r.setpoint_heading_error), kArriveHeading);

  rs.params.setpoint_final_approach = false;  // "setpoint_guidance": "thesis"
  const RunSummary t = RunClosedLoop(rs, "");
  std::printf("5.7.2, thesis guidance: final %.1f mm, %.2f deg\n", t.setpoint_error * 1e3,
              t.setpoint_heading_error * 180 / M_PI);
  EXPECT_FALSE(t.fell);
  EXPECT_GT(t.setpoint_error, kArrivePosition);
  EXPECT_LT(t.setpoint_error, 0.1);  // R
  EXPECT_LT(t.setpoint_settled_after, 0.0);
}

TEST(FirmwareClosedLoop, PushesAreRejectedOrDetectedAsFalls) {
  RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  rs.base.duration = 6.0;
  rs.pushes.push_back({3.0, 0.1, 1.0, 0.0});
  const RunSummary r = RunClosedLoop(rs, "");
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.final_mode, firmware::Mode::kBalancing);
  EXPECT_GT(r.max_abs_alpha, 0.0);

  RunScenario big = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  big.base.duration = 6.0;
  big.pushes.push_back({3.0, 0.3, 3.0, 0.0});
  const RunSummary f = RunClosedLoop(big, "");
  EXPECT_TRUE(f.firmware_fall);
  EXPECT_EQ(f.final_mode, firmware::Mode::kFallen);
  EXPECT_EQ(f.counters.falls, 1u);
  EXPECT_GT(f.t_fall, 3.0);
  // The detector fired on the estimated tilt: the true tilt then is at the
  // limit within the estimate's error while falling after a push the model
  // does not know (32.1 deg for the 40 deg limit, docs/firmware.md; a false
  // fall of a mistuned filter fired at 9 deg). The bound was 8 deg when the
  // twin's explicit back-EMF coupling put the true tilt at 34 deg; the
  // physics converged in the step (the same run at 0.25 ms: 32.2 deg; at
  // 0.1 ms 31.8 deg) puts the estimate's error at 8 deg, so 9 deg.
  constexpr double kFallingTiltError = 9.0 * M_PI / 180.0;
  EXPECT_NEAR(std::abs(f.alpha_at_fall), big.params.fall_tilt_limit, kFallingTiltError);
  // The twin's step does not move the tilt at which the fall is detected: the
  // same run at a quarter of the step agrees within 1 deg (with the back-EMF
  // at the start-of-step speed alone it was 2 deg off).
  RunScenario fine = big;
  fine.mjcf_attributes.push_back({"", "<option timestep", "timestep", "0.00025"});  // mjcf/scene.xml's step
  const RunSummary ff = RunClosedLoop(fine, "");
  EXPECT_TRUE(ff.firmware_fall);
  EXPECT_NEAR(std::abs(f.alpha_at_fall), std::abs(ff.alpha_at_fall), 1.0 * M_PI / 180.0);

  RunScenario off = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  off.base.duration = 3.0;
  off.commands.push_back({1.0, firmware::kCommandDisarm});
  const RunSummary o = RunClosedLoop(off, "");
  EXPECT_FALSE(o.firmware_fall);
  EXPECT_GT(o.max_abs_alpha, 1.0);  // it lies on its casters
  EXPECT_EQ(o.final_mode, firmware::Mode::kIdle);
}

// Issue 6's evidence: driving a 2 m square of set points (up to 0.6 m/s)
// through the firmware, the CQLKF's position error (estimate - truth, RMS)
// is at least 3 times smaller than baseline (a)'s, which uses each tracker
// packet at arrival (Fig. 6.1). The 40 s run of both: docs/estimator.md.
TEST(FirmwareClosedLoop, CqlkfBeatsBaselineAtArrivalWhileDriving) {
  const std::string square = std::string(TWIP_SOURCE_DIR) + "/scenarios/square_2m.json";
  RunScenario rs = LoadRunScenario(square, kScene, TWIP_MJCF_DIR);
  rs.base.duration = 16.0;  // the first two legs and a turn
  ASSERT_EQ(rs.params.delay_mode, 0);
  const RunSummary c = RunClosedLoop(rs, "");
  rs.params.delay_mode = 1;  // baseline (a)
  const RunSummary a = RunClosedLoop(rs, "");
  ASSERT_FALSE(c.fell);
  ASSERT_FALSE(a.fell);
  EXPECT_GT(c.counters.tracker_samples, 700u);
  EXPECT_GT(c.cqlkf.applied, 700u);
  EXPECT_LT(3.0 * c.est_rms_settled.pos, a.est_rms_settled.pos)
      << "CQLKF " << c.est_rms_settled.pos << " m, at arrival " << a.est_rms_settled.pos << " m";
  EXPECT_LT(c.est_rms_settled.pos, 0.005);  // [m]
}

// Tracking (true - desired over the ticks counted in RunSummary::tracking)
// within the thesis's experimental Tables 5.1 (x_B, y_B [m], theta, alpha
// [rad]) and, with `table_52`, 5.2 (v_alpha, v_theta [rad/s], v_d [m/s],
// i_R, i_L [A]). Table 5.2's rates are read as rad/s: its deg/s label does
// not fit its own values (docs/firmware.md).
void ExpectWithinTables51And52(const RunSummary& c, bool table_52) {
  const auto& t = c.tracking;
  constexpr double deg = M_PI / 180;
  EXPECT_LT(t.x_max, 0.017);
  EXPECT_LT(t.y_max, 0.016);
  EXPECT_LT(t.theta_max, 5.4 * deg);
  EXPECT_LT(t.alpha_max, 2.3 * deg);
  EXPECT_LT(t.x_rms, 0.0073);
  EXPECT_LT(t.y_rms, 0.0070);
  EXPECT_LT(t.theta_rms, 2.1 * deg);
  EXPECT_LT(t.alpha_rms, 0.62 * deg);
  std::printf("tracking over %zu ticks: max x %.1f y %.1f mm theta %.2f alpha %.2f deg, v_alpha "
              "%.3f v_theta %.3f rad/s v_d %.4f m/s i %.3f %.3f A; rms x %.2f y %.2f mm theta %.2f "
              "alpha %.2f deg, v_alpha %.4f v_theta %.4f rad/s v_d %.4f m/s i %.4f %.4f A\n",
              t.ticks, 1e3 * t.x_max, 1e3 * t.y_max, t.theta_max / deg, t.alpha_max / deg,
              t.v_alpha_max, t.v_theta_max, t.v_d_max, t.i_R_max, t.i_L_max, 1e3 * t.x_rms,
              1e3 * t.y_rms, t.theta_rms / deg, t.alpha_rms / deg, t.v_alpha_rms, t.v_theta_rms,
              t.v_d_rms, t.i_R_rms, t.i_L_rms);
  if (!table_52) return;
  EXPECT_LT(t.v_alpha_max, 0.49);
  EXPECT_LT(t.v_d_max, 0.049);
  EXPECT_LT(t.v_theta_max, 0.88);
  EXPECT_LT(std::max(t.i_R_max, t.i_L_max), 0.49);
  EXPECT_LT(t.v_alpha_rms, 0.11);
  EXPECT_LT(t.v_d_rms, 0.015);
  EXPECT_LT(t.v_theta_rms, 0.14);
  EXPECT_LT(t.i_R_rms, 0.10);
  EXPECT_LT(t.i_L_rms, 0.094);
}

// Trajectory mode: the analytic figure eight of controller/reference_trajectory.h
// (half width 1 m, 15.7 s a loop, up to ~0.5 m/s; a c-model simulation) of
// 0x02 points from the PC, placed at the robot's start by the scenario's
// offset, tracked through the firmware with the full sensor and link models.
// The CQLKF's position error is at least 3 times smaller than baseline
// (a)'s (issue 6), and the tracking errors (true - desired, every tick in
// trajectory mode) are within the thesis's experimental Tables 5.1 and 5.2
// (issue 7; this run, docs/firmware.md: max 14.9 / 13.8 mm, 4.1 deg, rms
// 6.8 / 5.6 mm).
TEST(FirmwareClosedLoop, FigureEightTrajectoryThroughTheFirmware) {
  const std::string f8 = std::string(TWIP_SOURCE_DIR) + "/scenarios/figure_eight.json";
  RunScenario rs = LoadRunScenario(f8, kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.has_trajectory);
  const RunSummary c = RunClosedLoop(rs, "");
  rs.params.delay_mode = 1;  // baseline (a)
  const RunSummary a = RunClosedLoop(rs, "");
  ASSERT_FALSE(c.fell);
  EXPECT_GT(c.tracking.ticks, 4000u);  // 21.x s of the 25 s in trajectory mode
  EXPECT_EQ(c.final_mode, firmware::Mode::kTrajectory);  // the eight runs past the end
  EXPECT_GT(c.counters.trajectory_points, 1050u);
  EXPECT_LT(3.0 * c.est_rms_settled.pos, a.est_rms_settled.pos)
      << "CQLKF " << c.est_rms_settled.pos << " m, at arrival " << a.est_rms_settled.pos << " m";
  ExpectWithinTables51And52(c, /*table_52=*/true);
}

// The optimizer's reference trajectory (trajectory/reference/reference.csv,
// scenarios/reference.json) through the firmware with the CQLKF and the full
// sensor and link models: its first kRefSeconds (start, way to the working
// area, the first half of eight no. 1; measured max 8.2 / 12.0 mm), tracked within the thesis's Tables
// 5.1/5.2 (max |e| x, y 17 mm, theta 5.4 deg, alpha 2.3 deg; RMS x 7.3 mm,
// y 7.0 mm, theta 2.1 deg, alpha 0.62 deg). The whole 86 s: docs/trajectory.md.
TEST(FirmwareClosedLoop, ReferenceTrajectorySliceWithinTables51And52) {
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/reference.json",
                                   kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.has_trajectory);
  rs.base.duration = 3.0 + kRefSeconds;
  const RunSummary c = RunClosedLoop(rs, "");
  ASSERT_FALSE(c.fell);
  EXPECT_GT(c.tracking.ticks, static_cast<size_t>(200 * (kRefSeconds - 0.5)));
  ExpectWithinTables51And52(c, /*table_52=*/false);
}

// Thesis 5.8.5 through the firmware (estimated state, sensor and link
// models): the PC shifts the reference trajectory by 1.5 m in x and y 1 s
// after its start (scenarios/trajectory_shift_5_8_5.json). The error in d
// jumps to 3 sqrt(2)/2 m, far outside the DoA; the trajectory command
// governor takes over, V(e_C) stays below the limiting level set of the
// allocation used, the tilt stays inside the DoA's e_alpha of pi/8 (Table
// 5.4) around the reference's, nothing saturates, and the governor lets go
// and the robot is back within Table 5.1's 2 cm / 6 deg before the end.
TEST(FirmwareClosedLoop, TrajectoryShiftOf585IsCaughtUpInsideTheDoa) {
  const RunScenario rs = LoadRunScenario(
      std::string(TWIP_SOURCE_DIR) + "/scenarios/trajectory_shift_5_8_5.json", kScene, TWIP_MJCF_DIR);
  ASSERT_EQ(rs.trajectory_source.shift_t, 1.0);
  const RunSummary r = RunClosedLoop(rs, "");
  const auto& sh = r.shift;
  std::printf("5.8.5 through the firmware: shift tracked from %.3f s, max e_d %.3f m, governor "
              "active %zu ticks, released after %.3f s, within Table 5.1 after %.3f s, max |e_C,d| "
              "%.3f m, max V/eta_L %.3f, tilt %.1f deg\n",
              sh.t, sh.max_e_d, sh.active_ticks, sh.released_after, sh.caught_up_after, sh.max_e_C_d,
              sh.max_V_over_eta_L, sh.max_alpha * 180 / M_PI);
  ASSERT_FALSE(r.fell);
  ASSERT_GE(sh.t, rs.trajectory_source.t + rs.trajectory_source.shift_t);
  EXPECT_GT(sh.max_e_d, 1.5 * std::sqrt(2.0) - 0.1);  // the shift reached the controller
  EXPECT_GT(sh.active_ticks, 0u);
  EXPECT_LE(sh.max_V_over_eta_L, 1.0);  // "V never above the limiting level set"
  EXPECT_LT(sh.max_e_C_d, 0.5 * sh.max_e_d);  // the governor, not the raw error, drives
  EXPECT_EQ(sh.saturated_ticks, 0u);
  constexpr double kDoaTilt = M_PI / 8;  // [rad] Table 5.4, dynamic allocation
  double ref_tilt = 0;
  for (int k = 0; k < rs.trajectory->rows(); ++k) ref_tilt = std::max(ref_tilt, std::abs(rs.trajectory->X(3, k)));
  EXPECT_LT(sh.max_alpha, ref_tilt + kDoaTilt);
  ASSERT_GE(sh.released_after, 0.0) << "the governor never let go";
  ASSERT_GE(sh.caught_up_after, 0.0) << "not back on the trajectory by the end";
  EXPECT_LE(sh.released_after, sh.caught_up_after + 1e-9);
}

// The thesis's Tables 5.1/5.2 are "one loop of the trajectory ... sliced out
// of the experimental data" of a long run (5.4.1). scenarios/reference_loops.json
// repeats the reference's section between its equality points (48 s) 8 times
// with the estimated clock; its 7th loop (299 s to 347 s of the run) comes
// after the clock estimation's first optimizations and is within both tables
// (docs/firmware.md: the loops before them are not, the time conversion
// drifts on the first packet's parameters).
TEST(FirmwareClosedLoop, ReferenceLoopAfterClockEstimationWithinTables51And52) {
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/reference_loops.json",
                                   kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.has_trajectory);
  rs.base.duration = 347.0;
  rs.tracking_from = 299.0;
  const RunSummary c = RunClosedLoop(rs, "");
  ASSERT_FALSE(c.fell);
  EXPECT_GE(c.clock_optimizations, 2u);
  EXPECT_GT(c.tracking.ticks, static_cast<size_t>(200 * 47.5));
  ExpectWithinTables51And52(c, /*table_52=*/true);
}

// Chapter 7 through the firmware: turning on the spot (set points 150 deg
// apart every second, heading-rate variance ~16 (rad/s)^2) for 150 s with the
// 25 ppm robot clock and T_m = 20.006 ms: the clock estimation optimizes, and
// its time conversion (6.3) ends within the thesis's 10 ms, where the
// parameters fixed from the first packet are off by tens of ms.
// Chapter 7 on the twin, turning on the spot (scenarios/spin_clock.json: T_m
// = 20.006 ms, T_o = 1000 as in 7.6.1, a 25 ppm robot clock, the full link),
// on scene_fast.xml (2.5 ms physics) for the suite's time. The 7.6.1 setting
// itself (4700 s on the reference trajectory) is `twip clock` with
// scenarios/clock_761.json (docs/estimator.md).
TEST(FirmwareClosedLoop, ClockEstimationCorrectsTheTimeConversion) {
  const std::string spin = std::string(TWIP_SOURCE_DIR) + "/scenarios/spin_clock.json";
  RunScenario rs = LoadRunScenario(spin, kScene, TWIP_MJCF_DIR);
  rs.base.model = std::string(TWIP_MJCF_DIR) + "/scene_fast.xml";
  ASSERT_TRUE(rs.params.clock_estimation);
  ClockLog est_log, free_log, first_log;
  const RunSummary est = RunClosedLoop(ClockVariantScenario(rs, ClockVariant::kNoisy), "", {&est_log});
  const RunSummary free =
      RunClosedLoop(ClockVariantScenario(rs, ClockVariant::kNoiseFree), "", {&free_log});
  const RunSummary first =
      RunClosedLoop(ClockVariantScenario(rs, ClockVariant::kFirstPacket), "", {&first_log});
  ASSERT_FALSE(est.fell);
  ASSERT_FALSE(free.fell);
  ASSERT_FALSE(first.fell);
  ASSERT_GE(est.clock_optimizations, 2u);
  ASSERT_GE(free_log.optimizations().size(), 2u);
  EXPECT_EQ(first.clock_optimizations, 0u);
  // The log and the run's own check convert the same images with the same parameters.
  EXPECT_DOUBLE_EQ(est_log.last_error(), est.clock_error_last);
  constexpr double kThesisTimeError = 0.010;  // [s] 7.6.1: below 10 ms after the first optimization
  const double t1 = est_log.optimizations().front().t;
  EXPECT_LT(est_log.MaxErrorFrom(t1), kThesisTimeError);
  EXPECT_GT(std::abs(first.clock_error_last), 2 * kThesisTimeError);
  EXPECT_LT(est.est_rms_settled.pos, first.est_rms_settled.pos);
  // Against the parameters fixed from the first packet over the same
  // interval the error is smaller. The thesis's ratio (below 3.9 %, 7.6.2)
  // is of a 4700 s run, where the fixed parameters' error has grown to a
  // second; over these 150 s theirs is 18-48 ms, set mostly by the first
  // packet's delay, so the ratio is that delay's (3.4-10.9 % over seeds 1,
  // 2, 3, 7, 11, the estimated error 1.3-2.5 ms in all: docs/estimator.md)
  // and not asserted here; the 4700 s ratio is `twip clock` on
  // scenarios/clock_761.json (0.95 % in closed loop, 0.39 % on data sets from the trajectory).
  EXPECT_LT(est_log.MaxErrorFrom(t1), first_log.MaxErrorFrom(t1));
  // Without noise (7.6.1: "exact after the second optimization"): from the
  // second optimization on, every image lands within half a robot step of
  // its true time, so (6.3) rounds it to its true step. Not to float
  // precision as on synthetic data: the two Savitzky-Golay filters (70 ms of
  // gyro, 280 ms of tracker samples) pass the turns' fast parts differently,
  // and the cost at the true parameters is above the optimum's (printed).
  const ClockLog::Optimization& o2 = free_log.optimizations()[1];
  const TrueClockParameters& truth = free_log.truth();
  std::printf("spin, no noise, after the 2nd optimization (%.1f s): T_m - true %.1f ns, T_o - true "
              "%.4f, cost %.4f (at the truth %.4f), max time error after it %.3f ms; noisy: max "
              "after the 1st %.3f ms; first packet: %.1f ms\n",
              o2.t, 1e9 * (o2.T_m - truth.T_m), o2.T_o - truth.T_o, o2.cost, o2.cost_at_truth,
              1e3 * free_log.MaxErrorFrom(o2.t), 1e3 * est_log.MaxErrorFrom(t1),
              1e3 * first_log.MaxErrorFrom(t1));
  EXPECT_LT(free_log.MaxErrorFrom(o2.t), 0.5 * rs.base.clock.nominal_period);
}

// The true clock parameters in the firmware's frame (sim/clock_log.h) against
// the image-by-image error of the run's check: two routes to one number.
TEST(ClockLog, TrueParametersGiveNoTimeErrorAndBothRoutesAgree) {
  RobotClock robot;
  robot.ppm = 25;
  robot.start = 0.37;
  TrackerConfig tracker;  // T_m = 20.006 ms, T_o = 1000 (7.6.1)
  const TrueClockParameters truth = TrueClock(robot, tracker);
  EXPECT_NEAR(truth.T_m, 0.020006 * (1 + 25e-6), 1e-15);
  EXPECT_NEAR(truth.T_o, 1000 + 0.37 / 0.020006, 1e-9);
  const estimator::rt::ClockParams exact = ToClockParams(truth);
  const estimator::rt::ClockParams off = estimator::rt::MakeClockParams(7e-6f, 1000, 0.25f);
  for (int64_t n : {0L, 50000L, 235000L}) {  // up to 4700 s
    TrackerSample im;
    im.index = static_cast<uint32_t>(n + tracker.offset);
    im.t = tracker.sample_time * static_cast<double>(n);
    if (im.t < robot.start) continue;
    // float parameters: dT_m to ~1e-12 s, times 235000 samples
    constexpr double kFloatParams = 1e-6;  // [s]
    EXPECT_LT(std::abs(TimeConversionError(exact, im, robot)), kFloatParams);
    EXPECT_NEAR(TimeConversionError(off, im, robot), TimeConversionError(off, im.index, truth),
                kFloatParams);
  }
}

// "clock": "exact" (the comparison setting of thesis 6.4): the parameters of
// ToClockParams(TrueClock(..)) put every tracker image at its true robot step through the
// firmware's single-precision time conversion (6.3), for a fast and a slow
// crystal, a late start and a different tracker period, over an hour of
// images; and in a run the time conversion error the harness measures is
// zero to float precision while no clock optimization runs.
TEST(FirmwareClosedLoop, ExactClockParametersGiveTheTrueRobotStep) {
  const estimator::rt::ClockModel model;
  for (const double ppm : {25.0, -30.0, 0.0}) {
    for (const double start : {0.0, 0.3127}) {
      for (const double T_m : {0.020006, 0.0199}) {
        RobotClock robot;
        robot.ppm = ppm;
        robot.start = start;
        TrackerConfig tracker;
        tracker.sample_time = T_m;
        tracker.offset = 1000;
        const estimator::rt::ClockParams p = ToClockParams(TrueClock(robot, tracker));
        ASSERT_TRUE(p.valid);
        for (int64_t n = 0; n <= 180000; n += 997) {  // images of the first hour
          const uint32_t T_k = static_cast<uint32_t>(n + tracker.offset);
          int32_t whole = 0;
          const float rest = estimator::rt::TrackerSampleInRobotSteps(model, p, T_k, &whole);
          const double truth = (T_m * static_cast<double>(n) - start) / robot.true_period();
          EXPECT_NEAR(static_cast<double>(whole) + rest, truth, 2e-3)
              << "ppm " << ppm << ", start " << start << ", T_m " << T_m << ", n " << n;
        }
      }
    }
  }
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/reference_exact_clock.json",
                                   kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.clock_exact);
  rs.base.duration = 5.0;
  const RunSummary r = RunClosedLoop(rs, "");
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.clock_optimizations, 0u);
  EXPECT_LT(r.clock_error_max, 1e-6);  // [s]
  EXPECT_EQ(r.cqlkf.no_clock, 0u);
}

// Issue 6's Tables 6.1/6.2 in the thesis's setting (scenarios/
// reference_exact_clock.json: the reference trajectory, the nominal robot,
// the drawn sensor errors of 3.2, exact clock parameters, and the thesis's
// own weights, Table C.2, with the DARE solved in quad precision): the
// estimation errors (RMS over the armed ticks after 3 s) within the tables'.
// v_alpha is printed, not asserted: its error is the drawn gyro
// misalignment times the heading rate (seed 7: 0.0150 rad/s per rad/s,
// near the bound; 8 of seeds 1-10 within 0.58 deg/s, docs/estimator.md).
TEST(FirmwareClosedLoop, TableC2InTheThesisSettingWithinTables61And62) {
  const RunScenario rs = LoadRunScenario(
      std::string(TWIP_SOURCE_DIR) + "/scenarios/reference_exact_clock.json", kScene, TWIP_MJCF_DIR);
  ASSERT_TRUE(rs.clock_exact);
  const RunSummary r = RunClosedLoop(rs, "");
  ASSERT_FALSE(r.fell);
  const auto& e = r.est_rms_settled;
  constexpr double deg = M_PI / 180;
  std::printf("Table C.2, thesis setting: x_B %.2f y_B %.2f mm, theta %.2f alpha %.3f deg, v_alpha "
              "%.2f deg/s, v_d %.2f mm/s, v_theta %.2f deg/s, currents %.1f mA\n",
              e.x * 1e3, e.y * 1e3, e.theta / deg, e.alpha / deg, e.v_alpha / deg, e.v_d * 1e3,
              e.v_theta / deg, e.i * 1e3);
  EXPECT_LT(e.x, 0.8e-3);
  EXPECT_LT(e.y, 1.0e-3);
  EXPECT_LT(e.theta, 0.44 * deg);
  EXPECT_LT(e.alpha, 0.095 * deg);
  EXPECT_LT(e.v_d, 1.9e-3);
  EXPECT_LT(e.v_theta, 1.1 * deg);
  EXPECT_LT(e.i, 14e-3);
}

// Each tick reads its registers at its own instant: with the physics step
// of PhysicsStepForTicks the robot's tick instants (crystal error +-1000 ppm,
// where the slide along a 1 ms grid wrapped every 200 ticks) are physics
// instants, so every interval between two reads is one true tick (with the
// scene's 1 ms step a read came up to 1 ms late, and one interval in 200 was
// 4 or 6 ms long).
class TickInstants : public RunObserver {
 public:
  void OnTick(int64_t, double t_tick, const Twin& twin, const firmware::Firmware&) override {
    max_late = std::max(max_late, std::abs(twin.data()->time - t_tick));
    if (have_last) {
      min_gap = std::min(min_gap, twin.data()->time - last);
      max_gap = std::max(max_gap, twin.data()->time - last);
    }
    last = twin.data()->time;
    have_last = true;
  }
  double max_late = 0, last = 0, min_gap = 1, max_gap = 0;
  bool have_last = false;
};

TEST(FirmwareClosedLoop, TicksReadTheRegistersAtTheirOwnInstants) {
  for (const double ppm : {1000.0, -1000.0, 25.0}) {
    RobotClock c;
    c.ppm = ppm;
    const double h = PhysicsStepForTicks(0.001, c);
    EXPECT_NEAR(h, c.true_period() / 5, 1e-18);
    EXPECT_NEAR(PhysicsStepForTicks(0.0025, c), c.true_period() / 2, 1e-18);
    RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
    rs.base.clock.ppm = ppm;
    rs.base.duration = 2.0;
    TickInstants ticks;
    const RunSummary r = RunClosedLoop(rs, "", {&ticks});
    EXPECT_FALSE(r.fell);
    EXPECT_LT(ticks.max_late, 1e-9) << ppm << " ppm";
    EXPECT_NEAR(ticks.min_gap, c.true_period(), 1e-9) << ppm << " ppm";
    EXPECT_NEAR(ticks.max_gap, c.true_period(), 1e-9) << ppm << " ppm";
  }
}

// What the estimation metric pairs: the current the twin has at tick k was
// driven by the voltage applied at tick k - 1 (its L/R = 0.27 ms settles
// within the tick: i = (u - k_E n_WM omega_delta) / R_M to a few mA), and
// that voltage carried the friction compensation u_F at tick k - 1's
// estimate, which the observer's u_O (6.10) took out. So summary.json's
// current error adds back u_F of the previous tick's estimate: on the drive
// of the square, where the wheels reverse, the error so paired stays below
// u_coulomb / R_M = 0.17 A at every tick, the same-tick pairing does not.
class CurrentPairing : public RunObserver {
 public:
  void OnTick(int64_t, double t_tick, const Twin& twin, const firmware::Firmware& fw) override {
    const model::Params p;
    const auto& kp = estimator::gen::kCqlkf;
    const double n_WM = p.n_WM, R = p.R_M;
    const double w = twin.data()->qvel[twin.layout().wheel_R];
    const firmware::StateEstimate& e = fw.estimate();
    const bool armed = fw.mode() == firmware::Mode::kBalancing ||
                       fw.mode() == firmware::Mode::kSetpoint;
    if (armed && have_prev && t_tick > 3.0) {
      const double model_i = (u_prev - p.k_E * n_WM * w) / R;
      sq += (twin.current_R() - model_i) * (twin.current_R() - model_i);
      ++n;
      const double prev = e.i_R + kp.u_coulomb * std::tanh(kp.d_0 * w_est_prev) / R;
      const double same = e.i_R + kp.u_coulomb * std::tanh(kp.d_0 * e.omega_delta_R) / R;
      max_prev = std::max(max_prev, std::abs(prev - twin.current_R()));
      max_same = std::max(max_same, std::abs(same - twin.current_R()));
    }
    u_prev = fw.output().u.u_R;
    w_est_prev = e.omega_delta_R;
    have_prev = true;
  }
  double u_prev = 0, w_est_prev = 0, sq = 0, max_prev = 0, max_same = 0;
  size_t n = 0;
  bool have_prev = false;
};

TEST(FirmwareClosedLoop, CurrentErrorPairsTheCurrentWithTheVoltageThatDroveIt) {
  RunScenario rs = LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/square_2m.json",
                                   kScene, TWIP_MJCF_DIR);
  rs.base.duration = 12.0;
  CurrentPairing c;
  const RunSummary r = RunClosedLoop(rs, "", {&c});
  ASSERT_FALSE(r.fell);
  ASSERT_GT(c.n, 1000u);
  const double rms = std::sqrt(c.sq / static_cast<double>(c.n));
  std::printf("current vs (u[k-1] - k_E n omega) / R_M: rms %.2f mA over %zu ticks; metric error "
              "max %.0f mA (previous tick's u_F), %.0f mA (same tick's)\n",
              rms * 1e3, c.n, c.max_prev * 1e3, c.max_same * 1e3);
  EXPECT_LT(rms, 0.005);  // [A]
  const double u_F_share = estimator::gen::kCqlkf.u_coulomb / model::Params{}.R_M;
  EXPECT_LT(c.max_prev, u_F_share);
  EXPECT_GT(c.max_same, u_F_share);  // the pairing the metric used before
}

// The speed factor for viewing: simulated time never runs ahead of
// speed x wall time (a lower bound on the wall time; no upper bound is
// checked on this shared machine).
TEST(FirmwareClosedLoop, SpeedFactorPacesTheLoop) {
  RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  rs.base.duration = 0.5;
  rs.speed = 2.0;
  const RunSummary r = RunClosedLoop(rs, "");
  EXPECT_GE(r.wall_time, 0.5 / 2.0 - 0.005);  // the last physics step may start just before
  EXPECT_FALSE(r.fell);
}

TEST(FirmwareClosedLoop, ScenarioErrorsNameTheFileAndField) {
  auto error = [](const std::string& text) {
    try {
      ParseRunScenario(text, "runs/x.json", kScene, TWIP_MJCF_DIR);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error(R"({"duration": 1, "mode": "fly"})"),
            "runs/x.json: field 'mode' must be \"balancing\" (arm when upright at start) or "
            "\"idle\" (got \"fly\")");
  EXPECT_NE(error(R"({"duration": 1, "setpoints": [[0.5, 1, 2]]})").find("field 'setpoints[0]'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "setpoints": [[2, 1, 2, 0]]})").find("field 'setpoints[0][0]'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "firmware": {"fall_tilt": 30}})").find("field 'firmware.fall_tilt'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "firmware": {"clock": "true"}})")
                .find("field 'firmware.clock' must be \"estimated\""),
            std::string::npos);
  EXPECT_TRUE(ParseRunScenario(R"({"duration": 1, "firmware": {"clock": "exact"}})", "runs/x.json",
                               kScene, TWIP_MJCF_DIR)
                  .clock_exact);
  EXPECT_NE(error(R"({"duration": 1, "input": {"voltage": [1, 1]}})").find("field 'input'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "pushes": [[0.1, 0.1, 500, 0]]})").find("field 'pushes[0][2]'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "commands": [[0.1, "jump"]]})").find("field 'commands[0][1]'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "trajectory": {"t": 0, "speed": 2}})").find("field 'trajectory.speed'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "trajectory": {"t": 5}})").find("field 'trajectory.t'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "firmware": {"estimator": "kalman"}})").find("field 'firmware.estimator'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "firmware": {"clock": 3}})").find("field 'firmware.clock'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "firmware": {"setpoint_guidance": "near"}})")
                .find("field 'firmware.setpoint_guidance'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "estimator_weights": {"q_x": 1}})").find("field 'estimator_weights.q_x'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "estimator_weights": {"r_Ed": -1}})").find("field 'estimator_weights.r_Ed'"),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "estimator_weights": "thesis"})").find("\"twin\" (the default), \"table_c2\""),
            std::string::npos);
  EXPECT_NE(error(R"({"duration": 1, "estimator_weights": 3})").find("field 'estimator_weights'"), std::string::npos);
  // "trajectory": a file relative to the scenario's folder, or the figure
  // eight, never both; offsets and repeat checked; the file's own errors
  // (line and field) come through under 'trajectory.file'.
  const std::string scen = std::string(TWIP_SOURCE_DIR) + "/scenarios/x.json";
  auto error_at = [&](const std::string& text) {
    try {
      ParseRunScenario(text, scen, kScene, TWIP_MJCF_DIR);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"t": 0}})").find("needs exactly one of"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"file": "none.csv"}})")
                .find("field 'trajectory.file' '" + std::string(TWIP_SOURCE_DIR) + "/scenarios/none.csv' does not exist"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"file": "../trajectory/reference/reference.csv",
                        "figure_eight": {}}})").find("needs exactly one of"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {"lobes": 3}}})")
                .find("field 'trajectory.figure_eight.lobes'"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {}, "offset": {"z": 1}}})")
                .find("field 'trajectory.offset.z'"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {}, "repeat": 2}})")
                .find("field 'trajectory.repeat' needs a trajectory file"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {}, "shift": {"x": 1.5}}})")
                .find("field 'trajectory.shift.t' is missing"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {}, "shift": {"t": 0.5, "z": 1}}})")
                .find("field 'trajectory.shift.z' is not known here (known: t, x, y)"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"figure_eight": {}, "shift": [1, 1.5, 1.5]}})")
                .find("field 'trajectory.shift' must be an object"),
            std::string::npos);
  EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"file": "../trajectory/reference/reference.csv",
                        "repeat": 1.5}})").find("field 'trajectory.repeat' must be an integer"),
            std::string::npos);
  {
    const std::string bad = ::testing::TempDir() + "/bad_traj.csv";
    std::ofstream(bad) << "# twip trajectory 1\n# dt_s: 0.005\n" << trajectory::kTrajectoryColumns
                       << "\n0,0,0,0,0,0,0,0,0,0,0,0,0\n1,0.005,0,0,0,0,0,0,0,0,0,x,0\n";
    const std::string e = error_at(R"({"duration": 1, "trajectory": {"file": ")" + bad + R"("}})");
    EXPECT_NE(e.find("field 'trajectory.file' " + bad + ":5: field u_R"), std::string::npos) << e;
    std::ofstream(bad) << "# twip trajectory 1\n# dt_s: 0.01\n" << trajectory::kTrajectoryColumns
                       << "\n0,0,0,0,0,0,0,0,0,0,0,0,0\n1,0.01,0,0,0,0,0,0,0,0,0,0,0\n";
    EXPECT_NE(error_at(R"({"duration": 1, "trajectory": {"file": ")" + bad + R"("}})").find("5 ms tick"),
              std::string::npos);
  }
  {  // The reference (86 s, repeatable 8 s to 56 s) repeated twice and placed by a rigid offset.
    const RunScenario two = ParseRunScenario(
        R"({"duration": 1, "trajectory": {"file": "../trajectory/reference/reference.csv", "repeat": 2,
            "offset": {"x": 1, "y": -2, "theta_deg": 90}}})", scen, kScene, TWIP_MJCF_DIR);
    const RunScenario one = ParseRunScenario(
        R"({"duration": 1, "trajectory": {"file": "../trajectory/reference/reference.csv"}})", scen,
        kScene, TWIP_MJCF_DIR);
    ASSERT_TRUE(two.has_trajectory && one.has_trajectory);
    const trajectory::Trajectory &a = *one.trajectory, &b = *two.trajectory;
    ASSERT_TRUE(a.repeat);
    const int len = a.repeat->k_end - a.repeat->k_begin;
    ASSERT_EQ(b.rows(), a.rows() + len);
    using C = model::CModel;
    for (int k : {0, 2000, a.repeat->k_end + 100, a.rows() - 1}) {
      const int kb = k >= a.repeat->k_end ? k + len : k;  // the same sample, after the copy
      EXPECT_NEAR(b.X(C::kXB, kb), 1 - a.X(C::kYB, k), 1e-12) << k;
      EXPECT_NEAR(b.X(C::kYB, kb), -2 + a.X(C::kXB, k), 1e-12) << k;
      EXPECT_NEAR(b.X(C::kTheta, kb), a.X(C::kTheta, k) + M_PI / 2, 1e-12) << k;
      EXPECT_EQ(b.X(C::kVD, kb), a.X(C::kVD, k));
      EXPECT_EQ(b.U.col(kb), a.U.col(k));
    }
    // Points every 20 ms, the last one the end state; the offset trajectory
    // does not start where the robot stands: refused, naming the offset.
    const auto pts = TrajectoryPoints(a);
    ASSERT_EQ(pts.size(), static_cast<size_t>((a.rows() - 1) / 4 + 1));
    EXPECT_EQ(pts[10].x, static_cast<float>(a.X(C::kXB, 40)));
    EXPECT_EQ(pts.back().u_R, static_cast<float>(a.U(0, a.rows() - 1)));
    try {
      RunClosedLoop(two, "");
      ADD_FAILURE() << "an offset trajectory away from the robot was run";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("field 'trajectory.offset'"), std::string::npos) << e.what();
    }
  }
  // The base fields are still checked by sim/scenario.
  EXPECT_NE(error(R"({"duration": 1, "trackr": {}})").find("field 'trackr'"), std::string::npos);
  const RunScenario ok = ParseRunScenario(
      R"({"duration": 2, "mode": "idle", "setpoints": [[1, 0.3, 0, 90]], "commands": [[0.5, "balance"]],
          "firmware": {"fall_tilt_deg": 30, "telemetry_every": 4, "estimator": "constant_delay",
                       "constant_delay_ms": 100, "clock": "first_packet",
                       "setpoint_guidance": "thesis"},
          "estimator_weights": {"r_Sz": 1e5}})",
      "runs/x.json", kScene, TWIP_MJCF_DIR);
  EXPECT_EQ(ok.boot, firmware::Boot::kIdle);
  ASSERT_EQ(ok.setpoints.size(), 1u);
  EXPECT_NEAR(ok.setpoints[0].theta, M_PI / 2, 1e-12);
  EXPECT_NEAR(ok.params.fall_tilt_limit, 30 * M_PI / 180, 1e-6);
  EXPECT_EQ(ok.params.telemetry_every, 4);
  EXPECT_EQ(ok.params.delay_mode, 2);
  EXPECT_EQ(ok.params.constant_delay_steps, 20);
  EXPECT_FALSE(ok.params.clock_estimation);
  EXPECT_FALSE(ok.clock_exact);
  EXPECT_FALSE(ok.params.setpoint_final_approach);
  ASSERT_NE(ok.params.cqlkf, nullptr);
  EXPECT_EQ(ok.params.cqlkf, ok.cqlkf.get());
}

// Records, at every tick and at the end, the whole MuJoCo state the run
// evolves (qpos, qvel, act, qacc, sensor registers and plugin states) bit
// for bit.
class StateRecorder : public RunObserver {
 public:
  void OnTick(int64_t, double, const Twin& twin, const firmware::Firmware&) override { Take(twin); }
  void OnEnd(const Twin& twin, const PcLink&) override { Take(twin); }
  std::vector<double> bits;

 private:
  void Take(const Twin& twin) {
    const mjModel* m = twin.model();
    const mjData* d = twin.data();
    auto add = [&](const mjtNum* v, int n) { bits.insert(bits.end(), v, v + n); };
    add(&d->time, 1);
    add(d->qpos, m->nq);
    add(d->qvel, m->nv);
    add(d->act, m->na);
    add(d->qacc, m->nv);
    add(d->ctrl, m->nu);
    add(d->sensordata, m->nsensordata);
    add(d->plugin_state, m->npluginstate);
  }
};

// The loop's physics step after a tick (Twin::StepAfterForward: only the
// acceleration stage redone after the tick's mj_forward) against a plain
// mj_step: bit-identical states at every tick and identical summaries, on
// both scenes, through a push that makes the robot fall and lie on the
// floor (new contacts) and a set point (driving).
TEST(FirmwareClosedLoop, StepAfterTickGivesTheBitsOfMjStep) {
  for (const char* scene : {"/scene.xml", "/scene_fast.xml"}) {
    SCOPED_TRACE(scene);
    RunScenario rs = LoadRunScenario(kScenario, std::string(TWIP_MJCF_DIR) + scene, TWIP_MJCF_DIR);
    rs.base.model = std::string(TWIP_MJCF_DIR) + scene;
    rs.base.duration = 3.0;
    rs.setpoints.push_back({0.2, 0.1, 0.0, 0.0});
    rs.pushes.push_back({1.5, 0.3, 3.0, 1.0});
    StateRecorder fast, plain;
    const RunSummary a = RunClosedLoop(rs, "", {&fast});
    rs.full_step_at_ticks = true;
    const RunSummary b = RunClosedLoop(rs, "", {&plain});
    EXPECT_TRUE(a.firmware_fall);  // the push did its job: contacts of the lying robot
    ASSERT_EQ(fast.bits.size(), plain.bits.size());
    ASSERT_GT(fast.bits.size(), 500u);
    EXPECT_EQ(0, std::memcmp(fast.bits.data(), plain.bits.data(), fast.bits.size() * sizeof(double)));
    EXPECT_EQ(a.ticks, b.ticks);
    EXPECT_EQ(a.max_abs_alpha, b.max_abs_alpha);
    EXPECT_EQ(a.t_fall, b.t_fall);
    EXPECT_EQ(a.est_alpha_rms, b.est_alpha_rms);
    EXPECT_EQ(a.est_d_rms, b.est_d_rms);
    EXPECT_EQ(a.counters.tracker_samples, b.counters.tracker_samples);
    EXPECT_EQ(a.counters.crc_errors, b.counters.crc_errors);
    EXPECT_EQ(a.telemetry_frames, b.telemetry_frames);
  }
}

}  // namespace
}  // namespace twip::sim
