// End-to-end checks of `pelletcal tpa`: metrics of a curve known in closed form, unit
// handling of the column headers, and one-line errors for bad curve files.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;

const std::string kReference = DataPath("tpa/reference_curve_mm.csv");


json RunJson(const std::vector<std::string>& args) {
  const ProgramOutput r = RunPelletcal(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return json::object();
  return json::parse(r.out);
}

void ExpectRel(const json& j, const std::string& key, double expected) {
  ASSERT_TRUE(j.contains(key) && j[key].is_number()) << key << " in " << j.dump();
  const double actual = j[key];
  EXPECT_NEAR(actual, expected, 1e-9 * std::abs(expected)) << key;
}

// Closed-form metrics of tests/data/tpa/reference_curve_mm.csv (see its README), in report
// units (N, mm, mJ).
struct Reference {
  double w1 = 0.5 * (0.2 + 12.0) * 1.5 + 0.5 * (12.0 + 15.0) * 0.5;
  double up1 = 0.5 * 15.0 * (15.0 / 15.5) * 0.5;
  double adhesive = 0.5 * 0.5 * (0.5 / 15.5) * 0.5 + 0.5 * 0.5 * 0.3;
  double a2_down = 0.5 * (1.0 + 8.0) * 1.1, a2_up = 0.5 * 8.0 * 0.3;
  double hardness = 15.0, d1 = 2.0, d2 = 2.0 - 0.82;  // D2 from the interpolated trigger crossing
};

// The CSV's rows as numbers (time, displacement, force), skipping the comment and header.
std::vector<std::array<double, 3>> ReadReferenceRows() {
  std::istringstream in(ReadFile(kReference));
  std::string line;
  std::vector<std::array<double, 3>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    std::array<double, 3> row{};
    std::istringstream fields(line);
    std::string field;
    for (double& v : row) {
      std::getline(fields, field, ',');
      v = std::stod(field);
    }
    rows.push_back(row);
  }
  return rows;
}

std::string Shortest(double v) {
  char buffer[64];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  return std::string(buffer, end);
}

// The reference curve rewritten with other units: value * scale per column.
std::string ConvertedCurve(const std::string& header, double t_scale, double z_scale, double f_scale) {
  std::string csv = header + "\n";
  for (const auto& r : ReadReferenceRows())
    csv += Shortest(r[0] * t_scale) + "," + Shortest(r[1] * z_scale) + "," + Shortest(r[2] * f_scale) + "\n";
  return csv;
}

TEST(TpaCommand, ReferenceCurveMatchesClosedForm) {
  const Reference e;
  const json j = RunJson({"tpa", kReference, "--format", "json"});
  const double a1 = e.w1 + e.up1, a2 = e.a2_down + e.a2_up;
  ExpectRel(j, "hardness_N", e.hardness);
  ExpectRel(j, "hardness_raw_N", e.hardness);
  EXPECT_TRUE(j["fracturability_N"].is_null()) << j.dump();
  ExpectRel(j, "work_first_compression_mJ", e.w1);
  ExpectRel(j, "area1_mJ", a1);
  ExpectRel(j, "area2_mJ", a2);
  ExpectRel(j, "adhesiveness_mJ", e.adhesive);
  ExpectRel(j, "cohesiveness", a2 / a1);
  ExpectRel(j, "resilience", e.up1 / e.w1);
  ExpectRel(j, "d1_mm", e.d1);
  ExpectRel(j, "springiness_mm", e.d2);
  ExpectRel(j, "springiness_ratio", e.d2 / e.d1);
  ExpectRel(j, "gumminess_N", e.hardness * a2 / a1);
  ExpectRel(j, "chewiness_mJ", e.hardness * a2 / a1 * e.d2);
  ExpectRel(j, "chewiness_ratio_N", e.hardness * a2 / a1 * e.d2 / e.d1);
  EXPECT_EQ(j["input"], kReference);
  EXPECT_EQ(j["program_version"], "0.2.0");
}

TEST(TpaCommand, DownstrokeConventionAndTriggerOption) {
  const Reference e;
  const json j = RunJson({"tpa", kReference, "--format", "json", "--areas", "downstroke"});
  ExpectRel(j, "area1_mJ", e.w1);
  ExpectRel(j, "area2_mJ", e.a2_down);
  ExpectRel(j, "cohesiveness", e.a2_down / e.w1);
  // A 1.5 N trigger moves the second contact: down2 runs through z = 0.9 + 0.11 k mm with force
  // 1 + 0.7 k N, so it reaches 1.5 N at k = 5/7, z = 0.9 + 0.11 (5/7) mm, and its first sample
  // at or above it is k = 1 (1.7 N, z = 1.01 mm). Cycle 1 reaches 1.5 N between z = 0.15 mm
  // (1.38 N) and z = 0.3 mm (2.56 N): at 0.15 + 0.15 (0.12 / 1.18) mm, its first sample at or
  // above it being z = 0.3 mm.
  const json k = RunJson({"tpa", kReference, "--format", "json", "--trigger-force", "1.5"});
  ExpectRel(k, "d1_mm", 2.0 - (0.15 + 0.15 * 0.12 / 1.18));
  ExpectRel(k, "springiness_mm", 2.0 - (0.9 + 0.11 * 5.0 / 7.0));
  EXPECT_EQ(k["analysis"]["trigger_position"], "interpolated");
  const json s = RunJson({"tpa", kReference, "--format", "json", "--trigger-force", "1.5", "--trigger-position", "sample"});
  ExpectRel(s, "d1_mm", 1.7);
  ExpectRel(s, "springiness_mm", 2.0 - 1.01);
  EXPECT_EQ(s["analysis"]["trigger_position"], "sample");
  const ProgramOutput bad = RunPelletcal({"tpa", kReference, "--trigger-position", "nearest"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--trigger-position = \"nearest\""), std::string::npos) << bad.err;
}

TEST(TpaCommand, SameCurveInOtherUnitsGivesTheSameMetrics) {
  TempDir dir;
  dir.Write("si.csv", ConvertedCurve("time_ms,distance_m,force_kN", 1e3, 1e-3, 1e-3));
  dir.Write("lab.csv", ConvertedCurve("Time (s),Displacement (um),Force (g)", 1.0, 1e3, 1.0 / 9.80665e-3));
  // The trigger sits between sample forces (0 and 0.2 N) so that unit round-off cannot move it.
  const std::vector<std::string> common = {"--format", "json", "--trigger-force", "0.1"};
  auto run = [&](const std::string& file) {
    std::vector<std::string> args = {"tpa", file};
    args.insert(args.end(), common.begin(), common.end());
    return RunJson(args);
  };
  const json mm = run(kReference), si = run(dir.File("si.csv")), lab = run(dir.File("lab.csv"));
  int compared = 0;
  for (const auto& [key, value] : mm.items()) {
    if (!value.is_number_float()) continue;
    if (key.find("_mJ") == std::string::npos && key.find("_N") == std::string::npos &&
        key.find("_mm") == std::string::npos && key != "cohesiveness" && key != "resilience" &&
        key != "springiness_ratio")
      continue;
    ExpectRel(si, key, value.get<double>());
    ExpectRel(lab, key, value.get<double>());
    ++compared;
  }
  EXPECT_GE(compared, 13);
  EXPECT_EQ(si["columns"]["force"], "force_kN");
  EXPECT_EQ(lab["columns"]["displacement"], "Displacement (um)");
}

TEST(TpaCommand, CsvAndTableFormatsCarryUnitsInNames) {
  const ProgramOutput csv = RunPelletcal({"tpa", kReference, "--format", "csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  ASSERT_EQ(CountLines(csv.out), 2);
  const std::string header = csv.out.substr(0, csv.out.find('\n'));
  for (const char* name : {"input", "hardness_N", "springiness_mm", "chewiness_mJ", "work_first_compression_mJ",
                           "cohesiveness"})
    EXPECT_NE(header.find(name), std::string::npos) << name;
  const ProgramOutput table = RunPelletcal({"tpa", kReference});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("hardness_N"), std::string::npos);
  EXPECT_NE(table.out.find("elasticity"), std::string::npos) << "paper terms are shown";
}

TEST(TpaCommand, PlotIsWrittenAsSvg) {
  TempDir dir;
  const ProgramOutput r = RunPelletcal({"tpa", kReference, "--plot", dir.File("curve.svg")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = ReadFile(dir.File("curve.svg"));
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(dir.List().size(), 1u) << "no temporary file left";
}

TEST(TpaCommand, BadInputsGiveOneLineErrors) {
  TempDir dir;
  const std::string header = "time_s,displacement_mm,force_N\n";
  dir.Write("no_force.csv", "time_s,displacement_mm\n0,0\n1,1\n");
  dir.Write("nan.csv", header + "0,0,0\n0.1,0.5,nan\n");
  dir.Write("empty_cell.csv", header + "0,0,0\n0.1,,1\n");
  dir.Write("text.csv", header + "0,0,0\n0.1,0.5,abc\n");
  dir.Write("no_unit.csv", "time_s,displacement_mm,force\n0,0,0\n");
  dir.Write("one_bite.csv", header + "0,0,0\n1,1,5\n2,2,10\n3,1,0\n4,0,0\n");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("missing.csv")}), "missing.csv");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("no_force.csv")}), "no force column");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("nan.csv")}), "'force_N' value 'nan'");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("empty_cell.csv")}), "'displacement_mm' is empty");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("text.csv")}), "'abc'");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("no_unit.csv")}), "'force' has no unit");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("one_bite.csv")}), "one compression");
  ExpectOneLineError(RunPelletcal({"tpa", kReference, "--areas", "both"}), "--areas");
  ExpectOneLineError(RunPelletcal({"tpa", kReference, "--window", "-0.02"}), "--window");
  // The file name is in each message, so a batch run shows which curve failed.
  EXPECT_NE(RunPelletcal({"tpa", dir.File("nan.csv")}).err.find("nan.csv:3"), std::string::npos);
}

}  // namespace
}  // namespace pelletcal::testing
