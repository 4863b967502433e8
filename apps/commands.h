// Subcommands of the `twip` tool; each file adds one to the CLI11 app.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace twip::apps {

// mjcf/scene.xml of the source tree (compiled in, so the tool runs anywhere).
std::string DefaultScene();

// Thrown by a command to end with this exit status after it has printed its result.
struct ExitStatus {
  int code;
};

void AddSimCommand(CLI::App& app);    // twip sim
void AddValidateCommand(CLI::App& app);  // twip validate
void RegisterMuJoCoLinearizeSource();    // twip linearize --source mujoco
void AddBenchCommand(CLI::App& app);  // twip bench
void AddSensorsCommand(CLI::App& app);  // twip sensors (cmd_sensors.cc)
void AddDelaysCommand(CLI::App& app);   // twip delays (cmd_sensors.cc)
void AddRunCommand(CLI::App& app);      // twip run (cmd_run.cc)
void AddDesignCommand(CLI::App& app);  // twip design (cmd_design.cc)
void AddRenderCommand(CLI::App& app);  // twip render, twip render-bench (cmd_render.cc)
void AddTrajoptCommand(CLI::App& app);  // twip trajopt, twip trajslice (cmd_trajopt.cc, with CasADi)

}  // namespace twip::apps
