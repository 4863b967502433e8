#include "plugins/motor_circuit.h"

#include <algorithm>
#include <cmath>

namespace twip::plugins {
namespace {

// Accumulates one segment of constant source behaviour into `acc`.
//   kDriven: terminal voltage v, current clamped to +-i_max by the driver.
//   kFreewheel: bridge open; while i != 0 the body diodes put v = -sign(i0) u_B
//     on the terminals; once i reaches zero it stays there.
enum class Segment { kDriven, kFreewheel };

class Integrator {
 public:
  Integrator(const MotorCircuit& c, double e) : c_(c), e_(e), tau_(c.L / c.R) {}

  // Advances `i` by `T` seconds and adds the integrals to `acc`.
  void Run(Segment kind, double v, double T, double& i, CircuitStep& acc) const {
    if (T <= 0) return;
    if (kind == Segment::kFreewheel) {
      if (i == 0.0) return;  // open circuit: no current, no energy
      const double s = i > 0 ? 1.0 : -1.0;
      const double v_diode = -s * c_.u_battery;
      const double a = (v_diode - e_) / c_.R;  // asymptote
      // The diodes block a reversal: stop where the current would reach zero.
      if (a * s < 0) {
        const double t_zero = tau_ * std::log((i - a) / (0.0 - a));
        if (t_zero < T) {
          Exp(a, v_diode, t_zero, i, acc);
          i = 0.0;
          return;
        }
      }
      Exp(a, v_diode, T, i, acc);
      return;
    }
    // Driven segment with the current limit.
    const double lim = c_.i_max;
    if (std::abs(i) > lim) i = std::copysign(lim, i);  // the chopper acts at once
    const double a = (v - e_) / c_.R;
    if (std::abs(a) > lim && (std::abs(i) < lim || i * a < 0)) {
      // The current heads beyond the limit: exponential until it reaches it.
      const double level = std::copysign(lim, a);
      const double t_hit = tau_ * std::log((i - a) / (level - a));
      if (t_hit < T) {
        Exp(a, v, t_hit, i, acc);
        i = level;
        Hold(level, T - t_hit, acc);
        return;
      }
    } else if (std::abs(i) == lim && std::abs(a) > lim && i * a > 0) {
      Hold(i, T, acc);
      return;
    }
    Exp(a, v, T, i, acc);
  }

 private:
  // Free exponential toward asymptote a under terminal voltage v.
  void Exp(double a, double v, double T, double& i, CircuitStep& acc) const {
    const double E = std::exp(-T / tau_);
    const double d = i - a;
    const double one_minus_E = -std::expm1(-T / tau_);
    const double one_minus_E2 = -std::expm1(-2.0 * T / tau_);
    const double q = a * T + d * tau_ * one_minus_E;
    const double i2 = a * a * T + 2.0 * a * d * tau_ * one_minus_E + d * d * 0.5 * tau_ * one_minus_E2;
    acc.q += q;
    acc.i2 += i2;
    acc.energy_in += v * q;
    i = a + d * E;
  }
  // Current held at `level` by the chopper: terminal voltage R*level + e.
  void Hold(double level, double T, CircuitStep& acc) const {
    acc.q += level * T;
    acc.i2 += level * level * T;
    acc.energy_in += (c_.R * level + e_) * level * T;
  }

  const MotorCircuit& c_;
  double e_;
  double tau_;
};

}  // namespace

CircuitStep IntegrateCircuit(const MotorCircuit& c, double i0, double u_cmd, double e, double t0,
                             double h) {
  CircuitStep acc;
  const Integrator integ(c, e);
  const double u = std::clamp(u_cmd, -c.u_battery, c.u_battery);
  double i = i0;
  if (c.mode == BridgeMode::kBrake) {
    integ.Run(Segment::kDriven, u, h, i, acc);
    acc.i_end = i;
    return acc;
  }
  // Coast mode, resolved per PWM period k: [k T, (k + duty) T) driven at
  // sign(u) u_B, the rest of the period with the bridge open. The period index
  // is an integer so that rounding at a boundary cannot stall the loop.
  const double period = 1.0 / c.pwm_frequency;
  const double duty = std::abs(u) / c.u_battery;
  const double v_on = std::copysign(c.u_battery, u);
  const double t_end = t0 + h;
  double t = t0;
  for (long k = static_cast<long>(std::floor(t0 / period)); t < t_end; ++k) {
    const double on_end = std::min(t_end, (static_cast<double>(k) + duty) * period);
    const double off_end = std::min(t_end, static_cast<double>(k + 1) * period);
    if (t < on_end) {
      integ.Run(Segment::kDriven, v_on, on_end - t, i, acc);
      t = on_end;
    }
    if (t < off_end) {
      integ.Run(Segment::kFreewheel, 0.0, off_end - t, i, acc);
      t = off_end;
    }
    if (off_end >= t_end) break;
  }
  acc.i_end = i;
  return acc;
}

RampFactors BackEmfRampFactors(double tau, double h) {
  RampFactors f;
  if (tau <= 0) {
    f.mean = 0.5;
    f.end = 1.0;
    return f;
  }
  const double r = h / tau;
  if (r < 1e-2) {
    // Series: the closed forms cancel to the last digits for short steps.
    f.mean = r / 6 - r * r / 24 + r * r * r / 120 - r * r * r * r / 720;
    f.end = r / 2 - r * r / 6 + r * r * r / 24 - r * r * r * r / 120;
    return f;
  }
  const double one_minus_E = -std::expm1(-r);
  f.mean = 0.5 - 1.0 / r + one_minus_E / (r * r);
  f.end = 1.0 - one_minus_E / r;
  return f;
}

}  // namespace twip::plugins
