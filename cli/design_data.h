// Reading a designed experiment (factor columns + response columns) from CSV, as used by
// `anova`, `optimize` and the calibration campaign.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace pelletcal::cli {

struct CodingOptions {
  // When both are given the factor columns hold actual values: X = (x - centre) / step.
  std::vector<double> centre, step;
  // Replace coded values of magnitude `recode_from` by the same sign times `recode_to`
  // (e.g. the paper's Table 4 prints the axial level as 2 where the design used 1.682).
  double recode_from = 0.0, recode_to = 0.0;
};

struct DesignData {
  std::string path;
  std::vector<std::string> factor_names;
  Eigen::MatrixXd coded;                     // N x k
  std::vector<std::string> response_names;
  std::vector<Eigen::VectorXd> responses;    // one per response name
  bool actual_units = false;                 // coding applied from centre/step
};

// Throws UserError naming file, column and value for every problem.
DesignData LoadDesignData(const std::string& path, const std::vector<std::string>& factors,
                          const std::vector<std::string>& responses, const CodingOptions& coding);

}  // namespace pelletcal::cli
