// Trajectory files: time, desired c-model state and feedforward input at the
// 5 ms sample time (format in docs/trajectory.md), the repeat/slice tool for
// long runs (Section 4.3: the section between two equality points repeated),
// and the power analysis of Table 3.1. No CasADi here.
#pragma once

#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "model/models.h"
#include "trajectory/problem.h"

namespace twip::trajectory {

class TrajectoryFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Trajectory {
  std::string name;
  double dt = 0.005;                   // [s]
  Eigen::MatrixXd X;                   // 9 x rows, c-model states (model/models.h order)
  Eigen::MatrixXd U;                   // 2 x rows, u[k] held over [t_k, t_k+1); last row: 0 V (rest)
  std::optional<RepeatSection> repeat;  // steps of the repeatable section, if known
  int rows() const { return static_cast<int>(X.cols()); }
};

// From an optimizer result (X 9 x (N+1), U 2 x N): the row at t_N gets the
// rest input 0 V, which the optimizer's end rate limit allows.
Trajectory MakeTrajectory(const Problem& p, const Eigen::MatrixXd& X, const Eigen::MatrixXd& U);

// The column header of the CSV, after the '#' comment lines.
inline constexpr const char* kTrajectoryColumns =
    "k,t,x_B,y_B,theta,alpha,v_alpha,v_d,v_theta,i_R,i_L,u_R,u_L";

void WriteTrajectoryCsv(const Trajectory& t, const std::string& path);
// Throws TrajectoryFileError("<file>:<line>: <what>").
Trajectory ReadTrajectoryCsv(const std::string& path);
// The same from a stream; `path` names it in messages.
Trajectory ReadTrajectoryCsv(std::istream& in, const std::string& path);

// Rows [0, k_begin) + `repeats` copies of [k_begin, k_end) + [k_end, end]
// (with keep_ends = false only the copies and the closing row k_end). The
// states at k_begin and k_end must agree to `state_tol` (equality points), so
// the joins are continuous. Throws std::invalid_argument otherwise.
Trajectory RepeatSlice(const Trajectory& t, int k_begin, int k_end, int repeats, bool keep_ends,
                       double state_tol);

// Table 3.1: RMS and maximum of the power terms and of the time derivatives
// of the energy terms (3.26)-(3.36), (3.99)-(3.103) along the trajectory's
// samples (rows with k < rows - 1, each with its held input). The
// derivatives are exact (dual numbers along the model's x_dot).
struct PowerTerm {
  std::string term, equation, component;
  double rms = 0.0, max = 0.0;  // [W]; max of the absolute value
};
struct PowerAnalysisResult {
  std::vector<PowerTerm> terms;
  // max over the samples of |P_conv - d/dt(T + V_B)| [W] with T the sum of
  // all kinetic terms including T_Corr (3.33) and T_M: the power balance of
  // docs/model.md, zero up to round-off.
  double balance_residual = 0.0;
  nlohmann::json ToJson() const;
};
PowerAnalysisResult PowerAnalysis(const Trajectory& t, const model::Params& p = {},
                                  const model::ModelOptions& o = {});

}  // namespace twip::trajectory
