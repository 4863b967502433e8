// The controllers the closed loop can run (the scenario's "controller"
// field): the thesis firmware ("firmware", the default), the in-tree example
// "encoder_lqr" (sim/encoder_lqr.h), and any a user registers before the run,
// for instance a program linked in through the installed package:
//
//   twip::sim::RegisterController("mine", [](const twip::sim::ControllerSetup& s) {
//     return std::make_shared<MyController>(s.hal, s.dt);
//   });
//
// then "controller": "mine" in a scenario. A controller talks to the robot
// only through the HAL (firmware/controller.h), as a robot's program does.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "firmware/controller.h"
#include "firmware/firmware.h"
#include "firmware/hal.h"

namespace twip::sim {

struct RunScenario;

inline constexpr const char* kThesisFirmware = "firmware";

struct ControllerSetup {
  firmware::Hal* hal = nullptr;         // the controller's only way to the robot
  double dt = 0.005;                    // [s] nominal tick of the robot clock
  const RunScenario* scenario = nullptr;  // the run (boot mode, the firmware's parameters)
};

using ControllerFactory = std::function<std::shared_ptr<firmware::Controller>(const ControllerSetup&)>;

// Adds `name`; std::invalid_argument if it is empty or taken.
void RegisterController(const std::string& name, ControllerFactory make);
bool HasController(const std::string& name);
std::vector<std::string> ControllerNames();  // sorted
std::string ControllerNamesText();           // "encoder_lqr, firmware, ..."
// A new instance, set up for a run (its Init done); std::invalid_argument
// for an unknown name.
std::shared_ptr<firmware::Controller> MakeController(const std::string& name, const ControllerSetup& setup);

// The thesis firmware for the run (its parameters with the scenario's
// overrides, the true clock parameters for "clock": "exact").
std::shared_ptr<firmware::Firmware> MakeThesisFirmware(const ControllerSetup& setup);

}  // namespace twip::sim
