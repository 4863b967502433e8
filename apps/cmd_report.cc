// twip report DIR: the report of a closed-loop run (DIR/report.html, report.md with its
// plots, scripts/run_report.py); `twip run` writes it after every run. The
// Python plots are run here, one place for `twip run`, `twip validate` and this.
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "apps/commands.h"

namespace twip::apps {

bool RunPlotScript(const std::string& who, const std::string& script, const std::vector<std::string>& args) {
  const std::string python = Python();
  const std::string path = DataDir() + "/scripts/" + script;
  if (!std::filesystem::exists(python)) {
    std::cerr << who << ": plots skipped: " << python
              << " is missing (scripts/bootstrap.sh installs it with matplotlib)\n";
    return false;
  }
  std::string cmd = "'" + python + "' '" + path + "'";
  for (const std::string& a : args) cmd += " '" + a + "'";
  if (RunChild(cmd) != 0) {
    std::cerr << who << ": the plot script failed: " << cmd << "\n";
    throw ExitStatus{1};
  }
  return true;
}

void WriteRunReport(const std::string& who, const std::string& dir) {
  RunPlotScript(who, "run_report.py", {dir});
}

void AddReportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Report of a closed-loop run: DIR/report.html, report.md with plots (twip run writes it)");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir, "The --out folder of `twip run`")->required()->check(CLI::ExistingDirectory);
  cmd->callback([dir] {
    if (!RunPlotScript("twip report", "run_report.py", {*dir})) throw ExitStatus{1};
  });
}

}  // namespace twip::apps
