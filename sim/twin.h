// The MuJoCo twin of the TWIP: model + data + the addresses of its named parts.
// Names are those of mjcf/twip.xml (documented in mjcf/README.md).
#pragma once

#include <string>

#include "sim/load.h"

namespace twip::sim {

// Addresses in qpos/qvel/act/ctrl of the robot's named elements.
struct TwipLayout {
  int body = -1, wheel_R_body = -1, wheel_L_body = -1;
  // qpos addresses (== qvel addresses: all joints are scalar).
  int x = -1, y = -1, z = -1, theta = -1, alpha = -1, wheel_R = -1, wheel_L = -1;
  int motor_R = -1, motor_L = -1;  // actuator ids (ctrl index)
  int i_R = -1, i_L = -1;          // act addresses of the armature currents
  int tyre_R = -1, tyre_L = -1;    // geom ids of the contact spheres

  // Throws LoadError naming the missing element.
  static TwipLayout Find(const mjModel* m, const std::string& label);
};

// Energies of the twin's state [J] (Section 3.1.11).
struct Energies {
  double kinetic = 0;    // MuJoCo's T (bodies, wheels, rotor and gear tendons)
  double potential = 0;  // gravitational, relative to the upright pose at rest
  double magnetic = 0;   // 1/2 L_M (i_R^2 + i_L^2)  (3.35)
  double stored() const { return kinetic + potential + magnetic; }
};

class Twin {
 public:
  explicit Twin(const std::string& mjcf_path);
  Twin(Loaded loaded, const std::string& label);

  mjModel* model() const { return model_.get(); }
  mjData* data() const { return data_.get(); }
  const TwipLayout& layout() const { return layout_; }

  // Commanded terminal voltages [V] (clamped to +-u_battery by the motor plugin).
  void SetVoltages(double u_R, double u_L);
  void Step() { mj_step(model_.get(), data_.get()); }
  // mj_step for a state whose position and velocity stages are current:
  // mj_forward ran at this qpos, qvel and time, and since then only ctrl,
  // qfrc_applied or xfrc_applied changed (the firmware's new duty, a push).
  // It redoes only the acceleration stage (actuation, smooth acceleration,
  // constraint solve, acceleration sensors) before integrating, and gives
  // the same bits as mj_step: MuJoCo's position and velocity stages depend
  // on qpos, qvel and time only (tests/firmware/closed_loop_test.cc,
  // FirmwareClosedLoop.StepAfterTickGivesTheBitsOfMjStep). Plugins in these stages
  // (the encoders, the wheel friction) must not read ctrl.
  void StepAfterForward();
  double time() const { return data_->time; }
  double timestep() const { return model_->opt.timestep; }
  // Sets the physics step [s] and the motors' implicit back-EMF damping for
  // it (plugins::SetBackEmfDamping).
  void SetTimestep(double h);

  // Sets tilt alpha [rad] (body about the axle, wheels kept where they are),
  // with zero velocities and currents, and recomputes derived quantities.
  void ResetUpright(double alpha = 0.0);

  double alpha() const { return data_->qpos[layout_.alpha]; }
  double current_R() const { return data_->act[layout_.i_R]; }
  double current_L() const { return data_->act[layout_.i_L]; }
  // Forward velocity of the axle along A_x and heading rate [m/s, rad/s].
  double v_d() const;
  double v_theta() const { return data_->qvel[layout_.theta]; }

  // Energies at the current state (calls mj_energyPos/Vel).
  Energies energies() const;

 private:
  ModelPtr model_;
  DataPtr data_;
  TwipLayout layout_;
  double potential0_ = 0;  // gravitational energy of the upright pose
};

}  // namespace twip::sim
