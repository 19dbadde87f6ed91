// Helpers shared by the fit tests: reference data loading and tolerance checks.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

namespace pelletcal::fit::testing {

inline std::string DataPath(const std::string& file) {
  return std::string(PELLETCAL_TEST_DATA_DIR) + "/fit/" + file;
}

// Table 4 of the paper as columns: header name -> values.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<double> Column(const std::string& name) const {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) {
        std::vector<double> out;
        for (const auto& row : rows) out.push_back(row[c]);
        return out;
      }
    ADD_FAILURE() << "no column " << name;
    return {};
  }
};

inline Table ReadCsv(const std::string& path) {
  Table table;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (first) {
      table.header = cells;
      first = false;
      continue;
    }
    std::vector<double> row;
    for (const auto& c : cells) row.push_back(std::strtod(c.c_str(), nullptr));
    table.rows.push_back(row);
  }
  return table;
}

// Paper design with the printed +-2 axial levels replaced by +-alpha (docs/model.md §7.10).
inline Eigen::MatrixXd PaperDesign(const Table& table, double alpha) {
  const std::vector<std::string> names = {"X1", "X2", "X3"};
  Eigen::MatrixXd x(static_cast<Eigen::Index>(table.rows.size()), 3);
  for (Eigen::Index c = 0; c < 3; ++c) {
    const std::vector<double> col = table.Column(names[static_cast<std::size_t>(c)]);
    for (Eigen::Index r = 0; r < x.rows(); ++r) {
      const double v = col[static_cast<std::size_t>(r)];
      x(r, c) = std::abs(v) == 2.0 ? std::copysign(alpha, v) : v;
    }
  }
  return x;
}

inline Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// |actual - expected| <= rel |expected| + abs_floor; NaN expected means NaN required.
inline ::testing::AssertionResult Near(double actual, double expected, double rel,
                                       double abs_floor = 0.0) {
  if (std::isnan(expected)) {
    if (std::isnan(actual)) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "expected NaN, got " << actual;
  }
  const double err = std::abs(actual - expected);
  const double tol = rel * std::abs(expected) + abs_floor;
  if (err <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "actual " << std::setprecision(17) << actual << " expected " << expected
         << " |diff| " << err << " > tol " << tol << " (rel diff " << err / std::abs(expected) << ")";
}

// Agreement "to the digits shown": `printed` is the number as printed in docs/model.md §7.10
// ("0.8383", "7.1e-4", "-0.2327"); passes when actual rounds to it (half a unit in the last
// printed digit).
inline ::testing::AssertionResult MatchesPrinted(double actual, const std::string& printed) {
  const double value = std::strtod(printed.c_str(), nullptr);
  const std::size_t e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  const int exponent = e == std::string::npos ? 0 : std::atoi(printed.c_str() + e + 1);
  const std::size_t dot = mantissa.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  const double half_unit = 0.5 * std::pow(10.0, exponent - decimals) * (1.0 + 1e-9);
  if (std::abs(actual - value) <= half_unit) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "actual " << std::setprecision(10) << actual
                                       << " does not round to printed " << printed;
}

}  // namespace pelletcal::fit::testing
