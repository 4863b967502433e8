// The closed-form armature-circuit step (plugins/motor_circuit.h) against the
// ODE it solves, integrated independently with a fine RK4, and its energy identity.
#include "plugins/motor_circuit.h"

#include <cmath>

#include <gtest/gtest.h>

namespace twip::plugins {
namespace {

MotorCircuit Thesis() { return MotorCircuit{}; }  // R, L, i_max, u_B of Section 2.3.2

// Brake-mode reference: L di/dt = u - R i - e with the current clamped at the
// limit, integrated with RK4 on the augmented state (i, int i, int i^2).
CircuitStep ReferenceBrake(const MotorCircuit& c, double i0, double u, double e, double h, int n) {
  struct X { double i, q, i2; };
  auto f = [&](const X& x) {
    double di = (u - c.R * x.i - e) / c.L;
    if ((x.i >= c.i_max && di > 0) || (x.i <= -c.i_max && di < 0)) di = 0;  // driver holds
    return X{di, x.i, x.i * x.i};
  };
  auto add = [](const X& a, const X& b, double s) { return X{a.i + s * b.i, a.q + s * b.q, a.i2 + s * b.i2}; };
  X x{std::clamp(i0, -c.i_max, c.i_max), 0, 0};
  const double dt = h / n;
  for (int k = 0; k < n; ++k) {
    const X k1 = f(x), k2 = f(add(x, k1, dt / 2)), k3 = f(add(x, k2, dt / 2)), k4 = f(add(x, k3, dt));
    x = X{x.i + dt / 6 * (k1.i + 2 * k2.i + 2 * k3.i + k4.i), x.q + dt / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q),
          x.i2 + dt / 6 * (k1.i2 + 2 * k2.i2 + 2 * k3.i2 + k4.i2)};
    x.i = std::clamp(x.i, -c.i_max, c.i_max);
  }
  return CircuitStep{x.i, x.q, x.i2, 0};
}

TEST(MotorCircuit, FreeExponentialMatchesClosedForm) {
  MotorCircuit c = Thesis();
  c.i_max = 100;  // limit out of the way
  const double tau = c.L / c.R;
  for (double h : {1e-4, 1e-3, 5e-3}) {
    const CircuitStep s = IntegrateCircuit(c, 0.5, 4.0, 1.2, 0.0, h);
    const double a = (4.0 - 1.2) / c.R;
    EXPECT_NEAR(s.i_end, a + (0.5 - a) * std::exp(-h / tau), 1e-12);
    const CircuitStep r = ReferenceBrake(c, 0.5, 4.0, 1.2, h, 20000);
    EXPECT_NEAR(s.i_end, r.i_end, 1e-9);
    EXPECT_NEAR(s.q, r.q, 1e-9 * h);
    EXPECT_NEAR(s.i2, r.i2, 1e-8 * h);
  }
}

TEST(MotorCircuit, CurrentLimitIsHeldAndMatchesReference) {
  const MotorCircuit c = Thesis();
  // 7.4 V on a locked rotor heads for 4.93 A; the driver holds 3 A.
  const CircuitStep s = IntegrateCircuit(c, 0.0, 7.4, 0.0, 0.0, 1e-3);
  EXPECT_DOUBLE_EQ(s.i_end, 3.0);
  const CircuitStep r = ReferenceBrake(c, 0.0, 7.4, 0.0, 1e-3, 200000);
  EXPECT_NEAR(s.q, r.q, 1e-6 * 1e-3);
  // Reverse drive from +3 A: passes zero and is held at -3 A.
  const CircuitStep back = IntegrateCircuit(c, 3.0, -7.4, 0.0, 0.0, 2e-3);
  EXPECT_DOUBLE_EQ(back.i_end, -3.0);
  const CircuitStep rb = ReferenceBrake(c, 3.0, -7.4, 0.0, 2e-3, 200000);
  EXPECT_NEAR(back.q, rb.q, 1e-6 * 2e-3);
}

TEST(MotorCircuit, CommandIsClampedToBattery) {
  MotorCircuit c = Thesis();
  c.i_max = 100;
  const CircuitStep over = IntegrateCircuit(c, 0.0, 20.0, 0.0, 0.0, 1e-3);
  const CircuitStep at = IntegrateCircuit(c, 0.0, 7.4, 0.0, 0.0, 1e-3);
  EXPECT_DOUBLE_EQ(over.i_end, at.i_end);
}

// Energy identity of the circuit: what the bridge delivers is dissipated in R,
// stored in L, or converted by the back-EMF: E_in = R int i^2 + dE_L + e int i.
TEST(MotorCircuit, EnergyBalanceClosesInEveryMode) {
  for (BridgeMode mode : {BridgeMode::kBrake, BridgeMode::kCoast}) {
    for (double u : {-7.4, -3.0, 0.0, 1.0, 5.5}) {
      for (double e : {-2.0, 0.0, 0.8, 3.0}) {
        for (double i0 : {-3.0, -0.4, 0.0, 1.3}) {
          MotorCircuit c = Thesis();
          c.mode = mode;
          const double h = 1e-3;
          const CircuitStep s = IntegrateCircuit(c, i0, u, e, 0.37e-3, h);
          const double dEL = 0.5 * c.L * (s.i_end * s.i_end - i0 * i0);
          EXPECT_NEAR(s.energy_in, c.R * s.i2 + dEL + e * s.q, 1e-12)
              << "mode " << int(mode) << " u " << u << " e " << e << " i0 " << i0;
          EXPECT_LE(std::abs(s.i_end), c.i_max);
        }
      }
    }
  }
}

// Brake mode: the PWM average makes the current follow the command linearly at
// steady state: i = (u - e) / R.
TEST(MotorCircuit, BrakeModeSteadyStateIsLinearInDuty) {
  MotorCircuit c = Thesis();
  for (double u : {0.5, 1.0, 2.0, 4.0}) {
    const double e = 0.3;
    const CircuitStep s = IntegrateCircuit(c, 0.0, u, e, 0.0, 0.05);  // 190 time constants
    EXPECT_NEAR(s.i_end, (u - e) / c.R, 1e-12);
  }
}

// Coast mode (Section 2.3.5): the current cannot reverse. Driven at a duty whose
// on-voltage stays below the back-EMF, no current flows and the motor gives no
// torque (the dead zone of Fig. 2.6); in brake mode the same command brakes.
TEST(MotorCircuit, CoastModeHasDeadZoneAndNeverReverses) {
  MotorCircuit coast = Thesis();
  coast.mode = BridgeMode::kCoast;
  MotorCircuit brake = Thesis();
  const double e = 2.0;  // back-EMF of a spinning wheel
  // Brake mode with the average command 1 V < e: current -0.67 A, braking.
  const CircuitStep sb = IntegrateCircuit(brake, 0.0, 1.0, e, 0.0, 0.02);
  EXPECT_NEAR(sb.i_end, (1.0 - e) / brake.R, 1e-9);
  // Coast mode: u_B = 7.4 V during on-time drives current forward, the off-time
  // decays it through the diodes; the mean is positive or zero, never negative.
  const CircuitStep sc = IntegrateCircuit(coast, 0.0, 1.0, e, 0.0, 0.02);
  EXPECT_GE(sc.q, 0.0);
  EXPECT_GE(sc.i_end, 0.0);
  // Mean current over many periods is far from the brake-mode value: the
  // averaged voltage is not duty * u_B in coast mode (2.2).
  EXPECT_GT(sc.q / 0.02 - sb.q / 0.02, 0.5);
  // At standstill (e = 0) and 20 % duty the discontinuous current of coast mode
  // averages far below the brake mode's u / R: with the Coulomb friction this is
  // the dead zone of Fig. 2.6 (stall needs d_C / (n_WM k_M) = 0.17 A).
  const CircuitStep low_coast = IntegrateCircuit(coast, 0.0, 0.2 * 7.4, 0.0, 0.0, 0.02);
  const CircuitStep low_brake = IntegrateCircuit(brake, 0.0, 0.2 * 7.4, 0.0, 0.0, 0.02);
  EXPECT_LT(low_coast.q, 0.25 * low_brake.q);
  EXPECT_LT(low_coast.q / 0.02, 0.17);
}

// Coast mode against a direct fine-step simulation of the switched circuit.
TEST(MotorCircuit, CoastModeMatchesSwitchedCircuitSimulation) {
  MotorCircuit c = Thesis();
  c.mode = BridgeMode::kCoast;
  const double u = 3.0, e = 0.9, h = 2e-3, t0 = 0.123e-3;
  const CircuitStep s = IntegrateCircuit(c, 0.2, u, e, t0, h);
  const double period = 1.0 / c.pwm_frequency, duty = u / c.u_battery;
  const int n = 2000000;
  const double dt = h / n;
  double i = 0.2, q = 0;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + (k + 0.5) * dt;
    const double phase = t / period - std::floor(t / period);
    double di;
    if (phase < duty) {
      di = (c.u_battery - c.R * i - e) / c.L;
    } else if (i > 0) {
      di = (-c.u_battery - c.R * i - e) / c.L;
    } else {
      di = 0;
    }
    const double next = (phase >= duty && i > 0) ? std::max(0.0, i + dt * di) : i + dt * di;
    q += 0.5 * (i + next) * dt;
    i = std::min(next, c.i_max);
  }
  EXPECT_NEAR(s.i_end, i, 2e-3);  // first-order reference, 1 ns steps
  EXPECT_NEAR(s.q / h, q / h, 2e-3);
}

// The ramp factors of the back-EMF (the motor's implicit coupling) against the
// circuit driven by a back-EMF that ramps from e0 to e1 over the step,
// resolved as 4000 pieces of constant back-EMF (each at its piece's middle):
// the mean and end currents move from those of the constant e0 by
// -mean (e1 - e0) / R and -end (e1 - e0) / R.
TEST(MotorCircuit, BackEmfRampFactorsMatchARampResolvedFinely) {
  MotorCircuit c = Thesis();
  c.i_max = 100;  // limit out of the way
  const double tau = c.L / c.R;
  const double i0 = 0.4, u = 3.0, e0 = 0.5, e1 = 0.9;
  for (double h : {2.5e-6, 2.5e-5, 1e-3, 2e-3, 2.5e-3, 5e-3}) {
    const int n = 4000;
    double i = i0, q = 0;
    for (int k = 0; k < n; ++k) {
      const double e = e0 + (e1 - e0) * (k + 0.5) / n;
      const CircuitStep piece = IntegrateCircuit(c, i, u, e, h * k / n, h / n);
      i = piece.i_end;
      q += piece.q;
    }
    const CircuitStep constant = IntegrateCircuit(c, i0, u, e0, 0.0, h);
    const double mean = -(q - constant.q) / h * c.R / (e1 - e0);
    const double end = -(i - constant.i_end) * c.R / (e1 - e0);
    const RampFactors f = BackEmfRampFactors(tau, h);
    std::printf("h %g s: mean %.6f (ramp %.6f), end %.6f (ramp %.6f)\n", h, f.mean, mean, f.end, end);
    EXPECT_NEAR(f.mean, mean, 1e-6 * f.mean + 1e-12);
    EXPECT_NEAR(f.end, end, 1e-6 * f.end + 1e-12);
  }
  // The short-step series and the closed form meet at r = h / tau = 1e-2.
  const RampFactors below = BackEmfRampFactors(tau, (1 - 1e-12) * 1e-2 * tau);
  const RampFactors above = BackEmfRampFactors(tau, 1e-2 * tau);
  EXPECT_NEAR(below.mean, above.mean, 1e-8 * above.mean);
  EXPECT_NEAR(below.end, above.end, 1e-8 * above.end);
  // Without inductance the current follows the back-EMF at once.
  EXPECT_EQ(BackEmfRampFactors(0.0, 1e-3).mean, 0.5);
  EXPECT_EQ(BackEmfRampFactors(0.0, 1e-3).end, 1.0);
}

}  // namespace
}  // namespace twip::plugins
