// twip robot: the robot parameter table (sim/robot.h) with the values of a
// model, or of a scenario's robot (its "robot" section over its model).
#include <iomanip>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "sim/robot.h"
#include "sim/run.h"

namespace twip::apps {

void AddRobotCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "robot", "The robot parameter table: name, unit, range and the value of a model or scenario");
  auto scenario = std::make_shared<std::string>();
  auto model = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("--scenario", *scenario, "Scenario file: its model with its \"robot\" section");
  cmd->add_option("--model", *model, "MJCF model (default: mjcf/scene.xml)");
  cmd->add_flag("--json", *as_json, "One JSON object: name -> {unit, lo, hi, value, what}");
  cmd->callback([=] {
    if (!scenario->empty() && !model->empty()) {
      throw CLI::ValidationError("--model", "give --scenario (with its model) or --model, not both");
    }
    std::string path = model->empty() ? DefaultScene() : *model;
    sim::RobotValues overrides;
    if (!scenario->empty()) {
      const sim::RunScenario rs = sim::LoadRunScenario(*scenario, DefaultScene(), MjcfDir());
      path = rs.base.model;
      overrides = rs.robot;
    }
    const sim::RobotValues v =
        sim::RobotValuesOf(sim::ApplyRobot(sim::FileMjcfTargets(path), overrides));
    if (*as_json) {
      nlohmann::json j = nlohmann::json::object();
      for (const sim::RobotParameter& p : sim::RobotParameters()) {
        if (!v.count(p.name)) continue;
        j[p.name] = {{"unit", p.unit}, {"lo", p.lo}, {"lo_open", p.lo_open}, {"hi", p.hi},
                     {"value", v.at(p.name)}, {"what", p.what}};
      }
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << "# " << path << (overrides.empty() ? "" : " with " + *scenario + "'s \"robot\"") << "\n";
    for (const sim::RobotParameter& p : sim::RobotParameters()) {
      if (!v.count(p.name)) continue;
      std::cout << std::left << std::setw(22) << p.name << std::setw(17) << std::setprecision(9)
                << v.at(p.name) << std::setw(11) << p.unit << (p.lo_open ? "(" : "[") << p.lo << ", "
                << p.hi << "]  " << p.what << "\n";
    }
  });
}

}  // namespace twip::apps
