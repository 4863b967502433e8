// twip: the command-line tool of the twin. `twip --help` lists the commands.
#include <iostream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/cmd_linearize.h"
#include "sim/load.h"

int main(int argc, char** argv) {
  CLI::App app{"twip-twin: MuJoCo digital twin of a two-wheeled inverted pendulum"};
  app.require_subcommand(1);
  twip::apps::AddSimCommand(app);
  twip::apps::AddBenchCommand(app);
  twip::apps::AddSensorsCommand(app);
  twip::apps::AddDelaysCommand(app);
  twip::apps::AddRunCommand(app);
  twip::apps::AddRolloutCommand(app);
  twip::apps::AddTuneCommand(app);
  twip::apps::AddClockCommand(app);
  twip::apps::AddDemoCommands(app);
  twip::apps::AddDesignCommand(app);
  twip::apps::AddExperimentCommand(app);
  twip::apps::AddRenderCommand(app);
  twip::apps::AddReportCommand(app);
  twip::apps::AddMeshCommand(app);
#ifdef TWIP_HAVE_TRAJOPT
  twip::apps::AddTrajoptCommand(app);
#endif
  twip::apps::AddValidateCommand(app);
  twip::apps::AddLinearizeCommand(app);
  twip::apps::RegisterMuJoCoLinearizeSource();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const twip::apps::ExitStatus& e) {
    return e.code;
  } catch (const twip::sim::LoadError& e) {
    std::cerr << "twip: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "twip: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
