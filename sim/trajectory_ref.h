// A figure-eight reference for the firmware's trajectory mode (0x02 points),
// dynamically consistent with the c-model: the PC side (Fig. 2.8) simulates
// the c-model linearized upright (3.98), ZOH at 5 ms (the model the LQR is
// designed on) with the planar kinematics (6.14), under the controller's own
// LQR chasing a carrot that runs along the lemniscate of Gerono
//   x = x0 + a sin s,  y = y0 + (a / 2) sin 2s,  ds/dt = omega (1 - exp(-t / tau)),
// and records the model's states and inputs. The feedforward of a point is
// the model's input plus the friction compensation (5.6) of the desired
// wheel speeds, so that the firmware's (5.72) form gives back the model's
// input on the desired motion. After `laps` the carrot stops and the model
// settles for `settle` seconds.
#pragma once

#include <vector>

#include "firmware/protocol.h"

namespace twip::sim {

struct FigureEightSpec {
  double t = 0;          // [s] the PC starts sending (point 0)
  double a = 1.0;        // [m] half width
  double omega = 0.4;    // [rad/s] phase rate (peak speed a omega sqrt 2)
  double tau = 1.0;      // [s] ramp of the phase rate
  double laps = 1.0;     // [-]
  double settle = 3.0;   // [s] after the carrot stops
};

// Points every 20 ms (firmware::kTrajectoryTicks ticks), starting at the pose
// (x0, y0, theta0) at rest.
std::vector<firmware::TrajectoryPoint> FigureEight(const FigureEightSpec& spec, double x0,
                                                   double y0, double theta0);

}  // namespace twip::sim
