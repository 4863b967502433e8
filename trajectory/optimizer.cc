#include "trajectory/optimizer.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>

#include <sys/resource.h>

#include <casadi/casadi.hpp>
#include <casadi/config.h>

#include "trajectory/nlp.h"
#include "trajectory/symbolic.h"

namespace twip::trajectory {

namespace {

using casadi::DM;
// User + system CPU seconds of this process so far.
double ProcessCpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
  for (const auto& [key, value] : s.ipopt.items()) {
    if (value.is_number_integer()) {
      d["ipopt." + key] = value.get<int>();
    } else if (value.is_number()) {
      d["ipopt." + key] = value.get<double>();
    } else {
      d["ipopt." + key] = value.get<std::string>();
    }
  }
  if (record) {
    *record = nlohmann::json{{"solver", "ipopt (CasADi nlpsol)"},
                             {"casadi_version", CASADI_VERSION_STRING},
                             {"ipopt.tol", s.tol},
                             {"ipopt.constr_viol_tol", s.constr_viol_tol},
                             {"ipopt.max_iter", s.max_iter},
                             {"ipopt.fixed_variable_treatment", s.fixed_variable_treatment},
                             {"ipopt.linear_solver", s.linear_solver},
                             {"ipopt.hessian_approximation", "exact"},
                             {"ipopt.other", s.ipopt},
                             {"derivatives",
                              "exact: per-step SX Hessian and Jacobian blocks by CasADi AD, mapped "
                              "over the steps (trajectory/nlp.h)"}};
  }
  return d;
}

StageResult SolveStage(ModelKind kind, const Problem& pb, const SolveOptions& so,
                       const Eigen::MatrixXd* X0, const Eigen::MatrixXd* U0,
                       const std::string& init_name) {
  const auto t_setup = std::chrono::steady_clock::now();
  const bool c = kind == ModelKind::kC;
  bool compiled = false;
  const StageNlp nlp = BuildStageNlp(kind, pb, so.params, so.model_options, so.jit, &compiled, so.log);
  const Layout& L = nlp.layout;
  const int nx = L.nx, nu = L.nu, N = L.N;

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
  casadi::Dict opts = IpoptOptions(pb.solver, so, &out.solver_options);
  // The per-step derivatives of trajectory/nlp.h instead of CasADi's
  // derivatives of the whole graph.
  opts["grad_f"] = nlp.grad_f;
  opts["jac_g"] = nlp.jac_g;
  opts["hess_lag"] = nlp.hess_lag;
  const casadi::Function solver = casadi::nlpsol(
      std::string(c ? "c" : "g") + "_stage", "ipopt", {{"x", nlp.w}, {"f", nlp.f}, {"g", nlp.g}}, opts);
  StageReport& rep = out.report;
  rep.model = c ? "c" : "g";
  rep.scheme = nlp.scheme;
  rep.compiled = compiled;
  rep.initialization = init_name;
  rep.variables = L.size();
  rep.constraints = static_cast<int>(nlp.lbg.size());
  rep.setup_seconds = Seconds(t_setup);

  const auto t_solve = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  const casadi::DMDict res = solver(casadi::DMDict{
      {"x0", DM(w0)}, {"lbx", DM(nlp.lbw)}, {"ubx", DM(nlp.ubw)}, {"lbg", DM(nlp.lbg)}, {"ubg", DM(nlp.ubg)}});
  rep.solve_seconds = Seconds(t_solve);
  rep.solve_cpu_seconds = ProcessCpuSeconds() - cpu0;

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
  // Wall time inside the derivative functions (CasADi's per-function timers).
  auto t_wall = [&stats](const std::string& fn) {
    const auto it = stats.find("t_wall_" + fn);
    return it == stats.end() ? 0.0 : it->second.as_double();
  };
  rep.hessian_seconds = t_wall("nlp_hess_l");
  rep.jacobian_seconds = t_wall("nlp_jac_g") + t_wall("nlp_grad_f");
  rep.function_seconds = t_wall("nlp_f") + t_wall("nlp_g");
  // CPU time inside the functions (CasADi's t_proc_ timers, clock()).
  auto t_proc = [&stats](const std::string& fn) {
    const auto it = stats.find("t_proc_" + fn);
    return it == stats.end() ? 0.0 : it->second.as_double();
  };
  rep.functions_cpu_seconds = t_proc("nlp_hess_l") + t_proc("nlp_jac_g") + t_proc("nlp_grad_f") +
                              t_proc("nlp_f") + t_proc("nlp_g");
  if (const auto it = stats.find("n_call_nlp_hess_l"); it != stats.end()) {
    rep.hessian_evaluations = static_cast<int>(it->second.as_int());
  }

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
            << " s, solve " << rep.solve_seconds << " s wall, " << rep.solve_cpu_seconds
            << " s CPU (" << rep.functions_cpu_seconds << " s CPU in f, g and derivatives; Hessian "
            << rep.hessian_seconds
            << " s, Jacobians " << rep.jacobian_seconds << " s, functions " << rep.function_seconds
            << " s wall; " << rep.variables << " variables, "
            << rep.constraints << " constraints)\n";
  }
  return out;
}

}  // namespace

std::string DefaultJitDir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) {
    return std::string(x) + "/twip/trajopt-jit";
  }
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/twip/trajopt-jit";
  return "/tmp/twip-trajopt-jit";
}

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
          {"solve_seconds", solve_seconds},
          {"hessian_seconds", hessian_seconds},
          {"jacobian_seconds", jacobian_seconds},
          {"function_seconds", function_seconds},
          {"solve_cpu_seconds", solve_cpu_seconds},
          {"functions_cpu_seconds", functions_cpu_seconds},
          {"hessian_evaluations", hessian_evaluations},
          {"compiled", compiled}};
}

void GGuessFromCheckpoints(const Problem& p, Eigen::MatrixXd* X0) {
  using G = model::GModel;
  using C = model::CModel;
  struct Pose {
    int k;
    double x, y, theta;
  };
  std::vector<Pose> poses{{0, p.initial(C::kXB), p.initial(C::kYB), p.initial(C::kTheta)}};
  for (const Checkpoint& c : p.checkpoints) poses.push_back({c.k, c.x_B, c.y_B, c.theta});
  poses.push_back({p.steps, p.final(C::kXB), p.final(C::kYB), p.final(C::kTheta)});
  // An equality point without a pose of its own takes the pose of a member
  // of its group that has one (so a repeated section, such as the second
  // eight of the reference, starts from the first one's headings).
  for (const EqualityGroup& g : p.equality) {
    const Pose* known = nullptr;
    for (int k : g.k) {
      for (const Pose& q : poses) {
        if (q.k == k) known = &q;
      }
      if (known) break;
    }
    if (!known) continue;
    const Pose copy = *known;
    for (int k : g.k) {
      const bool has = std::any_of(poses.begin(), poses.end(), [k](const Pose& q) { return q.k == k; });
      if (!has) poses.push_back({k, copy.x, copy.y, copy.theta});
    }
  }
  std::sort(poses.begin(), poses.end(), [](const Pose& a, const Pose& b) { return a.k < b.k; });
  X0->setZero(G::kStates, p.steps + 1);
  for (size_t s = 0; s + 1 < poses.size(); ++s) {
    const Pose& a = poses[s];
    const Pose& b = poses[s + 1];
    const double T = (b.k - a.k) * p.dt;
    const double vx = (b.x - a.x) / T, vy = (b.y - a.y) / T, w = (b.theta - a.theta) / T;
    for (int k = a.k; k <= b.k; ++k) {
      const double f = b.k > a.k ? double(k - a.k) / (b.k - a.k) : 0.0;
      const double theta = a.theta + f * (b.theta - a.theta);
      (*X0)(G::kXB, k) = a.x + f * (b.x - a.x);
      (*X0)(G::kYB, k) = a.y + f * (b.y - a.y);
      (*X0)(G::kTheta, k) = theta;
      // The segment's velocity along the heading (negative when backing up).
      (*X0)(G::kVD, k) = vx * std::cos(theta) + vy * std::sin(theta);
      (*X0)(G::kVTheta, k) = w;
    }
  }
}

StageResult SolveGStage(const Problem& p, const SolveOptions& o) {
  // Start from the poses interpolated linearly between the fixed ones
  // (initial, checkpoints, final, equality partners); inputs 0.
  Eigen::MatrixXd X0;
  GGuessFromCheckpoints(p, &X0);
  return SolveStage(ModelKind::kG, p, o, &X0, nullptr, "checkpoints");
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
