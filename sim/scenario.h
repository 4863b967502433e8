// Scenario files (JSON) for `twip sensors`: model, duration, start pose, an
// open-loop voltage program, seeds, and the robot clock, tracker and link
// settings. Format and fields: docs/scenarios.md (the closed-loop
// `twip run --scenario` extends the same file). Every field is checked; an
// error names the file and the field.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/pc_link.h"
#include "sim/robot_clock.h"
#include "sim/tracker.h"

namespace twip::sim {

class Twin;

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Voltages from time t on (piecewise constant).
struct VoltageSegment {
  double t = 0;              // [s]
  double u_R = 0, u_L = 0;   // [V] commanded terminal voltages
};

struct Scenario {
  std::string file;          // the scenario file, for messages
  std::string model;         // resolved MJCF path
  double duration = 0;       // [s]
  uint64_t seed = 1;         // master seed
  std::string keyframe;      // start from this MJCF keyframe, or
  double alpha0 = 0;         // [rad] initial tilt (upright scene)
  double v_alpha0 = 0;       // [rad/s] initial tilt rate (upright scene)
  double theta0 = 0;         // [rad] initial heading (upright scene)
  std::vector<VoltageSegment> voltages;  // sorted by t, first at t = 0
  uint64_t sensor_seed = 1;  // for plugins::ReseedSensors
  RobotClock clock;
  TrackerConfig tracker;
  LinkConfig link;
  // The sub-seeds the file gives itself ("sensors", "tracker", "link"
  // "seed"); the others follow the master seed (Reseed).
  bool sensor_seed_given = false, tracker_seed_given = false, link_seed_given = false;

  // The voltages in force at time t.
  VoltageSegment VoltagesAt(double t) const;
};

// Puts the twin in the scenario's start state: its keyframe, or upright at
// alpha0 with tilt rate v_alpha0 and heading theta0 (the wheels at rest on
// the floor), at rest otherwise. Throws ScenarioError if the keyframe is missing.
void ResetToStart(const Scenario& sc, Twin& twin);

// Reads and checks `path`. Relative "model" paths resolve against the
// scenario's directory, then `mjcf_dir`; absent, the model is `default_model`.
// The scenario as its file would read with "seed": seed: the master seed and
// every sub-seed the file does not give itself.
void Reseed(Scenario& s, uint64_t seed);

Scenario LoadScenario(const std::string& path, const std::string& default_model,
                      const std::string& mjcf_dir);
// The same from JSON text; `path` names it in messages and anchors relative paths.
// `closed_loop_fields`: the top-level fields a closed-loop caller (`twip run`,
// sim/run_scenario.cc) reads itself; they are skipped here and listed with the known
// fields when one is unknown, and the open-loop "input" is not known then.
Scenario ParseScenario(const std::string& text, const std::string& path,
                       const std::string& default_model, const std::string& mjcf_dir,
                       const std::vector<std::string>& closed_loop_fields = {});

}  // namespace twip::sim
