// The robot's physical parameters, one table (docs/robot.md): name, unit,
// physical range, where each value lives in the MJCF (mjcf/twip.xml) and in
// the analytic model (model::Params). A scenario's "robot" section sets any
// of them (`twip run`, `twip rollout` as the nominal its randomization draws
// around, `twip validate`, the analytic ghost of the video); `twip rollout`'s
// "randomize" draws them by the same names; summary.json records every value
// under "robot". The firmware keeps its own nominal parameters, as a real
// robot's program does.
//
// A variant of the robot is the model file's mjSpec with values set on its
// elements (sim::LoadRobotVariant; docs/decisions.md, "Robot variants").
#pragma once

#include <map>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <nlohmann/json_fwd.hpp>

#include "model/params.h"
#include "sim/load.h"

namespace twip::sim {

// The robot's values in the MJCF: target -> numbers, e.g. "body.diaginertia"
// -> {I_xx, I_yy, I_zz}, "motor_R.resistance" -> {R}.
using MjcfTargets = std::map<std::string, std::vector<double>>;

struct RobotParameter {
  const char* name;  // e.g. "body.mass", as in a scenario's "robot" and "randomize"
  const char* unit;
  const char* what;  // the quantity, with its symbol in the thesis (Table A.1)
  double lo, hi;     // physical range; lo is exclusive when lo_open
  bool lo_open;
  const char* needs;  // the MJCF target its nominal value is read from
  double (*nominal)(const MjcfTargets& model);
  // Writes value v into the targets (and what follows from it, e.g. the
  // body's height from the wheel radius), relative to the model's values.
  void (*apply)(double v, const MjcfTargets& model, MjcfTargets* out);
};

// The table, in the order of summary.json and the rollout's columns.
const std::vector<RobotParameter>& RobotParameters();
const RobotParameter* FindRobotParameter(const std::string& name);

// name -> value, every parameter of the table.
using RobotValues = std::map<std::string, double>;

// The MJCF values of a compiled model (LoadError if it lacks the robot's
// named parts), and those of a model file, compiled once per process.
MjcfTargets ReadMjcfTargets(const mjModel* m, const std::string& label);
const MjcfTargets& FileMjcfTargets(const std::string& model_path);
// The targets with `values` applied (only values that differ from the model's).
MjcfTargets ApplyRobot(const MjcfTargets& model, const RobotValues& values);
// Every parameter's value in these targets.
RobotValues RobotValuesOf(const MjcfTargets& targets);
// The targets of `out` that differ from `model`'s: a variant of the model.
MjcfTargets ChangedTargets(const MjcfTargets& model, const MjcfTargets& out);
// The variant of the model file with the robot's `values` (only what differs
// from the file's).
MjcfTargets RobotVariant(const std::string& model_path, const RobotValues& values);
// The model file with a variant's values, built through mjSpec: the file is
// parsed once per process; for each variant its spec gets the values on the
// elements (bodies, geoms, actuators, tendons, plugin configuration), is
// compiled and set back, under the loader's lock. LoadError naming a key
// that is not a target of the table or has the wrong number of values.
Loaded LoadRobotVariant(const std::string& model_path, const MjcfTargets& variant);

// A scenario's "robot" object: known names (the error lists them), numbers
// within each parameter's range. ScenarioError naming file and field.
RobotValues ParseRobotSection(const nlohmann::json& j, const std::string& file);

// The analytic model's parameters of the robot. The Lagrangian model is
// symmetric: where the two sides differ (wheel masses and inertias, motors)
// it takes their mean. The MJCF's body I_yy has the rotor and gear
// correction taken off (mjcf/twip.xml); it is added back here.
model::Params AnalyticParams(const RobotValues& values);

}  // namespace twip::sim
