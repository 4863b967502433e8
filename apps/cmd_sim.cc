#include "apps/commands.h"

#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/bench.h"
#include "sim/open_loop.h"
#include "sim/output_file.h"

namespace twip::apps {

std::pair<double, double> ParseVoltages(const std::string& text) {
  std::stringstream s(text);
  double a = 0, b = 0;
  char comma = 0;
  if (!(s >> a >> comma >> b) || comma != ',' || !(s >> std::ws).eof()) {
    throw CLI::ValidationError("--voltage", "expected two numbers 'U_R,U_L' in volts, got '" + text + "'");
  }
  return {a, b};
}

void AddSimCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim", "Open-loop run of the MuJoCo twin at constant voltages");
  auto spec = std::make_shared<sim::OpenLoopSpec>();
  auto model = std::make_shared<std::string>(DefaultScene());
  auto voltage = std::make_shared<std::string>("0,0");
  auto csv = std::make_shared<std::string>();
  auto alpha0_deg = std::make_shared<double>(0.0);
  cmd->add_option("--model", *model, "MJCF scene")->capture_default_str();
  cmd->add_option("--duration", spec->duration, "Simulated time [s]")->capture_default_str();
  cmd->add_option("--voltage", *voltage, "Terminal voltages U_R,U_L [V]")->capture_default_str();
  cmd->add_option("--alpha0", *alpha0_deg, "Initial tilt [deg]")->capture_default_str();
  cmd->add_option("--keyframe", spec->keyframe, "Start from this MJCF keyframe (e.g. lying)");
  cmd->add_option("--every", spec->decimation, "Write every n-th physics step")->capture_default_str();
  cmd->add_option("--csv", *csv, "Output CSV file (- for stdout)")->required();
  cmd->callback([=] {
    std::tie(spec->u_R, spec->u_L) = ParseVoltages(*voltage);
    spec->alpha0 = *alpha0_deg * M_PI / 180.0;
    PrepareOutputFile("--csv", *csv);
    sim::Twin twin(*model);
    if (*csv == "-") {
      sim::RunOpenLoop(twin, *spec, std::cout);
      sim::FlushOutput(std::cout, "the CSV to stdout");
      return;
    }
    std::ofstream out = sim::OpenOutput(*csv);
    sim::RunOpenLoop(twin, *spec, out);
    sim::CloseOutput(out, *csv);
    std::cerr << "twip sim: " << spec->duration << " s of " << *model << " written to " << *csv
              << "\n";
  });
}

void AddBenchCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "Physics throughput: simulated seconds per wall second");
  auto model = std::make_shared<std::string>(DefaultScene());
  auto seconds = std::make_shared<double>(20.0);
  auto repeats = std::make_shared<int>(5);
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--model", *model, "MJCF scene")->capture_default_str();
  cmd->add_option("--seconds", *seconds, "Simulated seconds per repeat")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--repeats", *repeats, "Repeats (median reported)")->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([=] {
    const sim::PhysicsBenchResult r = sim::BenchPhysics(*model, *seconds, *repeats);
    if (*json) {
      nlohmann::json j = {{"model", r.model},       {"timestep", r.timestep},
                          {"simulated_s", r.simulated}, {"ratios", r.ratios},
                          {"median_realtime_factor", r.median_ratio},
                          {"median_step_us", r.median_step_us}, {"threads", 1}};
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << "physics (passive model, 1 thread): " << r.model << "\n"
              << "  timestep            " << r.timestep * 1e3 << " ms\n"
              << "  simulated per run   " << r.simulated << " s x " << r.ratios.size() << "\n"
              << "  median real-time x  " << r.median_ratio << "\n"
              << "  median step         " << r.median_step_us << " us\n";
  });
}

}  // namespace twip::apps
