// Text exports of a design: CSV, JSON and Markdown, rows in run order.
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pelletcal/base/format.h"
#include "pelletcal/doe/design.h"

namespace pelletcal::doe {
namespace {

// Shortest decimal text that reads back to the same double (std::to_chars is locale
// independent, unlike printf). -0 is printed as 0: coded zeros are never meaningfully signed.
std::string Num(double value) { return value == 0.0 ? "0" : base::ShortestNumber(value); }

std::string ActualHeader(const Factor& factor) {
  return factor.unit.empty() ? factor.name + "_actual" : factor.name + " [" + factor.unit + "]";
}

std::vector<std::string> HeaderCells(const Design& design) {
  std::vector<std::string> cells = {"run", "std_order", "point_type"};
  for (const Factor& factor : design.factors) cells.push_back(factor.name);
  for (const Factor& factor : design.factors) cells.push_back(ActualHeader(factor));
  return cells;
}

// One row per run, in run order; all cells already formatted.
std::vector<std::vector<std::string>> BodyCells(const Design& design) {
  const Eigen::MatrixXd actual = design.Actual();
  std::vector<std::vector<std::string>> rows;
  rows.reserve(design.run_order.size());
  for (std::size_t r = 0; r < design.run_order.size(); ++r) {
    const int row = design.run_order[r];
    std::vector<std::string> cells = {std::to_string(r + 1), std::to_string(row + 1),
                                      PointTypeName(design.point_type[static_cast<std::size_t>(row)])};
    for (int j = 0; j < design.NumFactors(); ++j) cells.push_back(Num(design.coded(row, j)));
    for (int j = 0; j < design.NumFactors(); ++j) cells.push_back(Num(actual(row, j)));
    rows.push_back(std::move(cells));
  }
  return rows;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string MarkdownCell(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '|') escaped += '\\';
    escaped += c;
  }
  return escaped;
}

std::string JoinRow(const std::vector<std::string>& cells, std::string (*format)(const std::string&),
                    const char* separator, const char* prefix, const char* suffix) {
  std::string line = prefix;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) line += separator;
    line += format(cells[i]);
  }
  return line + suffix + "\n";
}

const char* FractionLabel(const Design& design) {
  const long long full = 1LL << design.NumFactors();
  if (design.factorial_points == full) return "full";
  if (2LL * design.factorial_points == full) return "half";
  return "other";
}

}  // namespace

std::string ToCsv(const Design& design) {
  std::string out = JoinRow(HeaderCells(design), CsvField, ",", "", "");
  for (const auto& row : BodyCells(design)) out += JoinRow(row, CsvField, ",", "", "");
  return out;
}

std::string ToMarkdown(const Design& design) {
  const std::vector<std::string> header = HeaderCells(design);
  std::string out = JoinRow(header, MarkdownCell, " | ", "| ", " |");
  // Numbers right-aligned, the point type left-aligned.
  std::vector<std::string> align(header.size(), "---:");
  align[2] = ":---";
  out += JoinRow(align, MarkdownCell, " | ", "| ", " |");
  for (const auto& row : BodyCells(design)) out += JoinRow(row, MarkdownCell, " | ", "| ", " |");
  return out;
}

std::string ToJson(const Design& design, const std::string& program_version) {
  // ordered_json keeps the keys in insertion order, so factors appear in design order.
  using json = nlohmann::ordered_json;
  json root;
  root["program_version"] = program_version;
  root["design"] = {
      {"num_factors", design.NumFactors()},
      {"alpha", design.alpha},
      {"factorial_points", design.factorial_points},
      {"axial_points", design.axial_points},
      {"centre_points", design.centre_points},
      {"num_runs", design.NumRuns()},
      {"fraction", FractionLabel(design)},
      {"run_order_seed", design.run_order_seed},
  };
  json factors = json::array();
  for (const Factor& factor : design.factors) {
    factors.push_back({{"name", factor.name},
                       {"unit", factor.unit},
                       {"centre", factor.centre},
                       {"step", factor.step}});
  }
  root["factors"] = std::move(factors);

  const Eigen::MatrixXd actual = design.Actual();
  json runs = json::array();
  for (std::size_t r = 0; r < design.run_order.size(); ++r) {
    const int row = design.run_order[r];
    json coded = json::object();
    json natural = json::object();
    for (int j = 0; j < design.NumFactors(); ++j) {
      const std::string& name = design.factors[static_cast<std::size_t>(j)].name;
      coded[name] = design.coded(row, j) == 0.0 ? 0.0 : design.coded(row, j);
      natural[name] = actual(row, j);
    }
    runs.push_back({{"run", r + 1},
                    {"std_order", row + 1},
                    {"point_type", PointTypeName(design.point_type[static_cast<std::size_t>(row)])},
                    {"coded", std::move(coded)},
                    {"actual", std::move(natural)}});
  }
  root["runs"] = std::move(runs);
  return root.dump(2) + "\n";
}

}  // namespace pelletcal::doe
