#include <iostream>

#include "commands.h"
#include "common.h"
#include "mpi_runs.h"

int main(int argc, char** argv) {
  // Under mpirun, ranks other than 0 only run simulations that rank 0 hands them.
  const pelletcal::cli::MpiSession mpi = pelletcal::cli::StartMpi(&argc, &argv);
  if (mpi.rank > 0) {
    const int code = pelletcal::cli::RunMpiWorker();
    pelletcal::cli::StopMpi(mpi);
    return code;
  }
  CLI::App app{"pelletcal: calibrate a bonded-particle DEM model of pellet feed against texture-analyzer (TPA) measurements"};
  app.set_version_flag("--version", std::string("pelletcal ") + pelletcal::cli::kProgramVersion);
  app.require_subcommand(1);
  pelletcal::cli::AddDoeCommand(app);
  pelletcal::cli::AddAnovaCommand(app);
  pelletcal::cli::AddOptimizeCommand(app);
  pelletcal::cli::AddSimulateCommand(app);
  pelletcal::cli::AddTpaCommand(app);
  pelletcal::cli::AddCalibrateCommand(app);
  app.add_subcommand("version", "Print the program version (same as --version)")->callback([] {
    std::cout << "pelletcal " << pelletcal::cli::kProgramVersion << "\n";
  });
  // A mistyped command is named (CLI11 alone says only that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "pelletcal: error: unknown command '" << argv[1] << "' (commands: " << names << "; see --help)\n";
      pelletcal::cli::StopMpi(mpi);
      return 2;
    }
  }
  const int code = pelletcal::cli::RunApp(app, argc, argv);
  pelletcal::cli::StopMpi(mpi);
  return code;
}
