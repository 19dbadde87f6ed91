#include <iostream>

#include "commands.h"
#include "common.h"

int main(int argc, char** argv) {
  CLI::App app{"pelletcal: calibrate a bonded-particle DEM model of pellet feed against texture-analyzer (TPA) measurements"};
  app.set_version_flag("--version", std::string("pelletcal ") + pelletcal::cli::kProgramVersion);
  app.require_subcommand(1);
  pelletcal::cli::AddDoeCommand(app);
  pelletcal::cli::AddAnovaCommand(app);
  pelletcal::cli::AddOptimizeCommand(app);
  pelletcal::cli::AddSimulateCommand(app);
  pelletcal::cli::AddTpaCommand(app);
  pelletcal::cli::AddCalibrateCommand(app);
  return pelletcal::cli::RunApp(app, argc, argv);
}
