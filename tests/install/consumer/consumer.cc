// A twip user's program against the installed package: its own controller,
// registered under a name and selected by the scenario's "controller" field,
// runs three seconds of closed loop from the installed balancing scenario
// (5 deg start); then the same with the thesis firmware. Prints the
// summaries' figures; exit 1 if the robot fell or did not come upright.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "firmware/controller.h"
#include "firmware/hal.h"
#include "sim/controllers.h"
#include "sim/encoder_lqr.h"
#include "sim/run.h"

namespace {

// The user's program: tilt from the accelerometer once, then the gyro alone;
// the distance from the encoders; the installed example's LQR gain.
class GyroLqr final : public twip::firmware::Controller {
 public:
  GyroLqr(twip::firmware::Hal* hal, double dt) : hal_(hal), dt_(dt), K_(twip::sim::EncoderLqr::Design(dt)) {}
  void Step() override {
    constexpr double kGyro = M_PI / 180.0 / 16.4;       // rad/s per LSB (ITG-3050)
    constexpr double kCounts = 3600.0 / (2.0 * M_PI);   // counts per rad
    constexpr double kWheel = 33e-3;                    // [m]
    const twip::firmware::ImuRegisters imu = hal_->ReadImu();
    const twip::firmware::EncoderCounters enc = hal_->ReadEncoders();
    if (ticks_++ == 0) {
      tilt_ = std::atan2(double(imu.acc[2]), double(imu.acc[0]));
      right0_ = enc.right;
      left0_ = enc.left;
    }
    const double rate = imu.gyro[1] * kGyro;
    tilt_ += rate * dt_;
    const double wheels = 0.5 * (int16_t(enc.right - right0_) + int16_t(enc.left - left0_)) / kCounts;
    Eigen::Matrix<double, 6, 1> x;
    x << kWheel * (wheels + tilt_), heading_ += imu.gyro[0] * kGyro * dt_, tilt_, rate,
        kWheel * ((wheels - wheels_) / dt_ + rate), imu.gyro[0] * kGyro;
    wheels_ = wheels;
    const Eigen::Vector2d u = -K_ * x;
    auto duty = [](double v) { return int16_t(std::lround(std::fmax(-1000.0, std::fmin(1000.0, v / 7.4 * 1000)))); };
    hal_->WritePwm(duty(u(0)), duty(u(1)));
  }
  int ticks() const { return ticks_; }

 private:
  twip::firmware::Hal* hal_;
  double dt_;
  Eigen::Matrix<double, 2, 6> K_;
  int ticks_ = 0;
  double tilt_ = 0, heading_ = 0, wheels_ = 0;
  uint16_t right0_ = 0, left0_ = 0;
};

}  // namespace

int main() {
  using namespace twip::sim;
  const std::string mjcf = TWIP_MJCF_DIR;
  std::shared_ptr<GyroLqr> mine;
  RegisterController("consumer_gyro_lqr", [&mine](const ControllerSetup& s) {
    mine = std::make_shared<GyroLqr>(s.hal, s.dt);
    return mine;
  });
  const double deg = 180.0 / M_PI;
  bool ok = true;
  for (const char* controller : {"consumer_gyro_lqr", "firmware"}) {
    RunScenario rs = LoadRunScenario(std::string(TWIP_DATA_DIR) + "/scenarios/balance_5deg.json",
                                     mjcf + "/scene.xml", mjcf);
    rs.controller = controller;
    rs.base.duration = 3.0;
    rs.settle_time = 2.0;
    const RunSummary r = RunClosedLoop(rs, "");
    std::printf("controller %s\nmodel %s\nticks %zu\nfell %d\nmax_abs_alpha_deg %.6f\nalpha_max_settled_deg %.6f\n",
                r.controller.c_str(), rs.base.model.c_str(), r.ticks, r.fell ? 1 : 0, r.max_abs_alpha * deg,
                r.alpha_max_settled * deg);
    ok = ok && !r.fell && r.ticks == 600 && r.alpha_max_settled * deg < 1.5;
  }
  if (!mine || mine->ticks() != 600) {
    std::printf("the consumer's controller ran %d ticks, not 600\n", mine ? mine->ticks() : 0);
    ok = false;
  }
  return ok ? 0 : 1;
}
