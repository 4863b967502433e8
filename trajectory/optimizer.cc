#include "trajectory/optimizer.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>

#include <casadi/casadi.hpp>
#include <casadi/config.h>

#include "trajectory/symbolic.h"

namespace twip::trajectory {

namespace {

using casadi::DM;
using casadi::MX;
using casadi::Slice;

constexpr double kInf = std::numeric_limits<double>::infinity();

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Index of x[k](i) and u[k](j) in w = (x[0], u[0], ..., x[N-1], u[N-1], x[N]).
struct Layout {
  int nx, nu, N;
  int X(int k, int i) const { return k * (nx + nu) + i; }
  int U(int k, int j) const { return k * (nx + nu) + nx + j; }
  int size() const { return (nx + nu) * N + nx; }
};

void Fix(std::vector<double>& lb, std::vector<double>& ub, int idx, double value) {
  lb[idx] = ub[idx] = value;
}

void Bound(std::vector<double>& lb, std::vector<double>& ub, int idx, double limit) {
  lb[idx] = std::max(lb[idx], -limit);
  ub[idx] = std::min(ub[idx], limit);
}

casadi::Dict IpoptOptions(const SolverSettings& s, const SolveOptions& o, nlohmann::json* record) {
  casadi::Dict d;
  d["ipopt.tol"] = s.tol;
  d["ipopt.constr_viol_tol"] = s.constr_viol_tol;
  d["ipopt.max_iter"] = s.max_iter;
  d["ipopt.fixed_variable_treatment"] = s.fixed_variable_treatment;
  d["ipopt.linear_solver"] = s.linear_solver;
  d["ipopt.hessian_approximation"] = std::string("exact");
  d["ipopt.print_level"] = o.print_level;
  d["ipopt.print_frequency_iter"] = o.print_frequency_iter;
  d["ipopt.sb"] = std::string("yes");
  d["print_time"] = false;
  d["expand"] = s.expand;
  if (record) {
    *record = nlohmann::json{{"solver", "ipopt (CasADi nlpsol)"},
                             {"casadi_version", CASADI_VERSION_STRING},
                             {"ipopt.tol", s.tol},
                             {"ipopt.constr_viol_tol", s.constr_viol_tol},
                             {"ipopt.max_iter", s.max_iter},
                             {"ipopt.fixed_variable_treatment", s.fixed_variable_treatment},
                             {"ipopt.linear_solver", s.linear_solver},
                             {"ipopt.hessian_approximation", "exact"},
                             {"expand", s.expand},
                             {"derivatives", "CasADi AD of the SX step function (exact, sparse)"}};
  }
  return d;
}

StageResult SolveStage(ModelKind kind, const Problem& pb, const SolveOptions& so,
                       const Eigen::MatrixXd* X0, const Eigen::MatrixXd* U0,
                       const std::string& init_name) {
  const auto t_setup = std::chrono::steady_clock::now();
  const bool c = kind == ModelKind::kC;
  const Discretization& d = c ? pb.c_scheme : pb.g_scheme;
  const Layout L{c ? model::CModel::kStates : model::GModel::kStates, 2, pb.steps};
  const int nx = L.nx, nu = L.nu, N = L.N;
  const TrajectoryLimits& lim = pb.limits;
  const model::Params& prm = so.params;

  const casadi::Function step =
      MakeStepFunction(kind, prm, so.model_options, d.scheme, d.substeps, pb.dt);
  const casadi::Function steps = step.map(N, "serial");

  const MX w = MX::sym("w", L.size());
  const MX V = reshape(w(Slice(0, (nx + nu) * N)), nx + nu, N);
  const MX Xk = V(Slice(0, nx), Slice());
  const MX Uk = V(Slice(nx, nx + nu), Slice());
  const MX xN = w(Slice((nx + nu) * N, L.size()));
  const MX X_next = horzcat(Xk(Slice(), Slice(1, N)), xN);
  const std::vector<MX> r = steps(std::vector<MX>{Xk, Uk});
  const MX J = sum2(r[1]);  // (4.4): sum of e[k+1]

  std::vector<MX> g;
  std::vector<double> lbg, ubg;
  auto add = [&](const MX& expr, double lo, double hi) {
    g.push_back(vec(expr));
    lbg.insert(lbg.end(), expr.numel(), lo);
    ubg.insert(ubg.end(), expr.numel(), hi);
  };
  add(r[0] - X_next, 0.0, 0.0);  // discrete dynamics
  // (c-ii): |u[k] - u[k-1]| <= du_max dt, with the rest input 0 V at both ends.
  const double du = lim.du_max_per_s * pb.dt;
  const MX zero_col = MX::zeros(nu, 1);
  add(horzcat(Uk, zero_col) - horzcat(zero_col, Uk), -du, du);
  for (const EqualityGroup& grp : pb.equality) {
    auto state_at = [&](int k) { return k < N ? Xk(Slice(), k) : xN; };
    for (size_t j = 1; j < grp.k.size(); ++j) add(state_at(grp.k[0]) - state_at(grp.k[j]), 0.0, 0.0);
  }
  if (!c) {
    // (c-iii) with the static currents (3.68) of the g-model.
    const casadi::SX xs = casadi::SX::sym("x", nx), us = casadi::SX::sym("u", nu);
    const casadi::Function currents("g_currents", {xs, us}, {GStaticCurrentsSx(prm, xs, us)});
    add(currents.map(N, "serial")(std::vector<MX>{Xk, Uk})[0], -lim.i_max, lim.i_max);
  }

  std::vector<double> lbw(L.size(), -kInf), ubw(L.size(), kInf);
  for (int k = 0; k < N; ++k) {
    Bound(lbw, ubw, L.U(k, 0), lim.u_max);  // (c-i)
    Bound(lbw, ubw, L.U(k, 1), lim.u_max);
  }
  for (int k = 0; k <= N; ++k) {
    if (c) {
      Bound(lbw, ubw, L.X(k, model::CModel::kAlpha), lim.alpha_max);  // (c-iv)
      Bound(lbw, ubw, L.X(k, model::CModel::kVTheta), lim.v_theta_max);  // (c-v)
      Bound(lbw, ubw, L.X(k, model::CModel::kIR), lim.i_max);  // (c-iii)
      Bound(lbw, ubw, L.X(k, model::CModel::kIL), lim.i_max);
    } else {
      Bound(lbw, ubw, L.X(k, model::GModel::kVTheta), lim.v_theta_max);
    }
  }
  // Fixed initial and final states (the g-model takes the c-states' pose and speeds).
  auto fix_state = [&](int k, const model::CModel::State& xc) {
    if (c) {
      for (int i = 0; i < nx; ++i) Fix(lbw, ubw, L.X(k, i), xc(i));
    } else {
      using C = model::CModel;
      using G = model::GModel;
      Fix(lbw, ubw, L.X(k, G::kXB), xc(C::kXB));
      Fix(lbw, ubw, L.X(k, G::kYB), xc(C::kYB));
      Fix(lbw, ubw, L.X(k, G::kTheta), xc(C::kTheta));
      Fix(lbw, ubw, L.X(k, G::kVD), xc(C::kVD));
      Fix(lbw, ubw, L.X(k, G::kVTheta), xc(C::kVTheta));
    }
  };
  fix_state(0, pb.initial);
  fix_state(N, pb.final);
  for (const Checkpoint& cp : pb.checkpoints) {  // x_B, y_B, theta are entries 0..2 in both models
    Fix(lbw, ubw, L.X(cp.k, 0), cp.x_B);
    Fix(lbw, ubw, L.X(cp.k, 1), cp.y_B);
    Fix(lbw, ubw, L.X(cp.k, 2), cp.theta);
  }

  std::vector<double> w0(L.size(), 0.0);
  if (X0) {
    if (X0->rows() != nx || X0->cols() != N + 1) throw std::invalid_argument("SolveStage: X0 shape");
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < nx; ++i) w0[L.X(k, i)] = (*X0)(i, k);
  }
  if (U0) {
    if (U0->rows() != nu || U0->cols() != N) throw std::invalid_argument("SolveStage: U0 shape");
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < nu; ++j) w0[L.U(k, j)] = (*U0)(j, k);
  }

  StageResult out;
  const casadi::Dict opts = IpoptOptions(pb.solver, so, &out.solver_options);
  const MX G = vertcat(g);
  const casadi::Function solver =
      casadi::nlpsol(std::string(c ? "c" : "g") + "_stage", "ipopt", {{"x", w}, {"f", J}, {"g", G}},
                     opts);
  StageReport& rep = out.report;
  rep.model = c ? "c" : "g";
  rep.scheme = SchemeName(d.scheme) + "x" + std::to_string(d.substeps);
  rep.initialization = init_name;
  rep.variables = L.size();
  rep.constraints = static_cast<int>(lbg.size());
  rep.setup_seconds = Seconds(t_setup);

  const auto t_solve = std::chrono::steady_clock::now();
  const casadi::DMDict res = solver(casadi::DMDict{
      {"x0", DM(w0)}, {"lbx", DM(lbw)}, {"ubx", DM(ubw)}, {"lbg", DM(lbg)}, {"ubg", DM(ubg)}});
  rep.solve_seconds = Seconds(t_solve);

  const casadi::Dict stats = solver.stats();
  rep.success = stats.at("success").as_bool();
  rep.status = stats.at("return_status").as_string();
  rep.iterations = static_cast<int>(stats.at("iter_count").as_int());
  const casadi::Dict iters = stats.at("iterations").as_dict();
  const std::vector<double> inf_pr = iters.at("inf_pr").as_double_vector();
  const std::vector<double> inf_du = iters.at("inf_du").as_double_vector();
  if (!inf_pr.empty()) rep.primal_infeasibility = inf_pr.back();
  if (!inf_du.empty()) rep.dual_infeasibility = inf_du.back();
  rep.objective = static_cast<double>(res.at("f"));

  const std::vector<double> wopt = std::vector<double>(res.at("x"));
  out.X.resize(nx, N + 1);
  out.U.resize(nu, N);
  for (int k = 0; k <= N; ++k)
    for (int i = 0; i < nx; ++i) out.X(i, k) = wopt[L.X(k, i)];
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < nu; ++j) out.U(j, k) = wopt[L.U(k, j)];

  if (so.log) {
    *so.log << "trajopt: " << rep.model << "-model stage (" << rep.scheme << ", start "
            << rep.initialization << "): " << rep.status << ", " << rep.iterations
            << " iterations, J = " << rep.objective << " J, inf_pr = " << rep.primal_infeasibility
            << ", inf_du = " << rep.dual_infeasibility << ", setup " << rep.setup_seconds
            << " s, solve " << rep.solve_seconds << " s (" << rep.variables << " variables, "
            << rep.constraints << " constraints)\n";
  }
  return out;
}

}  // namespace

nlohmann::json StageReport::ToJson() const {
  return {{"model", model},
          {"scheme", scheme},
          {"initialization", initialization},
          {"variables", variables},
          {"constraints", constraints},
          {"iterations", iterations},
          {"objective_J", objective},
          {"primal_infeasibility", primal_infeasibility},
          {"dual_infeasibility", dual_infeasibility},
          {"status", status},
          {"success", success},
          {"setup_seconds", setup_seconds},
          {"solve_seconds", solve_seconds}};
}

StageResult SolveGStage(const Problem& p, const SolveOptions& o) {
  return SolveStage(ModelKind::kG, p, o, nullptr, nullptr, "zero");
}

StageResult SolveCStage(const Problem& p, const SolveOptions& o, const Eigen::MatrixXd* X0,
                        const Eigen::MatrixXd* U0, const std::string& init_name) {
  return SolveStage(ModelKind::kC, p, o, X0, U0, init_name);
}

void CGuessFromG(const Problem& p, const model::Params& params, const StageResult& g,
                 Eigen::MatrixXd* X0, Eigen::MatrixXd* U0) {
  using C = model::CModel;
  using G = model::GModel;
  const int N = p.steps;
  X0->setZero(C::kStates, N + 1);
  *U0 = g.U;
  for (int k = 0; k <= N; ++k) {
    const double v_d = g.X(G::kVD, k), v_theta = g.X(G::kVTheta, k);
    (*X0)(C::kXB, k) = g.X(G::kXB, k);
    (*X0)(C::kYB, k) = g.X(G::kYB, k);
    (*X0)(C::kTheta, k) = g.X(G::kTheta, k);
    (*X0)(C::kVD, k) = v_d;
    (*X0)(C::kVTheta, k) = v_theta;
    const Eigen::Vector2d u = g.U.col(std::min(k, N - 1));
    (*X0)(C::kIR, k) = model::StaticCurrent(params, u(0), model::OmegaDeltaR(params, 0.0, v_d, v_theta));
    (*X0)(C::kIL, k) = model::StaticCurrent(params, u(1), model::OmegaDeltaL(params, 0.0, v_d, v_theta));
  }
}

Solution Solve(const Problem& p, const SolveOptions& o) {
  Solution s;
  StageResult cres;
  if (o.init == Initialization::kGModel) {
    const StageResult gres = SolveGStage(p, o);
    s.stages.push_back(gres.report);
    Eigen::MatrixXd X0, U0;
    CGuessFromG(p, o.params, gres, &X0, &U0);
    cres = SolveCStage(p, o, &X0, &U0, "g-model");
  } else {
    cres = SolveCStage(p, o, nullptr, nullptr, "zero");
  }
  s.stages.push_back(cres.report);
  s.X = cres.X;
  s.U = cres.U;
  s.solver_options = cres.solver_options;
  return s;
}

}  // namespace twip::trajectory
