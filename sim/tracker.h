// The optical tracking system (Vicon, thesis 2.4, 2.5): cameras triggered by
// their own clock every T_m (nominal 20 ms) give the pose of a marker object
// on the robot, stamped with the image index T_k, so that sample T_k is taken
// at true time t = T_m (T_k - T_o) (6.1). The tracking software then needs
// `latency` before the communication software can send the sample.
// Pure C++: the harness hands in the robot's pose at physics instants.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace twip::sim {

// The robot's pose at true time t: axle midpoint (x, y, z) [m] in the world,
// heading theta and tilt alpha [rad] (the generalized coordinates (3.46)).
struct Pose {
  double t = 0;
  double x = 0, y = 0, z = 0, theta = 0, alpha = 0;
};

struct TrackerConfig {
  double sample_time = 0.020006;     // [s] T_m: true seconds per image (7.6.1; nominal 20 ms)
  int64_t offset = 1000;             // [samples] T_o (7.6.1)
  double noise_xy = 0.5e-3;          // [m] std dev of x and y (a sub-millimetre system; assumed)
  double noise_theta = 0.5 * 3.141592653589793 / 180;  // [rad] std dev of theta (7.6.1)
  std::array<double, 3> marker{0, 0, 0};  // [m] marker origin in the body frame B
  double latency = 0.008;            // [s] image processing + communication software (assumed)
  uint64_t seed = 1;
};

struct TrackerSample {
  uint32_t index = 0;           // T_k
  double t = 0;                 // [s] true time of the image
  double x = 0, y = 0, theta = 0;        // measured, theta wrapped to (-pi, pi]
  double x_true = 0, y_true = 0, theta_true = 0;  // marker pose without noise (theta unwrapped)
};

class Tracker {
 public:
  explicit Tracker(TrackerConfig config) : config_(config) {}
  const TrackerConfig& config() const { return config_; }

  // True time of image n = T_k - T_o.
  double ImageTime(int64_t n) const { return config_.sample_time * static_cast<double>(n); }

  // Appends the images taken in [a.t, b.t] not yet taken, with the pose
  // linearly interpolated between a and b. Call with consecutive intervals.
  void Collect(const Pose& a, const Pose& b, std::vector<TrackerSample>* out);

  // The error-free measurement of pose p (marker position and heading).
  TrackerSample Measure(const Pose& p, int64_t n) const;
  // Image n of pose p as the tracker reports it: Measure plus the
  // configured noise, drawn per image from the seed (theta wrapped).
  TrackerSample Sample(const Pose& p, int64_t n) const;

 private:
  TrackerConfig config_;
  int64_t next_ = 0;  // n of the next image
};

// theta wrapped to (-pi, pi]
double WrapAngle(double theta);

}  // namespace twip::sim
