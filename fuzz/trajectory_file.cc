// libFuzzer harness: bytes as a trajectory file (docs/trajectory.md) through
// trajectory::ReadTrajectoryCsv, and a read trajectory's repeatable section
// through RepeatSlice, as `twip run` and `twip trajslice` use them. Clean:
// a trajectory that keeps the reader's promises, TrajectoryFileError from the
// reader, std::invalid_argument from RepeatSlice. Anything else (another
// exception, a broken promise, a sanitizer report) aborts: a finding.
#include "trajectory/trajectory_file.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

using twip::trajectory::ReadTrajectoryCsv;
using twip::trajectory::RepeatSlice;
using twip::trajectory::Trajectory;
using twip::trajectory::TrajectoryFileError;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  Trajectory t;
  try {
    t = ReadTrajectoryCsv(in, "fuzz.csv");
  } catch (const TrajectoryFileError&) {
    return 0;
  }
  // What the reader promises of a trajectory it returns.
  if (t.rows() < 2 || t.X.rows() != 9 || t.U.rows() != 2 || t.U.cols() != t.X.cols()) std::abort();
  if (!(t.dt > 0 && t.dt <= 0.1)) std::abort();
  if (!t.X.allFinite() || !t.U.allFinite()) std::abort();
  if (t.repeat && (t.repeat->k_begin < 0 || t.repeat->k_end <= t.repeat->k_begin ||
                   t.repeat->k_end >= t.rows())) {
    std::abort();
  }
  if (t.repeat) {
    try {
      const Trajectory r = RepeatSlice(t, t.repeat->k_begin, t.repeat->k_end, 2, true,
                                       std::numeric_limits<double>::infinity());
      const int section = t.repeat->k_end - t.repeat->k_begin;
      if (r.rows() != t.rows() + section) std::abort();
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
