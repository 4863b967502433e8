#include "plugins/dc_motor.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "plugins/plugin_config.h"
#include "plugins/plugin_lifecycle.h"

namespace twip::plugins {
namespace {

// Attribute names, once. Units are SI; see README.md.
constexpr char kAttrResistance[] = "resistance";  // [Ohm]
constexpr char kAttrInductance[] = "inductance";  // [H]
constexpr char kAttrKe[] = "ke";                  // [V s/rad]
constexpr char kAttrKm[] = "km";                  // [N m/A]
constexpr char kAttrGear[] = "gear";              // [-]
constexpr char kAttrBattery[] = "vbattery";       // [V]
constexpr char kAttrImax[] = "imax";              // [A]
constexpr char kAttrBridge[] = "bridge";          // brake | coast
constexpr char kAttrPwm[] = "pwmfreq";            // [Hz]
const char* const kAttributes[] = {kAttrResistance, kAttrInductance, kAttrKe, kAttrKm, kAttrGear,
                                   kAttrBattery, kAttrImax, kAttrBridge, kAttrPwm};

// The actuator that carries plugin `instance`, or -1.
int ActuatorOf(const mjModel* m, int instance) {
  for (int a = 0; a < m->nu; ++a) {
    if (m->actuator_plugin[a] == instance) return a;
  }
  return -1;
}

std::string ActuatorLabel(const mjModel* m, int a) {
  if (a < 0) return "no actuator";
  const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
  return name ? "actuator '" + std::string(name) + "'" : "actuator #" + std::to_string(a);
}

}  // namespace

std::optional<DcMotorConfig> DcMotorConfig::FromModel(const mjModel* m, int instance,
                                                      std::string* error) {
  const int a = ActuatorOf(m, instance);
  PluginConfig cfg(m, instance, kDcMotorName, ActuatorLabel(m, a));
  DcMotorConfig c;
  const double inf = mjMAXVAL;
  // Defaults: thesis Table A.1 and Section 2.3.2.
  c.circuit.R = cfg.Number(kAttrResistance, 1.5, 0, inf, "Ohm", true);
  c.circuit.L = cfg.Number(kAttrInductance, 4e-4, 0, inf, "H", true);
  c.k_E = cfg.Number(kAttrKe, 3.76e-3, 0, inf, "V s/rad", true);
  c.k_M = cfg.Number(kAttrKm, 3.76e-3, 0, inf, "N m/A", true);
  c.n = cfg.Number(kAttrGear, (78.0 / 11.0) * (78.0 / 11.0), 0, inf, "(wheel to motor)", true);
  c.circuit.u_battery = cfg.Number(kAttrBattery, 7.4, 0, inf, "V", true);
  c.circuit.i_max = cfg.Number(kAttrImax, 3.0, 0, inf, "A", true);
  const std::string bridge = cfg.Word(kAttrBridge, "brake", {"brake", "coast"});
  c.circuit.mode = bridge == "coast" ? BridgeMode::kCoast : BridgeMode::kBrake;
  c.circuit.pwm_frequency = cfg.Number(kAttrPwm, 6000.0, 0, 1e7, "Hz", true);

  if (a < 0) {
    cfg.Fail("the plugin instance is not used by any <actuator><plugin .../>; attach it with "
             "<plugin joint=\"...\" plugin=\"twip.dcmotor\" actdim=\"1\">");
  } else {
    if (m->actuator_trntype[a] != mjTRN_JOINT) {
      cfg.Fail("the actuator must act on a joint: use <plugin joint=\"wheel_R\" ...>");
    } else if (m->jnt_type[m->actuator_trnid[2 * a]] != mjJNT_HINGE) {
      cfg.Fail("the actuator's joint must be a hinge");
    }
    if (m->actuator_actnum[a] != 1) {
      cfg.Fail("the armature current is the actuator's activation: set actdim=\"1\" (found " +
               std::to_string(m->actuator_actnum[a]) + ")");
    }
    if (m->actuator_gear[6 * a] != 1.0) {
      cfg.Fail("leave the actuator's gear at 1; the gear ratio is the plugin attribute 'gear'");
    }
  }
  if (!cfg.ok()) {
    if (error) *error = cfg.error();
    return std::nullopt;
  }
  return c;
}

double DcMotorConfig::ImplicitDamping(double h) const {
  const double tau = circuit.L / circuit.R;
  return n * n * k_E * k_M / circuit.R * BackEmfRampFactors(tau, h).mean;
}

std::string BackEmfDampingError(const mjModel* m, int a, const DcMotorConfig& config) {
  const int joint = m->actuator_trnid[2 * a];
  const double damping = m->dof_damping[m->jnt_dofadr[joint]];
  const double need = config.ImplicitDamping(m->opt.timestep);
  if (damping == 0 || std::abs(damping - need) <= kDampingTolerance * need) return "";
  const char* name = mj_id2name(m, mjOBJ_JOINT, joint);
  // Shortest round-trip forms: the value printed is the value to write.
  auto shortest = [](double x) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), x);
    return std::string(buf, r.ptr);
  };
  return std::string(kDcMotorName) + " on " + ActuatorLabel(m, a) + ": joint '" + (name ? name : "?") +
         "' has damping=\"" + shortest(damping) + "\", but the back-EMF's implicit part at timestep=\"" +
         shortest(m->opt.timestep) + "\" is damping=\"" + shortest(need) +
         "\" (n^2 k_E k_M / R times the ramp factor, plugins/README.md): set that value on the joint "
         "for this timestep (0 couples the back-EMF explicitly); viscous wheel friction belongs to "
         "twip.friction's 'viscous'";
}

void SetBackEmfDamping(mjModel* m, const std::vector<int>& joints) {
  for (int a = 0; a < m->nu; ++a) {
    const int instance = m->actuator_plugin[a];
    if (instance < 0) continue;
    const mjpPlugin* plugin = mjp_getPluginAtSlot(m->plugin[instance]);
    if (!plugin || std::string(plugin->name) != kDcMotorName) continue;
    const auto config = DcMotorConfig::FromModel(m, instance, nullptr);
    if (!config) continue;  // the plugin's creation reports the bad attribute
    const int joint = m->actuator_trnid[2 * a];
    mjtNum& damping = m->dof_damping[m->jnt_dofadr[joint]];
    const bool listed = std::find(joints.begin(), joints.end(), joint) != joints.end();
    if (damping != 0 || listed) damping = config->ImplicitDamping(m->opt.timestep);
  }
}

DcMotor* DcMotor::Create(const mjModel* m, int instance) {
  std::string error;
  auto config = DcMotorConfig::FromModel(m, instance, &error);
  if (config) error = BackEmfDampingError(m, ActuatorOf(m, instance), *config);
  if (!error.empty()) {
    mju_warning("%s", error.c_str());
    return nullptr;
  }
  return new DcMotor(*config, ActuatorOf(m, instance), instance);
}

CircuitStep DcMotor::Step(const mjModel* m, const mjData* d) const {
  const int a = actuator_id_;
  const double i0 = d->act[m->actuator_actadr[a]];
  // [rad/s] wheel relative to body; read from qvel (not actuator_velocity) so the
  // step is a function of the state alone, also between mj_step calls.
  const double omega_delta = d->qvel[dof(m)];
  const double e = config_.k_E * config_.n * omega_delta;  // back-EMF (3.67)
  return IntegrateCircuit(config_.circuit, i0, d->ctrl[a], e, d->time, m->opt.timestep);
}

void DcMotor::Compute(const mjModel* m, mjData* d) const {
  const CircuitStep s = Step(m, d);
  const int j = dof(m);
  mjtNum* start = d->plugin_state + m->plugin_stateadr[instance_];
  start[kStateOmega] = d->qvel[j];
  start[kStateCurrent] = d->act[m->actuator_actadr[actuator_id_]];
  start[kStateTime] = d->time;
  // Torque n_WM k_M i on the wheel joint, mean over the step; the joint applies
  // the reaction on the body. The joint's damping b (the back-EMF's implicit
  // part, from the MJCF) takes b omega_end off in MuJoCo's implicit update; b omega_start
  // here makes the total the circuit's torque, taken at the end-of-step speed.
  d->actuator_force[actuator_id_] =
      config_.n * config_.k_M * s.q / m->opt.timestep + m->dof_damping[j] * d->qvel[j];
}

CircuitStep DcMotor::AppliedStep(const mjModel* m, const mjData* d) const {
  const mjtNum* start = d->plugin_state + m->plugin_stateadr[instance_];
  const double h = m->opt.timestep;
  const double tau = config_.circuit.L / config_.circuit.R;
  const double ke_n = config_.k_E * config_.n;
  const double e0 = ke_n * start[kStateOmega];
  const double e1 = ke_n * d->qvel[dof(m)];
  // A constant back-EMF moves the end current by (1 - E) / R per volt, the
  // ramp e0 -> e1 by end / R (BackEmfRampFactors): the constant that gives the
  // ramp's end current.
  const double one_minus_E = tau > 0 ? -std::expm1(-h / tau) : 1.0;
  const double e = e0 + BackEmfRampFactors(tau, h).end / one_minus_E * (e1 - e0);
  return IntegrateCircuit(config_.circuit, start[kStateCurrent], d->ctrl[actuator_id_], e,
                          start[kStateTime], h);
}

void DcMotor::Advance(const mjModel* m, mjData* d) const {
  d->act[m->actuator_actadr[actuator_id_]] = AppliedStep(m, d).i_end;
}

void DcMotor::ActDot(const mjModel* m, mjData* d) const {
  const CircuitStep s = Step(m, d);
  const int adr = m->actuator_actadr[actuator_id_];
  // Secant slope: MuJoCo's explicit activation update act += h * act_dot then
  // lands on the end-of-step current for the start-of-step speed; Advance
  // moves it to the end-of-step speed's.
  d->act_dot[adr] = (s.i_end - d->act[adr]) / m->opt.timestep;
}

const DcMotor* FindDcMotor(const mjModel* m, const mjData* d, int actuator_id) {
  if (actuator_id < 0 || actuator_id >= m->nu) return nullptr;
  const int instance = m->actuator_plugin[actuator_id];
  if (instance < 0) return nullptr;
  const mjpPlugin* plugin = mjp_getPluginAtSlot(m->plugin[instance]);
  if (!plugin || std::string(plugin->name) != kDcMotorName) return nullptr;
  return reinterpret_cast<const DcMotor*>(d->plugin_data[instance]);
}

void DcMotor::RegisterPlugin() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kDcMotorName;
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR;
  plugin.nattribute = sizeof(kAttributes) / sizeof(kAttributes[0]);
  plugin.attributes = kAttributes;
  SetImmutableLifecycle<DcMotor>(plugin);  // the current is the actuator's act
  // plugin_state: the step's start (speed, current, time), written by compute
  // and read by advance; a function of qvel, act and time, never a state of its own.
  plugin.nstate = +[](const mjModel*, int) { return DcMotor::kStateSize; };
  plugin.reset = +[](const mjModel* m, mjtNum* state, void*, int instance) {
    for (int k = 0; k < DcMotor::kStateSize; ++k) state[k] = 0;
  };
  plugin.compute = +[](const mjModel* m, mjData* d, int instance, int capability_bit) {
    reinterpret_cast<DcMotor*>(d->plugin_data[instance])->Compute(m, d);
  };
  plugin.advance = +[](const mjModel* m, mjData* d, int instance) {
    reinterpret_cast<DcMotor*>(d->plugin_data[instance])->Advance(m, d);
  };
  plugin.actuator_act_dot = +[](const mjModel* m, mjData* d, int instance) {
    reinterpret_cast<DcMotor*>(d->plugin_data[instance])->ActDot(m, d);
  };
  mjp_registerPlugin(&plugin);
}

}  // namespace twip::plugins
