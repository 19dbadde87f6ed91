// CSV, JSON and Markdown exports: headers, row order and numbers that read back exactly.
#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelletcal/doe/design.h"

namespace pelletcal::doe {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::vector<std::string> SplitPlain(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, sep)) cells.push_back(cell);
  return cells;
}

double Parse(const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  EXPECT_EQ(*end, '\0') << "not a number: '" << text << "'";
  return value;
}

// The paper's factors (docs/model.md §6.3), one without a unit, and a shuffled run order.
Design PaperDesign() {
  Design design = MakeCentralComposite(
      CcdOptions{}, {FactorFromCentreStep("bond_stiffness", "N/m^3", 1.0e9, 0.4e9),
                     FactorFromCentreStep("critical_stress", "kPa", 40.0, 10.0),
                     FactorFromCentreStep("bond_radius_ratio", "", 1.1, 0.05)});
  RandomizeRunOrder(design, 42);
  return design;
}

TEST(Export, CsvHeaderRowsAndExactNumbers) {
  const Design design = PaperDesign();
  const std::vector<std::string> lines = Lines(ToCsv(design));
  ASSERT_EQ(lines.size(), 24u);
  EXPECT_EQ(lines[0],
            "run,std_order,point_type,bond_stiffness,critical_stress,bond_radius_ratio,"
            "bond_stiffness [N/m^3],critical_stress [kPa],bond_radius_ratio_actual");
  const Eigen::MatrixXd actual = design.Actual();
  for (int r = 0; r < 23; ++r) {
    const std::vector<std::string> cells = SplitPlain(lines[r + 1], ',');
    ASSERT_EQ(cells.size(), 9u) << lines[r + 1];
    const int row = design.run_order[r];
    EXPECT_EQ(std::stoi(cells[0]), r + 1);
    EXPECT_EQ(std::stoi(cells[1]), row + 1);
    EXPECT_EQ(cells[2], PointTypeName(design.point_type[row]));
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(Parse(cells[3 + j]), design.coded(row, j));  // round trip, bit for bit
      EXPECT_EQ(Parse(cells[6 + j]), actual(row, j));
    }
  }
}

TEST(Export, CsvQuotesFieldsWithSeparators) {
  const Design design =
      MakeCentralComposite(CcdOptions{}, {FactorFromCentreStep("a,b", "", 0, 1),
                                          FactorFromCentreStep("say \"x\"", "", 0, 1),
                                          FactorFromCentreStep("c", "mm", 0, 1)});
  const std::string header = Lines(ToCsv(design))[0];
  EXPECT_EQ(header,
            "run,std_order,point_type,\"a,b\",\"say \"\"x\"\"\",c,\"a,b_actual\","
            "\"say \"\"x\"\"_actual\",c [mm]");
}

TEST(Export, JsonParsesBackWithAllValues) {
  const Design design = PaperDesign();
  const nlohmann::json j = nlohmann::json::parse(ToJson(design, "9.8.7"));
  EXPECT_EQ(j.at("program_version"), "9.8.7");

  const nlohmann::json& d = j.at("design");
  EXPECT_EQ(d.at("num_factors"), 3);
  EXPECT_EQ(d.at("alpha").get<double>(), design.alpha);
  EXPECT_EQ(d.at("factorial_points"), 8);
  EXPECT_EQ(d.at("axial_points"), 6);
  EXPECT_EQ(d.at("centre_points"), 9);
  EXPECT_EQ(d.at("num_runs"), 23);
  EXPECT_EQ(d.at("fraction"), "full");
  EXPECT_EQ(d.at("run_order_seed").get<std::uint64_t>(), 42u);

  ASSERT_EQ(j.at("factors").size(), 3u);
  for (int f = 0; f < 3; ++f) {
    const nlohmann::json& factor = j.at("factors")[f];
    EXPECT_EQ(factor.at("name"), design.factors[f].name);
    EXPECT_EQ(factor.at("unit"), design.factors[f].unit);
    EXPECT_EQ(factor.at("centre").get<double>(), design.factors[f].centre);
    EXPECT_EQ(factor.at("step").get<double>(), design.factors[f].step);
  }

  const nlohmann::json& runs = j.at("runs");
  ASSERT_EQ(runs.size(), 23u);
  const Eigen::MatrixXd actual = design.Actual();
  for (int r = 0; r < 23; ++r) {
    const int row = design.run_order[r];
    EXPECT_EQ(runs[r].at("run"), r + 1);
    EXPECT_EQ(runs[r].at("std_order"), row + 1);
    EXPECT_EQ(runs[r].at("point_type"), PointTypeName(design.point_type[row]));
    for (int f = 0; f < 3; ++f) {
      const std::string& name = design.factors[f].name;
      EXPECT_EQ(runs[r].at("coded").at(name).get<double>(), design.coded(row, f));
      EXPECT_EQ(runs[r].at("actual").at(name).get<double>(), actual(row, f));
    }
  }
}

TEST(Export, JsonKeepsFactorOrder) {
  const Design design = PaperDesign();
  const auto j = nlohmann::ordered_json::parse(ToJson(design, "1"));
  for (const char* block : {"coded", "actual"}) {
    std::vector<std::string> keys;
    for (const auto& item : j.at("runs")[0].at(block).items()) keys.push_back(item.key());
    EXPECT_EQ(keys, (std::vector<std::string>{"bond_stiffness", "critical_stress",
                                              "bond_radius_ratio"}));
  }
}

TEST(Export, JsonReportsTheHalfFraction) {
  CcdOptions options;
  options.num_factors = 5;
  const nlohmann::json j = nlohmann::json::parse(ToJson(MakeCentralComposite(options), "0"));
  EXPECT_EQ(j.at("design").at("fraction"), "half");
  EXPECT_EQ(j.at("design").at("num_runs"), 36);
  EXPECT_EQ(j.at("design").at("run_order_seed"), 0);
  EXPECT_EQ(j.at("runs")[0].at("std_order"), 1);
}

TEST(Export, MarkdownTable) {
  const Design design = PaperDesign();
  const std::vector<std::string> lines = Lines(ToMarkdown(design));
  ASSERT_EQ(lines.size(), 25u);  // header, alignment, 23 runs
  EXPECT_EQ(lines[0],
            "| run | std_order | point_type | bond_stiffness | critical_stress | "
            "bond_radius_ratio | bond_stiffness [N/m^3] | critical_stress [kPa] | "
            "bond_radius_ratio_actual |");
  EXPECT_TRUE(std::regex_match(lines[1], std::regex(R"(\|( :?-{3,}:? \|){9})"))) << lines[1];
  const std::regex row_pattern(R"(\| \d+ \| \d+ \| (factorial|axial|centre) \|( [-+.0-9e]+ \|){6})");
  for (int r = 0; r < 23; ++r) {
    const std::string& line = lines[r + 2];
    EXPECT_TRUE(std::regex_match(line, row_pattern)) << line;
    const std::vector<std::string> cells = SplitPlain(line, '|');
    ASSERT_EQ(cells.size(), 10u);  // leading empty cell + 9
    EXPECT_EQ(std::stoi(cells[2]), design.run_order[r] + 1);
    EXPECT_EQ(Parse(cells[4].substr(1, cells[4].size() - 2)), design.coded(design.run_order[r], 0));
  }
}

TEST(Export, MarkdownEscapesPipes) {
  const Design design =
      MakeCentralComposite(CcdOptions{}, {FactorFromCentreStep("a|b", "", 0, 1),
                                          FactorFromCentreStep("c", "", 0, 1),
                                          FactorFromCentreStep("d", "", 0, 1)});
  EXPECT_NE(Lines(ToMarkdown(design))[0].find("| a\\|b | c |"), std::string::npos);
}

}  // namespace
}  // namespace pelletcal::doe
