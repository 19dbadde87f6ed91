#include "design_data.h"

#include <cmath>

#include "common.h"

namespace pelletcal::cli {

DesignData LoadDesignData(const std::string& path, const std::vector<std::string>& factors,
                          const std::vector<std::string>& responses, const CodingOptions& coding) {
  if (factors.empty()) throw UserError("--factors is empty: name the factor columns, e.g. X1,X2,X3");
  if (responses.empty()) throw UserError("no response column named");
  std::vector<std::string> needed = factors;
  needed.insert(needed.end(), responses.begin(), responses.end());
  for (std::size_t i = 0; i < needed.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (needed[i] == needed[j]) throw UserError("column '" + needed[i] + "' is named twice");
  const Table table = ReadCsvTable(path, needed);

  const bool actual = !coding.centre.empty() || !coding.step.empty();
  if (actual && (coding.centre.size() != factors.size() || coding.step.size() != factors.size()))
    throw UserError("--centre and --step need one value per factor (" + std::to_string(factors.size()) + ")");
  for (std::size_t i = 0; actual && i < factors.size(); ++i)
    if (coding.step[i] == 0.0 || !std::isfinite(coding.step[i]))
      throw UserError("--step for factor '" + factors[i] + "' = " + FormatNumber(coding.step[i]) +
                      " must be finite and non-zero");
  if (coding.recode_from < 0.0 || coding.recode_to < 0.0 || !std::isfinite(coding.recode_to))
    throw UserError("--recode-axial values must be positive");

  DesignData data;
  data.path = path;
  data.factor_names = factors;
  data.response_names = responses;
  data.actual_units = actual;
  const auto n = static_cast<Eigen::Index>(table.rows.size());
  data.coded.resize(n, static_cast<Eigen::Index>(factors.size()));
  for (std::size_t f = 0; f < factors.size(); ++f) {
    const std::vector<double> column = table.Column(factors[f]);
    for (Eigen::Index r = 0; r < n; ++r) {
      double x = column[static_cast<std::size_t>(r)];
      if (actual) x = (x - coding.centre[f]) / coding.step[f];
      if (coding.recode_from > 0.0 && std::abs(std::abs(x) - coding.recode_from) < 1e-9)
        x = std::copysign(coding.recode_to, x);
      data.coded(r, static_cast<Eigen::Index>(f)) = x;
    }
  }
  for (const auto& name : responses) {
    const std::vector<double> column = table.Column(name);
    data.responses.push_back(Eigen::Map<const Eigen::VectorXd>(column.data(), n));
  }
  return data;
}

}  // namespace pelletcal::cli
