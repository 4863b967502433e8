#include "sim/encoder_lqr.h"

#include <algorithm>
#include <cmath>

#include "controller/dare.h"
#include "firmware/params.h"
#include "model/linearize.h"
#include "model/params.h"

namespace twip::sim {

Eigen::Matrix<double, 2, 6> EncoderLqr::Design(double dt) {
  const model::LinearSystem sys =
      model::DiscretizeZoh(model::LinearizeUpright(model::ModelKind::kN, model::Params{}), dt);
  // Bryson's rule: 5 cm, 0.2 rad of heading, 3 deg of tilt, 1 rad/s, 0.3 m/s,
  // 1 rad/s of heading rate; 3 V per motor.
  Eigen::Matrix<double, 6, 1> q;
  q << 1 / (0.05 * 0.05), 1 / (0.2 * 0.2), 1 / (0.05 * 0.05), 1.0, 1 / (0.3 * 0.3), 1.0;
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() / (3.0 * 3.0);
  return controller::SolveDare(sys.A, sys.B, q.asDiagonal().toDenseMatrix(), R).K;
}

EncoderLqr::EncoderLqr(firmware::Hal* hal, double dt) : hal_(hal), dt_(dt), K_(Design(dt)) {
  hal_->WritePwm(0, 0);
}

void EncoderLqr::Step() {
  const firmware::FirmwareParams chip;  // register scales of the chips (3.2.1, 3.2.2, 2.3.2)
  const firmware::ImuRegisters imu = hal_->ReadImu();
  const firmware::EncoderCounters enc = hal_->ReadEncoders();
  uint8_t discard[64];
  while (hal_->ReadUart(discard, sizeof discard) > 0) {
  }
  const double tilt_acc = std::atan2(imu.acc[2] * chip.acc_lsb, imu.acc[0] * chip.acc_lsb);
  const double tilt_rate = imu.gyro[1] * chip.gyro_lsb, heading_rate = imu.gyro[0] * chip.gyro_lsb;
  if (!started_) {
    x_(2) = tilt_acc;
    enc_R_ = enc.right;
    enc_L_ = enc.left;
    started_ = true;
  }
  // Counter increments as int16 (the counters wrap modulo 2^16).
  const double dphi = 0.5 *
                      (static_cast<int16_t>(enc.right - enc_R_) + static_cast<int16_t>(enc.left - enc_L_)) /
                      chip.counts_per_rad;
  enc_R_ = enc.right;
  enc_L_ = enc.left;
  phi_ += dphi;
  const double r_W = model::Params{}.r_W;
  constexpr double kGyroShare = 0.98;  // complementary filter: about 0.25 s for the accelerometer
  x_(2) = kGyroShare * (x_(2) + tilt_rate * dt_) + (1 - kGyroShare) * tilt_acc;
  x_(3) = tilt_rate;
  x_(0) = r_W * (phi_ + x_(2));                // d: the wheels' angle in the world (3.29)
  x_(4) = r_W * (dphi / dt_ + tilt_rate);      // v_d
  x_(1) += heading_rate * dt_;                 // theta
  x_(5) = heading_rate;
  if (std::abs(x_(2)) > chip.fall_tilt_limit) fallen_ = true;
  const Eigen::Vector2d u = fallen_ ? Eigen::Vector2d::Zero() : Eigen::Vector2d(-K_ * x_);
  int16_t duty[2];
  for (int i = 0; i < 2; ++i) {
    const double d = std::clamp(u(i) / chip.u_battery * firmware::kPwmFull, -1.0 * firmware::kPwmFull,
                                1.0 * firmware::kPwmFull);
    duty[i] = static_cast<int16_t>(std::lround(d));
    u_[i] = duty[i] * chip.u_battery / firmware::kPwmFull;
  }
  hal_->WritePwm(duty[0], duty[1]);
}

}  // namespace twip::sim
