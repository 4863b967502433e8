#include "sim/rollout.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "plugins/seeded_random.h"
#include "sim/output_file.h"
#include "sim/parallel.h"
#include "sim/robot.h"
#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace twip::sim {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------
// The randomized parameters: one table. Defaults are documented in
// docs/scenarios.md ("randomize"); bounds are what the quantity physically
// allows, and every possible draw must lie within them.
using D = Distribution;
constexpr D Uniform(D::Mode mode, double s) { return {D::Kind::kUniform, mode, s, 0, 0}; }
constexpr D UniformRange(double lo, double hi) { return {D::Kind::kUniform, D::Mode::kRange, 0, lo, hi}; }
constexpr D::Mode kRel = D::Mode::kRelative, kAbs = D::Mode::kAbsolute;

using Targets = MjcfTargets;

struct Context {
  const Targets& model;  // nominal MJCF values (the scenario's robot)
  Targets* out;          // perturbed MJCF values
  RunScenario* rs;
};

// A randomized parameter: one of the robot's (sim/robot.h, nominal and
// apply through its table) or of the run's scenario.
struct ParamDef {
  const char* name;
  const char* unit;
  D def;
  double lo, hi;       // bounds; lo is exclusive when lo_open
  bool lo_open;
  bool start;          // a start-state parameter (not with start.keyframe)
  const char* needs;   // the MJCF target it reads its nominal value from, or nullptr
  double (*nominal)(const Context& c);
  void (*apply)(double v, Context& c);
  const RobotParameter* robot = nullptr;

  double Nominal(const Context& c) const { return robot ? robot->nominal(c.model) : nominal(c); }
  void Apply(double v, Context& c) const {
    if (robot) {
      robot->apply(v, c.model, c.out);
    } else {
      apply(v, c);
    }
  }
};

// The default spreads of the robot's parameters (docs/scenarios.md,
// "randomize"); the others of sim/robot.h are drawn only when given.
const std::map<std::string, D> kRobotDefaults = {
    {"body.mass", Uniform(kRel, 0.05)},        {"body.inertia_xx", Uniform(kRel, 0.10)},
    {"body.inertia_yy", Uniform(kRel, 0.10)},  {"body.inertia_zz", Uniform(kRel, 0.10)},
    {"body.com_x", Uniform(kAbs, 0.001)},      {"body.com_z", Uniform(kAbs, 0.003)},
    {"wheel_R.mass", Uniform(kRel, 0.05)},     {"wheel_L.mass", Uniform(kRel, 0.05)},
    {"wheel_R.inertia", Uniform(kRel, 0.10)},  {"wheel_L.inertia", Uniform(kRel, 0.10)},
    {"wheel.radius", Uniform(kRel, 0.01)},     {"friction.viscous", Uniform(kRel, 0.20)},
    {"friction.coulomb", Uniform(kRel, 0.20)}, {"motor_R.resistance", Uniform(kRel, 0.10)},
    {"motor_L.resistance", Uniform(kRel, 0.10)}, {"motor_R.constant", Uniform(kRel, 0.05)},
    {"motor_L.constant", Uniform(kRel, 0.05)},
};

const ParamDef kScenarioParams[] = {
    // Start state (thesis 6.3.6: "initialized with random non-zero state vectors").
    {"start.alpha_deg", "deg", Uniform(kAbs, 3), -90, 90, false, true, nullptr,
     [](const Context& c) { return c.rs->base.alpha0 * kDegPerRad; },
     [](double v, Context& c) { c.rs->base.alpha0 = v * kDeg; }},
    {"start.v_alpha_deg_s", "deg/s", Uniform(kAbs, 10), -1000, 1000, false, true, nullptr,
     [](const Context& c) { return c.rs->base.v_alpha0 * kDegPerRad; },
     [](double v, Context& c) { c.rs->base.v_alpha0 = v * kDeg; }},
    {"start.theta_deg", "deg", Uniform(kAbs, 180), -36000, 36000, false, true, nullptr,
     [](const Context& c) { return c.rs->base.theta0 * kDegPerRad; },
     [](double v, Context& c) {
       // A trajectory is placed relative to the robot's start: it turns with
       // the drawn heading about the start point (the origin of the upright
       // scene), so the run tracks the same path from a turned start.
       const double turn = v * kDeg - c.rs->base.theta0;
       c.rs->base.theta0 = v * kDeg;
       if (c.rs->has_trajectory && turn != 0) {
         TrajectorySource& src = c.rs->trajectory_source;
         const double cs = std::cos(turn), sn = std::sin(turn);
         const double ox = src.offset_x, oy = src.offset_y;
         src.offset_theta += turn;
         src.offset_x = cs * ox - sn * oy;
         src.offset_y = sn * ox + cs * oy;
         c.rs->trajectory = std::make_shared<const trajectory::Trajectory>(LoadTrajectory(src));
       }
     }},
    // The robot's crystal (+-30 ppm, 2.3.2), the tracker and the PC link.
    {"robot_clock.ppm", "ppm", UniformRange(-30, 30), -1000, 1000, false, false, nullptr,
     [](const Context& c) { return c.rs->base.clock.ppm; },
     [](double v, Context& c) { c.rs->base.clock.ppm = v; }},
    {"tracker.latency", "s", Uniform(kRel, 0.25), 0, 10, false, false, nullptr,
     [](const Context& c) { return c.rs->base.tracker.latency; },
     [](double v, Context& c) { c.rs->base.tracker.latency = v; }},
    {"link.hold_mean", "s", Uniform(kRel, 0.20), 0, 10, true, false, nullptr,
     [](const Context& c) { return c.rs->base.link.hold_mean; },
     [](double v, Context& c) { c.rs->base.link.hold_mean = v; }},
    {"link.drop_probability", "-", UniformRange(0, 0.02), 0, 1, false, false, nullptr,
     [](const Context& c) { return c.rs->base.link.drop_probability; },
     [](double v, Context& c) { c.rs->base.link.drop_probability = v; }},
    {"link.byte_error_probability", "-", UniformRange(0, 1e-3), 0, 1, false, false, nullptr,
     [](const Context& c) { return c.rs->base.link.byte_error_probability; },
     [](double v, Context& c) { c.rs->base.link.byte_error_probability = v; }},
};

// The robot's parameters (sim/robot.h), then the scenario's.
const std::vector<ParamDef>& Params() {
  static const std::vector<ParamDef> all = [] {
    std::vector<ParamDef> v;
    for (const RobotParameter& r : RobotParameters()) {
      auto d = kRobotDefaults.find(r.name);
      v.push_back({r.name, r.unit, d == kRobotDefaults.end() ? D{} : d->second, r.lo, r.hi, r.lo_open,
                   false, r.needs, nullptr, nullptr, &r});
    }
    for (const ParamDef& p : kScenarioParams) v.push_back(p);
    return v;
  }();
  return all;
}

const ParamDef& Def(const std::string& name) {
  for (const ParamDef& p : Params()) {
    if (name == p.name) return p;
  }
  throw std::logic_error("rollout: no parameter " + name);
}

std::string ColumnName(const std::string& param) {
  std::string s = "p_" + param;
  std::replace(s.begin(), s.end(), '.', '_');
  return s;
}

// ---------------------------------------------------------------------------
// The metrics of a run: the one place that lists them (add a line here for a
// new field of RunSummary). NaN = not applicable.
struct Metric {
  const char* name;
  const char* unit;
  Column::Type type;
  double (*get)(const RunSummary& s);
};
using T = Column::Type;
const Metric kMetrics[] = {
    {"fell", "-", T::kBool, [](const RunSummary& s) { return double(s.fell); }},
    {"firmware_fall", "-", T::kBool, [](const RunSummary& s) { return double(s.firmware_fall); }},
    {"t_fall_s", "s", T::kDouble, [](const RunSummary& s) { return s.t_fall >= 0 ? s.t_fall : kNaN; }},
    {"final_mode", "-", T::kInt, [](const RunSummary& s) { return double(int(s.final_mode)); }},
    {"max_abs_alpha_deg", "deg", T::kDouble, [](const RunSummary& s) { return s.max_abs_alpha * kDegPerRad; }},
    {"hold_max_m", "m", T::kDouble, [](const RunSummary& s) { return s.hold_ticks ? s.hold_max : kNaN; }},
    {"hold_rms_m", "m", T::kDouble, [](const RunSummary& s) { return s.hold_ticks ? s.hold_rms : kNaN; }},
    {"alpha_max_settled_deg", "deg", T::kDouble, [](const RunSummary& s) { return s.alpha_max_settled * kDegPerRad; }},
    {"alpha_rms_settled_deg", "deg", T::kDouble, [](const RunSummary& s) { return s.alpha_rms_settled * kDegPerRad; }},
    {"est_alpha_rms_deg", "deg", T::kDouble, [](const RunSummary& s) { return s.est_alpha_rms * kDegPerRad; }},
    {"est_alpha_max_deg", "deg", T::kDouble, [](const RunSummary& s) { return s.est_alpha_max * kDegPerRad; }},
    {"est_d_rms_m", "m", T::kDouble, [](const RunSummary& s) { return s.est_d_rms; }},
    {"est_v_d_rms_mps", "m/s", T::kDouble, [](const RunSummary& s) { return s.est_v_d_rms; }},
    {"setpoint_error_m", "m", T::kDouble,
     [](const RunSummary& s) { return s.setpoint_error >= 0 ? s.setpoint_error : kNaN; }},
    {"ticks", "-", T::kInt, [](const RunSummary& s) { return double(s.ticks); }},
    {"telemetry_frames", "-", T::kInt, [](const RunSummary& s) { return double(s.telemetry_frames); }},
    {"tracker_samples", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.tracker_samples); }},
    {"tracker_seq_gaps", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.tracker_seq_gaps); }},
    {"crc_errors", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.crc_errors); }},
    {"setpoints_received", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.setpoints); }},
    {"control_sends", "-", T::kInt, [](const RunSummary& s) { return double(s.control.sends); }},
    {"control_given_up", "-", T::kInt, [](const RunSummary& s) { return double(s.control.given_up); }},
    {"falls", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.falls); }},
    {"saturated_ticks", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.saturated_ticks); }},
    {"arm_rejected", "-", T::kInt, [](const RunSummary& s) { return double(s.counters.arm_rejected); }},
    // The CQLKF against the truth after settle_time (Tables 6.1, 6.2) and the
    // clock parameters' time-conversion error (Chapter 7).
    {"est_pos_rms_settled_m", "m", T::kDouble, [](const RunSummary& s) { return s.est_rms_settled.pos; }},
    {"est_theta_rms_settled_deg", "deg", T::kDouble,
     [](const RunSummary& s) { return s.est_rms_settled.theta * kDegPerRad; }},
    {"est_alpha_rms_settled_deg", "deg", T::kDouble,
     [](const RunSummary& s) { return s.est_rms_settled.alpha * kDegPerRad; }},
    {"est_v_d_rms_settled_mps", "m/s", T::kDouble, [](const RunSummary& s) { return s.est_rms_settled.v_d; }},
    {"est_i_rms_settled_A", "A", T::kDouble, [](const RunSummary& s) { return s.est_rms_settled.i; }},
    {"clock_error_rms_s", "s", T::kDouble, [](const RunSummary& s) { return s.clock_error_rms; }},
    {"clock_optimizations", "-", T::kInt, [](const RunSummary& s) { return double(s.clock_optimizations); }},
    {"cqlkf_applied", "-", T::kInt, [](const RunSummary& s) { return double(s.cqlkf.applied); }},
};

// ---------------------------------------------------------------------------
std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof(b), "%.17g", x);
  return b;
}
std::string Short(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// The extreme values a distribution can give around x0.
std::pair<double, double> Extremes(const D& d, double x0) {
  const double k = d.kind == D::Kind::kNormal ? 3.0 : 1.0;
  switch (d.mode) {
    case D::Mode::kRelative: return {x0 * (1 - k * d.spread), x0 * (1 + k * d.spread)};
    case D::Mode::kAbsolute: return {x0 - k * d.spread, x0 + k * d.spread};
    case D::Mode::kRange: return {d.lo, d.hi};
  }
  return {x0, x0};
}

D ParseDistribution(const std::string& file, const std::string& field, const json& j) {
  if (!j.is_object()) {
    FailField(file, field, "must be an object: {\"dist\": \"uniform\" | \"normal\" | \"none\", and one of "
                      "\"rel\": s, \"abs\": s, \"range\": [lo, hi]}");
  }
  D d;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "dist" && it.key() != "rel" && it.key() != "abs" && it.key() != "range") {
      FailField(file, field + "." + it.key(), "is not known here (known: abs, dist, range, rel)");
    }
  }
  if (!j.contains("dist") || !j["dist"].is_string()) {
    FailField(file, field + ".dist", "is required: \"uniform\", \"normal\" or \"none\"");
  }
  const std::string kind = j["dist"].get<std::string>();
  if (kind == "none") {
    if (j.size() != 1) FailField(file, field, "with \"dist\": \"none\" takes no spread");
    return d;
  }
  if (kind == "uniform") d.kind = D::Kind::kUniform;
  else if (kind == "normal") d.kind = D::Kind::kNormal;
  else FailField(file, field + ".dist", "must be \"uniform\", \"normal\" or \"none\" (got \"" + kind + "\")");
  const int n = int(j.contains("rel")) + int(j.contains("abs")) + int(j.contains("range"));
  if (n != 1) {
    FailField(file, field, "needs exactly one of \"rel\" (fraction of the nominal value), \"abs\" (in the "
                      "parameter's unit) or \"range\" ([lo, hi])");
  }
  auto number = [&](const std::string& key, const json& v) {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0) {
      FailField(file, field + "." + key, "must be a number >= 0 (got " + v.dump() + ")");
    }
    return v.get<double>();
  };
  if (j.contains("rel")) {
    d.mode = D::Mode::kRelative;
    d.spread = number("rel", j["rel"]);
    const double k = d.kind == D::Kind::kNormal ? 3.0 : 1.0;
    if (k * d.spread >= 1) {
      FailField(file, field + ".rel", "must keep the sign of the nominal value: " +
                                     std::string(k > 1 ? "3 x " : "") + "rel < 1 (got " + Short(d.spread) + ")");
    }
  } else if (j.contains("abs")) {
    d.mode = D::Mode::kAbsolute;
    d.spread = number("abs", j["abs"]);
  } else {
    d.mode = D::Mode::kRange;
    const json& r = j["range"];
    if (d.kind != D::Kind::kUniform) FailField(file, field + ".range", "is for \"dist\": \"uniform\" only");
    if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number() ||
        !std::isfinite(r[0].get<double>()) || !std::isfinite(r[1].get<double>()) ||
        r[0].get<double>() > r[1].get<double>()) {
      FailField(file, field + ".range", "must be [lo, hi] with lo <= hi (got " + r.dump() + ")");
    }
    d.lo = r[0].get<double>();
    d.hi = r[1].get<double>();
  }
  return d;
}

// Draw number `attempt` of parameter `name` in run `seed` (counter-based: no
// draw depends on another parameter's).
double Draw(const D& d, double x0, uint64_t seed, const std::string& name, uint64_t attempt) {
  const uint64_t stream = random::StreamId("rollout/" + name);
  double u = 0;
  if (d.kind == D::Kind::kUniform) {
    u = 2.0 * random::UniformAt(seed, stream, attempt) - 1.0;
  } else {
    for (uint64_t k = attempt << 20;; ++k) {  // standard normal cut at +-3 (resampled)
      u = random::NormalAt(seed, stream, k);
      if (std::abs(u) <= 3.0) break;
    }
  }
  switch (d.mode) {
    case D::Mode::kRelative: return x0 * (1.0 + d.spread * u);
    case D::Mode::kAbsolute: return x0 + d.spread * u;
    case D::Mode::kRange: return d.lo + (d.hi - d.lo) * 0.5 * (u + 1.0);
  }
  return x0;
}

// The run's scenario, values and perturbed MJCF values.
struct Perturbed {
  std::vector<double> values;
  Targets targets;
};

// The scenario's robot (its "robot" section over the model file's values):
// the nominal the randomization draws around.
Targets NominalTargets(const RolloutSpec& spec) {
  return ApplyRobot(FileMjcfTargets(spec.nominal.base.model), spec.nominal.robot);
}

Perturbed Perturb(const RolloutSpec& spec, uint64_t seed, RunScenario* rs) {
  const Targets model = NominalTargets(spec);
  Perturbed p;
  p.targets = model;
  Context c{model, &p.targets, rs};
  RunScenario nominal_rs = *rs;
  Context nominal_c{model, nullptr, &nominal_rs};
  for (const RandomParameter& rp : spec.parameters) {
    const ParamDef& def = Def(rp.name);
    const double v = Draw(rp.dist, def.Nominal(nominal_c), seed, rp.name, 0);
    def.Apply(v, c);
    p.values.push_back(v);
  }
  // The body's principal moments must be those of a body (A + B >= C for
  // every order; MuJoCo refuses others): its three moments are drawn again,
  // together, until they are (the wheels' are scaled as a whole and stay so).
  auto triangle = [](const std::vector<double>& I) {
    return I[0] + I[1] >= I[2] && I[1] + I[2] >= I[0] && I[0] + I[2] >= I[1];
  };
  for (uint64_t attempt = 1; !triangle(p.targets.at("body.diaginertia")); ++attempt) {
    if (attempt > 1000) {
      throw ScenarioError(spec.file + ": field 'randomize' draws no body inertia with A + B >= C in 1000 "
                          "tries: make the spreads of body.inertia_* smaller");
    }
    for (size_t i = 0; i < spec.parameters.size(); ++i) {
      const ParamDef& def = Def(spec.parameters[i].name);
      if (!def.needs || std::string(def.needs) != "body.diaginertia") continue;
      p.values[i] = Draw(spec.parameters[i].dist, def.Nominal(nominal_c), seed, def.name, attempt);
      def.Apply(p.values[i], c);
    }
  }
  return p;
}

}  // namespace

// ---------------------------------------------------------------------------
RolloutSpec ParseRolloutSpec(const std::string& text, const std::string& path,
                             const std::string& default_model, const std::string& mjcf_dir) {
  json top = ParseScenarioObject(text, path);
  RolloutSpec spec;
  spec.file = path;
  spec.hash = random::StreamId(text);
  spec.default_model = default_model;
  spec.mjcf_dir = mjcf_dir;
  const json randomize = top.contains("randomize") ? top["randomize"] : json::object();
  const json success = top.contains("success") ? top["success"] : json::object();
  top.erase("randomize");
  top.erase("success");
  spec.run_json = top.dump();
  spec.nominal = ParseRunScenario(spec.run_json, path, default_model, mjcf_dir);

  if (!success.is_object()) FailField(path, "success", "must be a JSON object");
  for (auto it = success.begin(); it != success.end(); ++it) {
    const std::string f = "success." + it.key();
    const json& v = *it;
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 || v.get<double>() > 100) {
      FailField(path, f, "must be a number in [0, 100] m (got " + v.dump() + ")");
    }
    if (it.key() == "setpoint_error_max") spec.success.setpoint_error_max = v.get<double>();
    else if (it.key() == "hold_max") spec.success.hold_max = v.get<double>();
    else FailField(path, f, "is not known here (known: hold_max, setpoint_error_max)");
  }
  if (spec.success.hold_max >= 0 && spec.nominal.base.duration - HoldFrom(spec.nominal) < kMinHoldWindow) {
    std::ostringstream msg;
    msg << "needs a hold window of at least " << kMinHoldWindow << " s, but the hold metrics start at "
        << HoldFrom(spec.nominal) << " s (settle_time, after the last set point if there are set points) of a "
        << spec.nominal.base.duration << " s run: lower settle_time or lengthen the duration";
    FailField(path, "success.hold_max", msg.str());
  }

  if (!randomize.is_object()) FailField(path, "randomize", "must be a JSON object (parameter -> distribution)");
  bool use_defaults = true;
  std::map<std::string, D> given;
  for (auto it = randomize.begin(); it != randomize.end(); ++it) {
    if (it.key() == "use_defaults") {
      if (!it->is_boolean()) FailField(path, "randomize.use_defaults", "must be true or false");
      use_defaults = it->get<bool>();
      continue;
    }
    bool known = false;
    for (const ParamDef& p : Params()) known = known || it.key() == p.name;
    if (!known) {
      std::string list;
      for (const ParamDef& p : Params()) list += (list.empty() ? "" : ", ") + std::string(p.name);
      FailField(path, "randomize." + it.key(), "is not known here (known: use_defaults, " + list + ")");
    }
    given[it.key()] = ParseDistribution(path, "randomize." + it.key(), *it);
  }

  const Targets model = NominalTargets(spec);
  RunScenario nominal_rs = spec.nominal;
  Context c{model, nullptr, &nominal_rs};
  const bool keyframe = !spec.nominal.base.keyframe.empty();
  for (const ParamDef& p : Params()) {
    const std::string field = "randomize." + std::string(p.name);
    auto g = given.find(p.name);
    D d = g != given.end() ? g->second : (use_defaults ? p.def : D{});
    if (d.kind == D::Kind::kNone) continue;
    if (p.start && keyframe) {
      if (g != given.end()) FailField(path, field, "cannot be combined with 'start.keyframe'");
      continue;  // a keyframe fixes the start; the defaults leave it alone
    }
    if (p.needs && model.at(p.needs).empty()) {
      FailField(path, field, "needs '" + std::string(p.needs) + "' in " + spec.nominal.base.model +
                            ", which it does not have: set {\"dist\": \"none\"}");
    }
    const double x0 = p.Nominal(c);
    const auto [a, b] = Extremes(d, x0);
    if (a < p.lo || (p.lo_open && a <= p.lo) || b > p.hi) {
      FailField(path, field, "can reach [" + Short(a) + ", " + Short(b) + "] " + p.unit + " (nominal " +
                            Short(x0) + "), outside " + (p.lo_open ? "(" : "[") + Short(p.lo) + ", " +
                            Short(p.hi) + "] " + p.unit + ": make the spread smaller");
    }
    spec.parameters.push_back({p.name, p.unit, x0, d});
  }
  return spec;
}

RolloutSpec LoadRolloutSpec(const std::string& path, const std::string& default_model,
                            const std::string& mjcf_dir) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot read the scenario file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseRolloutSpec(text.str(), path, default_model, mjcf_dir);
}

uint64_t RunSeed(uint64_t master_seed, uint64_t index) {
  return random::Hash(master_seed, random::StreamId("rollout/run"), index) >> 11;
}

RolloutRun PrepareRun(const RolloutSpec& spec, uint64_t index) {
  RolloutRun run;
  run.index = index;
  run.seed = RunSeed(spec.nominal.base.seed, index);
  // The seeds of sensors, tracker and link as the file would give them with
  // "seed": run.seed (explicit sub-seeds in the file stay fixed).
  json j = json::parse(spec.run_json);
  j["seed"] = run.seed;
  const RunScenario seeded = ParseRunScenario(j.dump(), spec.file, spec.default_model, spec.mjcf_dir);
  run.scenario = spec.nominal;
  Scenario& b = run.scenario.base;
  b.seed = seeded.base.seed;
  b.sensor_seed = seeded.base.sensor_seed;
  b.tracker.seed = seeded.base.tracker.seed;
  b.link.seed = seeded.base.link.seed;
  const Perturbed p = Perturb(spec, run.seed, &run.scenario);
  run.values = p.values;
  run.scenario.mjcf_attributes = MjcfAttributesFor(FileMjcfTargets(spec.nominal.base.model), p.targets);
  return run;
}

void CheckPerturbedModel(const RolloutSpec& spec, const RolloutRun& run) {
  RunScenario rs = spec.nominal;
  const Perturbed p = Perturb(spec, run.seed, &rs);
  const std::string& model = spec.nominal.base.model;
  Loaded l = LoadMjcfVariant(model, {}, run.scenario.mjcf_attributes);
  CheckMjcfTargets(l.model.get(), model + " (run " + std::to_string(run.index) + ")", p.targets);
}

std::vector<Column> SummaryColumns(const RolloutSpec& spec) {
  std::vector<Column> c = {{"index", "-", T::kInt}, {"seed", "-", T::kInt}, {"success", "-", T::kBool}};
  for (const RandomParameter& p : spec.parameters) c.push_back({ColumnName(p.name), p.unit, T::kDouble});
  for (const Metric& m : kMetrics) c.push_back({m.name, m.unit, m.type});
  return c;
}

bool Succeeded(const SuccessCriteria& c, const RunScenario& rs, const RunSummary& s) {
  if (s.fell) return false;
  if (!rs.setpoints.empty() && !(s.setpoint_error <= c.setpoint_error_max)) return false;
  if (c.hold_max >= 0 && !(s.hold_max <= c.hold_max)) return false;
  return true;
}

ResultRow MakeRow(const RolloutSpec& spec, const RolloutRun& run, const RunSummary& s) {
  ResultRow r;
  r.index = run.index;
  r.cells = {double(run.index), double(run.seed), double(Succeeded(spec.success, run.scenario, s))};
  r.cells.insert(r.cells.end(), run.values.begin(), run.values.end());
  for (const Metric& m : kMetrics) r.cells.push_back(m.get(s));
  r.wall_time = s.wall_time;
  return r;
}

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = q * double(sorted.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (pos - double(i)) * (sorted[i + 1] - sorted[i]);
}

// ---------------------------------------------------------------------------
// Files of a batch directory.
namespace {

struct Manifest {
  std::string scenario;
  uint64_t hash = 0, master_seed = 0, count = 0;
  Shard shard;
  double duration = 0;
  std::vector<Column> columns;
  json parameters = json::array(), success = json::object();
};

const char* TypeName(T t) { return t == T::kInt ? "int64" : t == T::kBool ? "bool" : "float64"; }
T TypeOf(const std::string& s) { return s == "int64" ? T::kInt : s == "bool" ? T::kBool : T::kDouble; }
std::string Hex(uint64_t x) {
  char b[20];
  std::snprintf(b, sizeof(b), "%016llx", static_cast<unsigned long long>(x));
  return b;
}

json ToJson(const Manifest& m) {
  json cols = json::array();
  for (const Column& c : m.columns) cols.push_back({{"name", c.name}, {"unit", c.unit}, {"type", TypeName(c.type)}});
  return {{"format", "twip-rollout 1"}, {"scenario", m.scenario}, {"scenario_hash", Hex(m.hash)},
          {"master_seed", m.master_seed}, {"count", m.count},
          {"shard", {{"index", m.shard.index}, {"count", m.shard.count}}},
          {"duration_s", m.duration}, {"columns", cols}, {"parameters", m.parameters},
          {"success", m.success}};
}

Manifest ReadManifest(const fs::path& dir) {
  const fs::path p = dir / "rollout.json";
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot read it (is " + dir.string() + " a rollout directory?)");
  json j;
  try {
    j = json::parse(in);
    Manifest m;
    if (j.at("format") != "twip-rollout 1") throw std::runtime_error("unknown format " + j.at("format").dump());
    m.scenario = j.at("scenario");
    m.hash = std::stoull(j.at("scenario_hash").get<std::string>(), nullptr, 16);
    m.master_seed = j.at("master_seed");
    m.count = j.at("count");
    m.shard = {j.at("shard").at("index"), j.at("shard").at("count")};
    m.duration = j.at("duration_s");
    for (const json& c : j.at("columns")) m.columns.push_back({c.at("name"), c.at("unit"), TypeOf(c.at("type"))});
    m.parameters = j.at("parameters");
    m.success = j.at("success");
    return m;
  } catch (const std::exception& e) {
    throw std::runtime_error(p.string() + ": not a rollout manifest (" + e.what() + ")");
  }
}

bool SameColumns(const std::vector<Column>& a, const std::vector<Column>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].name != b[i].name || a[i].type != b[i].type) return false;
  }
  return true;
}

// What differs between two batches (empty: the same batch, shards aside).
std::string Difference(const Manifest& a, const Manifest& b) {
  if (a.hash != b.hash) return "the scenario file's text";
  if (a.master_seed != b.master_seed) return "the master seed";
  if (a.count != b.count) return "--count (" + std::to_string(a.count) + " vs " + std::to_string(b.count) + ")";
  if (!SameColumns(a.columns, b.columns)) return "the columns (another build of twip?)";
  if (a.parameters != b.parameters) return "the randomized parameters";
  return "";
}

std::string RecordLine(const ResultRow& r) {
  json cells = json::array();
  for (double x : r.cells) {
    if (std::isnan(x)) cells.push_back(nullptr);
    else cells.push_back(x);
  }
  return json{{"index", r.index}, {"cells", cells}, {"wall_s", r.wall_time}}.dump() + "\n";
}

// Reads runs.jsonl; a last line without its newline (a batch killed while
// writing it) is cut off the file.
std::vector<ResultRow> ReadRecords(const fs::path& dir, const Manifest& m, bool repair) {
  const fs::path p = dir / "runs.jsonl";
  std::vector<ResultRow> rows;
  if (!fs::exists(p)) return rows;
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size() && repair) fs::resize_file(p, complete);
  std::set<uint64_t> seen;
  size_t line_no = 0;
  for (size_t a = 0; a < complete;) {
    const size_t b = text.find('\n', a);
    ++line_no;
    const std::string line = text.substr(a, b - a);
    a = b + 1;
    ResultRow r;
    try {
      const json j = json::parse(line);
      r.index = j.at("index");
      for (const json& c : j.at("cells")) r.cells.push_back(c.is_null() ? kNaN : c.get<double>());
      r.wall_time = j.at("wall_s");
    } catch (const std::exception& e) {
      throw std::runtime_error(p.string() + ":" + std::to_string(line_no) + ": not a run record (" + e.what() + ")");
    }
    if (r.cells.size() != m.columns.size() || r.index >= m.count || r.index % m.shard.count != m.shard.index ||
        !seen.insert(r.index).second) {
      throw std::runtime_error(p.string() + ":" + std::to_string(line_no) +
                               ": record of run " + std::to_string(r.index) +
                               " does not belong to this batch or repeats one");
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string Cell(double x, T type) {
  if (std::isnan(x)) return "";
  if (type != T::kDouble) return std::to_string(static_cast<long long>(x));
  return Num(x);
}

json Stats(std::vector<double> v, const std::string& unit) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  std::sort(v.begin(), v.end());
  json j = {{"unit", unit}, {"n", v.size()}};
  if (v.empty()) return j;
  double mean = 0;
  for (double x : v) mean += x;
  mean /= double(v.size());
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  j["mean"] = mean;
  j["std"] = v.size() > 1 ? std::sqrt(var / double(v.size() - 1)) : 0.0;
  j["min"] = v.front();
  for (const auto& [name, q] : {std::pair{"p05", 0.05}, {"p25", 0.25}, {"p50", 0.5}, {"p75", 0.75}, {"p95", 0.95}}) {
    j[name] = Percentile(v, q);
  }
  j["max"] = v.back();
  return j;
}

void WriteOutputs(const fs::path& dir, const Manifest& m, const std::vector<ResultRow>& rows) {
  std::string csv;
  for (size_t i = 0; i < m.columns.size(); ++i) csv += (i ? "," : "") + m.columns[i].name;
  csv += "\n";
  for (const ResultRow& r : rows) {
    for (size_t i = 0; i < r.cells.size(); ++i) csv += (i ? "," : "") + Cell(r.cells[i], m.columns[i].type);
    csv += "\n";
  }
  WriteFileAtomically(dir / "summary.csv", csv);

  // Aggregate statistics; a pure function of the rows (the same for one run
  // and for merged shards).
  const size_t n = rows.size();
  size_t k = 0;
  json failed = json::array();
  for (const ResultRow& r : rows) {
    if (r.cells[2] != 0) ++k;
    else failed.push_back(r.index);
  }
  json agg = {{"scenario", m.scenario}, {"scenario_hash", Hex(m.hash)}, {"runs", n}, {"successes", k},
              {"success_criteria", m.success}, {"failed_runs", failed}};
  if (n > 0) {
    // Wilson score interval, 95 %.
    const double z = 1.959963984540054, p = double(k) / double(n);
    const double c = (p + z * z / (2.0 * n)) / (1 + z * z / n);
    const double h = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / (1 + z * z / n);
    agg["success_rate"] = p;
    agg["success_rate_wilson95"] = {std::max(0.0, c - h), std::min(1.0, c + h)};
  }
  json all = json::object(), ok = json::object();
  for (size_t i = 2; i < m.columns.size(); ++i) {
    std::vector<double> v, vs;
    for (const ResultRow& r : rows) {
      v.push_back(r.cells[i]);
      if (r.cells[2] != 0) vs.push_back(r.cells[i]);
    }
    all[m.columns[i].name] = Stats(v, m.columns[i].unit);
    ok[m.columns[i].name] = Stats(vs, m.columns[i].unit);
  }
  agg["all_runs"] = all;
  agg["successful_runs"] = ok;
  WriteFileAtomically(dir / "aggregate.json", agg.dump(2) + "\n");
}

Manifest ManifestOf(const RolloutSpec& spec, const BatchOptions& o) {
  Manifest m;
  m.scenario = spec.file;
  m.hash = spec.hash;
  m.master_seed = spec.nominal.base.seed;
  m.count = o.count;
  m.shard = o.shard;
  m.duration = spec.nominal.base.duration;
  m.columns = SummaryColumns(spec);
  for (const RandomParameter& p : spec.parameters) {
    const char* kind = p.dist.kind == D::Kind::kNormal ? "normal" : "uniform";
    json d = {{"name", p.name}, {"column", ColumnName(p.name)}, {"unit", p.unit}, {"nominal", p.nominal}, {"dist", kind}};
    if (p.dist.mode == D::Mode::kRelative) d["rel"] = p.dist.spread;
    else if (p.dist.mode == D::Mode::kAbsolute) d["abs"] = p.dist.spread;
    else d["range"] = {p.dist.lo, p.dist.hi};
    m.parameters.push_back(d);
  }
  m.success = {{"setpoint_error_max_m", spec.success.setpoint_error_max},
               {"hold_max_m", spec.success.hold_max}, {"not_fallen", true}};
  return m;
}

// Appends one line to a file, flushed to the disk before returning. Holds
// an exclusive lock on it (flock), so that two processes never write one
// batch (e.g. a requeued cluster job while the old one still runs).
class Appender {
 public:
  explicit Appender(const fs::path& p) : path_(p.string()) {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot open " + path_ + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error(path_ + " is in use by another process (a twip rollout still running on this "
                               "batch?): wait for it or stop it first");
    }
  }
  ~Appender() {
    if (fd_ >= 0) ::close(fd_);
  }
  Appender(const Appender&) = delete;
  Appender& operator=(const Appender&) = delete;
  void Write(const std::string& line) {
    size_t done = 0;
    while (done < line.size()) {
      const ssize_t w = ::write(fd_, line.data() + done, line.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
      done += static_cast<size_t>(w);
    }
    ::fdatasync(fd_);
  }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace

namespace {
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

BatchResult RunBatch(const RolloutSpec& spec, const BatchOptions& o) {
  if (o.count == 0 || o.count > kMaxRuns) {
    throw std::invalid_argument("--count N needs 1 <= N <= " + std::to_string(kMaxRuns) + " (got " +
                                std::to_string(o.count) + ")");
  }
  if (o.shard.count == 0 || o.shard.index >= o.shard.count) {
    throw std::invalid_argument("--shard I/N needs 0 <= I < N (got " + std::to_string(o.shard.index) + "/" +
                                std::to_string(o.shard.count) + ")");
  }
  if (!o.keep_logs.empty() && o.out_dir.empty()) throw std::invalid_argument("keep_logs needs an output directory");
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = CpuSeconds();
  const Manifest manifest = ManifestOf(spec, o);
  BatchResult result;
  result.columns = manifest.columns;
  std::vector<ResultRow> rows;
  std::unique_ptr<Appender> log;
  if (!o.out_dir.empty()) {
    const fs::path dir(o.out_dir);
    fs::create_directories(dir);
    if (fs::exists(dir / "rollout.json")) {
      const Manifest old = ReadManifest(dir);
      std::string diff = Difference(old, manifest);
      if (diff.empty() && (old.shard.index != o.shard.index || old.shard.count != o.shard.count)) diff = "--shard";
      if (!diff.empty()) {
        throw std::runtime_error(o.out_dir + " holds another batch (" + diff + " differs, see its rollout.json): "
                                 "choose another --out, or delete it to start again");
      }
      log = std::make_unique<Appender>(dir / "runs.jsonl");  // locked before it is read and repaired
      rows = ReadRecords(dir, manifest, true);
    } else {
      if (fs::exists(dir / "runs.jsonl")) {
        throw std::runtime_error(o.out_dir + " has runs.jsonl but no rollout.json: not resuming over it");
      }
      WriteFileAtomically(dir / "rollout.json", ToJson(manifest).dump(2) + "\n");
      log = std::make_unique<Appender>(dir / "runs.jsonl");
    }
  }
  result.resumed = rows.size();
  std::set<uint64_t> done;
  for (const ResultRow& r : rows) done.insert(r.index);
  std::vector<uint64_t> pending;
  uint64_t total = 0;
  for (uint64_t i = o.shard.index; i < o.count; i += o.shard.count) {
    ++total;
    if (!done.count(i)) pending.push_back(i);
  }
  if (!pending.empty()) CheckPerturbedModel(spec, PrepareRun(spec, pending.front()));

  std::mutex mu;  // the log, the rows, the result and the progress
  BatchProgress progress;
  progress.total = total;
  progress.done = progress.resumed = rows.size();
  ParallelFor(pending.size(), o.threads, [&](size_t k) {
    const RolloutRun run = PrepareRun(spec, pending[k]);
    std::string logs;
    if (o.keep_logs.count(run.index)) {
      char name[32];
      std::snprintf(name, sizeof(name), "run_%06llu", static_cast<unsigned long long>(run.index));
      logs = (fs::path(o.out_dir) / "logs" / name).string();
    }
    const RunSummary s = RunClosedLoop(run.scenario, logs);
    ResultRow row = MakeRow(spec, run, s);
    std::lock_guard<std::mutex> lock(mu);
    if (log) log->Write(RecordLine(row));
    rows.push_back(std::move(row));
    ++result.ran;
    result.sim_time += run.scenario.base.duration;
    ++progress.done;
    progress.sim_time = result.sim_time;
    progress.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (o.progress) o.progress(progress);
  });

  std::sort(rows.begin(), rows.end(), [](const ResultRow& a, const ResultRow& b) { return a.index < b.index; });
  result.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.cpu_time = CpuSeconds() - cpu0;
  if (!o.out_dir.empty()) WriteOutputs(o.out_dir, manifest, rows);
  result.rows = std::move(rows);
  return result;
}

BatchResult MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw std::invalid_argument("rollout merge needs at least one directory");
  const fs::path out(out_dir);
  if (fs::exists(out / "rollout.json") || fs::exists(out / "runs.jsonl")) {
    throw std::runtime_error(out_dir + " already holds a batch: merge into a new directory");
  }
  Manifest first = ReadManifest(dirs[0]);
  std::map<uint64_t, ResultRow> all;
  for (const std::string& d : dirs) {
    const Manifest m = ReadManifest(d);
    const std::string diff = Difference(first, m);
    if (!diff.empty()) throw std::runtime_error(d + " is part of another batch than " + dirs[0] + " (" + diff + " differs)");
    for (ResultRow& r : ReadRecords(d, m, false)) {
      auto it = all.find(r.index);
      if (it == all.end()) {
        all.emplace(r.index, std::move(r));
      } else if (std::memcmp(it->second.cells.data(), r.cells.data(), r.cells.size() * sizeof(double)) != 0) {
        throw std::runtime_error("run " + std::to_string(r.index) + " differs between the shards given");
      }
    }
  }
  std::string missing;
  size_t n_missing = 0;
  for (uint64_t i = 0; i < first.count; ++i) {
    if (all.count(i)) continue;
    if (++n_missing <= 10) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  }
  if (n_missing > 0) {
    throw std::runtime_error("rollout merge: " + std::to_string(n_missing) + " of " + std::to_string(first.count) +
                             " runs are in none of the directories (first: " + missing +
                             "); run or resume the shards that hold them");
  }
  BatchResult result;
  result.columns = first.columns;
  for (auto& [i, r] : all) result.rows.push_back(std::move(r));
  first.shard = {0, 1};
  fs::create_directories(out);
  WriteFileAtomically(out / "rollout.json", ToJson(first).dump(2) + "\n");
  std::string lines;
  for (const ResultRow& r : result.rows) lines += RecordLine(r);
  WriteFileAtomically(out / "runs.jsonl", lines);
  WriteOutputs(out, first, result.rows);
  return result;
}

}  // namespace twip::sim
