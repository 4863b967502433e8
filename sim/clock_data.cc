#include "sim/clock_data.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "estimator/generated/runtime_params.h"
#include "firmware/protocol.h"

namespace twip::sim {

namespace ert = estimator::rt;

HeadingMotion::HeadingMotion(const trajectory::Trajectory& t, double t0) : t0_(t0), dt_(t.dt) {
  constexpr int kTheta = 2, kVTheta = 6;  // rows of model/models.h's c-model order
  const int n = t.rows();
  if (n < 2) throw std::invalid_argument("HeadingMotion: the trajectory needs two rows");
  v_.resize(n);
  integral_.resize(n);
  for (int j = 0; j < n; ++j) v_[j] = t.X(kVTheta, j);
  integral_[0] = t.X(kTheta, 0);
  for (int j = 1; j < n; ++j) integral_[j] = integral_[j - 1] + 0.5 * dt_ * (v_[j - 1] + v_[j]);
}

double HeadingMotion::Rate(double t) const {
  const double x = (t - t0_) / dt_;
  if (x < 0 || x >= static_cast<double>(v_.size() - 1)) return 0.0;  // standing
  const size_t j = static_cast<size_t>(x);
  const double w = x - static_cast<double>(j);
  return v_[j] + w * (v_[j + 1] - v_[j]);
}

double HeadingMotion::Heading(double t) const {
  const double x = (t - t0_) / dt_;
  if (x <= 0) return integral_.front();
  if (x >= static_cast<double>(v_.size() - 1)) return integral_.back();
  const size_t j = static_cast<size_t>(x);
  const double w = x - static_cast<double>(j);
  return integral_[j] + dt_ * w * (v_[j] + 0.5 * w * (v_[j + 1] - v_[j]));
}

ClockDataSummary RunClockData(const RunScenario& base, ClockVariant variant, ClockLog* log) {
  if (!base.has_trajectory || !base.trajectory) {
    throw std::invalid_argument(base.base.file +
                                ": trajectory: the data sets of 7.6.1 are generated from a "
                                "trajectory; add a \"trajectory\" section (docs/scenarios.md)");
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const RunScenario rs = ClockVariantScenario(base, variant);
  const Scenario& sc = rs.base;
  const HeadingMotion motion(*rs.trajectory, rs.trajectory_source.t);
  const bool estimate = rs.params.clock_estimation;

  ert::ClockEstimator est(ert::ClockEstimatorConfig{}, estimator::gen::kSgSmooth,
                          estimator::gen::kSgDerivative);
  ert::ClockParams used;  // what the robot converts with (estimated, or from the first packet)
  PcLink link(sc.link);
  firmware::FrameParser parser;
  Tracker tracker(sc.tracker);  // images: times, indices, noise
  log->Start(rs);

  ClockDataSummary s;
  int64_t n_next = 0;  // next image
  std::vector<ByteArrival> bytes;
  for (int64_t k = 0;; ++k) {
    const double t = sc.clock.TickTime(k);
    if (t > sc.duration + 1e-9) break;
    // Images taken by now go into the link `latency` after they are taken.
    while (tracker.ImageTime(n_next) + sc.tracker.latency <= t) {
      Pose p;
      p.t = tracker.ImageTime(n_next);
      p.theta = motion.Heading(p.t);
      const TrackerSample im = tracker.Sample(p, n_next);  // the same noise as in the closed loop
      log->OnTrackerImage(im);
      firmware::TrackerSample tp;
      tp.index = im.index;
      tp.theta = static_cast<float>(im.theta);
      link.Send(im.t + sc.tracker.latency, FrameOf(tp, static_cast<uint8_t>(n_next & 0xff)));
      ++s.packets_sent;
      ++n_next;
    }
    bytes.clear();
    link.Receive(t, &bytes);
    const int32_t k32 = static_cast<int32_t>(k);
    for (const ByteArrival& b : bytes) {
      parser.Feed(&b.byte, 1, [&](const firmware::Packet& f) {
        firmware::TrackerSample tp;
        if (!tp.Decode(f)) return;
        est.AddTrackerSample(k32, tp.index, tp.theta);
        if (!estimate && !used.valid) {
          used = ert::ClockFromFirstPacket(ert::ClockModel{}, tp.index, k32, est.config().first_packet_delay);
        }
        ++s.packets_received;
      });
    }
    if (estimate) used = est.Step(k32, static_cast<float>(motion.Rate(t)));
    log->Record(k, used, est);
    s.ticks = k + 1;
  }
  s.crc_errors = parser.crc_errors();
  s.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

}  // namespace twip::sim
