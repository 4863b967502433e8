// Clock parameter estimation (Chapter 7) on synthetic data of the setting of
// 7.6.1: T_o = 1000 samples, T_m = 20.006 ms, nominal robot clock, a
// turning robot, delayed packets in order.
#include "estimator/runtime/clock_estimator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include "estimator/generated/runtime_params.h"
#include "trajectory/trajectory_file.h"

namespace twip::estimator::rt {
namespace {

constexpr double kTrueTm = 0.020006;  // [s] (7.6.1)
constexpr double kTrueTo = 1000.0;    // [samples] (7.6.1)
constexpr double kPi = 3.14159265358979323846;

// Heading rate [rad/s] and heading [rad] of a robot that keeps turning.
double Rate(double t) {
  return 2.5 * std::sin(2 * kPi * t / 1.7) + 1.0 * std::sin(2 * kPi * t / 0.63 + 0.5);
}
double Heading(double t) {
  return -2.5 * 1.7 / (2 * kPi) * std::cos(2 * kPi * t / 1.7) -
         1.0 * 0.63 / (2 * kPi) * std::cos(2 * kPi * t / 0.63 + 0.5);
}

double TimeError(const ClockParams& p, uint32_t T_k) {
  const double t_est =
      ClockEstimator::SampleTime(ClockModel{}, p) * (T_k - ClockEstimator::Offset(p));
  return t_est - kTrueTm * (T_k - kTrueTo);
}

struct Sim {
  explicit Sim(const ClockEstimatorConfig& c = ClockEstimatorConfig{}) : est(c, gen::kSgSmooth, gen::kSgDerivative) {}
  double theta_noise = 0.0;  // [rad] std dev of the tracker heading
  double rate_scale = 1.0;
  // The robot's heading rate [rad/s] and heading [rad] at time t [s].
  std::function<double(double)> rate = Rate, heading = Heading;
  uint32_t drop_every = 0;   // lose every n-th packet (0: none)
  uint32_t seed = 1;
  ClockEstimator est;
  std::mt19937 rng{seed};
  uint32_t next_T_k = 1000;  // first image at t = 0
  int32_t k = 0;
  std::vector<std::pair<int32_t, std::pair<uint32_t, float>>> in_flight;  // arrival step, sample

  // Runs to robot step `until`; packets delayed 40 to 100 ms, in order.
  void RunTo(int32_t until) {
    std::uniform_real_distribution<double> delay(0.040, 0.100);
    std::normal_distribution<double> noise(0.0, 1.0);
    int32_t last_arrival = 0;
    for (; k <= until; ++k) {
      const double t = 0.005 * k;
      while (kTrueTm * (next_T_k - kTrueTo) <= t + 0.2) {  // schedule the images ahead
        const double t_img = kTrueTm * (next_T_k - kTrueTo);
        int32_t arrival = static_cast<int32_t>(std::ceil((t_img + delay(rng)) / 0.005));
        if (!in_flight.empty()) arrival = std::max(arrival, in_flight.back().first);
        arrival = std::max(arrival, last_arrival);
        const double th = heading(t_img) * rate_scale + theta_noise * noise(rng);
        if (drop_every > 0 && next_T_k % drop_every == 0) {  // lost on the link
          ++next_T_k;
          continue;
        }
        in_flight.push_back({arrival, {next_T_k, static_cast<float>(std::remainder(th, 2 * kPi))}});
        ++next_T_k;
      }
      size_t used = 0;
      for (; used < in_flight.size() && in_flight[used].first <= k; ++used) {
        est.AddTrackerSample(k, in_flight[used].second.first, in_flight[used].second.second);
        last_arrival = in_flight[used].first;
      }
      in_flight.erase(in_flight.begin(), in_flight.begin() + static_cast<long>(used));
      est.Step(k, static_cast<float>(rate(t) * rate_scale));
    }
  }
};

TEST(ClockEstimator, StorageFitsTheBudget) {
  EXPECT_LE(sizeof(ClockStorage) * kStructures, static_cast<size_t>(kStorageBudgetBytes));
  std::printf("clock storage: %zu bytes per structure, %zu in all\n", sizeof(ClockStorage),
              sizeof(ClockStorage) * kStructures);
  // Every set is int32/float: 8 bytes per gyro set, 12 per tracker set.
  EXPECT_EQ(sizeof(GyroSet), 8u);
  EXPECT_EQ(sizeof(TrackerSet), 12u);
}

TEST(ClockEstimator, StraightDrivingStoresNothing) {
  Sim s;
  s.rate_scale = 0.1;  // variance 0.04 (rad/s)^2, below sigma^2_min = 1
  s.RunTo(4000);       // 20 s
  EXPECT_GT(s.est.status().rejected, 10u);
  EXPECT_EQ(s.est.status().kept, 0u);
  EXPECT_EQ(s.est.status().optimizations, 0u);
  // The first packet still gives clock parameters (nominal T_m).
  ASSERT_TRUE(s.est.params().valid);
  EXPECT_EQ(s.est.params().dT_m, 0.0f);
}

TEST(ClockEstimator, CostIsSmallestAtTheTrueParameters) {
  Sim s;
  // Fill all 8 structures (8 x (1 s + 12 s break)) and stop before the
  // first optimization has finished.
  while (!s.est.status().optimizing) s.RunTo(s.k + 100);
  const ClockParams truth = MakeClockParams(static_cast<float>(kTrueTm - 0.02), 1000, 0.0f);
  const float j0 = s.est.TotalCost(truth);
  for (double dT_o : {-0.5, 0.5}) {
    EXPECT_GT(s.est.TotalCost(MakeClockParams(truth.dT_m, 1000, static_cast<float>(dT_o))),
              j0 + 0.1f);
  }
  for (double dT_m : {-2e-7, 2e-7}) {
    EXPECT_GT(s.est.TotalCost(MakeClockParams(truth.dT_m + static_cast<float>(dT_m), 1000, 0.0f)),
              j0);
  }
  // Parameters that make delays negative pay the penalty of (7.9).
  EXPECT_GT(s.est.TotalCost(MakeClockParams(truth.dT_m, 1000, -10.0f)), j0 + 0.05f * 0.05f * 50);
}

TEST(ClockEstimator, NoiseFreeParametersAfterTheSecondOptimization) {
  Sim s;
  while (s.est.status().optimizations < 2) s.RunTo(s.k + 200);
  const ClockEstimatorStatus& st = s.est.status();
  EXPECT_LE(st.last_iterations, 40);
  // Time error over the stored horizon and 4700 s ahead (7.6.1: "exact"
  // without noise; here bounded by the float cost and the 2 ms of filter and
  // interpolation error of the heading-rate signals: one robot step).
  const ClockParams& p = s.est.params();
  std::printf(
      "after %u optimizations at %.1f s: T_m = %.9f ms, T_o = %.4f, iterations %d, "
      "cost %g, time error now %.3f ms\n",
      st.optimizations, 0.005 * s.k, 1e3 * ClockEstimator::SampleTime(ClockModel{}, p),
      ClockEstimator::Offset(p), st.last_iterations, st.last_cost, 1e3 * TimeError(p, s.next_T_k));
  constexpr double kNoiseFreeTimeTol = 0.005;  // [s] one robot step
  EXPECT_LT(std::fabs(TimeError(p, s.next_T_k)), kNoiseFreeTimeTol);
  EXPECT_LT(std::fabs(TimeError(p, 1000 + static_cast<uint32_t>(4700 / kTrueTm))),
            2 * kNoiseFreeTimeTol);
  // Versus the first-packet parameters, which drift with the 300 ppm skew.
  const ClockParams first = ClockFromFirstPacket(ClockModel{}, 1000, 12, 0.064f);
  EXPECT_GT(std::fabs(TimeError(first, s.next_T_k)), 10 * std::fabs(TimeError(p, s.next_T_k)));
}

TEST(ClockEstimator, NoisyTrackerTimeErrorBelowTenMilliseconds) {
  Sim s;
  s.theta_noise = 0.5 * kPi / 180;  // 0.5 deg (7.6.1)
  while (s.est.status().optimizations < 1) s.RunTo(s.k + 200);
  // 7.6.1: the time error stays below 10 ms after the first optimization.
  constexpr double kThesisTimeError = 0.010;  // [s]
  double worst = 0;
  const int32_t end = s.k + 60000;  // 300 s more, with further optimizations
  while (s.k < end) {
    s.RunTo(s.k + 200);
    worst = std::max(worst, std::fabs(TimeError(s.est.params(), s.next_T_k)));
  }
  const ClockParams first = ClockFromFirstPacket(ClockModel{}, 1000, 12, 0.064f);
  std::printf(
      "noisy (0.5 deg): %u optimizations by %.0f s, worst time error after the first "
      "%.3f ms; with the first-packet parameters %.1f ms at the end\n",
      s.est.status().optimizations, 0.005 * s.k, 1e3 * worst,
      1e3 * std::fabs(TimeError(first, s.next_T_k)));
  EXPECT_LT(worst, kThesisTimeError);
  EXPECT_GE(s.est.status().optimizations, 2u);
}

// A lost packet (a gap of one tracker index) is bridged by interpolating the
// heading instead of restarting the 15-sample filter, which would lose 15
// samples (300 ms) of tracker sets per gap; the estimate stays as good as
// without losses.
TEST(ClockEstimator, LostPacketsAreBridgedNotRestarted) {
  auto run = [](int fill_max, uint32_t drop_every, int* tracker_sets) {
    ClockEstimatorConfig c;
    c.tracker_fill_max = fill_max;
    Sim s(c);
    s.drop_every = drop_every;
    while (!s.est.status().optimizing) s.RunTo(s.k + 20);
    *tracker_sets = 0;
    for (int i = 0; i < kStructures; ++i) *tracker_sets += s.est.storage(i).n_t;
    while (s.est.status().optimizations < 2) s.RunTo(s.k + 200);
    return std::make_pair(s.est.status(), TimeError(s.est.params(), s.next_T_k));
  };
  int sets_lossless = 0, sets_filled = 0, sets_restarted = 0;
  const auto lossless = run(3, 0, &sets_lossless);
  const auto filled = run(3, 23, &sets_filled);      // about 2 gaps per second
  const auto restarted = run(0, 23, &sets_restarted);
  EXPECT_EQ(lossless.first.tracker_filled + lossless.first.tracker_restarts, 0u);
  EXPECT_GT(filled.first.tracker_filled, 100u);
  EXPECT_EQ(filled.first.tracker_restarts, 0u);
  EXPECT_GT(restarted.first.tracker_restarts, 100u);
  std::printf("tracker sets in the 8 structures: lossless %d, 1 in 23 lost and bridged %d, "
              "restarted %d; time error after the second optimization %.3f / %.3f / %.3f ms\n",
              sets_lossless, sets_filled, sets_restarted, 1e3 * lossless.second,
              1e3 * filled.second, 1e3 * restarted.second);
  // Bridged: the structures hold (all but the lost) tracker sets; restarted: a third fewer.
  EXPECT_GE(sets_filled, sets_lossless - 8);
  EXPECT_LT(sets_restarted, sets_lossless * 3 / 4);
  constexpr double kNoiseFreeTimeTol = 0.005;  // [s] one robot step, as above
  EXPECT_LT(std::fabs(filled.second), kNoiseFreeTimeTol);
}

// The reference trajectory's own heading and heading rate (its repeatable
// section repeated, as scenarios/clock_761.json drives it), exact: the
// filters and the optimization on the turns the twin is asked to drive.
// Without noise the first optimization's parameters put the images within a
// tenth of a robot step, so (6.3) rounds them to their true step: not to
// float precision, because the rows' own theta lags the integral of their
// v_theta by 0.22 ms (RK1 substeps), which reads as an offset; with the
// heading integrated from the rate (sim/clock_data.h) the estimate is exact
// to the optimizer's stop (tests/firmware/clock_data_test.cc).
TEST(ClockEstimator, ReferenceTrajectorySignalsWithoutNoise) {
  const trajectory::Trajectory ref =
      trajectory::ReadTrajectoryCsv(std::string(TWIP_SOURCE_DIR) + "/trajectory/reference/reference.csv");
  ASSERT_TRUE(ref.repeat.has_value());
  const trajectory::Trajectory t =
      trajectory::RepeatSlice(ref, ref.repeat->k_begin, ref.repeat->k_end, 10, true, 1e-6);
  // Rows of (5.8)/(6.8): x_B, y_B, theta, alpha, v_alpha, v_d, v_theta, ...
  constexpr int kTheta = 2, kVTheta = 6;
  const int k_check = t.rows() / 2;
  ASSERT_NEAR((t.X(kTheta, k_check + 1) - t.X(kTheta, k_check - 1)) / (2 * t.dt), t.X(kVTheta, k_check),
              0.02);
  auto at = [&t](int row, double time) {
    const double x = std::clamp(time / t.dt, 0.0, t.rows() - 1.001);
    const int i = static_cast<int>(x);
    return t.X(row, i) + (x - i) * (t.X(row, i + 1) - t.X(row, i));
  };
  Sim s;
  s.rate = [&](double time) { return at(kVTheta, time); };
  s.heading = [&](double time) { return at(kTheta, time); };
  const int32_t end = static_cast<int32_t>(t.rows()) - 100;
  while (s.est.status().optimizations < 1 && s.k < end) s.RunTo(s.k + 200);
  ASSERT_GE(s.est.status().optimizations, 1u);
  const ClockParams& p = s.est.params();
  const double dT_m = ClockEstimator::SampleTime(ClockModel{}, p) - kTrueTm;
  std::printf("reference trajectory, exact signals: first optimization at %.1f s: T_m - true %.2f ns, "
              "T_o - true %.4f, cost %.4f, time error now %.3f ms\n",
              0.005 * s.k, 1e9 * dT_m, ClockEstimator::Offset(p) - kTrueTo, s.est.status().last_cost,
              1e3 * TimeError(p, s.next_T_k));
  constexpr double kTenthStep = 0.1 * 0.005;  // [s]
  EXPECT_LT(std::fabs(TimeError(p, s.next_T_k)), kTenthStep);
}

}  // namespace
}  // namespace twip::estimator::rt
