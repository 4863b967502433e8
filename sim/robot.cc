#include "sim/robot.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <array>
#include <memory>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace twip::sim {
namespace {

// ---------------------------------------------------------------------------
// Where the values live in the MJCF (names of mjcf/twip.xml, mjcf/README.md):
// the kind of element, its name and, for a plugin, the configuration key. The
// compiled value is read from mjModel; a variant sets it on the mjSpec element.
enum class Site {
  kBodyMass, kBodyInertia, kBodyIpos, kBodyPos,  // a body's <inertial> and its frame
  kGeomSize,                                     // a geom's first size (a sphere's radius)
  kCtrlRange,                                    // an actuator's control range
  kMotorConfig,                                  // the twip.dcmotor plugin of an actuator
  kFrictionConfig,                               // a twip.friction instance of <extension>
  kSensorConfig,                                 // the plugin of a sensor
  kTimestep,                                     // <option timestep>
  kTendonCoef,                                   // a fixed tendon's coefficient of one joint
};

struct TargetDef {
  const char* key;
  Site site;
  const char* element;
  const char* config = "";
};

#define TWIP_MOTOR_TARGET(side, key) {"motor_" #side "." key, Site::kMotorConfig, "motor_" #side, key}

const TargetDef kTargets[] = {
    {"body.mass", Site::kBodyMass, "body"},
    {"body.diaginertia", Site::kBodyInertia, "body"},
    {"body.ipos", Site::kBodyIpos, "body"},
    {"body.pos", Site::kBodyPos, "body"},
    {"wheel_R.mass", Site::kBodyMass, "wheel_R"},
    {"wheel_R.diaginertia", Site::kBodyInertia, "wheel_R"},
    {"wheel_L.mass", Site::kBodyMass, "wheel_L"},
    {"wheel_L.diaginertia", Site::kBodyInertia, "wheel_L"},
    {"tyre_R.size", Site::kGeomSize, "tyre_R"},
    {"tyre_L.size", Site::kGeomSize, "tyre_L"},
    {"friction.viscous", Site::kFrictionConfig, "wheel_friction", "viscous"},
    {"friction.coulomb", Site::kFrictionConfig, "wheel_friction", "coulomb"},
    {"friction.slope", Site::kFrictionConfig, "wheel_friction", "slope"},
    TWIP_MOTOR_TARGET(R, "resistance"),
    TWIP_MOTOR_TARGET(R, "ke"),
    TWIP_MOTOR_TARGET(R, "km"),
    TWIP_MOTOR_TARGET(R, "inductance"),
    TWIP_MOTOR_TARGET(R, "vbattery"),
    TWIP_MOTOR_TARGET(R, "imax"),
    TWIP_MOTOR_TARGET(R, "gear"),
    TWIP_MOTOR_TARGET(L, "resistance"),
    TWIP_MOTOR_TARGET(L, "ke"),
    TWIP_MOTOR_TARGET(L, "km"),
    TWIP_MOTOR_TARGET(L, "inductance"),
    TWIP_MOTOR_TARGET(L, "vbattery"),
    TWIP_MOTOR_TARGET(L, "imax"),
    TWIP_MOTOR_TARGET(L, "gear"),
    // The rotor and intermediate gear of each motor as fixed tendons
    // (mjcf/twip.xml, (3.31)): their coefficients of the wheel joint are the
    // gear ratios n_WM and -n_WG.
    {"rotor_R.coef", Site::kTendonCoef, "rotor_R", "wheel_R"},
    {"gear_R.coef", Site::kTendonCoef, "gear_R", "wheel_R"},
    {"rotor_L.coef", Site::kTendonCoef, "rotor_L", "wheel_L"},
    {"gear_L.coef", Site::kTendonCoef, "gear_L", "wheel_L"},
    // The battery's voltage is also the commanded voltage's range, which the
    // harness's HAL reads as the PWM's full scale (sim/firmware_hal.h).
    {"motor_R.ctrlrange", Site::kCtrlRange, "motor_R"},
    {"motor_L.ctrlrange", Site::kCtrlRange, "motor_L"},
    // The gyro's white noise [rad/s] per axis (absent: the plugin's default),
    // off in the noise-free variant of `twip clock` (sim/clock_log.h).
    {"gyro.noise", Site::kSensorConfig, "gyro", "noise"},
    // The physics step (a scene's <option>; tests of the step's effect).
    {"option.timestep", Site::kTimestep, ""},
};
#undef TWIP_MOTOR_TARGET

bool IsPlugin(Site s) { return s == Site::kMotorConfig || s == Site::kFrictionConfig || s == Site::kSensorConfig; }

const TargetDef* FindTarget(const std::string& key) {
  for (const TargetDef& d : kTargets) {
    if (key == d.key) return &d;
  }
  return nullptr;
}

std::vector<double> Vec(const double* p, int n) { return std::vector<double>(p, p + n); }

int Id(const mjModel* m, mjtObj type, const char* name, const std::string& label) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) {
    throw LoadError(label + ": the robot's model has no " + mju_type2Str(type) + " named '" + name +
                    "' (the names of mjcf/twip.xml, mjcf/README.md)");
  }
  return id;
}

int PluginInstance(const mjModel* m, const TargetDef& d, const std::string& label) {
  switch (d.site) {
    case Site::kMotorConfig: return m->actuator_plugin[Id(m, mjOBJ_ACTUATOR, d.element, label)];
    case Site::kSensorConfig: return m->sensor_plugin[Id(m, mjOBJ_SENSOR, d.element, label)];
    default: return Id(m, mjOBJ_PLUGIN, d.element, label);
  }
}

// A plugin instance's numeric configuration attribute (numbers separated by
// spaces), or nothing if it is absent or not numbers.
std::vector<double> PluginConfig(const mjModel* m, int instance, const char* key) {
  if (instance < 0) return {};
  const char* v = mj_getPluginConfig(m, instance, key);
  std::vector<double> out;
  for (char* end = nullptr; v && *v; v = end) {
    const double x = std::strtod(v, &end);
    if (end == v) return {};
    out.push_back(x);
    while (*end == ' ') ++end;
  }
  return out;
}

std::vector<double> Read(const mjModel* m, const TargetDef& d, const std::string& label) {
  switch (d.site) {
    case Site::kBodyMass: return Vec(m->body_mass + Id(m, mjOBJ_BODY, d.element, label), 1);
    case Site::kBodyInertia: return Vec(m->body_inertia + 3 * Id(m, mjOBJ_BODY, d.element, label), 3);
    case Site::kBodyIpos: return Vec(m->body_ipos + 3 * Id(m, mjOBJ_BODY, d.element, label), 3);
    case Site::kBodyPos: return Vec(m->body_pos + 3 * Id(m, mjOBJ_BODY, d.element, label), 3);
    case Site::kGeomSize: return Vec(m->geom_size + 3 * Id(m, mjOBJ_GEOM, d.element, label), 1);
    case Site::kCtrlRange: return Vec(m->actuator_ctrlrange + 2 * Id(m, mjOBJ_ACTUATOR, d.element, label), 2);
    case Site::kTimestep: return Vec(&m->opt.timestep, 1);
    case Site::kTendonCoef: {
      const int t = Id(m, mjOBJ_TENDON, d.element, label);
      const int joint = Id(m, mjOBJ_JOINT, d.config, label);
      for (int w = m->tendon_adr[t]; w < m->tendon_adr[t] + m->tendon_num[t]; ++w) {
        if (m->wrap_type[w] == mjWRAP_JOINT && m->wrap_objid[w] == joint) return Vec(m->wrap_prm + w, 1);
      }
      throw LoadError(label + ": tendon '" + d.element + "' must be a fixed tendon of joint '" + d.config + "'");
    }
    default: return PluginConfig(m, PluginInstance(m, d, label), d.config);
  }
}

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

// A motor's gear ratio n_WM: the plugin's, the rotor tendon's coefficient
// (n_WM) and the intermediate gear's (-n_WG), both stages scaled alike.
void SetGear(const char* gear, const char* rotor, const char* stage, double v, const MjcfTargets& m,
             MjcfTargets* out) {
  const double f = v / Nom(m, gear, 0);
  At(out, gear, 0) = v;
  At(out, rotor, 0) = Nom(m, rotor, 0) * f;
  At(out, stage, 0) = Nom(m, stage, 0) * std::sqrt(f);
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
    {"motor_R.gear", "-", "right gear ratio wheel to motor n_WM (two equal stages: the intermediate gear turns at "
     "n_WG = sqrt(n_WM))", 1, 1e4, false, "motor_R.gear",
     [](const MjcfTargets& m) { return Nom(m, "motor_R.gear", 0); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { SetGear("motor_R.gear", "rotor_R.coef", "gear_R.coef", v, m, out); }},
    {"motor_L.gear", "-", "left gear ratio wheel to motor n_WM (two equal stages: the intermediate gear turns at "
     "n_WG = sqrt(n_WM))", 1, 1e4, false, "motor_L.gear",
     [](const MjcfTargets& m) { return Nom(m, "motor_L.gear", 0); },
     [](double v, const MjcfTargets& m, MjcfTargets* out) { SetGear("motor_L.gear", "rotor_L.coef", "gear_L.coef", v, m, out); }},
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

std::string NumText(const std::vector<double>& v) {
  std::string text;
  for (double x : v) text += (text.empty() ? "" : " ") + Num(x);
  return text;
}

// The model file, parsed once per process and path (a model file does not
// change during a run): its spec, which every variant copies, and the
// compiled model's values and plugin configurations.
struct FileModel {
  std::unique_ptr<mjSpec, void (*)(mjSpec*)> spec{nullptr, mj_deleteSpec};
  MjcfTargets targets;
  // element -> its plugin's name and configuration (key, value), for the
  // plugin targets' elements
  std::map<std::string, std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> configs;
};

const FileModel& File(const std::string& path) {
  static std::mutex mu;
  static std::map<std::string, FileModel> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(path);
  if (it != cache.end()) return it->second;
  FileModel f;
  Loaded l = LoadMjcf(path);  // the file's own errors, named as LoadMjcf names them
  const mjModel* m = l.model.get();
  f.targets = ReadMjcfTargets(m, path);
  for (const TargetDef& d : kTargets) {
    if (!IsPlugin(d.site) || f.configs.count(d.element)) continue;
    const int instance = PluginInstance(m, d, path);
    if (instance < 0) continue;
    const mjpPlugin* plugin = mjp_getPluginAtSlot(m->plugin[instance]);
    auto& [name, config] = f.configs[d.element];
    name = plugin->name;
    for (int i = 0; i < plugin->nattribute; ++i) {
      const char* v = mj_getPluginConfig(m, instance, plugin->attributes[i]);
      if (v && *v) config.emplace_back(plugin->attributes[i], v);
    }
  }
  f.spec.reset(ParseMjcfSpec(path));
  return cache.emplace(path, std::move(f)).first->second;
}

template <typename T>
T* SpecElement(mjSpec* s, mjtObj type, const char* name, T* (*as)(mjsElement*), const std::string& label) {
  mjsElement* e = mjs_findElement(s, type, name);
  T* t = e ? as(e) : nullptr;
  if (!t) throw LoadError(label + ": the robot's model has no " + mju_type2Str(type) + " named '" + name + "'");
  return t;
}

// The number of values of a target.
size_t Size(const TargetDef& d) {
  switch (d.site) {
    case Site::kBodyInertia: case Site::kBodyIpos: case Site::kBodyPos: return 3;
    case Site::kCtrlRange: return 2;
    case Site::kSensorConfig: return 3;
    default: return 1;
  }
}

// Sets n doubles of the spec at `to`, and how to set them back.
void Set(const std::vector<double>& v, double* to, SpecUndo& undo) {
  undo.push_back([to, old = std::vector<double>(to, to + v.size())] { std::copy(old.begin(), old.end(), to); });
  std::copy(v.begin(), v.end(), to);
}

// mjSpec sets a plugin's configuration only as a whole, from a C++ map of
// libmujoco's own C++ library (libc++, linked into libmujoco), which code
// built with another library cannot construct: the map is made by MuJoCo's
// own parser from the configuration alone and handed over between specs.
void SetPluginConfig(mjsPlugin* target, const std::string& plugin,
                     const std::vector<std::pair<std::string, std::string>>& config, const std::string& label) {
  auto attr = [](const std::string& v) {
    std::string out;
    for (char c : v) {
      switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '"': out += "&quot;"; break;
        default: out += c;
      }
    }
    return out;
  };
  std::string xml = "<mujoco><extension><plugin plugin=\"" + attr(plugin) + "\"><instance name=\"config\">";
  for (const auto& [key, value] : config) {
    xml += "<config key=\"" + attr(key) + "\" value=\"" + attr(value) + "\"/>";
  }
  xml += "</instance></plugin></extension></mujoco>";
  std::array<char, 1024> error{};
  std::unique_ptr<mjSpec, void (*)(mjSpec*)> s(mj_parseXMLString(xml.c_str(), nullptr, error.data(), error.size()),
                                               mj_deleteSpec);
  mjsElement* e = s ? mjs_findElement(s.get(), mjOBJ_PLUGIN, "config") : nullptr;
  if (!e) throw LoadError(label + ": cannot configure plugin " + plugin + ": " + error.data());
  mjs_setPluginAttributes(target, const_cast<void*>(mjs_getPluginAttributes(mjs_asPlugin(e))));
}

// mjSpec sets a fixed tendon's coefficients only when its joints are added:
// the tendons are added again, in their order, each as it was (every field,
// its strings and user data) with the new coefficients.
void SetTendonCoefficients(mjSpec* s, const std::map<std::string, std::pair<std::string, double>>& coefs,
                           const std::string& label) {
  struct Saved {
    mjsTendon fields;
    std::string name, material, info;
    std::vector<double> userdata;
    std::vector<std::pair<std::string, double>> joints;
  };
  std::vector<Saved> saved;
  std::vector<mjsElement*> elements;
  for (mjsElement* e = mjs_firstElement(s, mjOBJ_TENDON); e; e = mjs_nextElement(s, e)) {
    const mjsTendon* t = mjs_asTendon(e);
    Saved k{*t, mjs_getString(mjs_getName(e)), mjs_getString(t->material), mjs_getString(t->info), {}, {}};
    int n = 0;
    const double* u = mjs_getDouble(t->userdata, &n);
    k.userdata.assign(u, u + n);
    for (int i = 0; i < mjs_getWrapNum(t); ++i) {
      const mjsWrap* w = mjs_getWrap(t, i);
      mjsElement* target = mjs_getWrapTarget(w);
      if (w->type != mjWRAP_JOINT || !target) {
        throw LoadError(label + ": tendon '" + k.name + "' must be a fixed tendon (joints alone) for its "
                        "coefficients to change with the gear ratio");
      }
      std::string joint = mjs_getString(mjs_getName(target));
      double coef = mjs_getWrapCoef(w);
      auto c = coefs.find(k.name);
      if (c != coefs.end() && c->second.first == joint) coef = c->second.second;
      k.joints.emplace_back(std::move(joint), coef);
    }
    saved.push_back(std::move(k));
    elements.push_back(e);
  }
  for (const auto& [tendon, jc] : coefs) {
    if (std::none_of(saved.begin(), saved.end(), [&](const Saved& k) { return k.name == tendon; })) {
      throw LoadError(label + ": the robot's model has no tendon named '" + tendon + "'");
    }
  }
  for (mjsElement* e : elements) mjs_delete(s, e);
  for (const Saved& k : saved) {
    mjsTendon* t = mjs_addTendon(s, mjs_getSpecDefault(s));
    mjsTendon fields = k.fields;
    fields.element = t->element;
    fields.material = t->material;
    fields.userdata = t->userdata;
    fields.info = t->info;
    *t = fields;
    mjs_setName(t->element, k.name.c_str());
    mjs_setString(t->material, k.material.c_str());
    mjs_setString(t->info, k.info.c_str());
    mjs_setDouble(t->userdata, k.userdata.data(), static_cast<int>(k.userdata.size()));
    for (const auto& [joint, coef] : k.joints) mjs_wrapJoint(t, joint.c_str(), coef);
  }
}

// LoadError unless every key of the variant is a target with its number of values.
void CheckVariant(const MjcfTargets& variant, const std::string& label) {
  for (const auto& [key, v] : variant) {
    const TargetDef* d = FindTarget(key);
    if (!d) throw LoadError(label + ": '" + key + "' is not a value of the robot's model (sim/robot.cc)");
    if (v.size() != Size(*d)) {
      throw LoadError(label + ": target '" + key + "' needs " + std::to_string(Size(*d)) + " numbers, got " +
                      std::to_string(v.size()));
    }
  }
}

mjsPlugin* SpecPlugin(mjSpec* s, const TargetDef& d, const std::string& label) {
  switch (d.site) {
    case Site::kMotorConfig: return &SpecElement(s, mjOBJ_ACTUATOR, d.element, mjs_asActuator, label)->plugin;
    case Site::kSensorConfig: return &SpecElement(s, mjOBJ_SENSOR, d.element, mjs_asSensor, label)->plugin;
    default: return SpecElement(s, mjOBJ_PLUGIN, d.element, mjs_asPlugin, label);
  }
}

// Sets the variant's values on the elements of `s`, the file's spec, and
// records how to set the file's values back.
void WriteVariant(mjSpec* s, const FileModel& f, const MjcfTargets& variant, const std::string& label,
                  SpecUndo& undo) {
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> configs;  // element -> changed
  std::map<std::string, std::pair<std::string, double>> coefs, file_coefs;  // tendon -> joint, coefficient
  for (const auto& [key, v] : variant) {
    const TargetDef& d = *FindTarget(key);
    switch (d.site) {
      case Site::kBodyMass: Set(v, &SpecElement(s, mjOBJ_BODY, d.element, mjs_asBody, label)->mass, undo); break;
      case Site::kBodyInertia: Set(v, SpecElement(s, mjOBJ_BODY, d.element, mjs_asBody, label)->inertia, undo); break;
      case Site::kBodyIpos: Set(v, SpecElement(s, mjOBJ_BODY, d.element, mjs_asBody, label)->ipos, undo); break;
      case Site::kBodyPos: Set(v, SpecElement(s, mjOBJ_BODY, d.element, mjs_asBody, label)->pos, undo); break;
      case Site::kGeomSize: Set(v, SpecElement(s, mjOBJ_GEOM, d.element, mjs_asGeom, label)->size, undo); break;
      case Site::kCtrlRange:
        Set(v, SpecElement(s, mjOBJ_ACTUATOR, d.element, mjs_asActuator, label)->ctrlrange, undo);
        break;
      case Site::kTimestep: Set(v, &s->option.timestep, undo); break;
      case Site::kTendonCoef:
        coefs[d.element] = {d.config, v[0]};
        file_coefs[d.element] = {d.config, f.targets.at(key).at(0)};
        break;
      default: configs[d.element].emplace_back(d.config, NumText(v));
    }
  }
  for (const auto& [element, changed] : configs) {
    const TargetDef* d = nullptr;
    for (const TargetDef& t : kTargets) {
      if (IsPlugin(t.site) && element == t.element) d = &t;
    }
    mjsPlugin* plugin = SpecPlugin(s, *d, label);
    const auto& [name, file_config] = f.configs.at(element);
    auto config = file_config;
    for (const auto& [key, value] : changed) {
      auto it = std::find_if(config.begin(), config.end(), [&](const auto& kv) { return kv.first == key; });
      if (it == config.end()) {
        config.emplace_back(key, value);
      } else {
        it->second = value;
      }
    }
    undo.push_back([plugin, name = name, file_config = file_config, label] {
      SetPluginConfig(plugin, name, file_config, label);
    });
    SetPluginConfig(plugin, name, config, label);
  }
  if (!coefs.empty()) {
    undo.push_back([s, file_coefs, label] { SetTendonCoefficients(s, file_coefs, label); });
    SetTendonCoefficients(s, coefs, label);
  }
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
  TwipLayout::Find(m, label);  // the robot's structure, named where it is missing
  MjcfTargets t;
  for (const TargetDef& d : kTargets) t[d.key] = Read(m, d, label);
  return t;
}

const MjcfTargets& FileMjcfTargets(const std::string& model_path) { return File(model_path).targets; }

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

MjcfTargets ChangedTargets(const MjcfTargets& model, const MjcfTargets& out) {
  MjcfTargets changed;
  for (const auto& [key, v] : out) {
    auto it = model.find(key);
    if (it == model.end() || it->second != v) changed[key] = v;
  }
  return changed;
}

MjcfTargets RobotVariant(const std::string& model_path, const RobotValues& values) {
  const MjcfTargets& file = FileMjcfTargets(model_path);
  return ChangedTargets(file, ApplyRobot(file, values));
}

Loaded LoadRobotVariant(const std::string& model_path, const MjcfTargets& variant) {
  const std::string label = model_path + " (variant)";
  CheckVariant(variant, label);
  const FileModel& f = File(model_path);
  // The file's own spec, edited and set back under the loader's lock
  // (mj_copySpec drops the named plugin instances of <extension>).
  return CompileSpec(
      f.spec.get(), [&](SpecUndo& undo) { WriteVariant(f.spec.get(), f, variant, label, undo); }, label);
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
  p.n_WM = mean("motor_R.gear", "motor_L.gear", nominal.n_WM);
  p.n_WG = nominal.n_WG * std::sqrt(p.n_WM / nominal.n_WM);
  p.u_battery = get("battery.voltage", nominal.u_battery);
  p.i_max = get("driver.current_limit", nominal.i_max);
  return p;
}

}  // namespace twip::sim
