#include "trajectory/nlp.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace twip::trajectory {

namespace {

using casadi::DM;
using casadi::MX;
using casadi::Slice;
using casadi::Sparsity;
using casadi::SX;

constexpr double kInf = std::numeric_limits<double>::infinity();

void Fix(std::vector<double>& lb, std::vector<double>& ub, int idx, double value) {
  lb[idx] = ub[idx] = value;
}

void Bound(std::vector<double>& lb, std::vector<double>& ub, int idx, double limit) {
  lb[idx] = std::max(lb[idx], -limit);
  ub[idx] = std::min(ub[idx], limit);
}

// Block-diagonal sparsity with N copies of `block` followed by an empty
// rows_after x cols_after block: the global pattern of N per-step blocks.
Sparsity BlockDiagonal(const Sparsity& block, int N, int rows_after, int cols_after) {
  return Sparsity::diagcat({Sparsity::kron(Sparsity::diag(N), block),
                            Sparsity(rows_after, cols_after)});
}

// N blocks of pattern `block` (mapped side by side in `blocks`), block k
// placed at row k row_step and column k col_step of a rows x cols matrix;
// entries where blocks overlap are summed. The scatter is a product with a
// constant sparse 0/1 matrix (one nonzero per block nonzero).
MX Assemble(const MX& blocks, const Sparsity& block, int N, int row_step, int col_step, int rows,
            int cols) {
  const std::vector<casadi_int> br = block.get_row(), bc = block.get_col();
  const casadi_int nnz = block.nnz();
  std::vector<casadi_int> r, c;
  r.reserve(nnz * N);
  c.reserve(nnz * N);
  for (int k = 0; k < N; ++k) {
    for (casadi_int l = 0; l < nnz; ++l) {
      r.push_back(k * row_step + br[l]);
      c.push_back(k * col_step + bc[l]);
    }
  }
  std::vector<casadi_int> mapping;  // triplet -> nonzero of the global pattern
  const Sparsity global = Sparsity::triplet(rows, cols, r, c, mapping, true);
  std::vector<casadi_int> src(mapping.size());
  for (size_t i = 0; i < src.size(); ++i) src[i] = static_cast<casadi_int>(i);
  const DM scatter = DM::triplet(mapping, src, DM::ones(static_cast<casadi_int>(src.size()), 1),
                                 global.nnz(), static_cast<casadi_int>(src.size()));
  const MX nz = MX::sparsity_cast(blocks, Sparsity::dense(nnz * N, 1));
  return MX::sparsity_cast(densify(mtimes(MX(scatter), nz)), global);
}

// FNV-1a, 64 bit: a stable name for the generated source (std::hash is not
// specified to be stable across builds).
std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::vector<casadi::Function> CompileFunctions(const std::string& name,
                                               const std::vector<casadi::Function>& fs,
                                               const JitSettings& jit, std::ostream* log) {
  namespace fsys = std::filesystem;
  casadi::CodeGenerator gen(name + ".c", casadi::Dict{{"with_header", false}});
  for (const casadi::Function& f : fs) gen.add(f);
  const std::string source = gen.dump();
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx",
                static_cast<unsigned long long>(Fnv1a(source + jit.compiler + " " + jit.flags)));
  const fsys::path dir(jit.dir);
  const fsys::path lib = dir / (name + "_" + hash + ".so");
  if (!fsys::exists(lib)) {
    fsys::create_directories(dir);
    // Private file names until the library is complete, so that concurrent
    // processes never load a half-written library.
    const std::string tmp = name + "_" + hash + ".tmp" + std::to_string(::getpid());
    const fsys::path c_file = dir / (tmp + ".c"), so_tmp = dir / (tmp + ".so"),
                     out_file = dir / (tmp + ".log");
    std::ofstream(c_file) << source;
    const std::string cmd = jit.compiler + " " + jit.flags + " -fPIC -shared -o '" +
                            so_tmp.string() + "' '" + c_file.string() + "' > '" +
                            out_file.string() + "' 2>&1";
    const auto t0 = std::chrono::steady_clock::now();
    if (log) *log << "trajopt: compiling " << name << " (" << source.size() / 1024 << " kB of C)\n" << std::flush;
    const int rc = std::system(cmd.c_str());
    std::ostringstream compiler_output;
    compiler_output << std::ifstream(out_file).rdbuf();
    fsys::remove(c_file);
    fsys::remove(out_file);
    if (rc != 0 || !fsys::exists(so_tmp)) {
      fsys::remove(so_tmp);
      throw std::runtime_error("trajopt: compiling the per-step functions failed: `" + cmd +
                               "` exited with " + std::to_string(rc) + ": " +
                               compiler_output.str() +
                               " (give another compiler, or run without compilation: --no-jit)");
    }
    fsys::rename(so_tmp, lib);
    if (log) {
      *log << "trajopt: compiled " << lib.string() << " in "
           << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
           << " s\n";
    }
  }
  std::vector<casadi::Function> out;
  for (const casadi::Function& f : fs) out.push_back(casadi::external(f.name(), lib.string()));
  return out;
}

StageNlp BuildStageNlp(ModelKind kind, const Problem& pb, const model::Params& prm,
                       const model::ModelOptions& mo, const JitSettings& jit, bool* compiled,
                       std::ostream* log) {
  const bool c = kind == ModelKind::kC;
  const Discretization& d = c ? pb.c_scheme : pb.g_scheme;
  StageNlp nlp;
  nlp.layout = Layout{c ? model::CModel::kStates : model::GModel::kStates, 2, pb.steps};
  const Layout& L = nlp.layout;
  const int nx = L.nx, nu = L.nu, N = L.N, nv = nx + nu;
  nlp.scheme = DiscretizationName(d);
  const TrajectoryLimits& lim = pb.limits;

  // ---- One step and its derivatives. Explicit schemes: x[k], u[k] ->
  // (F_dis, e, path constraints), the dynamics F_dis - x[k+1]. The
  // variational scheme: x[k], u[k], x[k+1] -> (r, e), the dynamics r = 0
  // (implicit; its blocks overlap in x[k+1], see Assemble below).
  const bool implicit = c && d.variational;
  if (d.variational && !c) {
    throw std::invalid_argument("BuildStageNlp: the variational scheme is for the c-model only");
  }
  const SX xs = SX::sym("x", nx), us = SX::sym("u", nu), xns = SX::sym("x_next", nx);
  SX cons, e, v;
  std::vector<SX> step_in{xs, us};
  std::vector<std::string> step_in_names{"x", "u"};
  if (implicit) {
    nlp.step = MakeVariationalStepFunction(prm, mo, pb.dt);
    const std::vector<SX> fx = nlp.step(std::vector<SX>{xs, us, xns});
    cons = fx[0];
    e = fx[1];
    step_in.push_back(xns);
    step_in_names.push_back("x_next");
    v = vertcat(std::vector<SX>{xs, us, xns});
  } else {
    nlp.step = MakeStepFunction(kind, prm, mo, d.scheme, d.substeps, pb.dt);
    const std::vector<SX> fx = nlp.step(std::vector<SX>{xs, us});
    // (c-iii) for the g-model: the static currents (3.68); the c-model bounds
    // its current states instead.
    const SX path = c ? SX(0, 1) : GStaticCurrentsSx(prm, xs, us);
    cons = vertcat(fx[0], path);
    e = fx[1];
    v = vertcat(xs, us);
  }
  const int nc = static_cast<int>(cons.size1());  // nonlinear constraints per step
  nlp.n_path = nc - nx;
  casadi::Function step_values("step_values", step_in, {cons, e}, step_in_names, {"c", "e"});
  casadi::Function step_gradient("step_gradient", step_in, {gradient(e, v)}, step_in_names,
                                 {"grad_e"});
  nlp.step_derivatives =
      casadi::Function("step_jacobian", step_in, {jacobian(cons, v)}, step_in_names, {"jac_c"});
  const SX sigma = SX::sym("sigma"), lam = SX::sym("lam", nc);
  const SX H = triu(hessian(sigma * e + dot(lam, cons), v));
  std::vector<SX> hess_in = step_in;
  std::vector<std::string> hess_in_names = step_in_names;
  hess_in.insert(hess_in.end(), {sigma, lam});
  hess_in_names.insert(hess_in_names.end(), {"sigma", "lam"});
  nlp.step_hessian = casadi::Function("step_hessian", hess_in, {H}, hess_in_names, {"H"});
  if (compiled) *compiled = false;
  if (!jit.dir.empty()) {
    const std::vector<casadi::Function> cf = CompileFunctions(
        std::string(c ? "c" : "g") + "_" + nlp.scheme,
        {step_gradient, nlp.step_derivatives, nlp.step_hessian, step_values,
         step_values.jacobian()},
        jit, log);
    step_gradient = cf[0];
    nlp.step_derivatives = cf[1];
    nlp.step_hessian = cf[2];
    // The step's values too: f and g are evaluated at every trial point of
    // the line search and inside jac_g and grad_f (which return g and f);
    // in the VM they cost a third of the c-stage's function time. Their
    // compiled Jacobian (the library's jac_step_values) keeps f and g
    // differentiable for CasADi (nlpsol builds its Lagrangian gradient).
    step_values = cf[3];
    if (compiled) *compiled = true;
  }
  const Sparsity sp_jac = nlp.step_derivatives.sparsity_out(0);
  const Sparsity sp_hess = nlp.step_hessian.sparsity_out(0);

  // ---- The NLP in terms of w.
  nlp.w = MX::sym("w", L.size());
  const MX& w = nlp.w;
  const MX V = reshape(w(Slice(0, nv * N)), nv, N);
  const MX Xk = V(Slice(0, nx), Slice());
  const MX Uk = V(Slice(nx, nv), Slice());
  const MX xN = w(Slice(nv * N, L.size()));
  const MX X_next = horzcat(Xk(Slice(), Slice(1, N)), xN);
  std::vector<MX> map_in{Xk, Uk};
  if (implicit) map_in.push_back(X_next);
  const std::vector<MX> vr = step_values.map(N, "serial")(map_in);
  const MX& C = vr[0];  // nc x N
  nlp.f = sum2(vr[1]);  // (4.4): the sum of e[k+1]

  // Nonlinear block: per step (F_dis - x[k+1], path), or r of the variational step.
  std::vector<MX> g_blocks;
  if (implicit) {
    g_blocks.push_back(vec(C));
  } else {
    const MX dyn = C(Slice(0, nx), Slice()) - X_next;
    g_blocks.push_back(vec(nlp.n_path > 0 ? vertcat(dyn, C(Slice(nx, nc), Slice())) : dyn));
  }
  nlp.lbg.assign(static_cast<size_t>(nc) * N, 0.0);
  nlp.ubg.assign(static_cast<size_t>(nc) * N, 0.0);
  for (int k = 0; k < N; ++k) {
    for (int i = nx; i < nc; ++i) {
      nlp.lbg[k * nc + i] = -lim.i_max;
      nlp.ubg[k * nc + i] = lim.i_max;
    }
  }
  // Linear constraints, as triplets of their (constant) Jacobian.
  std::vector<casadi_int> jr, jc;
  std::vector<double> jv;
  int row = nc * N;
  if (!implicit) {
    for (int k = 0; k < N; ++k) {  // -x[k+1] in the dynamics
      for (int i = 0; i < nx; ++i) {
        jr.push_back(k * nc + i);
        jc.push_back(L.X(k + 1, i));
        jv.push_back(-1.0);
      }
    }
  }
  // (c-ii): |u[k] - u[k-1]| <= du_max dt, with the rest input 0 V before
  // k = 0 and after k = N - 1.
  const double du = lim.du_max_per_s * pb.dt;
  const MX zero_col = MX::zeros(nu, 1);
  g_blocks.push_back(vec(horzcat(Uk, zero_col) - horzcat(zero_col, Uk)));
  for (int k = 0; k <= N; ++k) {
    for (int j = 0; j < nu; ++j, ++row) {
      if (k < N) {
        jr.push_back(row);
        jc.push_back(L.U(k, j));
        jv.push_back(1.0);
      }
      if (k > 0) {
        jr.push_back(row);
        jc.push_back(L.U(k - 1, j));
        jv.push_back(-1.0);
      }
      nlp.lbg.push_back(-du);
      nlp.ubg.push_back(du);
    }
  }
  // Equality points x[k_0] = x[k_j].
  auto state_at = [&](int k) { return k < N ? MX(Xk(Slice(), k)) : xN; };
  for (const EqualityGroup& grp : pb.equality) {
    for (size_t j = 1; j < grp.k.size(); ++j) {
      g_blocks.push_back(state_at(grp.k[0]) - state_at(grp.k[j]));
      for (int i = 0; i < nx; ++i, ++row) {
        jr.push_back(row);
        jc.push_back(L.X(grp.k[0], i));
        jv.push_back(1.0);
        jr.push_back(row);
        jc.push_back(L.X(grp.k[j], i));
        jv.push_back(-1.0);
        nlp.lbg.push_back(0.0);
        nlp.ubg.push_back(0.0);
      }
    }
  }
  nlp.g = vertcat(g_blocks);
  const int ng = static_cast<int>(nlp.lbg.size());
  const int n_linear_rows = ng - nc * N;

  // ---- Derivatives from the per-step blocks.
  const MX p = MX::sym("p", 0, 1);
  const MX J_blocks = nlp.step_derivatives.map(N, "serial")(map_in)[0];
  const MX G_blocks = step_gradient.map(N, "serial")(map_in)[0];
  const MX lam_f = MX::sym("lam_f"), lam_g = MX::sym("lam_g", ng);
  const MX Lam = reshape(lam_g(Slice(0, nc * N)), nc, N);
  std::vector<MX> hess_map_in = map_in;
  hess_map_in.insert(hess_map_in.end(), {lam_f, Lam});
  const MX H_blocks = nlp.step_hessian.map(N, "serial")(hess_map_in)[0];
  const DM J_linear = DM::triplet(jr, jc, DM(jv), ng, L.size());
  MX grad, J_steps, H_all;
  if (implicit) {
    // Step k's blocks cover (x[k], u[k], x[k+1]), columns k nv .. k nv + 2 nx + nu - 1
    // of w: neighbouring steps share x[k+1], so their Hessian and gradient
    // entries there add up. Assemble scatters the blocks' nonzeros into the
    // global pattern with a constant 0/1 matrix (sums where blocks overlap).
    grad = densify(Assemble(G_blocks, step_gradient.sparsity_out(0), N, nv, 0, L.size(), 1));
    J_steps = Assemble(J_blocks, sp_jac, N, nc, nv, ng, L.size());
    H_all = Assemble(H_blocks, sp_hess, N, nv, nv, L.size(), L.size());
  } else {
    // The per-step gradients, then 0 for x[N].
    grad = densify(vertcat(vec(G_blocks), MX::zeros(nx, 1)));
    // The mapped per-step Jacobians (nc x nv blocks side by side) are the
    // nonzeros of the block-diagonal part.
    J_steps = MX::sparsity_cast(J_blocks, BlockDiagonal(sp_jac, N, n_linear_rows, nx));
    H_all = MX::sparsity_cast(H_blocks, BlockDiagonal(sp_hess, N, nx, nx));
  }
  nlp.grad_f = casadi::Function("nlp_grad_f", {w, p}, {nlp.f, grad}, {"x", "p"}, {"f", "grad_f_x"});
  nlp.jac_g = casadi::Function("nlp_jac_g", {w, p}, {nlp.g, J_steps + MX(J_linear)}, {"x", "p"},
                               {"g", "jac_g_x"});
  // Hessian of lam_f f + lam_g' g: only the per-step terms are nonlinear.
  nlp.hess_lag = casadi::Function("nlp_hess_l", {w, p, lam_f, lam_g}, {H_all},
                                  {"x", "p", "lam_f", "lam_g"}, {"hess_gamma_x_x"});

  // ---- Bounds.
  nlp.lbw.assign(L.size(), -kInf);
  nlp.ubw.assign(L.size(), kInf);
  std::vector<double>& lbw = nlp.lbw;
  std::vector<double>& ubw = nlp.ubw;
  for (int k = 0; k < N; ++k) {
    Bound(lbw, ubw, L.U(k, 0), lim.u_max);  // (c-i)
    Bound(lbw, ubw, L.U(k, 1), lim.u_max);
  }
  for (int k = 0; k <= N; ++k) {
    if (c) {
      Bound(lbw, ubw, L.X(k, model::CModel::kAlpha), lim.alpha_max);    // (c-iv)
      Bound(lbw, ubw, L.X(k, model::CModel::kVTheta), lim.v_theta_max);  // (c-v)
      Bound(lbw, ubw, L.X(k, model::CModel::kIR), lim.i_max);            // (c-iii)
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
      using CM = model::CModel;
      using G = model::GModel;
      Fix(lbw, ubw, L.X(k, G::kXB), xc(CM::kXB));
      Fix(lbw, ubw, L.X(k, G::kYB), xc(CM::kYB));
      Fix(lbw, ubw, L.X(k, G::kTheta), xc(CM::kTheta));
      Fix(lbw, ubw, L.X(k, G::kVD), xc(CM::kVD));
      Fix(lbw, ubw, L.X(k, G::kVTheta), xc(CM::kVTheta));
    }
  };
  fix_state(0, pb.initial);
  fix_state(N, pb.final);
  for (const Checkpoint& cp : pb.checkpoints) {  // x_B, y_B, theta are entries 0..2 in both models
    Fix(lbw, ubw, L.X(cp.k, 0), cp.x_B);
    Fix(lbw, ubw, L.X(cp.k, 1), cp.y_B);
    Fix(lbw, ubw, L.X(cp.k, 2), cp.theta);
  }
  return nlp;
}

}  // namespace twip::trajectory
