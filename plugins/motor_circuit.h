// Exact integration of the armature circuit of a DC motor over one physics step.
//
//   L di/dt = u - R i - e,   e = k_E n_WM omega_delta   (3.67)
//
// with the back-EMF e held constant over the step (the mechanical speed changes
// little in the 0.27 ms electrical time constant, while a fine enough physics
// step to resolve L/R explicitly would cost 10x the run time). Within the step
// the solution is a sum of exponentials, integrated in closed form, including
// - the driver's current limit |i| <= i_max (DRV8835 overload protection,
//   modelled as an ideal chopper that holds the current at the limit), and
// - the H-bridge mode (Section 2.3.5): brake mode applies the PWM average
//   u = duty * u_B; coast mode is resolved per PWM period: on-phase at +-u_B,
//   off-phase with all switches open, the current recirculating through the
//   body diodes into the supply (terminal voltage -sign(i) u_B) until it reaches
//   zero, where it stays (it cannot reverse) while the terminals float at e.
//
// Pure functions, no MuJoCo: used by the dcmotor plugin and tested on their own.
#pragma once

namespace twip::plugins {

enum class BridgeMode { kBrake, kCoast };

struct MotorCircuit {
  double R = 1.5;             // [Ohm] armature resistance
  double L = 4e-4;            // [H] armature inductance
  double i_max = 3.0;         // [A] driver current limit
  double u_battery = 7.4;     // [V] supply voltage; the command is clamped to +-u_battery
  BridgeMode mode = BridgeMode::kBrake;
  double pwm_frequency = 6000.0;  // [Hz] PWM frequency, used in coast mode
};

// Integrals of one step of length h that starts at time t0 with current i0.
struct CircuitStep {
  double i_end = 0;      // [A] current at t0 + h
  double q = 0;          // [C] integral of i dt (charge); i_avg = q / h
  double i2 = 0;         // [A^2 s] integral of i^2 dt (resistive loss / R)
  double energy_in = 0;  // [J] integral of u_terminal * i dt, energy delivered by the bridge
};

// u_cmd: commanded terminal voltage [V] (clamped to +-u_battery; in coast mode
// duty = |u_cmd| / u_battery and the direction is sign(u_cmd)); e: back-EMF [V];
// t0 only sets the PWM phase in coast mode (PWM periods start at t = k / f).
CircuitStep IntegrateCircuit(const MotorCircuit& c, double i0, double u_cmd, double e, double t0,
                             double h);

// How a back-EMF that ramps linearly over a step, e(t) = e0 + (e1 - e0) t / h
// (the wheel speed changing steadily within the step), moves the step's
// currents, for the driven circuit without the current limit:
//   mean current = that of the constant e0 - mean * (e1 - e0) / R
//   end current  = that of the constant e0 - end * (e1 - e0) / R
// With r = h / tau, tau = L / R, E = exp(-r):
//   mean = 1/2 - 1/r + (1 - E) / r^2,  end = 1 - (1 - E) / r
// (1/2 and 1 for L = 0; r/6 and r/2 for h << tau). A constant back-EMF e
// instead of e0 moves them by -(1 - 1/r (1 - E)) (e - e0) / R and -(1 - E) (e - e0) / R.
struct RampFactors {
  double mean = 0;
  double end = 0;
};
RampFactors BackEmfRampFactors(double tau, double h);

}  // namespace twip::plugins
