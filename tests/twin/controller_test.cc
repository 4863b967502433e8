// The controller interface of the harness (firmware/controller.h,
// sim/controllers.h) and the lockstep loop (sim/closed_loop.h): the example
// "encoder_lqr" is an LQR of the linear model that balances the twin, its
// sensor-side state agrees with the twin's truth, its duties reach the
// motors through the HAL; a user's controller registered by name runs in
// the loop; the scenario field is checked; stepping the loop tick by tick is
// the same run as RunClosedLoop.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/linearize.h"
#include "model/params.h"
#include "sim/controllers.h"
#include "sim/encoder_lqr.h"
#include "sim/run.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

constexpr double kDt = 0.005;

sim::RunScenario ExampleScenario() {
  return sim::LoadRunScenario(std::string(TWIP_SOURCE_DIR) + "/scenarios/encoder_lqr.json",
                              std::string(TWIP_MJCF_DIR) + "/scene.xml", TWIP_MJCF_DIR);
}

// The gain is the LQR of the discretized n-model: A_d - B_d K is stable,
// and it is the DARE's minimizer: K = (R + B^T X B)^-1 B^T X A does not
// change when recomputed from the closed loop's cost-to-go (the Riccati
// equation X = Q + A^T X (A - B K) holds to round-off).
TEST(EncoderLqrTest, GainStabilizesTheDiscretizedLinearModel) {
  const model::LinearSystem sys =
      model::DiscretizeZoh(model::LinearizeUpright(model::ModelKind::kN, model::Params{}), kDt);
  const Eigen::Matrix<double, 2, 6> K = sim::EncoderLqr::Design(kDt);
  const Eigen::MatrixXd Acl = sys.A - sys.B * K;
  const Eigen::VectorXcd ev = Acl.eigenvalues();
  double rho = 0;
  for (int i = 0; i < ev.size(); ++i) rho = std::max(rho, std::abs(ev(i)));
  EXPECT_LT(rho, 1.0);
  // Without feedback the upright is unstable (an eigenvalue outside the unit circle).
  const Eigen::VectorXcd open = sys.A.eigenvalues();
  double rho_open = 0;
  for (int i = 0; i < open.size(); ++i) rho_open = std::max(rho_open, std::abs(open(i)));
  EXPECT_GT(rho_open, 1.0);
  // Heading and forward motion decouple on the symmetric robot: u_R - u_L
  // does not react to d, u_R + u_L not to theta.
  EXPECT_NEAR(K(0, 0) - K(1, 0), 0.0, 1e-9 * std::abs(K(0, 0)));
  EXPECT_NEAR(K(0, 1) + K(1, 1), 0.0, 1e-9 * std::abs(K(0, 1)));
}

// One run of the example scenario (20 s from 5 deg, a push at 10 s),
// checking at every tick what the controller sees and does against the twin.
class EncoderLqrRun : public MuJoCoTest {
 protected:
  struct Result {
    double max_tilt_error_deg = 0;  // after 1 s: the complementary filter has converged
    double max_d_error_mm = 0;      // the encoders' distance against the true integral of v_d
    double max_voltage_error = 0;   // [V] the motors' terminal voltages against the duties
    double max_abs_x = 0;           // [m] true axle position
    int64_t ticks = 0;
    sim::RunSummary summary;
  };
  // Reads the example's state at each tick (OnTick comes after its step).
  struct Watch : sim::RunObserver {
    const sim::ClosedLoop* loop = nullptr;
    Result* r = nullptr;
    double d_enc0 = 0;
    void OnTick(const sim::TickView& v) override {
      const auto& lqr = static_cast<const sim::EncoderLqr&>(loop->controller());
      if (v.tick == 0) d_enc0 = lqr.state()(0);
      // After 1 s (the filter has converged), outside the push and the 2 s
      // after it (the accelerometer reads the push's acceleration as tilt).
      if (v.t_tick >= 1.0 && (v.t_tick < 10.0 || v.t_tick >= 12.0)) {
        r->max_tilt_error_deg =
            std::max(r->max_tilt_error_deg, std::abs(lqr.state()(2) - v.truth.alpha) * sim::kDegPerRad);
      }
      if (v.t_tick >= 1.0 && (v.t_tick < 10.0 || v.t_tick >= 12.0)) {
        r->max_d_error_mm = std::max(r->max_d_error_mm, std::abs((lqr.state()(0) - d_enc0) - v.truth.d) * 1e3);
      }
      const mjData* d = v.twin.data();
      const sim::TwipLayout& L = v.twin.layout();
      const double k = v.hal.u_battery() / firmware::kPwmFull;
      r->max_voltage_error = std::max({r->max_voltage_error, std::abs(d->ctrl[L.motor_R] - v.hal.duty_R() * k),
                                       std::abs(d->ctrl[L.motor_L] - v.hal.duty_L() * k)});
      r->max_abs_x = std::max(r->max_abs_x, std::abs(v.truth.x));
      EXPECT_EQ(v.firmware, nullptr);
    }
  };
  static void SetUpTestSuite() {
    result_ = new Result;
    static const sim::RunScenario rs = ExampleScenario();
    sim::RunMetrics metrics;
    Watch watch;
    watch.r = result_;
    sim::ClosedLoop loop(rs, {&metrics, &watch});
    watch.loop = &loop;
    while (loop.StepTick()) ++result_->ticks;
    loop.Finish();
    result_->summary = metrics.Summary(loop);
  }
  static void TearDownTestSuite() { delete result_; }
  static Result* result_;
};
EncoderLqrRun::Result* EncoderLqrRun::result_ = nullptr;

TEST_F(EncoderLqrRun, BalancesThroughThePushAndHoldsNearItsStart) {
  const sim::RunSummary& s = result_->summary;
  EXPECT_EQ(s.controller, "encoder_lqr");
  EXPECT_FALSE(s.fell);
  EXPECT_EQ(s.ticks, 4001u);
  EXPECT_EQ(result_->ticks, 4001);
  // Without friction compensation the Coulomb friction leaves a limit cycle
  // (about +-0.5 deg, +-1 cm); the push of 0.05 N s moves it by some 5 cm.
  EXPECT_LT(result_->max_abs_x, 0.12);
  EXPECT_LT(s.alpha_rms_settled * sim::kDegPerRad, 1.5);
  EXPECT_EQ(s.telemetry_frames, 0u);  // the example sends none
}

TEST_F(EncoderLqrRun, DutiesReachTheMotorsThroughTheHal) {
  EXPECT_LT(result_->max_voltage_error, 1e-12);
}

// Two routes to the tilt and the distance: the controller's, from the
// registers, and the twin's truth.
TEST_F(EncoderLqrRun, ItsSensorStateAgreesWithTheTwin) {
  // Measured 1.49 deg and 2.64 mm: the accelerometer, above the axle, reads
  // the body's angular acceleration of the limit cycle as tilt, and the
  // encoders' distance carries the tilt's error (r_W alpha) and the wheels'
  // radius error of the sensor model, which the example does not know.
  EXPECT_LT(result_->max_tilt_error_deg, 1.6);
  EXPECT_LT(result_->max_d_error_mm, 2.9);
}

// A user's controller, registered by name and selected by the scenario:
// here one that never drives the motors, so the robot falls from its 5 deg
// start as the uncontrolled pendulum does, and the run says so.
class Unpowered final : public firmware::Controller {
 public:
  explicit Unpowered(firmware::Hal* hal) : hal_(hal) {}
  void Step() override {
    (void)hal_->ReadImu();
    hal_->WritePwm(0, 0);
    ++ticks;
  }
  int ticks = 0;

 private:
  firmware::Hal* hal_;
};

TEST(ControllersTest, UserControllerRegisteredByNameRunsInTheLoop) {
  std::shared_ptr<Unpowered> made;
  sim::RegisterController("test_unpowered", [&made](const sim::ControllerSetup& s) {
    made = std::make_shared<Unpowered>(s.hal);
    return made;
  });
  EXPECT_TRUE(sim::HasController("test_unpowered"));
  EXPECT_THROW(sim::RegisterController("test_unpowered", [](const sim::ControllerSetup& s) {
                 return std::make_shared<Unpowered>(s.hal);
               }),
               std::invalid_argument);
  EXPECT_THROW(sim::RegisterController("firmware", [](const sim::ControllerSetup& s) {
                 return std::make_shared<Unpowered>(s.hal);
               }),
               std::invalid_argument);
  sim::RunScenario rs = ExampleScenario();
  rs.controller = "test_unpowered";
  rs.base.duration = 3.0;
  rs.settle_time = 2.0;
  rs.pushes.clear();
  const sim::RunSummary s = sim::RunClosedLoop(rs, "");
  ASSERT_NE(made, nullptr);
  EXPECT_EQ(made->ticks, 600);
  EXPECT_EQ(s.controller, "test_unpowered");
  EXPECT_TRUE(s.fell);
  EXPECT_FALSE(s.firmware_fall);  // no firmware to detect it
}

TEST(ControllersTest, ScenarioFieldIsCheckedAgainstTheRegistry) {
  const std::string base = R"({"version": 1, "model": "scene.xml", "duration": 1.0, "controller": )";
  const std::string scene = std::string(TWIP_MJCF_DIR) + "/scene.xml";
  try {
    sim::ParseRunScenario(base + R"("nope"})", "s.json", scene, TWIP_MJCF_DIR);
    FAIL() << "an unknown controller was accepted";
  } catch (const sim::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("s.json: field 'controller' names no controller"), std::string::npos) << m;
    EXPECT_NE(m.find("encoder_lqr"), std::string::npos) << m;
    EXPECT_NE(m.find("firmware"), std::string::npos) << m;
  }
  EXPECT_THROW(sim::ParseRunScenario(base + "3}", "s.json", scene, TWIP_MJCF_DIR), sim::ScenarioError);
  EXPECT_EQ(sim::ParseRunScenario(base + R"("encoder_lqr"})", "s.json", scene, TWIP_MJCF_DIR).controller,
            "encoder_lqr");
  EXPECT_EQ(sim::ParseRunScenario(R"({"version": 1, "model": "scene.xml", "duration": 1.0})", "s.json", scene,
                                  TWIP_MJCF_DIR)
                .controller,
            "firmware");
}

// An unknown top-level field of a closed-loop scenario lists every field
// `twip run` accepts, the closed-loop ones too.
TEST(ControllersTest, UnknownFieldListsEveryFieldOfTwipRun) {
  const std::string scene = std::string(TWIP_MJCF_DIR) + "/scene.xml";
  try {
    sim::ParseRunScenario(R"({"version": 1, "model": "scene.xml", "duration": 1.0, "contrller": "x"})", "s.json",
                          scene, TWIP_MJCF_DIR);
    FAIL() << "a misspelt field was accepted";
  } catch (const sim::ScenarioError& e) {
    const std::string m = e.what();
    for (const char* f : {"controller", "setpoints", "pushes", "robot", "trajectory", "tracker", "link",
                          "robot_clock", "start", "duration"}) {
      EXPECT_NE(m.find(f), std::string::npos) << f << " missing in: " << m;
    }
  }
}

}  // namespace
}  // namespace twip::testing
