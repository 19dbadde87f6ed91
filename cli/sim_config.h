// The `pelletcal simulate` configuration: a TOML file whose sections and keys mirror
// core::SimulationConfig (docs/simulate.md lists every key), resolved to SI once here so the
// rest of the program only sees value types. Also the report names of TPA metrics, shared by
// `simulate`, `tpa` and the HDF5 writer.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "pelletcal/core/simulate.h"
#include "pelletcal/core/tpa_analysis.h"

namespace pelletcal::cli {

// Everything one simulation run reads from its configuration, in SI.
struct SimulateInputs {
  core::SimulationConfig simulation;  // [analysis] is simulation.analysis
  // [calibration]: when given, simulation.bond = core::ToBondParameters(calibration, [bond]).
  bool calibration_given = false;
  core::CalibrationFactors calibration;
  std::string pellet_preset;  // "sample", "paper" or empty (no preset applied)
  std::string source;         // file the configuration came from
};

// Loads `path` and applies `overrides` ("section.key=value", value in TOML syntax; a bare
// word is taken as a string). Throws UserError with one line naming the file, key and value
// for unknown keys (with the closest known key), wrong types, non-finite numbers, conflicting
// keys and values that fail SimulationConfig::IsValid / TpaAnalysisOptions::IsValid.
SimulateInputs LoadSimulateConfig(const std::string& path, const std::vector<std::string>& overrides = {});
// Same from TOML text; `source_name` is used in messages.
SimulateInputs ParseSimulateConfig(const std::string& toml_text, const std::string& source_name,
                                   const std::vector<std::string>& overrides = {});

// Same from an already parsed table (e.g. the [simulation] table of a campaign file, moved out
// of its parent: toml++ copies drop source positions), so messages cite `source_name`:LINE of
// the original file. The table may be modified.
// validate = false leaves SimulationConfig::IsValid to the caller: a campaign's table is only
// complete once its design factors are applied.
SimulateInputs ResolveSimulateTable(toml::table& table, const std::string& source_name, bool validate = true);

// Puts `over`'s keys into the unresolved table `root`, section by section, each replacing the
// same quantity in whatever unit `root` gave it (as --set does): a campaign's
// [moisture.N.simulation] over its [simulation].
void MergeSimulateTable(toml::table& root, const toml::table& over);

// The resolved configuration with canonical SI keys, nested by section.
nlohmann::json SimulateInputsToJson(const SimulateInputs& inputs);
// The resolved configuration as TOML that LoadSimulateConfig reads back to the same inputs.
std::string SimulateInputsToToml(const SimulateInputs& inputs);
// One entry per resolved setting, key "section.key" (canonical SI name).
using SettingValue = std::variant<double, std::int64_t, std::string, bool>;
struct Setting {
  std::string key;
  SettingValue value;
};
std::vector<Setting> FlattenSimulateInputs(const SimulateInputs& inputs);
// Every key the loader accepts, "section.key", unit variants included.
std::vector<std::string> SimulateConfigKeys();

// Report name of a metric: name + "_" + report unit ("hardness_N", "chewiness_mJ",
// "cohesiveness"), or with the SI unit for archives ("chewiness_J", "springiness_m").
std::string MetricReportKey(const core::MetricInfo& info);
std::string MetricSiKey(const core::MetricInfo& info);
// {"ok", "message", <report key>: value in report units (null when not defined)}.
nlohmann::json TpaAnalysisToJson(const core::TpaAnalysis& analysis);
std::string AreaConventionName(core::AreaConvention convention);  // "down-up" | "downstroke"
// Parses "down-up" / "downstroke"; throws UserError naming `what` otherwise.
core::AreaConvention ParseAreaConvention(const std::string& text, const std::string& what);
std::string TriggerPositionName(core::TriggerPosition position);  // "interpolated" | "sample"
// Throws UserError naming `what` for any other text.
core::TriggerPosition ParseTriggerPosition(const std::string& text, const std::string& what);

}  // namespace pelletcal::cli
