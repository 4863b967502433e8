#include "trajectory/trajectory_file.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "model/dual.h"
#include "model/energy.h"
#include "model/lagrange.h"

namespace twip::trajectory {

namespace {
constexpr int kNx = model::CModel::kStates;
constexpr const char* kMagic = "# twip trajectory 1";
}  // namespace

Trajectory MakeTrajectory(const Problem& p, const Eigen::MatrixXd& X, const Eigen::MatrixXd& U) {
  if (X.rows() != kNx || U.rows() != 2 || X.cols() != U.cols() + 1) {
    throw std::invalid_argument("MakeTrajectory: X must be 9 x (N+1), U 2 x N");
  }
  Trajectory t;
  t.name = p.name;
  t.dt = p.dt;
  t.X = X;
  t.U = Eigen::MatrixXd::Zero(2, X.cols());
  t.U.leftCols(U.cols()) = U;
  t.repeat = p.repeat;
  return t;
}

void WriteTrajectoryCsv(const Trajectory& t, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw TrajectoryFileError(path + ": cannot write");
  out << kMagic << "\n";
  out << "# name: " << t.name << "\n";
  out << "# dt_s: " << std::setprecision(17) << t.dt << "\n";
  if (t.repeat) {
    out << "# repeat_k: " << t.repeat->k_begin << " " << t.repeat->k_end << "\n";
  }
  out << kTrajectoryColumns << "\n";
  out << std::setprecision(17);
  for (int k = 0; k < t.rows(); ++k) {
    out << k << "," << k * t.dt;
    for (int i = 0; i < kNx; ++i) out << "," << t.X(i, k);
    out << "," << t.U(0, k) << "," << t.U(1, k) << "\n";
  }
  if (!out) throw TrajectoryFileError(path + ": write failed");
}

Trajectory ReadTrajectoryCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TrajectoryFileError(path + ": cannot open the file");
  return ReadTrajectoryCsv(in, path);
}

Trajectory ReadTrajectoryCsv(std::istream& in, const std::string& path) {
  auto fail = [&](int line, const std::string& what) {
    throw TrajectoryFileError(path + ":" + std::to_string(line) + ": " + what);
  };
  Trajectory t;
  std::string line;
  int n = 0;
  bool header = false;
  std::vector<std::array<double, kNx + 2>> rows;
  static const char* const kNames[] = {"k", "t", "x_B", "y_B", "theta", "alpha", "v_alpha",
                                       "v_d", "v_theta", "i_R", "i_L", "u_R", "u_L"};
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n == 1 && line != kMagic) fail(n, std::string("not a trajectory file (expected '") + kMagic + "')");
    if (line.empty()) continue;
    if (line[0] == '#') {
      std::istringstream s(line.substr(1));
      std::string key;
      s >> key;
      if (key == "name:") {
        std::getline(s >> std::ws, t.name);
      } else if (key == "dt_s:") {
        if (header) fail(n, "the '# dt_s:' line must come before the column header");
        if (!(s >> t.dt) || !(t.dt > 0.0 && t.dt <= 0.1)) fail(n, "dt_s must be a number in (0, 0.1] s");
      } else if (key == "repeat_k:") {
        RepeatSection r;
        if (!(s >> r.k_begin >> r.k_end) || r.k_begin < 0 || r.k_end <= r.k_begin)
          fail(n, "repeat_k needs two ascending steps, the first 0 or later");
        t.repeat = r;
      }
      continue;
    }
    if (!header) {
      if (line != kTrajectoryColumns) fail(n, std::string("expected the header '") + kTrajectoryColumns + "'");
      header = true;
      continue;
    }
    std::istringstream s(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(s, cell, ',')) {
      if (v.size() >= kNx + 4) fail(n, "more than the " + std::to_string(kNx + 4) + " columns of the header");
      const std::string field = kNames[v.size()];
      try {
        size_t used = 0;
        v.push_back(std::stod(cell, &used));
        if (used != cell.size() || !std::isfinite(v.back())) throw std::invalid_argument(cell);
      } catch (const std::exception&) {
        fail(n, "field " + field + ": not a finite number: '" + cell + "'");
      }
    }
    if (v.size() != kNx + 4)
      fail(n, "expected " + std::to_string(kNx + 4) + " columns (" + kTrajectoryColumns +
                  "), found " + std::to_string(v.size()));
    if (v[0] != static_cast<double>(rows.size()))
      fail(n, "field k: must count 0, 1, 2, ... (found " + std::to_string(v[0]) + " where " +
                  std::to_string(rows.size()) + " belongs)");
    if (std::abs(v[1] - v[0] * t.dt) > 1e-6 * std::max(1.0, std::abs(v[1])))
      fail(n, "field t: must be k * dt_s (" + std::to_string(v[0] * t.dt) + " s), found " + std::to_string(v[1]));
    std::array<double, kNx + 2> r;
    std::copy(v.begin() + 2, v.end(), r.begin());
    rows.push_back(r);
  }
  if (!header) fail(n, "no column header");
  if (rows.size() < 2) fail(n, "fewer than two rows");
  t.X.resize(kNx, rows.size());
  t.U.resize(2, rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    for (int i = 0; i < kNx; ++i) t.X(i, k) = rows[k][i];
    t.U(0, k) = rows[k][kNx];
    t.U(1, k) = rows[k][kNx + 1];
  }
  if (t.repeat && t.repeat->k_end >= t.rows()) fail(n, "repeat_k beyond the last row");
  return t;
}

Trajectory RepeatSlice(const Trajectory& t, int k_begin, int k_end, int repeats, bool keep_ends,
                       double state_tol) {
  if (k_begin < 0 || k_end >= t.rows() || k_end <= k_begin) {
    throw std::invalid_argument("trajslice: need 0 <= from < to <= last row (" +
                                std::to_string(t.rows() - 1) + "), got " +
                                std::to_string(k_begin) + ", " + std::to_string(k_end));
  }
  if (repeats < 1) throw std::invalid_argument("trajslice: repeats must be >= 1");
  const double gap = (t.X.col(k_begin) - t.X.col(k_end)).cwiseAbs().maxCoeff();
  if (repeats > 1 && gap > state_tol) {
    std::ostringstream s;
    s << "trajslice: the states at steps " << k_begin << " and " << k_end << " differ by " << gap
      << " (more than " << state_tol << "); only a section between equality points can repeat";
    throw std::invalid_argument(s.str());
  }
  const int len = k_end - k_begin;
  const int head = keep_ends ? k_begin : 0;
  const int tail = keep_ends ? t.rows() - k_end : 1;
  Trajectory out;
  out.name = t.name + (keep_ends ? "" : " (section)") +
             (repeats > 1 ? " x" + std::to_string(repeats) : "");
  out.dt = t.dt;
  out.X.resize(kNx, head + repeats * len + tail);
  out.U.resize(2, out.X.cols());
  int c = 0;
  auto copy = [&](int from, int count) {
    out.X.middleCols(c, count) = t.X.middleCols(from, count);
    out.U.middleCols(c, count) = t.U.middleCols(from, count);
    c += count;
  };
  if (keep_ends) copy(0, k_begin);
  for (int r = 0; r < repeats; ++r) copy(k_begin, len);
  copy(k_end, tail);
  if (keep_ends) out.repeat = RepeatSection{k_begin, k_begin + len};
  return out;
}

PowerAnalysisResult PowerAnalysis(const Trajectory& t, const model::Params& p,
                                  const model::ModelOptions& o) {
  using C = model::CModel;
  using D = model::Dual<double>;
  namespace gq = model::gq;
  const C m(p, o);
  std::vector<PowerTerm> terms = {
      {"P_in", "(3.99)", "input"},
      {"dV_M,el/dt", "(3.103)", "motor"},
      {"P_diss,fric", "(3.100)", "friction"},
      {"P_diss,res", "(3.101)", "resistance"},
      {"P_conv", "(3.102)", "converted"},
      {"dT_W/dt", "(3.27)", "wheels rotational"},
      {"dT_G/dt", "(3.31)", "motor rotational"},
      {"dT_B/dt", "(3.26)", "body translational"},
      {"dT_G/dt", "(3.31)", "gears rotational"},
      {"dT_W/dt", "(3.27)", "wheels translational"},
      {"dT_B/dt", "(3.26)", "body rotational"},
      {"dV_B/dt", "(3.34)", "body"},
      {"dT_M/dt", "(3.35)", "inductance"},
      {"dT_Corr/dt", "(3.33)", "rotor/gear correction"},
  };
  PowerAnalysisResult result;
  const int n = t.rows() - 1;
  std::vector<double> sum_sq(terms.size(), 0.0);
  for (int k = 0; k < n; ++k) {
    const C::State x = t.X.col(k);
    const Eigen::Vector2d u = t.U.col(k);
    const C::State xdot = m.Derivative(x, u);
    const Eigen::Matrix<double, 5, 1> nu = x.segment<5>(C::kVAlpha);
    const Eigen::Matrix<double, 5, 1> nu_dot = xdot.segment<5>(C::kVAlpha);
    const Eigen::Matrix<double, 8, 5> S = model::SelectionMatrix(p, x(C::kTheta));
    const model::Vector8d dq = S * nu;
    const model::Vector8d ddq = S * nu_dot + model::SelectionMatrixDot(p, x(C::kTheta), x(C::kVTheta)) * nu;
    std::array<D, gq::kSize> qd, dqd;
    const std::array<double, gq::kSize> q0 = {x(C::kXB), x(C::kYB), x(C::kTheta), x(C::kAlpha),
                                              0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < gq::kSize; ++i) {
      qd[i] = D(q0[i], dq(i));
      dqd[i] = D(dq(i), ddq(i));
    }
    const model::EnergyTerms<D> e = model::ComputeEnergyTerms(p, qd, dqd);
    const double wR = model::OmegaDeltaR(p, x(C::kVAlpha), x(C::kVD), x(C::kVTheta));
    const double wL = model::OmegaDeltaL(p, x(C::kVAlpha), x(C::kVD), x(C::kVTheta));
    const double p_in = m.InputPower(x, u);
    const double p_fric = m.FrictionLoss(x);
    const double p_res = m.ResistiveLoss(x);
    const double v = p.k_E * p.n_WM * (wR * x(C::kIR) + wL * x(C::kIL));  // (3.103)
    const double values[] = {p_in,           v,           p_fric,        p_res,
                             p_in - p_fric - p_res,       e.T_W_rot.d,   e.T_G_motor.d,
                             e.T_B_trans.d,  e.T_G_gear.d, e.T_W_trans.d, e.T_B_rot.d,
                             e.V_B.d,        e.T_M.d,      e.T_Corr.d};
    const double stored_rate = e.T().d + e.V_B.d;
    result.balance_residual =
        std::max(result.balance_residual, std::abs(p_in - p_fric - p_res - stored_rate));
    for (size_t i = 0; i < terms.size(); ++i) {
      sum_sq[i] += values[i] * values[i];
      terms[i].max = std::max(terms[i].max, std::abs(values[i]));
    }
  }
  for (size_t i = 0; i < terms.size(); ++i) terms[i].rms = std::sqrt(sum_sq[i] / std::max(n, 1));
  result.terms = terms;
  return result;
}

nlohmann::json PowerAnalysisResult::ToJson() const {
  nlohmann::json a = nlohmann::json::array();
  for (const PowerTerm& t : terms) {
    a.push_back({{"term", t.term},
                 {"equation", t.equation},
                 {"component", t.component},
                 {"rms_W", t.rms},
                 {"max_W", t.max}});
  }
  return {{"terms", a}, {"balance_residual_W", balance_residual}};
}

}  // namespace twip::trajectory
