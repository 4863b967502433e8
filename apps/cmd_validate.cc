#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "apps/progress.h"
#include "sim/output_file.h"
#include "controller/design.h"
#include "sim/run.h"
#include "sim/validate.h"

namespace twip::apps {

void AddValidateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("validate", "Cross-validate the MuJoCo twin against the analytic model");
  auto o = std::make_shared<sim::ValidationOptions>();
  o->scene = DefaultScene();
  o->ground_scene = MjcfDir() + "/scene_ground.xml";
  auto out = std::make_shared<std::string>();
  cmd->add_option("--out", *out, "Folder for validation.json and the time series (CSV)");
  cmd->add_option("--scene", o->scene, "Balancing scene")->capture_default_str();
  cmd->add_option("--ground-scene", o->ground_scene, "On-ground scene with keyframe 'lying'")
      ->capture_default_str();
  auto robot_from = std::make_shared<std::string>();
  cmd->add_option("--robot", *robot_from,
                  "Scenario file whose \"robot\" section sets the robot of both scenes and of the "
                  "analytic model (docs/robot.md)");
  cmd->add_option("--mujoco-dt", o->mujoco_dt, "MuJoCo step [s] (0: the scene's)")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--model-dt", o->model_dt, "RK4 step of the analytic model [s]")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lin-dt", o->lin_dt, "MuJoCo step of the linearization check [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--horizon-scale", o->horizon_scale,
                  "Shorten every run to this fraction of its horizon (quick checks; the tolerances are "
                  "for 1)")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 1.0));
  auto no_convergence = std::make_shared<bool>(false);
  cmd->add_flag("--no-convergence", *no_convergence, "Skip check 6 (the runs again at half the steps)");
  auto no_report = std::make_shared<bool>(false);
  cmd->add_flag("--no-report", *no_report, "Do not write the plots and DIR/report.html, report.md");
  cmd->callback([=] {
    o->convergence = !*no_convergence;
    // Check 4 uses the thesis's LQR (Section 5.4, controller/design.h).
    o->step_gain = controller::DesignController().K;
    if (!robot_from->empty()) o->robot = sim::LoadRunScenario(*robot_from, DefaultScene(), MjcfDir()).robot;
    if (!out->empty()) PrepareOutputDir("--out", *out);
    std::unique_ptr<Progress> progress;  // made at the start, when the number of runs is known
    sim::ValidationOptions opt = *o;
    opt.progress = [&progress](int done, int total) {
      if (!progress) progress = std::make_unique<Progress>("twip validate", total, "runs");
      progress->Update(done);
    };
    const sim::ValidationReport rep = sim::RunValidation(opt);
    if (progress) progress->Finish();
    std::cout << std::left << std::setw(64) << "check" << std::right << std::setw(12) << "analytic"
              << std::setw(12) << "MuJoCo" << std::setw(12) << "difference" << std::setw(11)
              << "tolerance" << "  pass\n";
    for (const auto& r : rep.rows) {
      std::cout << std::left << std::setw(64) << r.check << std::right << std::setprecision(5)
                << std::setw(12) << r.analytic << std::setw(12) << r.mujoco << std::setw(12)
                << r.difference << std::setw(11) << r.tolerance << "  " << (r.pass ? "yes" : "NO")
                << "\n";
    }
    for (const auto& n : rep.notes) std::cout << "note: " << n << "\n";
    if (!out->empty()) {
      nlohmann::json j;
      j["pass"] = rep.all_pass();
      for (const auto& r : rep.rows) {
        j["checks"].push_back({{"check", r.check}, {"analytic", r.analytic}, {"mujoco", r.mujoco},
                               {"difference", r.difference}, {"tolerance", r.tolerance},
                               {"unit", r.unit}, {"pass", r.pass}});
      }
      j["notes"] = rep.notes;
      sim::WriteFileAtomically(*out + "/validation.json", j.dump(2) + "\n");
      for (const auto& s : rep.series) {
        const std::string path = *out + "/" + s.name + ".csv";
        std::ofstream f = sim::OpenOutput(path);
        f.precision(10);
        for (size_t c = 0; c < s.columns.size(); ++c) f << (c ? "," : "") << s.columns[c];
        f << "\n";
        for (const auto& row : s.rows) {
          for (size_t c = 0; c < row.size(); ++c) f << (c ? "," : "") << row[c];
          f << "\n";
        }
        sim::CloseOutput(f, path);
      }
      std::cout << "wrote " << *out << "/validation.json and the time series\n";
      // Plots with matplotlib from the project's .venv (scripts/bootstrap.sh), then the report.
      if (!*no_report && RunPlotScript("twip validate", "plot_validation.py", {*out})) {
        RunPlotScript("twip validate", "validate_report.py", {*out});
      }
    }
    std::cout << (rep.all_pass() ? "all checks pass\n" : "some checks FAIL\n");
    if (!rep.all_pass()) throw ExitStatus{3};
  });
}

}  // namespace twip::apps
