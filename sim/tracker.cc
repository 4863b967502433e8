#include "sim/tracker.h"

#include <cmath>

#include "plugins/seeded_random.h"

namespace twip::sim {

double WrapAngle(double theta) {
  double w = std::remainder(theta, 2.0 * M_PI);  // [-pi, pi]
  if (w <= -M_PI) w += 2.0 * M_PI;
  return w;
}

TrackerSample Tracker::Measure(const Pose& p, int64_t n) const {
  // Marker in the world: axle + Rz(theta) Ry(alpha) marker.
  const auto& m = config_.marker;
  const double ca = std::cos(p.alpha), sa = std::sin(p.alpha);
  const double ct = std::cos(p.theta), st = std::sin(p.theta);
  const double bx = ca * m[0] + sa * m[2], by = m[1];  // Ry(alpha) m, x and y
  TrackerSample s;
  s.index = static_cast<uint32_t>(n + config_.offset);
  s.t = ImageTime(n);
  s.x_true = p.x + ct * bx - st * by;
  s.y_true = p.y + st * bx + ct * by;
  s.theta_true = p.theta;
  return s;
}

TrackerSample Tracker::Sample(const Pose& p, int64_t n) const {
  static const uint64_t kStream = random::StreamId("tracker");
  TrackerSample s = Measure(p, n);
  const uint64_t k = static_cast<uint64_t>(n);
  s.x = s.x_true + config_.noise_xy * random::NormalAt(config_.seed, kStream, 3 * k);
  s.y = s.y_true + config_.noise_xy * random::NormalAt(config_.seed, kStream, 3 * k + 1);
  s.theta = WrapAngle(s.theta_true + config_.noise_theta * random::NormalAt(config_.seed, kStream, 3 * k + 2));
  return s;
}

void Tracker::Collect(const Pose& a, const Pose& b, std::vector<TrackerSample>* out) {
  for (;;) {
    const double t = ImageTime(next_);
    if (t > b.t + 1e-12) return;
    const double span = b.t - a.t;
    const double w = span > 0 ? std::fmax(0.0, std::fmin(1.0, (t - a.t) / span)) : 1.0;
    Pose p;
    p.t = t;
    p.x = a.x + w * (b.x - a.x);
    p.y = a.y + w * (b.y - a.y);
    p.z = a.z + w * (b.z - a.z);
    p.theta = a.theta + w * (b.theta - a.theta);
    p.alpha = a.alpha + w * (b.alpha - a.alpha);
    out->push_back(Sample(p, next_));
    ++next_;
  }
}

}  // namespace twip::sim
