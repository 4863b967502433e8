// Runtime parts (float) against hand-computed cases: friction compensation
// (5.6)/(5.72), guidance (5.9)-(5.15), error transformation (5.18), control
// law (5.19) with saturation, and the command governors (5.34)-(5.60).
#include <gtest/gtest.h>

#include <cmath>

#include "controller/generated/runtime_params.h"
#include "controller/runtime/angles.h"
#include "controller/runtime/command_governor.h"
#include "controller/runtime/control_law.h"
#include "controller/runtime/friction_compensation.h"
#include "controller/runtime/guidance.h"
#include "controller/runtime/tracking.h"

namespace twip::controller::rt {
namespace {

// Single precision: a few ulps of values of order one.
constexpr float kFloatTol = 1e-6f;
// Headings after ten revolutions (|theta| ~ 66 rad): float spacing 7.6e-6.
constexpr float kUnwrappedTol = 1e-4f;
// Hand computations below are carried to 7 digits.
constexpr float kHandTol = 2e-6f;

TEST(AnglesTest, WrapsIntoHalfOpenInterval) {
  EXPECT_FLOAT_EQ(WrapAngle(0.5f), 0.5f);
  EXPECT_FLOAT_EQ(WrapAngle(kPi), -kPi);  // [-pi, pi)
  EXPECT_FLOAT_EQ(WrapAngle(-kPi), -kPi);
  EXPECT_NEAR(WrapAngle(-6.0f), -6.0f + 2.0f * kPi, kFloatTol);
  EXPECT_NEAR(WrapAngle(3.0f + 20.0f * kPi), 3.0f, kUnwrappedTol);
  EXPECT_NEAR(WrapAngle(-3.0f - 20.0f * kPi), -3.0f, kUnwrappedTol);
}

TEST(FrictionCompensationTest, MatchesTanhLawAndItsTrajectoryForm) {
  const FrictionCompensationParams p{0.258652806f, 8.0f};
  const WheelVoltages zero = FrictionCompensation(p, 0.0f, 0.0f);
  EXPECT_EQ(zero.u_R, 0.0f);
  EXPECT_EQ(zero.u_L, 0.0f);
  const WheelVoltages u = FrictionCompensation(p, 0.1f, -0.1f);
  EXPECT_NEAR(u.u_R, 0.258652806f * 0.6640368f, kHandTol);  // tanh(0.8) = 0.6640368
  EXPECT_NEAR(u.u_L, -0.258652806f * 0.6640368f, kHandTol);
  const WheelVoltages big = FrictionCompensation(p, 50.0f, -50.0f);
  EXPECT_FLOAT_EQ(big.u_R, 0.258652806f);  // saturates at u_coulomb, the 0.26 V of 5.2
  EXPECT_FLOAT_EQ(big.u_L, -0.258652806f);
  // (5.72): on the desired trajectory nothing is added.
  const WheelVoltages same = FrictionCompensationTrajectory(p, 3.0f, -2.0f, 3.0f, -2.0f);
  EXPECT_EQ(same.u_R, 0.0f);
  EXPECT_EQ(same.u_L, 0.0f);
  const WheelVoltages diff = FrictionCompensationTrajectory(p, 0.1f, 0.0f, 0.0f, 0.1f);
  EXPECT_NEAR(diff.u_R, u.u_R, kFloatTol);
  EXPECT_NEAR(diff.u_L, -u.u_R, kFloatTol);
}

TEST(FrictionCompensationTest, GeneratedParametersAreTheThesisMaximum) {
  // R_M d_C / (n_WM k_M) = 1.5 * 0.0326 / ((78/11)^2 * 3.76e-3) = 0.2586528 V.
  EXPECT_NEAR(gen::kFriction.u_coulomb, 0.2586528f, kHandTol);
  EXPECT_EQ(gen::kFriction.d_0, 8.0f);
}

TEST(FrictionCompensationTest, RelativeWheelSpeeds) {
  // (3.29): v_d / r_W + d_W / r_W v_theta - v_alpha.
  EXPECT_NEAR(OmegaDeltaR(0.033f, 0.049f, 0.5f, 0.33f, 1.0f), 10.0f + 1.4848485f - 0.5f, 1e-5f);
  EXPECT_NEAR(OmegaDeltaL(0.033f, 0.049f, 0.5f, 0.33f, 1.0f), 10.0f - 1.4848485f - 0.5f, 1e-5f);
}

GuidanceResult G(PlanarPose desired, PlanarPose est, float v_d) {
  return Guidance(GuidanceParams{}, desired, est, v_d);
}

TEST(GuidanceTest, ExactlyAtTheTarget) {
  GuidanceResult r = G({1.0f, 2.0f, 0.3f}, {1.0f, 2.0f, 0.3f}, 0.0f);
  EXPECT_EQ(r.e_d, 0.0f);
  EXPECT_EQ(r.e_theta, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kNear);
  r = G({1.0f, 2.0f, 0.5f}, {1.0f, 2.0f, 0.2f}, 0.3f);
  EXPECT_EQ(r.e_d, 0.0f);
  EXPECT_NEAR(r.e_theta, 0.3f, kFloatTol);
}

TEST(GuidanceTest, FarRegimeDrivesStraightAtTheTarget) {
  GuidanceResult r = G({1.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kFar);
  EXPECT_FLOAT_EQ(r.e_d, 1.0f);
  EXPECT_FLOAT_EQ(r.e_theta, 0.0f);
  // 1.5 m in x and y (Section 5.7.2): e_d = 1.5 sqrt(2), e_theta = 45 deg.
  r = G({1.5f, 1.5f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_NEAR(r.e_d, 2.1213203f, kHandTol);
  EXPECT_NEAR(r.e_theta, 0.7853982f, kHandTol);
  // Inside the view range (80 deg) and outside it (100 deg) (5.12).
  const float a80 = 80.0f * kPi / 180.0f, a100 = 100.0f * kPi / 180.0f;
  r = G({std::cos(a80), std::sin(a80), 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_NEAR(r.e_d, 1.0f, kFloatTol);
  EXPECT_NEAR(r.e_theta, a80, kFloatTol);
  r = G({std::cos(a100), std::sin(a100), 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kFarBehind);
  EXPECT_EQ(r.e_d, 0.0f);
  EXPECT_NEAR(r.e_theta, a100, kFloatTol);
  // Straight behind: turn (by -pi, the wrap's end), no distance error.
  r = G({-1.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.e_d, 0.0f);
  EXPECT_NEAR(std::fabs(r.e_theta), kPi, kFloatTol);
}

TEST(GuidanceTest, HeadingErrorTakesTheShortWayAcrossPi) {
  // Robot heading 3.0 rad, target in direction -3.0 rad: turn +0.2832 rad,
  // not -6 rad.
  const PlanarPose target{std::cos(-3.0f), std::sin(-3.0f), 0.0f};
  GuidanceResult r = G(target, {0.0f, 0.0f, 3.0f}, 0.0f);
  EXPECT_NEAR(r.e_theta, 2.0f * kPi - 6.0f, kFloatTol);
  EXPECT_NEAR(r.e_d, 1.0f, kFloatTol);
  // The same after ten revolutions of the unwrapped heading.
  r = G(target, {0.0f, 0.0f, 3.0f + 20.0f * kPi}, 0.0f);
  EXPECT_NEAR(r.e_theta, 2.0f * kPi - 6.0f, kUnwrappedTol);
  // Near regime: desired heading 3.1, robot at -3.1 (both near pi).
  r = G({0.0f, 0.0f, 3.1f}, {0.0f, 0.0f, -3.1f}, 0.0f);
  EXPECT_NEAR(r.e_theta, 6.2f - 2.0f * kPi, kFloatTol);
}

TEST(GuidanceTest, NearRegimeSteersOntoThePath) {
  // Desired (0, 0, 0); robot at (-0.05, 0.03, 0), left of the path.
  // Delta_d = 0.0583095, Delta_theta = atan2(-0.03, 0.05) = -0.5404195,
  // e_d = cos(-0.5404195) 0.0583095 = 0.05, Delta_Z = -0.5404195 forward.
  const PlanarPose desired{0.0f, 0.0f, 0.0f}, est{-0.05f, 0.03f, 0.0f};
  GuidanceResult r = G(desired, est, 0.2f);
  EXPECT_EQ(r.regime, GuidanceRegime::kNear);
  EXPECT_NEAR(r.delta_d, 0.0583095f, kHandTol);
  EXPECT_NEAR(r.e_d, 0.05f, kHandTol);
  EXPECT_NEAR(r.e_theta, -0.5404195f * 0.583095f, kHandTol);  // turn right, onto the path
  // Below v_lim the approach term is scaled by |v_d| / v_lim (5.15).
  r = G(desired, est, 0.05f);
  EXPECT_NEAR(r.e_theta, -0.5404195f * 0.583095f * 0.5f, kHandTol);
  // v_d near zero: only the heading error remains, continuously.
  r = G(desired, est, 1e-6f);
  EXPECT_NEAR(r.e_theta, 0.0f, 1e-5f);
  r = G(desired, est, 0.0f);
  EXPECT_EQ(r.e_theta, 0.0f);
  // Reversing: the other sign (5.14).
  r = G(desired, est, -0.2f);
  EXPECT_NEAR(r.e_theta, 0.5404195f * 0.583095f, kHandTol);
}

TEST(GuidanceTest, NearRegimeTargetBehind) {
  // Robot at (0.05, 0.03, 0), past the desired point: e_d < 0; phi =
  // -2.6011732; forward: Delta_Z = wrap(-phi + pi) = -0.5404195; reversing:
  // Delta_Z = wrap(phi + pi) = 0.5404195.
  const PlanarPose desired{0.0f, 0.0f, 0.0f}, est{0.05f, 0.03f, 0.0f};
  GuidanceResult r = G(desired, est, 0.2f);
  EXPECT_NEAR(r.e_d, -0.05f, kHandTol);
  EXPECT_NEAR(r.e_theta, -0.5404195f * 0.583095f, kHandTol);
  r = G(desired, est, -0.2f);
  EXPECT_NEAR(r.e_theta, 0.5404195f * 0.583095f, kHandTol);
}

TEST(GuidanceTest, NearRegimeMeasuresFromTheDesiredHeading) {
  // (5.13) takes the angle between Delta_theta and the desired heading, not
  // the robot's; (5.15) adds theta_desired - theta. Desired (0, 0, 0.4),
  // robot at (-0.05, 0.03) heading 0.1, v_d = 0.2: phi = -0.5404195 - 0.4
  // = -0.9404195, e_d = cos(phi) 0.0583095 = 0.0343705, Delta_Z = phi,
  // e_theta = 0.4 - 0.1 + phi 0.5830952 = -0.2483541.
  const GuidanceResult r = G({0.0f, 0.0f, 0.4f}, {-0.05f, 0.03f, 0.1f}, 0.2f);
  EXPECT_EQ(r.regime, GuidanceRegime::kNear);
  EXPECT_NEAR(r.e_d, 0.0343705f, kHandTol);
  EXPECT_NEAR(r.e_theta, -0.2483541f, kHandTol);
}

TEST(GuidanceTest, NearRegimeRotatesWithTheDesiredHeading) {
  // Section 5.3: "For theta_desired != 0 the vector field shown will be
  // rotated around the origin with theta_desired" (Figure 5.2). Rotating
  // the robot's pose about the desired point by theta_desired, adding it to
  // both headings and moving the point leaves e_d and e_theta unchanged,
  // for all four cases of (5.14) and across +-pi.
  const PlanarPose offsets[] = {{-0.05f, 0.03f, 0.1f}, {0.05f, 0.03f, -0.2f},
                                {-0.02f, -0.07f, 0.3f}, {0.06f, -0.01f, 0.0f}};
  for (const PlanarPose& o : offsets) {
    for (float v_d : {0.2f, 0.05f, -0.05f, -0.2f}) {
      const GuidanceResult base = G({0.0f, 0.0f, 0.0f}, o, v_d);
      ASSERT_EQ(base.regime, GuidanceRegime::kNear);
      for (float rot : {0.7f, 3.0f, -3.0f, kPi}) {
        const float c = std::cos(rot), s = std::sin(rot);
        const PlanarPose desired{1.0f, -2.0f, rot};
        const PlanarPose est{desired.x + c * o.x - s * o.y, desired.y + s * o.x + c * o.y,
                             o.theta + rot};
        const GuidanceResult r = G(desired, est, v_d);
        SCOPED_TRACE(::testing::Message() << "offset " << o.x << "," << o.y << " v_d " << v_d
                                          << " rotation " << rot);
        EXPECT_EQ(r.regime, GuidanceRegime::kNear);
        EXPECT_NEAR(r.e_d, base.e_d, 1e-6f);
        EXPECT_NEAR(WrapAngle(r.e_theta - base.e_theta), 0.0f, 1e-5f);
      }
    }
  }
}

TEST(GuidanceTest, RegimeSwitchAtR) {
  GuidanceResult r = G({0.1f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kFar);  // Delta_d = R belongs to the far regime (5.11)
  r = G({0.0999f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kNear);
  EXPECT_NEAR(r.e_d, 0.0999f, kFloatTol);  // both give Delta_d straight ahead: continuous
}

// --- final approach for setpoints (GuidanceParams::final_approach_radius) ---

GuidanceResult F(PlanarPose desired, PlanarPose est, float v_d) {
  GuidanceParams p;
  p.final_approach_radius = 0.005f;
  return Guidance(p, desired, est, v_d);
}

TEST(GuidanceFinalApproachTest, DrivesStraightAtThePointInsideR) {
  // Target (0.05, 0.03) from the origin, heading 0: Delta_theta = 0.5404195,
  // e_d = cos(0.5404195) 0.0583095 = 0.05, e_theta = 0.5404195, whatever
  // v_d is (no |v_d| / v_lim scaling).
  for (float v_d : {0.0f, 0.3f, -0.3f}) {
    const GuidanceResult r = F({0.05f, 0.03f, 0.3f}, {0.0f, 0.0f, 0.0f}, v_d);
    EXPECT_EQ(r.regime, GuidanceRegime::kApproach);
    EXPECT_NEAR(r.e_d, 0.05f, kHandTol);
    EXPECT_NEAR(r.e_theta, 0.5404195f, kHandTol);
  }
  // Target behind-left (-0.05, 0.03): reverse onto it, turning the back
  // towards it: psi = 2.6011732 folds to psi - pi = -0.5404195, e_d = -0.05.
  GuidanceResult r = F({-0.05f, 0.03f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_NEAR(r.e_d, -0.05f, kHandTol);
  EXPECT_NEAR(r.e_theta, -0.5404195f, kHandTol);
  // Exactly beside the robot (psi = pi/2 folds to -pi/2): no distance to
  // drive along the axis until it has turned.
  r = F({0.0f, 0.05f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_NEAR(r.e_d, 0.0f, 1e-8f);
  EXPECT_NEAR(std::fabs(r.e_theta), 0.5f * kPi, kFloatTol);
  // Outside R nothing changes: the far regime of the thesis.
  r = F({1.5f, 1.5f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kFar);
  EXPECT_NEAR(r.e_d, 2.1213203f, kHandTol);
  // Continuous at R for a target straight ahead.
  r = F({0.0999f, 0.0f, 0.7f}, {0.0f, 0.0f, 0.0f}, 0.0f);
  EXPECT_NEAR(r.e_d, 0.0999f, kFloatTol);
  EXPECT_NEAR(r.e_theta, 0.0f, kFloatTol);
}

TEST(GuidanceFinalApproachTest, TurnsInPlaceInsideTheFinalRadius) {
  // 3 mm ahead of a robot heading 1 rad, desired heading 0: turn by -1 rad;
  // e_d is the error's projection on the robot's axis, cos(-1) 0.003.
  GuidanceResult r = F({0.003f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kAlign);
  EXPECT_NEAR(r.e_theta, -1.0f, kFloatTol);
  EXPECT_NEAR(r.e_d, 0.003f * 0.5403023f, kHandTol);
  // Across +-pi: desired 3.1, robot -3.1 (and ten revolutions further).
  r = F({0.0f, 0.0f, 3.1f}, {0.001f, 0.0f, -3.1f}, 0.0f);
  EXPECT_NEAR(r.e_theta, 6.2f - 2.0f * kPi, kFloatTol);
  r = F({0.0f, 0.0f, 3.1f}, {0.001f, 0.0f, -3.1f - 20.0f * kPi}, 0.0f);
  EXPECT_NEAR(r.e_theta, 6.2f - 2.0f * kPi, kUnwrappedTol);
  // Exactly at the target.
  r = F({1.0f, 2.0f, 0.5f}, {1.0f, 2.0f, 0.2f}, 0.0f);
  EXPECT_EQ(r.regime, GuidanceRegime::kAlign);
  EXPECT_EQ(r.e_d, 0.0f);
  EXPECT_NEAR(r.e_theta, 0.3f, kFloatTol);
}

// The latched turn in place (GuidanceParams::final_approach_exit_radius,
// GuidanceLatch): entered below r_F = 5 mm, left only at r_X = 20 mm.
// Target at the origin with desired heading 1.2, the robot at (0, -dist)
// heading 0.3: Delta_theta = pi/2, psi = pi/2 - 0.3 = 1.2707963 (no fold),
// e_d = cos(psi) dist = sin(0.3) dist = 0.2955202 dist in both inner rules;
// e_theta = 1.2707963 approaching, 1.2 - 0.3 = 0.9 turning in place.
GuidanceResult L(float dist, GuidanceLatch* latch) {
  return Guidance(SetpointGuidance(), {0.0f, 0.0f, 1.2f}, {0.0f, -dist, 0.3f}, 0.0f, latch);
}

TEST(GuidanceFinalApproachTest, LatchedTurnEntersBelowRfAndLeavesAtRx) {
  ASSERT_EQ(SetpointGuidance().final_approach_radius, 0.005f);
  ASSERT_EQ(SetpointGuidance().final_approach_exit_radius, 0.020f);
  struct Step {
    float dist;
    GuidanceRegime regime;
  };
  const GuidanceRegime A = GuidanceRegime::kApproach, T = GuidanceRegime::kAlign;
  // Down to r_F approaching, into the turn below it, held out to just
  // below r_X, out at r_X (r_X belongs to the approach), not back in until
  // below r_F again.
  const Step seq[] = {{0.008f, A}, {0.0051f, A}, {0.0049f, T}, {0.012f, T}, {0.0199f, T},
                      {0.020f, A}, {0.007f, A},  {0.005f, A},  {0.0042f, T}};
  GuidanceLatch latch;
  for (const Step& st : seq) {
    const GuidanceResult r = L(st.dist, &latch);
    SCOPED_TRACE(st.dist);
    EXPECT_EQ(r.regime, st.regime);
    EXPECT_EQ(latch.align, st.regime == T);
    EXPECT_NEAR(r.e_d, 0.2955202f * st.dist, kHandTol);
    EXPECT_NEAR(r.e_theta, st.regime == T ? 0.9f : 1.2707963f, kHandTol);
  }
  // Without a latch 7 mm is the approach (the switch at r_F both ways).
  EXPECT_EQ(L(0.007f, nullptr).regime, A);
  // Leaving R clears the latch: back inside at 7 mm it approaches.
  latch.align = true;
  EXPECT_EQ(L(0.2f, &latch).regime, GuidanceRegime::kFar);
  EXPECT_FALSE(latch.align);
  EXPECT_EQ(L(0.007f, &latch).regime, A);
  // An exit radius below r_F (unset) is taken as r_F: no switch back and
  // forth at one distance.
  GuidanceParams p = SetpointGuidance();
  p.final_approach_exit_radius = 0.0f;
  latch.align = true;
  EXPECT_EQ(Guidance(p, {0.0f, 0.0f, 1.2f}, {0.0f, -0.0049f, 0.3f}, 0.0f, &latch).regime, T);
  EXPECT_EQ(Guidance(p, {0.0f, 0.0f, 1.2f}, {0.0f, -0.0051f, 0.3f}, 0.0f, &latch).regime, A);
  // The thesis's rule ignores the latch.
  latch.align = true;
  EXPECT_EQ(Guidance(GuidanceParams{}, {0.0f, 0.0f, 1.2f}, {0.0f, -0.003f, 0.3f}, 0.0f, &latch).regime,
            GuidanceRegime::kNear);
}

TEST(GuidanceFinalApproachTest, LatchedTurnDoesNotChatterWhereTheDistanceWandersAcrossRf) {
  // A scripted distance that wanders across r_F, as the turn in place moves
  // the axle: 4.5 mm + 3 mm sin(0.7 k), 1.5-7.5 mm, below r_X. The
  // memoryless switch flips 46 times (counted by hand in double, twice a
  // period of 9 ticks), the latch once.
  GuidanceLatch latch;
  int flips_latched = 0, flips_memoryless = 0;
  GuidanceRegime last_latched = L(0.02f, &latch).regime;
  GuidanceRegime last_memoryless = L(0.02f, nullptr).regime;
  for (int k = 0; k < 200; ++k) {
    const float dist = 0.0045f + 0.003f * std::sin(0.7f * static_cast<float>(k));
    const GuidanceRegime a = L(dist, &latch).regime, b = L(dist, nullptr).regime;
    flips_latched += a != last_latched;
    flips_memoryless += b != last_memoryless;
    last_latched = a;
    last_memoryless = b;
  }
  EXPECT_EQ(flips_latched, 1);
  EXPECT_EQ(last_latched, GuidanceRegime::kAlign);
  EXPECT_GE(flips_memoryless, 44);
}

TEST(GuidanceTest, ThesisNearRegimeAtRestBesideTheTargetIsAnEquilibrium) {
  // docs/decisions.md: at v_d = 0 with the desired heading reached, (5.13)
  // and (5.15) give e_d = 0 and e_theta = 0 anywhere on the line through the
  // target across the desired heading: the lateral offset stays.
  for (float lateral : {0.01f, 0.04f, -0.09f}) {
    const GuidanceResult r = G({1.5f, 1.5f, 0.0f}, {1.5f, 1.5f - lateral, 0.0f}, 0.0f);
    EXPECT_EQ(r.regime, GuidanceRegime::kNear);
    EXPECT_NEAR(r.e_d, 0.0f, 1e-8f);
    EXPECT_EQ(r.e_theta, 0.0f);
  }
}

TEST(TrackingErrorTest, GuidanceForThePlaneDifferencesForTheRest) {
  CState desired, est;
  desired.x = 1.5f;
  desired.y = 1.5f;
  desired.alpha = 0.02f;
  desired.v_alpha = 0.1f;
  desired.v_d = 0.4f;
  desired.v_theta = -0.3f;
  desired.i_R = 0.25f;
  desired.i_L = 0.2f;
  est.alpha = -0.01f;
  est.v_alpha = 0.3f;
  est.v_d = 0.1f;
  est.v_theta = 0.2f;
  est.i_R = 0.5f;
  est.i_L = -0.1f;
  float e[kStates];
  const GuidanceResult g = TrackingError(GuidanceParams{}, desired, est, e);
  // The far regime from the origin: (5.9), (5.11) with the estimated v_d.
  EXPECT_EQ(g.regime, GuidanceRegime::kFar);
  EXPECT_NEAR(e[kD], 2.1213203f, kHandTol);
  EXPECT_NEAR(e[kTheta], 0.7853982f, kHandTol);
  const float rest[6] = {0.03f, -0.2f, 0.3f, -0.5f, -0.25f, 0.3f};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(e[kAlpha + i], rest[i], kFloatTol) << i;
  // Near regime: the guidance sees the estimated v_d (5.14), (5.15).
  desired = CState{};
  est = CState{};
  est.x = -0.05f;
  est.y = 0.03f;
  est.v_d = 0.05f;
  TrackingError(GuidanceParams{}, desired, est, e);
  EXPECT_NEAR(e[kTheta], -0.5404195f * 0.583095f * 0.5f, kHandTol);
  EXPECT_NEAR(e[kVD], -0.05f, kFloatTol);
}

TEST(ControlLawTest, ComposeErrorSplitsTheCurrents) {
  const float e_Fw[5] = {1.0f, 2.0f, 3.0f, 4.0f, 1.0f};  // d, alpha, v_d, v_alpha, i_Fw
  const float e_He[3] = {5.0f, 6.0f, 0.5f};              // theta, v_theta, i_He
  float e_C[kStates];
  ComposeError(e_Fw, e_He, e_C);
  const float expected[kStates] = {1.0f, 5.0f, 2.0f, 4.0f, 3.0f, 6.0f, 0.75f, 0.25f};
  for (int i = 0; i < kStates; ++i) EXPECT_EQ(e_C[i], expected[i]) << i;
}

TEST(ControlLawTest, GainTimesErrorAndSaturation) {
  const float K[kInputs][kStates] = {{1, 2, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0, 1, -1}};
  const float e[kStates] = {0.5f, 0.25f, 9, 9, 9, 9, 2.0f, 0.5f};
  const WheelVoltages u = ControlLaw(K, e);
  EXPECT_EQ(u.u_R, 1.0f);
  EXPECT_EQ(u.u_L, 1.5f);
  PlantInput p = PlantInputSaturated(u, {0.25f, -0.25f}, {1.0f, 0.0f}, 7.4f);
  EXPECT_FALSE(p.saturated);
  EXPECT_EQ(p.u.u_R, 2.25f);
  EXPECT_EQ(p.u.u_L, 1.25f);
  p = PlantInputSaturated({9.0f, -8.0f}, {0.0f, 0.0f}, {0.0f, 0.0f}, 7.4f);
  EXPECT_TRUE(p.saturated);
  EXPECT_EQ(p.u.u_R, 7.4f);
  EXPECT_EQ(p.u.u_L, -7.4f);
  EXPECT_EQ(p.u_demand.u_R, 9.0f);
}

// --- command governor, with the generated setpoint DoA ---------------------

void Zero(float e[kStates]) {
  for (int i = 0; i < kStates; ++i) e[i] = 0.0f;
}

// Relative float tolerance of V = e^T P e with |P| ~ 100, |e| ~ 2: sums of 64
// products, each rounded at 6e-8.
constexpr float kVRelTol = 1e-4f;

TEST(CommandGovernorTest, InactiveInsideTheSafeLevel) {
  const DoaSet& s = gen::kDoaSetpoint;
  float e[kStates];
  Zero(e);
  e[kD] = 0.01f;
  const GovernorResult r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kInactive);
  EXPECT_FALSE(r.active());
  for (int i = 0; i < kStates; ++i) EXPECT_EQ(r.e_C[i], e[i]);
  EXPECT_NEAR(r.V_D, s.P[kD][kD] * 1e-4f, kVRelTol * r.V_D);
  EXPECT_FLOAT_EQ(r.eta_S, s.k_S * s.eta0);
}

TEST(CommandGovernorTest, LargeDistanceErrorIsCutToTheSafeLevel) {
  // The 5.7.2 command: e_d = 1.5 sqrt(2) m, far outside the EDoA.
  const DoaSet& s = gen::kDoaSetpoint;
  float e[kStates];
  Zero(e);
  e[kD] = 2.1213203f;
  const GovernorResult r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kTemporary);
  EXPECT_FALSE(r.two_dof);
  EXPECT_GT(r.V_D, s.eta0);
  EXPECT_NEAR(r.V_T, r.eta_S, kVRelTol * r.eta_S);
  EXPECT_GE(r.c, 0.0f);
  EXPECT_LT(r.c, 1.0f);
  // Only d is shifted; e_C,d = sqrt(eta_S / P_dd) when only d is in error.
  for (int i = 1; i < kStates; ++i) EXPECT_EQ(r.e_T[i], 0.0f);
  EXPECT_NEAR(r.e_C[kD], std::sqrt(r.eta_S / s.P[kD][kD]), 1e-4f);
}

TEST(CommandGovernorTest, HeadingErrorNeedsTheSecondDegreeOfFreedom) {
  const DoaSet& s = gen::kDoaSetpoint;
  float e[kStates];
  Zero(e);
  e[kD] = 1.0f;
  e[kTheta] = 2.0f;  // V from theta alone: 6.43 * 4 >> eta_S
  const GovernorResult r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kTemporary);
  EXPECT_TRUE(r.two_dof);
  EXPECT_NE(r.e_T[kTheta], 0.0f);
  EXPECT_NEAR(r.V_T, r.eta_S, kVRelTol * r.eta_S);
}

TEST(CommandGovernorTest, FallbacksWhenNoTemporaryEquilibriumExists) {
  const DoaSet& s = gen::kDoaSetpoint;
  float e[kStates];
  // A tilt error no shift of d and theta can compensate: V(e - e_R) is set by
  // alpha alone, P_alpha|R = the Schur complement; scan alpha to land first
  // between eta_S and eta0, then above eta0.
  bool saw_reference_only = false, saw_outside = false;
  for (float alpha = 0.01f; alpha < 1.0f; alpha += 0.01f) {
    Zero(e);
    e[kAlpha] = alpha;
    const GovernorResult r = GovernSetpoint(s, e);
    if (r.status == GovernorStatus::kReferenceOnly) {
      saw_reference_only = true;
      EXPECT_GT(r.V_T, r.eta_S);
      EXPECT_LE(r.V_T, r.eta_L);
    }
    if (r.status == GovernorStatus::kOutsideDoa) {
      saw_outside = true;
      EXPECT_GT(r.V_T, r.eta_L);
      EXPECT_TRUE(saw_reference_only);  // the order of the regions along the scan
    }
    if (r.status != GovernorStatus::kInactive) {
      EXPECT_LE(r.V_T, r.V_D * (1 + kVRelTol));  // e_R never makes V worse
    }
  }
  EXPECT_TRUE(saw_reference_only);
  EXPECT_TRUE(saw_outside);
}

TEST(CommandGovernorTest, ZeroErrorAndErrorsFarOutsideTheDoa) {
  const DoaSet& s = gen::kDoaSetpoint;
  float e[kStates];
  Zero(e);
  GovernorResult r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kInactive);
  EXPECT_EQ(r.V_D, 0.0f);
  for (int i = 0; i < kStates; ++i) EXPECT_EQ(r.e_C[i], 0.0f);
  // 1 km away: still cut to the safe level, with d alone.
  e[kD] = 1000.0f;
  r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kTemporary);
  EXPECT_NEAR(r.V_T, r.eta_S, kVRelTol * r.eta_S);
  EXPECT_NEAR(r.e_C[kD], std::sqrt(r.eta_S / s.P[kD][kD]), 1e-3f);
  // Far away, turned around and falling (tilt 1 rad, 10 rad/s): no e_T, the
  // fallback e_R, every output finite.
  e[kTheta] = 3.0f;
  e[kAlpha] = 1.0f;
  e[kVAlpha] = 10.0f;
  r = GovernSetpoint(s, e);
  EXPECT_EQ(r.status, GovernorStatus::kOutsideDoa);
  EXPECT_TRUE(r.two_dof);
  EXPECT_EQ(r.c, 0.0f);
  for (int i = 0; i < kStates; ++i) EXPECT_TRUE(std::isfinite(r.e_C[i])) << i;
  EXPECT_TRUE(std::isfinite(r.V_T));
  EXPECT_LE(r.V_T, r.V_D);
}

TEST(CommandGovernorTest, NothingLeftForTheController) {
  // eta_L = 0 (the trajectory takes a whole limit): only e = 0 is inside.
  const DoaSet& s = gen::kDoaTrajectoryDynamic;
  float e[kStates];
  Zero(e);
  EXPECT_EQ(GovernSetpoint(s, e, 0.0f).status, GovernorStatus::kInactive);
  e[kD] = 0.01f;
  const GovernorResult r = GovernSetpoint(s, e, 0.0f);
  EXPECT_NE(r.status, GovernorStatus::kInactive);
  EXPECT_EQ(r.eta_S, 0.0f);
  // The trajectory governor then takes the static allocation.
  const TrajectoryGovernorResult t = GovernTrajectory(
      gen::kDoaTrajectoryStatic, s, e, {s.u_C, 0.0f}, 0.0f, 0.0f, 0.0f);
  EXPECT_EQ(t.dynamic_alloc.eta_L, 0.0f);
  EXPECT_EQ(t.method, Allocation::kStatic);
  EXPECT_EQ(t.selected.status, GovernorStatus::kInactive);
}

TEST(CommandGovernorTest, DynamicLimitingLevel) {
  const DoaSet& s = gen::kDoaTrajectoryDynamic;
  // Half the input taken by the trajectory: eta_L = (1 - 0.5)^2 eta0.
  EXPECT_NEAR(DynamicLimitingLevel(s, {0.5f * s.u_C, 0.0f}, 0.0f, 0.0f, 0.0f), 0.25f * s.eta0,
              kFloatTol);
  // The largest share wins: 0.2 of the tilt vs 0.6 of i_L.
  EXPECT_NEAR(DynamicLimitingLevel(s, {0.0f, 0.0f}, 0.2f * s.e_alpha, 0.0f, -0.6f * s.e_i),
              0.16f * s.eta0, kFloatTol);
  EXPECT_EQ(DynamicLimitingLevel(s, {0.0f, 0.0f}, 0.0f, 0.0f, 0.0f), s.eta0);
  EXPECT_EQ(DynamicLimitingLevel(s, {s.u_C * 1.5f, 0.0f}, 0.0f, 0.0f, 0.0f), 0.0f);
}

TEST(CommandGovernorTest, TrajectoryGovernorSelectsAndReports) {
  float e[kStates];
  Zero(e);
  e[kD] = 2.1213203f;
  // No feedforward: DAL has its full level and the larger EDoA in d
  // (P_dd 156 vs 449 of SAL): both give e_T, DAL's |e_T,d| is smaller.
  TrajectoryGovernorResult t = GovernTrajectory(gen::kDoaTrajectoryStatic,
                                                gen::kDoaTrajectoryDynamic, e, {0.0f, 0.0f},
                                                0.0f, 0.0f, 0.0f);
  EXPECT_EQ(t.which, TrajectoryCase::kAllTemporary);
  EXPECT_EQ(t.method, Allocation::kDynamic);
  EXPECT_TRUE(t.active());
  EXPECT_LT(std::fabs(t.dynamic_alloc.e_T[kD]), std::fabs(t.static_alloc.e_T[kD]));
  // The trajectory takes 95 % of the input: DAL's level collapses to
  // 0.0025 eta0, SAL is selected.
  t = GovernTrajectory(gen::kDoaTrajectoryStatic, gen::kDoaTrajectoryDynamic, e,
                       {0.95f * gen::kDoaTrajectoryDynamic.u_C, 0.0f}, 0.0f, 0.0f, 0.0f);
  EXPECT_EQ(t.method, Allocation::kStatic);
  EXPECT_NEAR(t.dynamic_alloc.eta_L, 0.0025f, 1e-6f);
  EXPECT_NEAR(t.selected.V_T, t.selected.eta_S, kVRelTol);
}

}  // namespace
}  // namespace twip::controller::rt
