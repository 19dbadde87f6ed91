// Flags shared by the commands that read a designed experiment from CSV (anova, optimize).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "design_data.h"
#include "fit_report.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::cli {

struct DesignArgs {
  std::string data_path;
  std::string factors = "X1,X2,X3";
  std::string centre, step;        // actual -> coded
  std::string recode_axial;        // "FROM=TO"
  std::string model = "quadratic";
  double backward_p = 0.0;         // 0: no elimination
  double replicate_tolerance = 1e-9;

  std::vector<std::string> FactorNames() const;
  CodingOptions Coding() const;
  fit::FitOptions FitOptions() const;
  ActualCoding Actual() const;     // empty unless --centre/--step were given
};

void AddDesignArgs(CLI::App* cmd, DesignArgs* args);

// Fits every response; throws UserError with the fitter's message when a fit fails.
std::vector<fit::FitReport> FitAll(const DesignData& data, const fit::FitOptions& options);

}  // namespace pelletcal::cli
