// Clock parameter estimation in the thesis's own setting of 7.6.1 (sim/clock_data.h):
// data sets generated from the reference trajectory (repeated to 4700 s),
// T_m = 20.006 ms, T_o = 1000, nominal robot clock, the scenario's link.
#include "sim/clock_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "sim/run.h"

namespace twip::sim {
namespace {

const std::string kScenario = std::string(TWIP_SOURCE_DIR) + "/scenarios/clock_761.json";
const std::string kScene = std::string(TWIP_MJCF_DIR) + "/scene.xml";

// The heading is the exact integral of the rate: its central difference is
// the rate at the midpoint to the interpolation's second order (exact for a
// rate linear between rows), inside a row interval and across rows; before
// and after the trajectory the robot stands.
TEST(HeadingMotion, HeadingIsTheIntegralOfTheRate) {
  trajectory::Trajectory t;
  t.dt = 0.005;
  t.X = Eigen::MatrixXd::Zero(9, 4);
  t.X(2, 0) = 0.3;  // theta at row 0
  const double v[4] = {0.0, 1.0, -2.0, 0.5};
  for (int j = 0; j < 4; ++j) t.X(6, j) = v[j];
  const HeadingMotion m(t, 3.0);
  EXPECT_EQ(m.Rate(2.9), 0.0);
  EXPECT_EQ(m.Heading(2.9), 0.3);
  EXPECT_NEAR(m.Rate(3.0025), 0.5, 1e-12);  // half-way between rows 0 and 1
  // Trapezoids of the rows: 0.3 + 0.005 (0.5 - 0.5 - 0.75) at the end.
  EXPECT_NEAR(m.Heading(3.015), 0.3 + 0.005 * (0.5 + (-0.5) + (-0.75)), 1e-15);
  EXPECT_NEAR(m.Heading(3.1), m.Heading(3.015), 1e-15);
  EXPECT_EQ(m.Rate(3.1), 0.0);
  for (double s : {3.001, 3.0049, 3.006, 3.0111}) {
    const double h = 1e-6;
    EXPECT_NEAR((m.Heading(s + h) - m.Heading(s - h)) / (2 * h), m.Rate(s), 1e-8) << s;
  }
  // Integral over part of a row interval by hand: v from 1 at 3.005 falling 600 rad/s^2.
  const double tau = 0.002;
  EXPECT_NEAR(m.Heading(3.005 + tau) - m.Heading(3.005), 1.0 * tau - 0.5 * 600 * tau * tau, 1e-15);
}

// 7.6.1: "without noise ... accurate clock parameter estimation with
// negligible small numerical errors after the second run of the
// optimization"; with 0.5 deg on the tracker heading "the maximum error in
// time stays below 10 ms after the first optimization run". The full
// 4700 s of the thesis (about half a second per run).
TEST(ClockData, ThesisSetting761OverTheFullRun) {
  const RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  ASSERT_GE(rs.base.duration, 4700.0);
  ClockLog free_log, noisy_log, first_log;
  const ClockDataSummary fs = RunClockData(rs, ClockVariant::kNoiseFree, &free_log);
  RunClockData(rs, ClockVariant::kNoisy, &noisy_log);
  RunClockData(rs, ClockVariant::kFirstPacket, &first_log);
  EXPECT_EQ(fs.ticks, 940001);
  EXPECT_GT(fs.packets_received, fs.packets_sent * 95 / 100);  // 1 % drops, bit errors
  EXPECT_LT(fs.packets_received, fs.packets_sent);
  ASSERT_GE(free_log.optimizations().size(), 2u);
  ASSERT_GE(noisy_log.optimizations().size(), 2u);
  EXPECT_TRUE(first_log.optimizations().empty());

  const TrueClockParameters& truth = free_log.truth();
  const ClockLog::Optimization& o2 = free_log.optimizations()[1];
  const double t1 = noisy_log.optimizations().front().t;
  std::printf("7.6.1 data sets: no noise, 2nd optimization at %.1f s: T_m - true %.2f ns, T_o - "
              "true %.5f, max time error after it %.3f ms; noisy: max after the 1st (%.1f s) %.3f ms; "
              "first packet over the same interval %.1f ms\n",
              o2.t, 1e9 * (o2.T_m - truth.T_m), o2.T_o - truth.T_o, 1e3 * free_log.MaxErrorFrom(o2.t),
              t1, 1e3 * noisy_log.MaxErrorFrom(t1), 1e3 * first_log.MaxErrorFrom(t1));
  // No noise: from the second optimization on T_m is exact to the
  // Nelder-Mead stop (7.5.3: simplex area below 1e-7 in ms x samples, which
  // with T_o edges of ~0.01 samples leaves dT_m edges of ~1e-5 ms: 10 ns,
  // 0.5 ppm), and every image afterwards lands within a tenth of a robot
  // step for the rest of the hour.
  constexpr double kStopTm = 20e-9;  // [s] twice the stop's resolution
  for (const ClockLog::Optimization& o : free_log.optimizations()) {
    if (o.n < 2) continue;
    EXPECT_LT(std::abs(o.T_m - truth.T_m), kStopTm) << o.n;
    // The data's minimum is at the truth: no optimization finds a point
    // clearly cheaper than the true parameters (in the closed loop on the
    // twin it does, by 8 %: docs/estimator.md); it stops within its area
    // criterion of it, up to a few % above.
    EXPECT_GT(o.cost, 0.99f * o.cost_at_truth) << o.n;
  }
  EXPECT_LT(free_log.MaxErrorFrom(o2.t), 0.1 * rs.base.clock.nominal_period);
  // Noisy: below 10 ms after the first optimization (7.6.1).
  constexpr double kThesisTimeError = 0.010;  // [s]
  EXPECT_LT(noisy_log.MaxErrorFrom(t1), kThesisTimeError);
  // Against the first packet's parameters (300 ppm of T_m: 1.4 s at 4700 s).
  EXPECT_GT(first_log.MaxErrorFrom(t1), 1.0);
  EXPECT_LT(noisy_log.MaxErrorFrom(t1), 0.01 * first_log.MaxErrorFrom(t1));
}

// Same scenario and seed, same numbers (the link and the tracker noise are
// seeded per scenario).
TEST(ClockData, Deterministic) {
  RunScenario rs = LoadRunScenario(kScenario, kScene, TWIP_MJCF_DIR);
  rs.base.duration = 500;
  ClockLog a, b;
  RunClockData(rs, ClockVariant::kNoisy, &a);
  RunClockData(rs, ClockVariant::kNoisy, &b);
  ASSERT_EQ(a.optimizations().size(), b.optimizations().size());
  ASSERT_FALSE(a.optimizations().empty());
  EXPECT_EQ(a.optimizations().back().T_m, b.optimizations().back().T_m);
  EXPECT_EQ(a.last_error(), b.last_error());
}

TEST(ClockData, ScenarioWithoutTrajectoryIsNamed) {
  const RunScenario rs =
      LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/spin_clock.json", kScene, TWIP_MJCF_DIR);
  ASSERT_FALSE(rs.has_trajectory);
  ClockLog log;
  try {
    RunClockData(rs, ClockVariant::kNoisy, &log);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("spin_clock.json: trajectory"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace twip::sim
