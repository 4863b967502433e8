// An example of bringing one's own controller (firmware/controller.h): an
// LQR of the forward and heading motion on the robot's own sensors, without
// the tracker and the PC link. The tilt comes from a complementary filter of
// the gyro and the accelerometer, the distance from the encoders (3.29), the
// heading from the gyro; the gain is an LQR of the analytic n-model (no
// motor inductance, 3.2.4) of the nominal robot, discretized at the tick.
// It balances where it starts and holds there; it ignores set points and
// sends no telemetry. Scenario: "controller": "encoder_lqr".
#pragma once

#include <Eigen/Dense>
#include <cstdint>

#include "firmware/controller.h"
#include "firmware/hal.h"

namespace twip::sim {

inline constexpr const char* kEncoderLqr = "encoder_lqr";

class EncoderLqr final : public firmware::Controller {
 public:
  // The LQR gain (u_R, u_L) = -K (d, theta, alpha, v_alpha, v_d, v_theta).
  static Eigen::Matrix<double, 2, 6> Design(double dt);

  EncoderLqr(firmware::Hal* hal, double dt);
  void Step() override;

  // The state it fed back at the last tick, the voltages it applied.
  const Eigen::Matrix<double, 6, 1>& state() const { return x_; }
  double u_R() const { return u_[0]; }
  double u_L() const { return u_[1]; }
  bool fallen() const { return fallen_; }

 private:
  firmware::Hal* hal_;
  double dt_;
  Eigen::Matrix<double, 2, 6> K_;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  double u_[2] = {0, 0};
  bool started_ = false, fallen_ = false;
  uint16_t enc_R_ = 0, enc_L_ = 0;  // the counters at the last tick
  double phi_ = 0;                  // [rad] mean wheel angle relative to the body, unwrapped
};

}  // namespace twip::sim
