// Tracker, PC link, robot clock and the delay statistics
// (thesis 2.4, 2.5, 6.1.3, 6.2.1, 7.6).
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "sim/delay_stats.h"
#include "sim/link_study.h"
#include "sim/pc_link.h"
#include "sim/robot_clock.h"
#include "sim/tracker.h"

namespace twip::sim {
namespace {

// Thesis 7.6.2: average delay 64 ms, maximum 161 ms over 4700 s; 6.1.3: clumps
// of three to five, the first the latest. The twin's model is tuned to these
// (docs/validation.md); bounds: the mean within 3 ms, the maximum "about 160 ms"
// within 140..185 ms (the maximum of one 4700 s run varies with the seed:
// 158..178 ms over seeds 1..3).
constexpr double kThesisMeanDelay = 0.064, kMeanTolerance = 0.003;
constexpr double kMaxDelayLow = 0.140, kMaxDelayHigh = 0.185;

TEST(LinkModel, DelayStatisticsMatchTheThesis) {
  LinkStudySpec spec;  // defaults: 4700 s, T_m 20.006 ms, the fitted link
  const LinkStudy r = RunLinkStudy(spec);
  const DelaySummary s = Summarize(r.delay_tick);
  std::map<int, int> sizes;
  for (int c : r.clump_sizes) ++sizes[c];
  int three_to_five = sizes[3] + sizes[4] + sizes[5];
  std::printf("delays at the robot tick: n %zu, mean %.2f ms, sd %.2f ms, max %.2f ms, p99 %.2f ms\n",
              s.n, s.mean * 1e3, s.sd * 1e3, s.max * 1e3, s.p99 * 1e3);
  std::printf("clumps: %zu, sizes 3-5: %.1f %%, first of a clump the latest: %.2f %%\n",
              r.clump_sizes.size(), 100.0 * three_to_five / r.clump_sizes.size(),
              100 * r.first_is_latest);
  EXPECT_NEAR(s.mean, kThesisMeanDelay, kMeanTolerance);
  EXPECT_GT(s.max, kMaxDelayLow);
  EXPECT_LT(s.max, kMaxDelayHigh);
  EXPECT_GT(static_cast<double>(three_to_five) / r.clump_sizes.size(), 0.9);
  EXPECT_GT(r.first_is_latest, 0.99);
  EXPECT_EQ(r.parsed, r.sent);  // no loss configured: every frame arrives intact
  EXPECT_EQ(r.crc_errors, 0u);
}

TEST(LinkModel, LjungBoxRejectsIndependenceOnlyForTheBufferedModel) {
  // 6.1.3: the measured delays are strongly autocorrelated; a plain i.i.d.
  // Gamma sampler with the same distribution is not.
  LinkStudySpec spec;
  spec.duration = 200;  // 10000 images
  const LinkStudy r = RunLinkStudy(spec);
  const LjungBox lb = LjungBoxTest(r.delay_tick, 20);
  const GammaFit g = FitGamma(r.delay_tick);
  std::printf("buffered model: Q(20) = %.0f, p = %.3g; lag-1 autocorrelation %.3f\n", lb.q, lb.p,
              Autocorrelation(r.delay_tick, 1));
  EXPECT_LT(lb.p, 1e-10);
  // i.i.d. Gamma with the fitted parameters: at the 5 % level, 20 seeds reject
  // about once; more than 4 rejections has probability 0.3 % (binomial).
  int rejections = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const auto x = IidGammaDelays(r.delay_tick.size(), g.shape, g.scale, seed);
    if (LjungBoxTest(x, 20).p < 0.05) ++rejections;
  }
  std::printf("i.i.d. Gamma(%.2f, %.4f s): %d of 20 seeds rejected at 5 %%\n", g.shape, g.scale,
              rejections);
  EXPECT_LE(rejections, 4);
}

TEST(DelayStats, IncompleteGammaFitsAndChiSquare) {
  for (double x : {0.1, 1.0, 3.0, 10.0}) {
    EXPECT_NEAR(GammaQ(1.0, x), std::exp(-x), 1e-14);                      // exponential
    EXPECT_NEAR(GammaQ(0.5, x), std::erfc(std::sqrt(x)), 1e-13);           // chi2 with 1 dof
    EXPECT_NEAR(GammaP(3.0, x), 1 - std::exp(-x) * (1 + x + x * x / 2), 1e-13);
  }
  // Maximum likelihood recovers the parameters of a known sample: 100000
  // draws, shape standard error about 0.4 %.
  const auto x = IidGammaDelays(100000, 7.0, 0.0093, 5);
  const GammaFit g = FitGamma(x);
  EXPECT_NEAR(g.shape / 7.0, 1, 0.02);
  EXPECT_NEAR(g.shape * g.scale / 0.065, 1, 0.01);
  std::vector<double> ln(50000);
  random::Generator r(3, 4);
  for (double& e : ln) e = std::exp(-2.7 + 0.35 * r.Normal());
  const LogNormalFit l = FitLogNormal(ln);
  EXPECT_NEAR(l.mu, -2.7, 0.01);
  EXPECT_NEAR(l.sigma, 0.35, 0.01);
  EXPECT_NEAR(l.Cdf(std::exp(-2.7)), 0.5, 0.02);
}

std::vector<ByteArrival> RunLink(const LinkConfig& cfg, int packets) {
  PcLink link(cfg);
  for (int n = 0; n < packets; ++n) {
    link.Send(0.02 * n, FrameOf(firmware::TrackerSample{static_cast<uint32_t>(n), 0, 0, 0}, static_cast<uint8_t>(n)));
  }
  link.Flush();
  std::vector<ByteArrival> out;
  link.Receive(std::numeric_limits<double>::infinity(), &out);
  return out;
}

TEST(LinkModel, SameSeedSameBytesDifferentSeedDifferentTiming) {
  LinkConfig cfg;
  cfg.byte_error_probability = 1e-3;
  cfg.drop_probability = 0.05;
  const auto a = RunLink(cfg, 2000), b = RunLink(cfg, 2000);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].byte, b[i].byte);
    ASSERT_EQ(a[i].t, b[i].t);
  }
  cfg.seed = 2;
  const auto c = RunLink(cfg, 2000);
  bool differ = c.size() != a.size();
  for (size_t i = 0; !differ && i < a.size(); ++i) differ = a[i].t != c[i].t || a[i].byte != c[i].byte;
  EXPECT_TRUE(differ);
}

TEST(LinkModel, DropoutsOutagesAndBitErrors) {
  LinkStudySpec spec;
  spec.duration = 600;
  spec.link.drop_probability = 0.1;
  LinkStudy r = RunLinkStudy(spec);
  const double lost = static_cast<double>(r.lost) / r.sent;
  std::printf("drop probability 0.1: lost %.4f of %zu\n", lost, r.sent);
  EXPECT_NEAR(lost, 0.1, 0.01);  // 30000 packets: standard error 0.0017
  // Outages hold the bursts back: the longest delay grows by about the longest
  // outage, and the bounded buffer loses what does not fit.
  spec.link.drop_probability = 0;
  spec.link.outage_rate = 0.05;
  spec.link.outage_mean = 1.0;
  spec.link.buffer_packets = 30;
  r = RunLinkStudy(spec);
  const DelaySummary s = Summarize(r.delay);
  std::printf("outages 0.05/s, 1 s mean, buffer 30: max delay %.3f s, lost %zu of %zu\n", s.max,
              r.lost, r.sent);
  double longest = 0;
  for (const auto& [start, end] : r.outages) longest = std::max(longest, end - start);
  EXPECT_GT(s.max, 0.5);
  // A packet waits at most through one outage plus a hold, the radio and a
  // full buffer's bytes (30 x 23 bytes at 115200 baud, 60 ms).
  EXPECT_LT(s.max, longest + 0.25);
  EXPECT_GT(r.lost, 0u);
  // Bit errors: every corrupted frame is rejected by the checksum, none accepted.
  spec.link.outage_rate = 0;
  spec.link.byte_error_probability = 1e-3;
  r = RunLinkStudy(spec);
  std::printf("bit errors 1e-3 per byte: %zu of %zu frames rejected\n", r.sent - r.parsed, r.sent);
  EXPECT_GT(r.crc_errors, 0u);
  // A frame of 23 bytes survives with probability 0.999^23 = 97.7 %.
  EXPECT_NEAR(static_cast<double>(r.parsed) / r.sent, std::pow(0.999, 23), 0.005);
}

TEST(Tracker, ImagesOnItsOwnClockWithIndexMarkerAndNoise) {
  TrackerConfig cfg;
  cfg.marker = {0.01, 0.0, 0.2};
  Tracker tracker(cfg);
  std::vector<TrackerSample> out;
  // A robot tilted by 0.3 rad, heading 1 rad, standing still, for 100 s in 1 ms steps.
  Pose a{0, 0.5, -0.2, 0, 1.0, 0.3};
  for (int k = 1; k <= 100000; ++k) {
    Pose b = a;
    b.t = k * 1e-3;
    tracker.Collect(a, b, &out);
    a = b;
  }
  ASSERT_EQ(out.size(), static_cast<size_t>(std::floor(100.0 / 0.020006)) + 1);
  for (size_t n = 0; n < out.size(); ++n) {
    ASSERT_EQ(out[n].index, 1000 + n);                                   // T_k = T_o + n
    ASSERT_NEAR(out[n].t, 0.020006 * (out[n].index - 1000.0), 1e-12);    // (6.1)
  }
  // Marker: axle + Rz(theta) Ry(alpha) m.
  const double bx = std::cos(0.3) * 0.01 + std::sin(0.3) * 0.2;
  EXPECT_NEAR(out[0].x_true, 0.5 + std::cos(1.0) * bx, 1e-12);
  EXPECT_NEAR(out[0].y_true, -0.2 + std::sin(1.0) * bx, 1e-12);
  double sx = 0, sth = 0;
  for (const auto& s : out) {
    sx += (s.x - s.x_true) * (s.x - s.x_true);
    sth += std::pow(WrapAngle(s.theta - s.theta_true), 2);
  }
  // 4998 samples: the standard deviations within 4 % (standard error 1 %).
  EXPECT_NEAR(std::sqrt(sx / out.size()) / cfg.noise_xy, 1, 0.04);
  EXPECT_NEAR(std::sqrt(sth / out.size()) / cfg.noise_theta, 1, 0.04);
  EXPECT_NEAR(WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);
}

TEST(RobotClock, CrystalErrorDriftsAgainstTrueTime) {
  // 2.3.2: +-30 ppm is up to 108 ms per hour.
  RobotClock clock;
  clock.ppm = 30;
  const int64_t ticks_per_hour = 720000;  // the firmware's belief: 3600 s / 5 ms
  const double drift = ticks_per_hour * clock.nominal_period - clock.TickTime(ticks_per_hour);
  EXPECT_NEAR(drift, 0.108, 1e-4);
  EXPECT_EQ(clock.LastTickAt(clock.TickTime(1234)), 1234);
  EXPECT_EQ(clock.LastTickAt(clock.TickTime(1234) - 1e-7), 1233);
  EXPECT_EQ(clock.LastTickAt(-1.0), -1);
}

}  // namespace
}  // namespace twip::sim
