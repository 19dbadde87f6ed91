// Fuzz target: the TOML configuration loaders. The first byte picks the reader: `simulate`'s
// configuration (text with three --set overrides taken from the input's last lines) or a
// calibration campaign file. Bad input must end in UserError; any other exception, a crash or
// a sanitizer report is a finding. A configuration that loads must round-trip through the
// TOML it is reported as, and its cost estimate must be computable.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "campaign_config.h"
#include "common.h"
#include "fuzz_support.h"
#include "pelletcal/core/simulate.h"
#include "sim_config.h"

using namespace pelletcal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool campaign = data[0] & 1;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (campaign) {
    const std::string path = fuzz::WriteScratch(data + 1, size - 1, ".toml");
    try {
      const cli::CampaignConfig c = cli::LoadCampaignConfig(path);
      (void)core::EstimateRunCost(c.simulation.simulation);
    } catch (const cli::UserError&) {
    }
    return 0;
  }
  // Lines starting with "--set " are overrides, the rest is the file.
  std::vector<std::string> sets;
  std::string toml;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("--set ", 0) == 0 && sets.size() < 3) sets.push_back(line.substr(6));
    else toml += line + "\n";
  }
  cli::SimulateInputs inputs;
  try {
    inputs = cli::ParseSimulateConfig(toml, "fuzz.toml", sets);
  } catch (const cli::UserError&) {
    return 0;
  }
  const core::RunCostEstimate e = core::EstimateRunCost(inputs.simulation);
  (void)core::CheckRunCost(inputs.simulation, e);
  (void)cli::SimulateInputsToJson(inputs).dump();
  // What --print-config prints must read back.
  const cli::SimulateInputs again = cli::ParseSimulateConfig(cli::SimulateInputsToToml(inputs), "round-trip.toml");
  if (cli::SimulateInputsToToml(again) != cli::SimulateInputsToToml(inputs)) __builtin_trap();
  return 0;
}
