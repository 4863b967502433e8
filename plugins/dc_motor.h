// twip.dcmotor: DC motor with armature-current state, driven through an H-bridge.
// Equations, MJCF snippet and attribute table: plugins/README.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "plugins/motor_circuit.h"

namespace twip::plugins {

inline constexpr char kDcMotorName[] = "twip.dcmotor";

// Immutable configuration of one motor, read once from MJCF.
struct DcMotorConfig {
  MotorCircuit circuit;
  double k_E = 3.76e-3;      // [V s/rad] back-EMF constant (motor side)
  double k_M = 3.76e-3;      // [N m/A] torque constant (motor side)
  double n = 2704.0 / 121.0;  // [-] gear ratio wheel to motor, n_WM = (78/11)^2

  // Reads and validates the attributes of plugin `instance`; on failure returns
  // nullopt and sets `error` to a message naming the attribute.
  static std::optional<DcMotorConfig> FromModel(const mjModel* m, int instance,
                                                std::string* error);

  // [N m s/rad] The back-EMF's damping of the wheel joint that the motor hands
  // to MuJoCo's implicit joint damping at step h: d torque / d omega of the
  // step's mean current for a speed that ramps over the step,
  // n^2 k_E k_M / R times BackEmfRampFactors(L / R, h).mean.
  double ImplicitDamping(double h) const;
};

// The back-EMF's implicit part. MuJoCo's Euler and implicit integrators apply
// joint damping at the end-of-step speed; a motor's wheel joint that carries
// damping="ImplicitDamping(timestep)" in the MJCF gets the circuit's torque for
// a speed that ramps over the step (the plugin adds damping * omega_start to
// its force, the joint takes damping * omega_end off). damping="0" couples the
// back-EMF explicitly (first order). Any other value is refused when the data
// is made, naming the joint and the value the timestep needs; the relative
// tolerance lets a value printed with 17 digits pass.
inline constexpr double kDampingTolerance = 1e-12;
// The message for actuator `a` (a twip.dcmotor with `config`), empty if its
// joint's damping is 0 or the implicit part at the model's timestep.
std::string BackEmfDampingError(const mjModel* m, int a, const DcMotorConfig& config);
// Sets the damping of every twip.dcmotor joint that has one, and of the
// `joints` given (ids), to the implicit part at the model's timestep: after
// the timestep or a motor parameter was changed on a compiled model
// (sim::Twin::SetTimestep, sim::CompileSpec of the robot's variants).
void SetBackEmfDamping(mjModel* m, const std::vector<int>& joints = {});

class DcMotor {
 public:
  // Returns null (with an mju_warning naming the attribute) on a bad configuration.
  static DcMotor* Create(const mjModel* m, int instance);

  const DcMotorConfig& config() const { return config_; }
  int actuator_id() const { return actuator_id_; }

  // The step the current takes from the state in `d` over one timestep:
  // drives both the actuator force (mean current) and act_dot (end current).
  CircuitStep Step(const mjModel* m, const mjData* d) const;

  // Actuator force: n k_M times the step's mean current, plus the joint
  // damping times the start-of-step speed (see kDampingTolerance).
  // Keeps the step's start (speed, current, time) in plugin_state for Advance.
  void Compute(const mjModel* m, mjData* d) const;
  void ActDot(const mjModel* m, mjData* d) const;
  // After the integration: the end-of-step current again, for the back-EMF
  // ramping from the start-of-step to the end-of-step speed (BackEmfRampFactors),
  // so that the current state follows the speed the step reached.
  void Advance(const mjModel* m, mjData* d) const;
  // After a step: the closed-form step Advance took the end current from (its
  // integrals are the step's electrical energies, for tools and tests).
  CircuitStep AppliedStep(const mjModel* m, const mjData* d) const;

  // plugin_state layout: the step's start as Compute saw it.
  static constexpr int kStateOmega = 0, kStateCurrent = 1, kStateTime = 2, kStateSize = 3;

  static void RegisterPlugin();

 private:
  DcMotor(DcMotorConfig config, int actuator_id, int instance)
      : config_(config), actuator_id_(actuator_id), instance_(instance) {}
  int dof(const mjModel* m) const { return m->jnt_dofadr[m->actuator_trnid[2 * actuator_id_]]; }

  DcMotorConfig config_;
  int actuator_id_;
  int instance_;
};

// The motor configuration behind actuator `actuator_id`, or null if that actuator
// is not a twip.dcmotor (for tools and tests that account for energy).
const DcMotor* FindDcMotor(const mjModel* m, const mjData* d, int actuator_id);

}  // namespace twip::plugins
