// Where the trajectory of a `twip run` scenario comes from ("trajectory",
// docs/scenarios.md) and how the PC side (Fig. 2.8) turns it into the
// firmware's 0x02 points. One representation: trajectory::Trajectory
// (trajectory/trajectory_file.h), read from a trajectory file (the
// optimizer's output, e.g. trajectory/reference/reference.csv) or made by the
// analytic figure eight of controller/reference_trajectory.h; placed by a
// rigid offset and, for long runs, with its repeatable section repeated.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "controller/reference_trajectory.h"
#include "firmware/protocol.h"
#include "trajectory/trajectory_file.h"

namespace twip::sim {

struct TrajectorySource {
  double t = 0;          // [s] the PC starts sending (point 0)
  std::string file;      // a trajectory file (resolved), or empty for the figure eight
  controller::FigureEightOptions figure_eight;  // when file is empty
  // Rigid placement: each pose rotated by offset_theta about the origin,
  // then shifted by (offset_x, offset_y); the c-model is invariant under it.
  double offset_x = 0, offset_y = 0, offset_theta = 0;  // [m, m, rad]
  int repeat = 1;        // copies of the file's repeatable section (its "# repeat_k:")
  // The experiment of thesis 5.8.5: from shift_t [s after the first point]
  // on, the PC sends every point shifted by (shift_x, shift_y); shift_t < 0:
  // no shift.
  double shift_t = -1, shift_x = 0, shift_y = 0;  // [s, m, m]
  // Whether 0x02 point n is sent shifted; point_period [s] between points
  // (firmware::kTrajectoryTicks robot ticks).
  bool Shifted(uint32_t n, double point_period) const {
    return shift_t >= 0 && point_period * n >= shift_t - 1e-9;
  }
};

// The trajectory of `s`, offset and repeated. Throws
// trajectory::TrajectoryFileError (file and line) for a bad file and
// std::invalid_argument for a repeat the file cannot do or a dt other than
// the firmware's 5 ms tick.
trajectory::Trajectory LoadTrajectory(const TrajectorySource& s);

// The rows at the points' 20 ms spacing (every firmware::kTrajectoryTicks-th
// row of a 5 ms trajectory) as 0x02 points, point n = row 4 n; the last row
// is always sent. The feedforward is the trajectory's input as it is: it
// holds the friction of the desired motion (c-model with friction), which
// the firmware's (5.72) does not compensate twice.
std::vector<firmware::TrajectoryPoint> TrajectoryPoints(const trajectory::Trajectory& t);

}  // namespace twip::sim
