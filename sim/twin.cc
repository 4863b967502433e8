#include "sim/twin.h"

#include <cmath>
#include <string>
#include <utility>

#include "plugins/dc_motor.h"

namespace twip::sim {
namespace {

int Require(const mjModel* m, mjtObj type, const char* name, const std::string& label) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) {
    throw LoadError(label + ": the twin needs a " + mju_type2Str(type) + " named '" + name +
                    "' (see mjcf/README.md for the names of mjcf/twip.xml)");
  }
  return id;
}

// The plugin type of instance `i` ("twip.dcmotor"), "" if there is none.
std::string PluginName(const mjModel* m, int instance) {
  if (instance < 0 || instance >= m->nplugin) return "";
  const mjpPlugin* p = mjp_getPluginAtSlot(m->plugin[instance]);
  return p && p->name ? p->name : "";
}

// What the harness relies on beyond the names (sim/twin.h): each motor a
// twip.dcmotor plugin on its own wheel joint, no other actuator (a motor on
// `alpha` would balance the robot for the firmware), the friction plugin
// between body and wheels, and the sensor chips of the firmware's HAL.
void CheckStructure(const mjModel* m, const TwipLayout& l, const std::string& label) {
  const std::string hint = " (mjcf/twip.xml and mjcf/README.md show the robot the harness needs)";
  for (const auto& [id, joint] : {std::pair{l.motor_R, "wheel_R"}, std::pair{l.motor_L, "wheel_L"}}) {
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, id);
    if (PluginName(m, m->actuator_plugin[id]) != "twip.dcmotor") {
      throw LoadError(label + ": actuator '" + name + "' must be a twip.dcmotor plugin actuator" + hint);
    }
    const int j = mj_name2id(m, mjOBJ_JOINT, joint);
    if (m->actuator_trntype[id] != mjTRN_JOINT || m->actuator_trnid[2 * id] != j) {
      throw LoadError(label + ": actuator '" + name + "' must drive joint '" + joint + "'" + hint);
    }
  }
  for (int a = 0; a < m->nu; ++a) {
    if (a == l.motor_R || a == l.motor_L) continue;
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
    const std::string joint = m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] >= 0
                                  ? std::string(" on joint '") + mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * a]) + "'"
                                  : "";
    throw LoadError(label + ": actuator " + (name ? "'" + std::string(name) + "'" : "#" + std::to_string(a)) +
                    joint + " is not one of the robot's motors motor_R, motor_L: the harness drives only "
                    "those; remove it" + hint);
  }
  bool friction = false;
  for (int i = 0; i < m->nplugin; ++i) friction = friction || PluginName(m, i) == "twip.friction";
  if (!friction) {
    throw LoadError(label + ": the twin needs an instance of the twip.friction plugin (the body-wheel "
                    "friction of (3.37))" + hint);
  }
  for (const auto& [sensor, type] : {std::pair{"accelerometer", "twip.accelerometer"}, std::pair{"gyro", "twip.gyro"},
                                     std::pair{"encoder_R", "twip.encoder"}, std::pair{"encoder_L", "twip.encoder"}}) {
    const int s = mj_name2id(m, mjOBJ_SENSOR, sensor);
    if (s < 0 || PluginName(m, m->sensor_plugin[s]) != type) {
      throw LoadError(label + ": the twin needs a " + type + " plugin sensor named '" + sensor + "'" + hint);
    }
  }
}

}  // namespace

TwipLayout TwipLayout::Find(const mjModel* m, const std::string& label) {
  TwipLayout l;
  l.body = Require(m, mjOBJ_BODY, "body", label);
  l.wheel_R_body = Require(m, mjOBJ_BODY, "wheel_R", label);
  l.wheel_L_body = Require(m, mjOBJ_BODY, "wheel_L", label);
  auto q = [&](const char* name) {
    return m->jnt_qposadr[Require(m, mjOBJ_JOINT, name, label)];
  };
  l.x = q("x");
  l.y = q("y");
  l.z = q("z");
  l.theta = q("theta");
  l.alpha = q("alpha");
  l.wheel_R = q("wheel_R");
  l.wheel_L = q("wheel_L");
  l.motor_R = Require(m, mjOBJ_ACTUATOR, "motor_R", label);
  l.motor_L = Require(m, mjOBJ_ACTUATOR, "motor_L", label);
  if (m->actuator_actnum[l.motor_R] != 1 || m->actuator_actnum[l.motor_L] != 1) {
    throw LoadError(label + ": actuators motor_R and motor_L must carry the current as act "
                    "(actdim=\"1\")");
  }
  l.i_R = m->actuator_actadr[l.motor_R];
  l.i_L = m->actuator_actadr[l.motor_L];
  l.tyre_R = Require(m, mjOBJ_GEOM, "tyre_R", label);
  l.tyre_L = Require(m, mjOBJ_GEOM, "tyre_L", label);
  CheckStructure(m, l, label);
  return l;
}

Twin::Twin(const std::string& mjcf_path) : Twin(LoadMjcf(mjcf_path), mjcf_path) {}

Twin::Twin(Loaded loaded, const std::string& label)
    : model_(std::move(loaded.model)), data_(std::move(loaded.data)),
      layout_(TwipLayout::Find(model_.get(), label)) {
  mj_resetData(model_.get(), data_.get());
  mj_forward(model_.get(), data_.get());
  mj_energyPos(model_.get(), data_.get());
  potential0_ = data_->energy[0];
}

void Twin::SetVoltages(double u_R, double u_L) {
  data_->ctrl[layout_.motor_R] = u_R;
  data_->ctrl[layout_.motor_L] = u_L;
}

void Twin::StepAfterForward() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  // mj_step's own sequence (MuJoCo 3.x engine_forward.c), with mj_forward
  // replaced by its acceleration stage.
  const int bad_q = d->warning[mjWARN_BADQPOS].number, bad_v = d->warning[mjWARN_BADQVEL].number;
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  if (d->warning[mjWARN_BADQPOS].number != bad_q || d->warning[mjWARN_BADQVEL].number != bad_v) {
    mj_forward(m, d);  // the checks reset the state: nothing of the last mj_forward holds
  } else {
    mj_forwardSkip(m, d, mjSTAGE_VEL, 0);
  }
  mj_checkAcc(m, d);
  if (m->opt.enableflags & mjENBL_FWDINV) mj_compareFwdInv(m, d);
  switch (m->opt.integrator) {
    case mjINT_EULER:
      mj_Euler(m, d);
      break;
    case mjINT_RK4:
      mj_RungeKutta(m, d, 4);
      break;
    default:  // mjINT_IMPLICIT, mjINT_IMPLICITFAST
      mj_implicit(m, d);
      break;
  }
}

void Twin::SetTimestep(double h) {
  model_->opt.timestep = h;
  plugins::SetBackEmfDamping(model_.get());
}

void Twin::ResetUpright(double alpha) {
  mj_resetData(model_.get(), data_.get());
  data_->qpos[layout_.alpha] = alpha;
  mj_forward(model_.get(), data_.get());
}

double Twin::v_d() const {
  const double th = data_->qpos[layout_.theta];
  return std::cos(th) * data_->qvel[layout_.x] + std::sin(th) * data_->qvel[layout_.y];
}

Energies Twin::energies() const {
  mj_energyPos(model_.get(), data_.get());
  mj_energyVel(model_.get(), data_.get());
  Energies e;
  e.kinetic = data_->energy[1];
  e.potential = data_->energy[0] - potential0_;
  for (int a : {layout_.motor_R, layout_.motor_L}) {
    const plugins::DcMotor* motor = plugins::FindDcMotor(model_.get(), data_.get(), a);
    const double i = data_->act[model_->actuator_actadr[a]];
    if (motor) e.magnetic += 0.5 * motor->config().circuit.L * i * i;  // (3.35)
  }
  return e;
}

}  // namespace twip::sim
