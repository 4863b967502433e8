// Cross-validation of the MuJoCo twin against the analytic c- and g-models
// (thesis Sections 3.3 and 3.4). `twip validate` runs it; docs/validation.md
// holds the table it prints.
#pragma once

#include "sim/robot.h"

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace twip::sim {

struct ValidationRow {
  std::string check;    // e.g. "1 linearization: forward 4 (balancing, unstable)"
  double analytic = 0;  // the model's value
  double mujoco = 0;    // the twin's value
  double difference = 0;  // relative unless `unit` says otherwise
  double tolerance = 0;
  std::string unit;     // "rel" or a unit for absolute differences
  bool pass = false;
};

struct TimeSeries {
  std::string name;                  // e.g. "switch_off"
  std::vector<std::string> columns;  // t, then pairs "<var>_model", "<var>_mujoco"
  std::vector<std::vector<double>> rows;
};

struct ValidationReport {
  std::vector<ValidationRow> rows;
  std::vector<std::string> notes;      // extra MuJoCo modes and their explanation, ...
  std::vector<TimeSeries> series;
  bool all_pass() const;
};

struct ValidationOptions {
  std::string scene;          // balancing scene (mjcf/scene.xml)
  std::string ground_scene;   // on-ground scene with keyframe "lying"
  // The robot of both scenes and of the analytic model: these parameters
  // over the scenes' (sim/robot.h, a scenario's "robot" section).
  RobotValues robot;
  // MuJoCo step of checks 2-5 [s]; 0: the scene's own step. The default
  // resolves the 0.27 ms electrical time constant, so the checks measure the
  // physics, not the twin's step error (that is docs/validation.md's
  // fine-step-reference table; the runs at the scene's step are reported as notes).
  double mujoco_dt = 5e-5;
  double model_dt = 5e-5;     // [s] RK4 step of the analytic model
  double lin_dt = 2.5e-4;     // [s] step for the linearization check (resolves L/R)
  double horizon_scale = 1.0; // < 1 shortens the runs (tests)
  bool convergence = true;    // check 6: rerun 2-3 at half the steps
  // Check 4: a 2 x 8 state feedback u = K (x_desired - x) in the c-d order
  // (d, theta, alpha, v_alpha, v_d, v_theta, i_R, i_L), applied every 5 ms with
  // a zero-order hold (the thesis's LQR from controller/, passed in by the
  // caller: sim/ does not depend on controller/). Empty: check 4 is skipped
  // with a note.
  Eigen::MatrixXd step_gain;
  double step_distance = 0.3;  // [m] Fig. 3.12
  // Called at the start and after each of the suite's runs with the runs done and their total.
  std::function<void(int done, int total)> progress;
};

ValidationReport RunValidation(const ValidationOptions& options);

}  // namespace twip::sim
