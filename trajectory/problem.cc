#include "trajectory/problem.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

namespace twip::trajectory {

namespace {

using nlohmann::json;

constexpr double kDeg = std::numbers::pi / 180.0;
// A time counts as a multiple of dt when it is within this fraction of a step
// of one (times in files are written with a few decimals).
constexpr double kStepFractionTol = 1e-6;

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw ProblemError(source_ + ": " + field + ": " + what);
  }

  void OnlyKeys(const json& obj, const std::string& field, const std::set<std::string>& keys) const {
    if (!obj.is_object()) Fail(field, "must be an object");
    for (const auto& [key, value] : obj.items()) {
      if (!keys.count(key)) {
        std::string allowed;
        for (const auto& k : keys) allowed += (allowed.empty() ? "" : ", ") + k;
        Fail(field.empty() ? key : field + "." + key, "unknown field (allowed: " + allowed + ")");
      }
    }
  }

  double Number(const json& obj, const std::string& field, const std::string& key,
                std::optional<double> fallback = std::nullopt) const {
    const std::string name = field.empty() ? key : field + "." + key;
    if (!obj.contains(key)) {
      if (fallback) return *fallback;
      Fail(name, "missing");
    }
    const json& v = obj.at(key);
    if (!v.is_number()) Fail(name, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(name, "must be finite");
    return d;
  }

  double Positive(const json& obj, const std::string& field, const std::string& key,
                  std::optional<double> fallback = std::nullopt) const {
    const double d = Number(obj, field, key, fallback);
    if (!(d > 0.0)) Fail(field.empty() ? key : field + "." + key, "must be positive");
    return d;
  }

  // t [s] -> step index, which must lie in [lo, hi].
  int Step(double t, double dt, const std::string& name, int lo, int hi) const {
    const double kf = t / dt;
    const double k = std::round(kf);
    if (std::abs(kf - k) > kStepFractionTol) {
      std::ostringstream s;
      s << "time " << t << " s is not a multiple of dt = " << dt << " s";
      Fail(name, s.str());
    }
    if (k < lo || k > hi) {
      std::ostringstream s;
      s << "time " << t << " s is outside (" << lo * dt << ", " << hi * dt << ") s";
      Fail(name, s.str());
    }
    return static_cast<int>(k);
  }

  // A c-model state with angles in degrees; unset entries are zero.
  model::CModel::State State(const json& obj, const std::string& field) const {
    OnlyKeys(obj, field,
             {"x_B", "y_B", "theta_deg", "alpha_deg", "v_alpha_deg_s", "v_d", "v_theta_deg_s",
              "i_R", "i_L"});
    model::CModel::State x;
    using M = model::CModel;
    x(M::kXB) = Number(obj, field, "x_B", 0.0);
    x(M::kYB) = Number(obj, field, "y_B", 0.0);
    x(M::kTheta) = Number(obj, field, "theta_deg", 0.0) * kDeg;
    x(M::kAlpha) = Number(obj, field, "alpha_deg", 0.0) * kDeg;
    x(M::kVAlpha) = Number(obj, field, "v_alpha_deg_s", 0.0) * kDeg;
    x(M::kVD) = Number(obj, field, "v_d", 0.0);
    x(M::kVTheta) = Number(obj, field, "v_theta_deg_s", 0.0) * kDeg;
    x(M::kIR) = Number(obj, field, "i_R", 0.0);
    x(M::kIL) = Number(obj, field, "i_L", 0.0);
    return x;
  }

  Discretization Scheme(const json& obj, const std::string& field, Discretization d) const {
    OnlyKeys(obj, field, {"method", "substeps"});
    if (obj.contains("method")) {
      const json& m = obj.at("method");
      if (!m.is_string()) Fail(field + ".method", "must be a string (rk1, rk2, rk4, variational)");
      const std::string s = m.get<std::string>();
      d.variational = false;
      if (s == "variational") {
        d.variational = true;
        d.substeps = 1;
      } else if (s == "rk1") {
        d.scheme = model::RkScheme::kRk1;
      } else if (s == "rk2") {
        d.scheme = model::RkScheme::kRk2;
      } else if (s == "rk4") {
        d.scheme = model::RkScheme::kRk4;
      } else {
        Fail(field + ".method", "unknown method '" + s + "' (rk1, rk2, rk4, variational)");
      }
    }
    if (obj.contains("substeps")) {
      const json& v = obj.at("substeps");
      if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 1000) {
        Fail(field + ".substeps", "must be an integer in [1, 1000]");
      }
      d.substeps = v.get<int>();
      if (d.variational && d.substeps != 1) {
        Fail(field + ".substeps",
             "the variational integrator takes one step per dt (leave substeps out)");
      }
    }
    return d;
  }

 private:
  std::string source_;
};

void CheckStateWithinLimits(const Reader& r, const model::CModel::State& x,
                            const TrajectoryLimits& l, const std::string& field) {
  using M = model::CModel;
  if (std::abs(x(M::kAlpha)) > l.alpha_max) r.Fail(field + ".alpha_deg", "outside limits.alpha_max_deg");
  if (std::abs(x(M::kVTheta)) > l.v_theta_max) {
    r.Fail(field + ".v_theta_deg_s", "outside limits.v_theta_max_deg_s");
  }
  if (std::abs(x(M::kIR)) > l.i_max) r.Fail(field + ".i_R", "outside limits.i_max");
  if (std::abs(x(M::kIL)) > l.i_max) r.Fail(field + ".i_L", "outside limits.i_max");
}

}  // namespace

std::string DiscretizationName(const Discretization& d) {
  return d.variational ? std::string("variational")
                       : SchemeName(d.scheme) + "x" + std::to_string(d.substeps);
}

std::string SchemeName(model::RkScheme s) {
  switch (s) {
    case model::RkScheme::kRk1:
      return "rk1";
    case model::RkScheme::kRk2:
      return "rk2";
    case model::RkScheme::kRk4:
      return "rk4";
  }
  return "?";
}

Problem ParseProblem(const json& j, const std::string& source) {
  const Reader r(source);
  r.OnlyKeys(j, "",
             {"name", "description", "dt", "duration", "initial", "final", "checkpoints",
              "equality_points", "repeat", "limits", "scheme", "solver"});
  Problem p;
  p.source = source;
  if (j.contains("name")) {
    if (!j.at("name").is_string()) r.Fail("name", "must be a string");
    p.name = j.at("name").get<std::string>();
  }
  p.dt = r.Positive(j, "", "dt", 0.005);
  const double duration = r.Positive(j, "", "duration");
  p.steps = r.Step(duration, p.dt, "duration", 2, 100000000);

  if (j.contains("limits")) {
    const json& l = j.at("limits");
    r.OnlyKeys(l, "limits",
               {"u_max", "du_max_per_s", "i_max", "alpha_max_deg", "v_theta_max_deg_s"});
    TrajectoryLimits d;
    p.limits.u_max = r.Positive(l, "limits", "u_max", d.u_max);
    p.limits.du_max_per_s = r.Positive(l, "limits", "du_max_per_s", d.du_max_per_s);
    p.limits.i_max = r.Positive(l, "limits", "i_max", d.i_max);
    p.limits.alpha_max = r.Positive(l, "limits", "alpha_max_deg", d.alpha_max / kDeg) * kDeg;
    p.limits.v_theta_max =
        r.Positive(l, "limits", "v_theta_max_deg_s", d.v_theta_max / kDeg) * kDeg;
    if (p.limits.alpha_max >= std::numbers::pi / 2.0) {
      r.Fail("limits.alpha_max_deg", "must be below 90 (the floor, Section 3.1.9)");
    }
  }

  if (!j.contains("initial")) r.Fail("initial", "missing");
  if (!j.contains("final")) r.Fail("final", "missing");
  p.initial = r.State(j.at("initial"), "initial");
  p.final = r.State(j.at("final"), "final");
  CheckStateWithinLimits(r, p.initial, p.limits, "initial");
  CheckStateWithinLimits(r, p.final, p.limits, "final");

  std::set<int> used_checkpoint_steps;
  if (j.contains("checkpoints")) {
    const json& cs = j.at("checkpoints");
    if (!cs.is_array()) r.Fail("checkpoints", "must be an array");
    for (size_t i = 0; i < cs.size(); ++i) {
      const std::string f = "checkpoints[" + std::to_string(i) + "]";
      r.OnlyKeys(cs[i], f, {"t", "x_B", "y_B", "theta_deg", "label"});
      Checkpoint c;
      c.k = r.Step(r.Number(cs[i], f, "t"), p.dt, f + ".t", 1, p.steps - 1);
      if (!used_checkpoint_steps.insert(c.k).second) r.Fail(f + ".t", "two checkpoints at one time");
      c.x_B = r.Number(cs[i], f, "x_B");
      c.y_B = r.Number(cs[i], f, "y_B");
      c.theta = r.Number(cs[i], f, "theta_deg") * kDeg;
      p.checkpoints.push_back(c);
    }
    std::sort(p.checkpoints.begin(), p.checkpoints.end(),
              [](const Checkpoint& a, const Checkpoint& b) { return a.k < b.k; });
  }

  std::set<int> used_equality_steps;
  if (j.contains("equality_points")) {
    const json& es = j.at("equality_points");
    if (!es.is_array()) r.Fail("equality_points", "must be an array");
    std::set<std::string> labels;
    for (size_t i = 0; i < es.size(); ++i) {
      const std::string f = "equality_points[" + std::to_string(i) + "]";
      r.OnlyKeys(es[i], f, {"label", "t"});
      EqualityGroup g;
      if (!es[i].contains("label") || !es[i].at("label").is_string()) {
        r.Fail(f + ".label", "must be a string");
      }
      g.label = es[i].at("label").get<std::string>();
      if (!labels.insert(g.label).second) r.Fail(f + ".label", "label '" + g.label + "' used twice");
      if (!es[i].contains("t") || !es[i].at("t").is_array() || es[i].at("t").size() < 2) {
        r.Fail(f + ".t", "must be an array of at least two times");
      }
      const json& ts = es[i].at("t");
      for (size_t m = 0; m < ts.size(); ++m) {
        const std::string tf = f + ".t[" + std::to_string(m) + "]";
        if (!ts[m].is_number()) r.Fail(tf, "must be a number");
        const int k = r.Step(ts[m].get<double>(), p.dt, tf, 1, p.steps - 1);
        if (!used_equality_steps.insert(k).second) r.Fail(tf, "time used by another equality point");
        g.k.push_back(k);
      }
      std::sort(g.k.begin(), g.k.end());
      p.equality.push_back(g);
    }
  }

  if (j.contains("repeat")) {
    const json& rj = j.at("repeat");
    r.OnlyKeys(rj, "repeat", {"from", "to"});
    RepeatSection s;
    s.k_begin = r.Step(r.Number(rj, "repeat", "from"), p.dt, "repeat.from", 1, p.steps - 1);
    s.k_end = r.Step(r.Number(rj, "repeat", "to"), p.dt, "repeat.to", 1, p.steps - 1);
    if (s.k_end <= s.k_begin) r.Fail("repeat.to", "must be after repeat.from");
    bool found = false;
    for (const EqualityGroup& g : p.equality) {
      const bool has_b = std::find(g.k.begin(), g.k.end(), s.k_begin) != g.k.end();
      const bool has_e = std::find(g.k.begin(), g.k.end(), s.k_end) != g.k.end();
      found = found || (has_b && has_e);
    }
    if (!found) {
      r.Fail("repeat", "from and to must be times of one equality point group (equal states)");
    }
    p.repeat = s;
  }

  if (j.contains("scheme")) {
    const json& s = j.at("scheme");
    r.OnlyKeys(s, "scheme", {"c_model", "g_model"});
    if (s.contains("c_model")) {
      Discretization d;  // defaults: rk4 with 7 substeps
      if (s.at("c_model").contains("method") && !s.at("c_model").contains("substeps")) {
        // The thesis's substeps for the method (Section 4.2).
        d.substeps = s.at("c_model").at("method") == "rk4" ? 7 : 10;
      }
      p.c_scheme = r.Scheme(s.at("c_model"), "scheme.c_model", d);
    }
    if (s.contains("g_model")) {
      p.g_scheme = r.Scheme(s.at("g_model"), "scheme.g_model", p.g_scheme);
      if (p.g_scheme.variational) {
        r.Fail("scheme.g_model.method",
               "the variational integrator is a c-model scheme; the g-model stage uses rk1, rk2 "
               "or rk4 (Section 4.2: rk1 with one step)");
      }
    }
  }

  if (j.contains("solver")) {
    const json& s = j.at("solver");
    r.OnlyKeys(s, "solver",
               {"max_iter", "tol", "constr_viol_tol", "fixed_variable_treatment", "linear_solver",
                "ipopt", "g_stage", "c_stage_warm_start"});
    for (const char* field : {"ipopt", "g_stage", "c_stage_warm_start"}) {
      if (!s.contains(field)) continue;
      const std::string name = std::string("solver.") + field;
      const json& o = s.at(field);
      if (!o.is_object()) r.Fail(name, "must be an object of IPOPT option names and values");
      for (const auto& [key, value] : o.items()) {
        if (!value.is_number() && !value.is_string()) {
          r.Fail(name + "." + key, "must be a number or a string");
        }
        if (key == "tol" || key == "constr_viol_tol" || key == "max_iter" ||
            key == "fixed_variable_treatment" || key == "linear_solver" ||
            key == "hessian_approximation") {
          r.Fail(name + "." + key, "is set by solver." + key + " (or fixed), not here");
        }
      }
      const std::string f(field);
      (f == "ipopt" ? p.solver.ipopt : f == "g_stage" ? p.solver.g_stage : p.solver.c_stage_warm_start) = o;
    }
    if (s.contains("max_iter")) {
      if (!s.at("max_iter").is_number_integer() || s.at("max_iter").get<int>() < 1) {
        r.Fail("solver.max_iter", "must be a positive integer");
      }
      p.solver.max_iter = s.at("max_iter").get<int>();
    }
    p.solver.tol = r.Positive(s, "solver", "tol", p.solver.tol);
    p.solver.constr_viol_tol = r.Positive(s, "solver", "constr_viol_tol", p.solver.constr_viol_tol);
    for (const char* key : {"fixed_variable_treatment", "linear_solver"}) {
      if (!s.contains(key)) continue;
      if (!s.at(key).is_string()) r.Fail(std::string("solver.") + key, "must be a string");
      (std::string(key) == "linear_solver" ? p.solver.linear_solver
                                           : p.solver.fixed_variable_treatment) =
          s.at(key).get<std::string>();
    }
    const std::set<std::string> fvt = {"make_parameter", "make_parameter_nodual",
                                       "make_constraint", "relax_bounds"};
    if (!fvt.count(p.solver.fixed_variable_treatment)) {
      r.Fail("solver.fixed_variable_treatment",
             "unknown value '" + p.solver.fixed_variable_treatment +
                 "' (make_parameter, make_parameter_nodual, make_constraint, relax_bounds)");
    }
  }
  return p;
}

Problem LoadProblem(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ProblemError(path + ": cannot open the file");
  json j;
  try {
    j = json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double (3E750).
    throw ProblemError(path + ": not valid JSON: " + e.what());
  }
  return ParseProblem(j, path);
}

}  // namespace twip::trajectory
