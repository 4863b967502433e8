#include "sim/robot.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace twip::sim {
namespace {

// ---------------------------------------------------------------------------
// Where the values live in the MJCF (names of mjcf/twip.xml, mjcf/README.md):
// anchor, element and attribute for sim::MjcfAttribute, and how to read the
// compiled value from mjModel.
struct TargetDef {
  const char* key;
  const char* anchor;
  const char* element;
  const char* attribute;
  std::vector<double> (*read)(const mjModel* m, const TwipLayout& L);
};

std::vector<double> Vec(const double* p, int n) { return std::vector<double>(p, p + n); }

// A plugin instance's numeric configuration attribute, or nothing.
std::vector<double> PluginConfig(const mjModel* m, int instance, const char* key) {
  if (instance < 0) return {};
  const char* v = mj_getPluginConfig(m, instance, key);
  if (!v || !*v) return {};
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v) return {};
  return {x};
}
int FrictionInstance(const mjModel* m) { return mj_name2id(m, mjOBJ_PLUGIN, "wheel_friction"); }
int MotorInstance(const mjModel* m, int actuator) { return m->actuator_plugin[actuator]; }

#define TWIP_MOTOR_TARGET(side, key)                                                          \
  {"motor_" #side "." key, "name=\"motor_" #side "\"", "<config key=\"" key "\"", "value",    \
   [](const mjModel* m, const TwipLayout& L) {                                                \
     return PluginConfig(m, MotorInstance(m, L.motor_##side), key);                            \
   }}

const TargetDef kTargets[] = {
    {"body.mass", "<body name=\"body\"", "<inertial", "mass",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_mass + L.body, 1); }},
    {"body.diaginertia", "<body name=\"body\"", "<inertial", "diaginertia",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_inertia + 3 * L.body, 3); }},
    {"body.ipos", "<body name=\"body\"", "<inertial", "pos",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_ipos + 3 * L.body, 3); }},
    {"body.pos", "", "<body name=\"body\"", "pos",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_pos + 3 * L.body, 3); }},
    {"wheel_R.mass", "<body name=\"wheel_R\"", "<inertial", "mass",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_mass + L.wheel_R_body, 1); }},
    {"wheel_R.diaginertia", "<body name=\"wheel_R\"", "<inertial", "diaginertia",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_inertia + 3 * L.wheel_R_body, 3); }},
    {"wheel_L.mass", "<body name=\"wheel_L\"", "<inertial", "mass",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_mass + L.wheel_L_body, 1); }},
    {"wheel_L.diaginertia", "<body name=\"wheel_L\"", "<inertial", "diaginertia",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->body_inertia + 3 * L.wheel_L_body, 3); }},
    {"tyre_R.size", "", "<geom name=\"tyre_R\"", "size",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->geom_size + 3 * L.tyre_R, 1); }},
    {"tyre_L.size", "", "<geom name=\"tyre_L\"", "size",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->geom_size + 3 * L.tyre_L, 1); }},
    {"friction.viscous", "name=\"wheel_friction\"", "<config key=\"viscous\"", "value",
     [](const mjModel* m, const TwipLayout&) { return PluginConfig(m, FrictionInstance(m), "viscous"); }},
    {"friction.coulomb", "name=\"wheel_friction\"", "<config key=\"coulomb\"", "value",
     [](const mjModel* m, const TwipLayout&) { return PluginConfig(m, FrictionInstance(m), "coulomb"); }},
    {"friction.slope", "name=\"wheel_friction\"", "<config key=\"slope\"", "value",
     [](const mjModel* m, const TwipLayout&) { return PluginConfig(m, FrictionInstance(m), "slope"); }},
    TWIP_MOTOR_TARGET(R, "resistance"),
    TWIP_MOTOR_TARGET(R, "ke"),
    TWIP_MOTOR_TARGET(R, "km"),
    TWIP_MOTOR_TARGET(R, "inductance"),
    TWIP_MOTOR_TARGET(R, "vbattery"),
    TWIP_MOTOR_TARGET(R, "imax"),
    TWIP_MOTOR_TARGET(L, "resistance"),
    TWIP_MOTOR_TARGET(L, "ke"),
    TWIP_MOTOR_TARGET(L, "km"),
    TWIP_MOTOR_TARGET(L, "inductance"),
    TWIP_MOTOR_TARGET(L, "vbattery"),
    TWIP_MOTOR_TARGET(L, "imax"),
    // The battery's voltage is also the commanded voltage's range, which the
    // harness's HAL reads as the PWM's full scale (sim/firmware_hal.h).
    {"motor_R.ctrlrange", "", "<plugin name=\"motor_R\"", "ctrlrange",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->actuator_ctrlrange + 2 * L.motor_R, 2); }},
    {"motor_L.ctrlrange", "", "<plugin name=\"motor_L\"", "ctrlrange",
     [](const mjModel* m, const TwipLayout& L) { return Vec(m->actuator_ctrlrange + 2 * L.motor_L, 2); }},
};
#undef TWIP_MOTOR_TARGET

double Nom(const MjcfTargets& t, const char* key, size_t i) { return t.at(key)[i]; }
double& At(MjcfTargets* t, const char* key, size_t i) { return (*t)[key][i]; }

void SetBattery(double v, MjcfTargets* out) {
  for (const char* side : {"motor_R", "motor_L"}) {
    const std::string s(side);
    (*out)[s + ".vbattery"] = {v};
    (*out)[s + ".ctrlrange"] = {-v, v};
  }
}

// A wheel's "inertia" scales its three moments together (the value is I_yy).
void ScaleWheelInertia(const char* key, double v, const MjcfTargets& m, MjcfTargets* out) {
  const double f = v / Nom(m, key, 1);
  for (size_t i = 0; i < 3; ++i) At(out, key, i) = Nom(m, key, i) * f;
  At(out, key, 1) = v;
}

// The motor constant k_M = k_E (the same number in SI units: both scale together).
void SetMotorConstant(const char* km, const char* ke, double v, const MjcfTargets& m, MjcfTargets* out) {
  At(out, km, 0) = v;
  At(out, ke, 0) = Nom(m, ke, 0) * v / Nom(m, km, 0);
}

#define TWIP_SCALAR(target)                                          \
  [](const MjcfTargets& m) { return Nom(m, target, 0); },            \
      [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, target, 0) = v; }

const std::vector<RobotParameter> kParameters = {
    // The body (housing, battery, PCB, motors).
    {"body.mass", "kg", "body mass m_B", 0, 100, true, "body.mass", TWIP_SCALAR("body.mass")},
    {"body.inertia_xx", "kg m^2", "body moment about B_x at its centre of gravity, I_Bxx", 0, 1, true,
     "body.diaginertia", [](const MjcfTargets& m) { return Nom(m, "body.diaginertia", 0); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, "body.diaginertia", 0) = v; }},
    {"body.inertia_yy", "kg m^2",
     "body moment about B_y (the axle) at its centre of gravity, I_Byy less 2 (I_M + I_G) (mjcf/twip.xml)",
     0, 1, true, "body.diaginertia", [](const MjcfTargets& m) { return Nom(m, "body.diaginertia", 1); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, "body.diaginertia", 1) = v; }},
    {"body.inertia_zz", "kg m^2", "body moment about B_z at its centre of gravity, I_Bzz", 0, 1, true,
     "body.diaginertia", [](const MjcfTargets& m) { return Nom(m, "body.diaginertia", 2); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, "body.diaginertia", 2) = v; }},
    // Centre of gravity in the body frame: x forward of the axle, z up the body (l_B).
    {"body.com_x", "m", "centre of gravity forward of the axle (0 in the thesis's model)", -0.1, 0.1, false,
     "body.ipos", [](const MjcfTargets& m) { return Nom(m, "body.ipos", 0); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, "body.ipos", 0) = v; }},
    {"body.com_z", "m", "centre of gravity above the axle, l_B", 0, 0.3, true, "body.ipos",
     [](const MjcfTargets& m) { return Nom(m, "body.ipos", 2); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { At(out, "body.ipos", 2) = v; }},
    // Wheels, each on its own.
    {"wheel_R.mass", "kg", "right wheel mass m_W", 0, 10, true, "wheel_R.mass", TWIP_SCALAR("wheel_R.mass")},
    {"wheel_L.mass", "kg", "left wheel mass m_W", 0, 10, true, "wheel_L.mass", TWIP_SCALAR("wheel_L.mass")},
    {"wheel_R.inertia", "kg m^2", "right wheel moment about the axle I_Wyy (the other two scale with it)",
     0, 1, true, "wheel_R.diaginertia", [](const MjcfTargets& m) { return Nom(m, "wheel_R.diaginertia", 1); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { ScaleWheelInertia("wheel_R.diaginertia", v, m, out); }},
    {"wheel_L.inertia", "kg m^2", "left wheel moment about the axle I_Wyy (the other two scale with it)",
     0, 1, true, "wheel_L.diaginertia", [](const MjcfTargets& m) { return Nom(m, "wheel_L.diaginertia", 1); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { ScaleWheelInertia("wheel_L.diaginertia", v, m, out); }},
    // Wheel radius r_W (both tyres; the body starts r_W above the floor).
    {"wheel.radius", "m", "wheel radius r_W (both wheels)", 0, 1, true, "tyre_R.size",
     [](const MjcfTargets& m) { return Nom(m, "tyre_R.size", 0); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) {
       At(out, "tyre_R.size", 0) = v;
       At(out, "tyre_L.size", 0) = v * Nom(m, "tyre_L.size", 0) / Nom(m, "tyre_R.size", 0);
       At(out, "body.pos", 2) = Nom(m, "body.pos", 2) + v - Nom(m, "tyre_R.size", 0);
     }},
    // Body/wheel friction (3.37), tau_F = d_V w + d_C tanh(d_0 w), both wheels.
    {"friction.viscous", "N m s/rad", "viscous friction d_V", 0, 10, false, "friction.viscous",
     TWIP_SCALAR("friction.viscous")},
    {"friction.coulomb", "N m", "Coulomb friction d_C", 0, 10, false, "friction.coulomb",
     TWIP_SCALAR("friction.coulomb")},
    {"friction.slope", "s/rad", "slope d_0 of the tanh approximation", 0, 1e4, true, "friction.slope",
     TWIP_SCALAR("friction.slope")},
    // Motors, each on its own.
    {"motor_R.resistance", "Ohm", "right armature resistance R_M", 0, 1e3, true, "motor_R.resistance",
     TWIP_SCALAR("motor_R.resistance")},
    {"motor_L.resistance", "Ohm", "left armature resistance R_M", 0, 1e3, true, "motor_L.resistance",
     TWIP_SCALAR("motor_L.resistance")},
    {"motor_R.constant", "N m/A", "right motor constant k_M = k_E", 0, 1, true, "motor_R.km",
     [](const MjcfTargets& m) { return Nom(m, "motor_R.km", 0); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { SetMotorConstant("motor_R.km", "motor_R.ke", v, m, out); }},
    {"motor_L.constant", "N m/A", "left motor constant k_M = k_E", 0, 1, true, "motor_L.km",
     [](const MjcfTargets& m) { return Nom(m, "motor_L.km", 0); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { SetMotorConstant("motor_L.km", "motor_L.ke", v, m, out); }},
    {"motor_R.inductance", "H", "right armature inductance L_M", 0, 1, true, "motor_R.inductance",
     TWIP_SCALAR("motor_R.inductance")},
    {"motor_L.inductance", "H", "left armature inductance L_M", 0, 1, true, "motor_L.inductance",
     TWIP_SCALAR("motor_L.inductance")},
    // Power electronics (2.3.2).
    {"battery.voltage", "V", "battery voltage u_B, the full scale of the PWM (both bridges)", 0, 50, true,
     "motor_R.vbattery", [](const MjcfTargets& m) { return Nom(m, "motor_R.vbattery", 0); },
     [](double v, const MjcfTargets&, MjcfTargets* out) { SetBattery(v, out); }},
    {"driver.current_limit", "A", "the driver's current limit i_max (both bridges)", 0, 100, true,
     "motor_R.imax", [](const MjcfTargets& m) { return Nom(m, "motor_R.imax", 0); },
     [](double v, const MjcfTargets&, MjcfTargets* out) {
       At(out, "motor_R.imax", 0) = v;
       At(out, "motor_L.imax", 0) = v;
     }},
};
#undef TWIP_SCALAR

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof(b), "%.17g", x);
  return b;
}

}  // namespace

const std::vector<RobotParameter>& RobotParameters() { return kParameters; }

const RobotParameter* FindRobotParameter(const std::string& name) {
  for (const RobotParameter& p : kParameters) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

MjcfTargets ReadMjcfTargets(const mjModel* m, const std::string& label) {
  const TwipLayout L = TwipLayout::Find(m, label);
  MjcfTargets t;
  for (const TargetDef& d : kTargets) t[d.key] = d.read(m, L);
  return t;
}

const MjcfTargets& FileMjcfTargets(const std::string& model_path) {
  // Compiled once per process and path (a model file does not change during a run).
  static std::mutex mu;
  static std::map<std::string, MjcfTargets> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(model_path);
  if (it == cache.end()) {
    Loaded l = LoadMjcf(model_path);
    it = cache.emplace(model_path, ReadMjcfTargets(l.model.get(), model_path)).first;
  }
  return it->second;
}

MjcfTargets ApplyRobot(const MjcfTargets& model, const RobotValues& values) {
  MjcfTargets out = model;
  for (const RobotParameter& p : kParameters) {
    auto v = values.find(p.name);
    if (v == values.end() || model.at(p.needs).empty() || v->second == p.nominal(model)) continue;
    p.apply(v->second, model, &out);
  }
  return out;
}

RobotValues RobotValuesOf(const MjcfTargets& targets) {
  RobotValues v;
  for (const RobotParameter& p : kParameters) {
    if (!targets.at(p.needs).empty()) v[p.name] = p.nominal(targets);
  }
  return v;
}

std::vector<MjcfAttribute> MjcfAttributesFor(const MjcfTargets& model, const MjcfTargets& out) {
  std::vector<MjcfAttribute> a;
  for (const TargetDef& d : kTargets) {
    const std::vector<double>& v = out.at(d.key);
    if (v == model.at(d.key)) continue;
    std::string text;
    for (double x : v) {
      if (!text.empty()) text += ' ';
      text += Num(x);
    }
    a.push_back({d.anchor, d.element, d.attribute, text});
  }
  return a;
}

void CheckMjcfTargets(const mjModel* m, const std::string& label, const MjcfTargets& want) {
  const MjcfTargets got = ReadMjcfTargets(m, label);
  for (const TargetDef& d : kTargets) {
    if (got.at(d.key) == want.at(d.key)) continue;
    std::string w, h;
    for (double x : want.at(d.key)) w += " " + Num(x);
    for (double x : got.at(d.key)) h += " " + Num(x);
    throw LoadError(label + ": the robot's variant has " + d.key + " =" + h + " instead of" + w +
                    " (attribute '" + d.attribute + "' of '" + d.element + "' after '" + d.anchor +
                    "'): is the MJCF laid out like mjcf/twip.xml?");
  }
}

RobotValues ParseRobotSection(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object()) {
    FailField(file, "robot", "must be an object of robot parameters, e.g. {\"body.mass\": 0.308} "
                             "(docs/robot.md)");
  }
  RobotValues values;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string field = "robot." + it.key();
    const RobotParameter* p = FindRobotParameter(it.key());
    if (!p) {
      std::string known;
      for (const RobotParameter& q : kParameters) known += (known.empty() ? "" : ", ") + std::string(q.name);
      FailField(file, field, "is not a robot parameter (known: " + known + ")");
    }
    const double v = it->is_number() ? it->get<double>() : 0;
    if (!it->is_number() || !std::isfinite(v) || v < p->lo || (p->lo_open && v <= p->lo) || v > p->hi) {
      std::ostringstream s;
      s << "must be a number in " << (p->lo_open ? "(" : "[") << p->lo << ", " << p->hi << "] " << p->unit
        << ", the " << p->what << " (got " << it->dump() << ")";
      FailField(file, field, s.str());
    }
    values[p->name] = v;
  }
  return values;
}

model::Params AnalyticParams(const RobotValues& v) {
  model::Params p;
  // A value the model has (a model without a part keeps the thesis's value).
  auto get = [&](const char* name, double fallback) {
    auto it = v.find(name);
    return it == v.end() ? fallback : it->second;
  };
  auto mean = [&](const char* r, const char* l, double fallback) {
    return 0.5 * (get(r, fallback) + get(l, fallback));
  };
  const model::Params nominal;
  p.m_B = get("body.mass", nominal.m_B);
  p.l_B = get("body.com_z", nominal.l_B);
  p.I_Bxx = get("body.inertia_xx", nominal.I_Bxx);
  p.I_Byy = get("body.inertia_yy", nominal.I_Byy - 2 * (p.I_M + p.I_G)) + 2 * (p.I_M + p.I_G);
  p.I_Bzz = get("body.inertia_zz", nominal.I_Bzz);
  p.m_W = mean("wheel_R.mass", "wheel_L.mass", nominal.m_W);
  p.I_Wyy = mean("wheel_R.inertia", "wheel_L.inertia", nominal.I_Wyy);
  p.I_Wxx = nominal.I_Wxx * (p.I_Wyy / nominal.I_Wyy);
  p.I_Wzz = nominal.I_Wzz * (p.I_Wyy / nominal.I_Wyy);
  p.r_W = get("wheel.radius", nominal.r_W);
  p.d_V = get("friction.viscous", nominal.d_V);
  p.d_C = get("friction.coulomb", nominal.d_C);
  p.d_0 = get("friction.slope", nominal.d_0);
  p.R_M = mean("motor_R.resistance", "motor_L.resistance", nominal.R_M);
  p.k_M = mean("motor_R.constant", "motor_L.constant", nominal.k_M);
  p.k_E = p.k_M * (nominal.k_E / nominal.k_M);
  p.L_M = mean("motor_R.inductance", "motor_L.inductance", nominal.L_M);
  p.u_battery = get("battery.voltage", nominal.u_battery);
  p.i_max = get("driver.current_limit", nominal.i_max);
  return p;
}

}  // namespace twip::sim
