// twip experiment: the controller experiments of thesis Sections 5.7.2
// (setpoint) and 5.8.5 (trajectory) on the twin with ideal state feedback,
// their figures of merit as JSON and, with --out DIR, every 5 ms sample in
// DIR/<name>.csv, the JSON in DIR/<name>.json and the plots of
// scripts/plot_controller.py (Figures 5.5, 5.6, 5.8, 5.9).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "sim/output_file.h"
#include "apps/trajectory_check_json.h"
#include "controller/design.h"
#include "controller/doa.h"
#include "controller/reference_trajectory.h"
#include "trajectory/trajectory_file.h"
#include "sim/control_experiment.h"
#include "sim/run.h"

namespace twip::apps {
namespace {

nlohmann::json MetricsJson(const sim::ExperimentMetrics& m) {
  auto after = [&](double t) { return t < 0 ? nlohmann::json(nullptr) : nlohmann::json(t - m.event_time); };
  return {{"event_time_s", m.event_time},
          {"settled_after_s", after(m.settled_at)},
          {"settled_along_after_s", after(m.settled_along_at)},
          {"final_along_m", m.final_along},
          {"final_lateral_m", m.final_lateral},
          {"final_heading_deg", m.final_heading * 180 / M_PI},
          {"max_tilt_deg", m.max_alpha * 180 / M_PI},
          {"max_v_d_m_s", m.max_v_d},
          {"max_current_A", m.max_i},
          {"max_voltage_V", m.max_u},
          {"saturated_steps", m.saturated_steps},
          {"governor_active_s", m.governor_active_time},
          {"max_V_T_active", m.max_V_T_active},
          {"max_V_T_over_eta_L", m.max_V_T_over_eta_L},
          {"max_e_C_d_m", m.max_e_C_d},
          {"max_e_C_d_per_sqrt_eta_S_m", m.max_e_C_d_per_sqrt_eta_S},
          {"governor_released_after_s", after(m.released_at)},
          {"max_e_d_m", m.max_e_d}};
}

// DIR/<name>.csv, DIR/<name>.json and the plots (matplotlib of the project's .venv).
void WriteOutputs(const std::string& dir, const std::string& name,
                  const std::vector<sim::ControlSample>& log, const nlohmann::json& j, bool plots) {
  PrepareOutputDir("--out", dir);
  const std::string csv = dir + "/" + name + ".csv";
  sim::WriteControlCsv(log, csv);
  sim::WriteFileAtomically(dir + "/" + name + ".json", j.dump(2) + "\n");
  std::cerr << "wrote " << csv << " and " << dir << "/" << name << ".json\n";
  if (!plots) return;
  const std::string python = Python();
  const std::string script = DataDir() + "/scripts/plot_controller.py";
  if (!std::filesystem::exists(python)) {
    std::cerr << "twip experiment: plots skipped: " << python
              << " is missing (scripts/bootstrap.sh installs it with matplotlib)\n";
    return;
  }
  const std::string command = "'" + python + "' '" + script + "' '" + csv + "' 1>&2";
  if (RunChild(command) != 0) {
    std::cerr << "twip experiment: the plot script failed: " << command << "\n";
    throw ExitStatus{1};
  }
}

}  // namespace

void AddExperimentCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "experiment", "Controller experiments on the twin with ideal state feedback (Sections 5.7.2, 5.8.5)");
  cmd->require_subcommand(1);
  auto scene = std::make_shared<std::string>(DefaultScene());
  auto out = std::make_shared<std::string>();
  auto no_plots = std::make_shared<bool>(false);
  auto no_governor = std::make_shared<bool>(false);
  auto final_approach = std::make_shared<double>(controller::rt::kSetpointFinalApproachRadius);
  auto trajectory = std::make_shared<std::string>();
  auto write_trajectory = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(0.0);

  auto* sp = cmd->add_subcommand("setpoint", "1.5 m in x and y at t = 3.5 s (Section 5.7.2)");
  auto* tr = cmd->add_subcommand("trajectory",
                                 "trajectory shifted by 1.5 m in x and y at t = 1 s (Section 5.8.5)");
  for (CLI::App* c : {sp, tr}) {
    c->add_option("--scene", *scene, "MJCF scene")->check(CLI::ExistingFile);
    c->add_option("--out", *out,
                  "Write DIR/<name>.csv (every 5 ms sample), DIR/<name>.json and the plots "
                  "DIR/<name>_states.png, DIR/<name>_governor.png");
    c->add_flag("--no-plots", *no_plots, "With --out: no plots");
    c->add_flag("--no-governor", *no_governor, "Run without the command governor");
    c->add_option("--duration", *duration, "Simulated time [s] (default 10.5 / 8)")
        ->check(CLI::Range(0.1, 1000.0));
  }
  auto target = std::make_shared<std::vector<double>>(std::vector<double>{1.5, 1.5, 0.0});
  sp->add_option("--target", *target,
                 "Setpoint x,y [m] and heading [deg] commanded at t = 3.5 s (default 1.5,1.5,0)")
      ->expected(3)
      ->delimiter(',');
  sp->add_option("--final-approach", *final_approach,
                 "Final-approach radius r_F [m] of the guidance (default 0.005; 0: the thesis's "
                 "near regime (5.13)-(5.15), which stops up to R beside the point; docs/decisions.md)")
      ->check(CLI::Range(0.0, 0.1));
  tr->add_option("--trajectory", *trajectory,
                 "Trajectory file (trajectory/trajectory_file.h, docs/trajectory.md), e.g. trajectory/reference/reference.csv; default: the analytic figure eight")
      ->check(CLI::ExistingFile);
  auto shift_time = std::make_shared<double>(1.0);
  tr->add_option("--shift-time", *shift_time, "When the trajectory is shifted [s] (Section 5.8.5: 1 s)")
      ->check(CLI::Range(0.0, 1000.0));
  tr->add_option("--write-trajectory", *write_trajectory,
                 "Also write the trajectory used to this CSV");

  sp->callback([=] {
    if (!out->empty()) PrepareOutputDir("--out", *out);
    sim::SetpointExperimentOptions o;
    o.scene = *scene;
    o.governor = !*no_governor;
    o.guidance.final_approach_radius = static_cast<float>(*final_approach);
    o.shift_x = (*target)[0];
    o.shift_y = (*target)[1];
    o.theta_desired = (*target)[2] * M_PI / 180.0;
    if (*duration > 0) o.duration = *duration;
    const auto log = sim::RunSetpointExperiment(o);
    const auto m = sim::Summarize(log, o.command_time, 0.01, M_PI / 180.0);
    nlohmann::json j = {{"experiment", "setpoint"},
                        {"governor", o.governor},
                        {"final_approach_radius_m", *final_approach},
                        {"target", {{"x_m", o.shift_x}, {"y_m", o.shift_y}, {"theta_deg", (*target)[2]}}},
                        {"tolerances", {{"position_m", 0.01}, {"heading_deg", 1.0}}},
                        {"metrics", MetricsJson(m)}};
    std::cout << j.dump(2) << "\n";
    if (!out->empty()) {
      std::string name = "setpoint";
      if (!o.governor) name += "_no_governor";
      if (!(*final_approach > 0)) name += "_thesis_guidance";
      WriteOutputs(*out, name, log, j, !*no_plots);
    }
  });
  tr->callback([=] {
    if (!out->empty()) PrepareOutputDir("--out", *out);
    const controller::ControllerDesign d = controller::DesignController();
    twip::trajectory::Trajectory r;
    try {
      r = trajectory->empty() ? controller::GenerateFigureEight(d)
                              : twip::trajectory::ReadTrajectoryCsv(*trajectory);
    } catch (const std::runtime_error& e) {
      throw CLI::ValidationError("--trajectory", e.what());
    }
    if (!write_trajectory->empty()) twip::trajectory::WriteTrajectoryCsv(r, *write_trajectory);
    sim::TrajectoryExperimentOptions o;
    o.scene = *scene;
    o.governor = !*no_governor;
    o.shift_time = *shift_time;
    if (*duration > 0) o.duration = *duration;
    std::vector<sim::ControlSample> log;
    try {
      log = sim::RunTrajectoryExperiment(r, o);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--trajectory", e.what());
    }
    const auto m = sim::Summarize(log, o.shift_time, sim::kTable51Position, sim::kTable51Heading);
    controller::AllocationLimits a;
    a.dt = d.inputs.dt;
    const auto check = controller::CheckTrajectory(r, controller::TrajectoryStaticDoaLimits(),
                                                   controller::TrajectoryDynamicDoaLimits(), a);
    nlohmann::json j = {{"experiment", "trajectory"},
                        {"trajectory", r.name},
                        {"governor", o.governor},
                        {"tolerances", {{"position_m", sim::kTable51Position}, {"heading_deg", sim::kTable51Heading * 180.0 / M_PI}}},
                        {"metrics", MetricsJson(m)},
                        {"trajectory_check", TrajectoryCheckJson(check)}};
    std::cout << j.dump(2) << "\n";
    if (!out->empty()) WriteOutputs(*out, o.governor ? "trajectory" : "trajectory_no_governor", log, j, !*no_plots);
  });
}

}  // namespace twip::apps
