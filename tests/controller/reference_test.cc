// The analytic reference trajectory (controller/reference_trajectory.h):
// the kinematic eight against finite differences, the trajectory's dynamic
// consistency with the c-d-model by an independent integration, the CSV
// round trip and its errors, and (5.71) for the trajectory against an
// independent route through the runtime's limiting level (5.54)-(5.60).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "controller/doa.h"
#include "controller/generated/runtime_params.h"
#include "controller/reference_trajectory.h"
#include "controller/runtime/command_governor.h"
#include "model/integrators.h"
#include "model/models.h"

namespace twip::controller {
namespace {

using C = model::CModel;

TEST(FigureEightTest, PoseDerivativesMatchFiniteDifferences) {
  const FigureEightOptions o;
  const double h = 1e-5;
  for (double t : {0.3, 2.0, 5.9, 6.0, 9.0, 13.7, 17.0}) {
    const KinematicPose a = FigureEightPose(o, t - h), b = FigureEightPose(o, t + h);
    const KinematicPose p = FigureEightPose(o, t);
    const double vx = (b.x - a.x) / (2 * h), vy = (b.y - a.y) / (2 * h);
    EXPECT_NEAR(p.v, std::hypot(vx, vy), 1e-6) << t;
    EXPECT_NEAR(p.omega, (b.theta - a.theta) / (2 * h), 1e-5) << t;
    if (p.v > 1e-3) {
      EXPECT_NEAR(std::remainder(p.theta - std::atan2(vy, vx), 2 * M_PI), 0.0, 1e-6);
    }
  }
  // At rest at the start, on the path's tangent; the heading is continuous
  // over whole loops (no 2 pi jumps) and returns after one loop.
  const KinematicPose p0 = FigureEightPose(o, 0.0);
  EXPECT_EQ(p0.v, 0.0);
  EXPECT_NEAR(p0.theta, std::atan2(2 * o.half_height, o.half_width), 1e-12);
  double prev = p0.theta;
  for (double t = 0.01; t < 40.0; t += 0.01) {
    const double th = FigureEightPose(o, t).theta;
    EXPECT_LT(std::abs(th - prev), 0.05) << t;
    prev = th;
  }
  const double t1 = o.ramp + 2.0;
  EXPECT_NEAR(FigureEightPose(o, t1).theta, FigureEightPose(o, t1 + o.period).theta, 1e-9);
}

TEST(FigureEightTest, StatesAndInputsAreConsistentWithTheCdModel) {
  const ControllerDesign d = DesignController();
  FigureEightOptions o;
  o.duration = 14.0;  // through the lobe after the ramp, where the eight is fastest
  const trajectory::Trajectory r = GenerateFigureEight(d, o);
  ASSERT_EQ(r.rows(), 2801);
  // Independent route: the d-form c-model (3.98) with the planar
  // kinematics x' = v_d cos(theta), y' = v_d sin(theta), RK4 with 40
  // substeps instead of 10, one step from each x[k] with u[k].
  const model::CdModel cd(d.params, model::ModelOptions{true});
  using Z = Eigen::Matrix<double, 10, 1>;  // (c-d state, x_B, y_B)
  auto f = [&](const Z& z, const Eigen::Vector2d& u) {
    Z dz;
    dz.head<8>() = cd.Derivative(z.head<8>(), u);
    dz(8) = z(model::CdModel::kVD) * std::cos(z(model::CdModel::kTheta));
    dz(9) = z(model::CdModel::kVD) * std::sin(z(model::CdModel::kTheta));
    return dz;
  };
  double worst_pos = 0, worst_other = 0;
  for (int k = 0; k + 1 < r.rows(); k += 7) {
    const C::State x = r.X.col(k);
    Z z;
    z << 0.0, x(C::kTheta), x(C::kAlpha), x(C::kVAlpha), x(C::kVD), x(C::kVTheta), x(C::kIR),
        x(C::kIL), x(C::kXB), x(C::kYB);
    const Z z1 = model::RkStep(model::RkScheme::kRk4, f, z, Eigen::Vector2d(r.U.col(k)), r.dt, 40);
    const C::State n = r.X.col(k + 1);
    worst_pos = std::max({worst_pos, std::abs(z1(8) - n(C::kXB)), std::abs(z1(9) - n(C::kYB))});
    const double other[6] = {z1(1) - n(C::kTheta), z1(2) - n(C::kAlpha), z1(3) - n(C::kVAlpha),
                             z1(4) - n(C::kVD),    z1(5) - n(C::kVTheta), z1(6) - n(C::kIR)};
    for (double e : other) worst_other = std::max(worst_other, std::abs(e));
  }
  std::printf("one-step mismatch: position %.2e m, other states %.2e\n", worst_pos, worst_other);
  EXPECT_LT(worst_pos, 1e-9);
  EXPECT_LT(worst_other, 1e-7);
  // The thesis's kind of trajectory (Sections 4.3, 5.8.1): a few tenths of a
  // m/s, within the maxima Table 5.4's static allocation assumes.
  const TrajectoryCheck c = CheckTrajectory(r, TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits());
  EXPECT_GT(c.max_v_d, 0.4);
  EXPECT_LT(c.max_u, 4.28);
  EXPECT_LT(c.max_i, 0.37);
  EXPECT_LT(c.max_alpha, 0.05);
  EXPECT_TRUE(c.sal_ok);
}

// (5.71) along the trajectory by another route: the runtime's limiting
// level eta_L[k] (5.54)-(5.60), float, and the condition (5.65) with V on
// the border, -beta eta_L[k] <= eta_L[k+1] - eta_L[k], solved for beta.
double RequiredBetaFromLevels(const trajectory::Trajectory& r) {
  double beta = 0;
  float prev = -1;
  for (int k = 0; k < r.rows(); ++k) {
    const C::State x = r.X.col(k);
    const float eta = rt::DynamicLimitingLevel(
        gen::kDoaTrajectoryDynamic,
        {static_cast<float>(r.U(0, k)), static_cast<float>(r.U(1, k))},
        static_cast<float>(x(C::kAlpha)), static_cast<float>(x(C::kIR)),
        static_cast<float>(x(C::kIL)));
    if (prev > 0) beta = std::max(beta, static_cast<double>(prev - eta) / prev);
    prev = eta;
  }
  return beta;
}

TEST(FigureEightTest, RequiredDecayRateAgreesWithTheLimitingLevels) {
  const ControllerDesign d = DesignController();
  FigureEightOptions o;
  o.duration = 12.0;
  trajectory::Trajectory r = GenerateFigureEight(d, o);
  TrajectoryCheck c = CheckTrajectory(r, TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits());
  const double other = RequiredBetaFromLevels(r);
  std::printf("figure eight: (5.71) beta >= %.6f (levels: %.6f), Table 5.4 beta %.4f\n",
              c.required_beta, other, c.beta);
  EXPECT_GT(c.required_beta, 0.0);
  EXPECT_NEAR(c.required_beta, other, 2e-3 * c.required_beta);  // float levels
  EXPECT_TRUE(c.dal_ok);
  ASSERT_GE(c.required_beta_step, 0);
  // A start five times as abrupt needs more than Table 5.4's beta.
  o.ramp = 1.2;
  o.duration = 3.0;
  r = GenerateFigureEight(d, o);
  c = CheckTrajectory(r, TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits());
  EXPECT_NEAR(c.required_beta, RequiredBetaFromLevels(r), 2e-3 * c.required_beta);
  EXPECT_GT(c.required_beta, c.beta);
  EXPECT_FALSE(c.dal_ok);
  // Another sample time would change what a step is: refused.
  r.dt = 0.01;
  EXPECT_THROW(CheckTrajectory(r, TrajectoryStaticDoaLimits(), TrajectoryDynamicDoaLimits()),
               std::invalid_argument);
}

// An eight that asks more of the input, currents or tilt than Section 4.2's
// trajectory limits is refused, with the limit, the time and the options
// named; the tracking law would otherwise hand the controller a reference
// outside its design (here 6 V of the 7.14 V the dynamic allocation has).
TEST(FigureEightTest, BeyondTheTrajectoryLimitsIsRefused) {
  const ControllerDesign d = DesignController();
  FigureEightOptions o;
  o.ramp = 0.6;
  o.duration = 3.0;
  try {
    GenerateFigureEight(d, o);
    ADD_FAILURE() << "a 0.6 s ramp was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("(c-i) |u| = 6.03 V"), std::string::npos) << what;
    EXPECT_NE(what.find("ramp 0.6 s"), std::string::npos) << what;
    EXPECT_NE(what.find("(limit 5 V)"), std::string::npos) << what;
  }
  // Faster, from a gentle start (0.5 m/s on average): the tracking law runs
  // into the battery's 7.4 V (at 8.5 s).
  o = FigureEightOptions{};
  o.half_width = 1.0, o.half_height = 0.5, o.period = 12.0, o.ramp = 3.0, o.duration = 20.0;
  try {
    GenerateFigureEight(d, o);
    ADD_FAILURE() << "a 12 s eight was accepted";
  } catch (const std::invalid_argument& e) {
    // Every limit it passes is named: the battery's voltage and the tilt.
    const std::string what = e.what();
    EXPECT_NE(what.find("(c-i) |u| = 7.4 V"), std::string::npos) << what;
    EXPECT_NE(what.find("(c-iv) |alpha| = "), std::string::npos) << what;
  }
  // The default eight is within the limits (3.41 V, 0.30 A, 1.7 deg).
  o = FigureEightOptions{};
  EXPECT_NO_THROW(GenerateFigureEight(d, o));
}

// The one trajectory file format (trajectory/trajectory_file.h), written and
// read back exactly, and its errors naming file, line and field.
TEST(TrajectoryFileTest, RoundTripAndClearErrors) {
  const ControllerDesign d = DesignController();
  FigureEightOptions o;
  o.duration = 0.5;
  trajectory::Trajectory r = GenerateFigureEight(d, o);
  r.repeat = trajectory::RepeatSection{10, 60};
  const std::string path = ::testing::TempDir() + "/ref.csv";
  trajectory::WriteTrajectoryCsv(r, path);
  const trajectory::Trajectory back = trajectory::ReadTrajectoryCsv(path);
  ASSERT_EQ(back.rows(), r.rows());
  EXPECT_EQ(back.name, r.name);
  EXPECT_EQ(back.dt, r.dt);
  ASSERT_TRUE(back.repeat);
  EXPECT_EQ(back.repeat->k_begin, 10);
  EXPECT_EQ(back.repeat->k_end, 60);
  EXPECT_EQ(back.X, r.X);  // 17 digits: exact
  EXPECT_EQ(back.U, r.U);
  auto expect_error = [&](const std::string& text, const std::string& what) {
    const std::string bad = ::testing::TempDir() + "/bad.csv";
    std::ofstream(bad) << text;
    try {
      trajectory::ReadTrajectoryCsv(bad);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const trajectory::TrajectoryFileError& e) {
      EXPECT_NE(std::string(e.what()).find(bad + ":"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  const std::string head =
      "# twip trajectory 1\n# dt_s: 0.005\nk,t,x_B,y_B,theta,alpha,v_alpha,v_d,v_theta,i_R,i_L,u_R,u_L\n";
  const std::string row0 = "0,0,0,0,0,0,0,0,0,0,0,0,0\n";
  expect_error("k,t\n", ":1: not a trajectory file");
  expect_error(head + "0,0,0,0,0,0,0,0,0,0,0,0\n", ":4: expected 13 columns");
  expect_error(head + "0,0,0,0,0,0,0,0,0,0,0,0,x\n", ":4: field u_L");
  expect_error(head + "0,0,0,0,0,0,0,nan,0,0,0,0,0\n", "field v_d: not a finite number");
  expect_error(head + "1,0,0,0,0,0,0,0,0,0,0,0,0\n", "field k");
  expect_error(head + row0 + "1,0.5,0,0,0,0,0,0,0,0,0,0,0\n", ":5: field t: must be k * dt_s");
  expect_error(head + row0, "fewer than two rows");
  expect_error("# twip trajectory 1\n# dt_s: -1\n", ":2: dt_s");
  expect_error("# twip trajectory 1\n# dt_s: 0.005\n# repeat_k: 5 1\n", ":3: repeat_k");
  // A section before step 0 was read, and RepeatSlice refused it only later
  // (the reader's promise, checked by fuzz/trajectory_file.cc: 0 <= k_begin).
  expect_error("# twip trajectory 1\n# dt_s: 0.005\n# repeat_k: -5 1\n", ":3: repeat_k needs two ascending steps, the first 0");
  expect_error(head + row0 + "1,0.005,0,0,0,0,0,0,0,0,0,0,0\n3,0.015,0,0,0,0,0,0,0,0,0,0,0\n", ":6: field k");
  // CRLF line ends (a file saved on Windows) read the same.
  {
    std::ifstream in(path);
    std::stringstream crlf;
    for (std::string line; std::getline(in, line);) crlf << line << "\r\n";
    const std::string p2 = ::testing::TempDir() + "/ref_crlf.csv";
    std::ofstream(p2) << crlf.str();
    EXPECT_EQ(trajectory::ReadTrajectoryCsv(p2).X, r.X);
  }
  EXPECT_THROW(trajectory::ReadTrajectoryCsv(::testing::TempDir() + "/does_not_exist.csv"),
               trajectory::TrajectoryFileError);
}

}  // namespace
}  // namespace twip::controller
