#include "sim/trajectory_ref.h"

#include <cmath>
#include <stdexcept>

#include "controller/design.h"

namespace twip::sim {

namespace {
using C = model::CModel;
}

trajectory::Trajectory LoadTrajectory(const TrajectorySource& s) {
  trajectory::Trajectory t = s.file.empty()
                                 ? controller::GenerateFigureEight(controller::DesignController(),
                                                                   s.figure_eight)
                                 : trajectory::ReadTrajectoryCsv(s.file);
  const double tick = 0.005;  // the firmware's nominal step: a row per tick
  if (std::abs(t.dt - tick) > 1e-9)
    throw std::invalid_argument(s.file + ": dt_s is " + std::to_string(t.dt) +
                                " s; the firmware's points need rows at its 5 ms tick");
  if (s.repeat > 1) {
    if (!t.repeat)
      throw std::invalid_argument(s.file + ": has no '# repeat_k:' section to repeat");
    t = trajectory::RepeatSlice(t, t.repeat->k_begin, t.repeat->k_end, s.repeat,
                                /*keep_ends=*/true, 1e-6);
  }
  if (s.offset_x != 0 || s.offset_y != 0 || s.offset_theta != 0) {
    const double c = std::cos(s.offset_theta), sn = std::sin(s.offset_theta);
    for (int k = 0; k < t.rows(); ++k) {
      const double x = t.X(C::kXB, k), y = t.X(C::kYB, k);
      t.X(C::kXB, k) = s.offset_x + c * x - sn * y;
      t.X(C::kYB, k) = s.offset_y + sn * x + c * y;
      t.X(C::kTheta, k) += s.offset_theta;
    }
  }
  return t;
}

std::vector<firmware::TrajectoryPoint> TrajectoryPoints(const trajectory::Trajectory& t) {
  std::vector<firmware::TrajectoryPoint> out;
  const int step = static_cast<int>(firmware::kTrajectoryTicks);
  for (int k = 0; k < t.rows(); k += step) {
    // The last point is the last row (a trajectory's end state), even off the grid.
    const int row = (k + step >= t.rows()) ? t.rows() - 1 : k;
    firmware::TrajectoryPoint p;
    p.n = static_cast<uint32_t>(out.size());
    p.x = static_cast<float>(t.X(C::kXB, row));
    p.y = static_cast<float>(t.X(C::kYB, row));
    p.theta = static_cast<float>(t.X(C::kTheta, row));
    p.alpha = static_cast<float>(t.X(C::kAlpha, row));
    p.v_alpha = static_cast<float>(t.X(C::kVAlpha, row));
    p.v_d = static_cast<float>(t.X(C::kVD, row));
    p.v_theta = static_cast<float>(t.X(C::kVTheta, row));
    p.i_R = static_cast<float>(t.X(C::kIR, row));
    p.i_L = static_cast<float>(t.X(C::kIL, row));
    p.u_R = static_cast<float>(t.U(0, row));
    p.u_L = static_cast<float>(t.U(1, row));
    out.push_back(p);
  }
  return out;
}

}  // namespace twip::sim
