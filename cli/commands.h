// Each subcommand is a pair: AddXCommand binds its flags to an options struct owned by the
// returned closure, and the run function does the work and returns the exit code. main()
// only registers and parses (CLI11 examples/subcom_in_files style).
#pragma once

#include <CLI/CLI.hpp>

namespace pelletcal::cli {

void AddDoeCommand(CLI::App& app);
void AddAnovaCommand(CLI::App& app);
void AddOptimizeCommand(CLI::App& app);
void AddSimulateCommand(CLI::App& app);
void AddTpaCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);

}  // namespace pelletcal::cli
