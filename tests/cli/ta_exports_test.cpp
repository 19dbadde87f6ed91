// `pelletcal tpa` on texture-analyser and spreadsheet exports (tests/data/ta_exports, made by
// make_exports.py from tests/data/tpa/reference_curve_mm.csv): every dialect gives the metrics
// of the plain CSV, the file's dialect is reported, and multi-test files need --test.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;

// The trigger sits between sample forces (0 and 0.2 N) so that unit round-off cannot move it.
const std::vector<std::string> kCommon = {"--format", "json", "--trigger-force", "0.1"};

json RunTpaJson(const std::string& file, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"tpa", file};
  args.insert(args.end(), kCommon.begin(), kCommon.end());
  args.insert(args.end(), extra.begin(), extra.end());
  const ProgramOutput r = RunPelletcal(args);
  EXPECT_EQ(r.exit_code, 0) << file << ": " << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  if (r.exit_code != 0) return json::object();
  return json::parse(r.out);
}

// Every metric of `plain` (numbers with a unit suffix or dimensionless ratios) in `other`.
int ExpectSameMetrics(const json& plain, const json& other, const std::string& what) {
  int compared = 0;
  for (const auto& [key, value] : plain.items()) {
    if (key == "samples" || key == "program_version") continue;
    if (value.is_null()) {
      EXPECT_TRUE(other[key].is_null()) << what << ": " << key;
      continue;
    }
    if (!value.is_number_float()) continue;
    EXPECT_TRUE(other.contains(key) && other[key].is_number()) << what << ": " << key;
    if (!other.contains(key) || !other[key].is_number()) continue;
    const double expected = value.get<double>();
    EXPECT_NEAR(other[key].get<double>(), expected, 1e-9 * std::abs(expected) + 1e-15) << what << ": " << key;
    ++compared;
  }
  EXPECT_EQ(other["samples"], plain["samples"]) << what;
  return compared;
}

struct Export {
  const char* file;
  std::vector<std::string> extra;
  const char* separator;
  bool decimal_comma;
  bool bom;
  int tests;
  const char* force_column;
};

TEST(TaExports, EveryDialectGivesThePlainCsvMetrics) {
  const json plain = RunTpaJson(DataPath("tpa/reference_curve_mm.csv"));
  ASSERT_TRUE(plain.contains("hardness_N"));
  const std::vector<Export> exports = {
      {"excel_utf8_bom.csv", {}, "comma", false, true, 1, "Force (g)"},
      {"tab_title_lines.txt", {}, "tab", false, false, 1, "Force (g)"},
      {"tab_units_row.txt", {}, "tab", false, false, 1, "Force (kg)"},
      {"semicolon_decimal_comma.csv", {}, "semicolon", true, false, 1, "Force (N)"},
      {"tab_decimal_comma_units.txt", {}, "tab", true, false, 1, "Force (mN)"},
      {"multi_test_stacked.txt", {"--test", "2"}, "tab", false, false, 3, "Force (g)"},
      {"multi_test_side_by_side.csv", {"--test", "2"}, "comma", false, false, 2, "Force (N)"},
  };
  for (const Export& e : exports) {
    const json j = RunTpaJson(DataPath(std::string("ta_exports/") + e.file), e.extra);
    if (j.empty()) continue;
    EXPECT_GE(ExpectSameMetrics(plain, j, e.file), 13) << e.file;
    EXPECT_EQ(j["file"]["separator"], e.separator) << e.file;
    EXPECT_EQ(j["file"]["decimal_comma"], e.decimal_comma) << e.file;
    EXPECT_EQ(j["file"]["byte_order_mark"], e.bom) << e.file;
    EXPECT_EQ(j["file"]["tests"], e.tests) << e.file;
    EXPECT_EQ(j["columns"]["force"], e.force_column) << e.file;
  }
}

TEST(TaExports, TitleLinesUnitsRowAndTestNamesAreReported) {
  const json titled = RunTpaJson(DataPath("ta_exports/tab_title_lines.txt"));
  EXPECT_EQ(titled["file"]["header_line"], 7);
  EXPECT_EQ(titled["file"]["title_lines"].size(), 5u);
  EXPECT_TRUE(titled["file"]["units_line"].is_null());
  const json units = RunTpaJson(DataPath("ta_exports/tab_units_row.txt"));
  EXPECT_EQ(units["file"]["header_line"], 1);
  EXPECT_EQ(units["file"]["units_line"], 2);
  EXPECT_EQ(units["columns"]["time"], "Time (ms)");
  const json stacked = RunTpaJson(DataPath("ta_exports/multi_test_stacked.txt"), {"--test", "3"});
  EXPECT_EQ(stacked["file"]["test_name"], "Test 3: pellet C");
  const json side = RunTpaJson(DataPath("ta_exports/multi_test_side_by_side.csv"), {"--test", "1"});
  EXPECT_EQ(side["file"]["test_name"], "pellet A");
  EXPECT_EQ(side["samples"], 44) << "the shorter test stops at its blank cells";
}

TEST(TaExports, OtherTestsOfAFileAreTheirOwnCurves) {
  // Test 3 of the stacked file is the reference with 1.1 x the force: hardness scales.
  const json plain = RunTpaJson(DataPath("tpa/reference_curve_mm.csv"));
  const json third = RunTpaJson(DataPath("ta_exports/multi_test_stacked.txt"), {"--test", "3"});
  EXPECT_NEAR(third["hardness_N"].get<double>(), 1.1 * plain["hardness_N"].get<double>(), 1e-9);
}

TEST(TaExports, MultiTestFilesNeedATestNumber) {
  const std::string stacked = DataPath("ta_exports/multi_test_stacked.txt");
  ExpectOneLineError(RunPelletcal({"tpa", stacked}), "3 tests in the file (1 'Test 1: pellet A', 2 'Test 2: pellet B'");
  ExpectOneLineError(RunPelletcal({"tpa", stacked}), "choose one with --test 1..3");
  ExpectOneLineError(RunPelletcal({"tpa", stacked, "--test", "4"}), "--test 4: ");
  ExpectOneLineError(RunPelletcal({"tpa", DataPath("ta_exports/tab_units_row.txt"), "--test", "2"}), "holds 1 test");
  EXPECT_EQ(RunPelletcal({"tpa", stacked, "--test", "4"}).exit_code, 2);
}

TEST(TaExports, TriggerForceTakesUnitsAndStatesItsDefault) {
  const std::string file = DataPath("tpa/reference_curve_mm.csv");
  auto trigger = [&](const std::string& value) {
    const ProgramOutput r = RunPelletcal({"tpa", file, "--format", "json", "--trigger-force", value});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? json::parse(r.out)["analysis"]["trigger_force_N"].get<double>() : -1.0;
  };
  EXPECT_NEAR(trigger("5g"), 5 * 9.80665e-3, 1e-15);
  EXPECT_NEAR(trigger("5 gf"), 5 * 9.80665e-3, 1e-15);
  EXPECT_NEAR(trigger("49mN"), 0.049, 1e-15);
  EXPECT_NEAR(trigger("0.3 N"), 0.3, 1e-15);
  EXPECT_NEAR(trigger("0.3"), 0.3, 1e-15);
  const ProgramOutput def = RunPelletcal({"tpa", file, "--format", "json"});
  ASSERT_EQ(def.exit_code, 0) << def.err;
  EXPECT_EQ(json::parse(def.out)["analysis"]["trigger_force_N"], 0.2);
  const ProgramOutput help = RunPelletcal({"tpa", "--help"});
  EXPECT_NE(help.out.find("Default 0.2 N"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("5 g"), std::string::npos) << help.out;
  ExpectOneLineError(RunPelletcal({"tpa", file, "--trigger-force", "5 lb"}), "unknown force unit 'lb'");
  ExpectOneLineError(RunPelletcal({"tpa", file, "--trigger-force", "abc"}), "--trigger-force 'abc'");
}

TEST(TaExports, BadExportsGiveOneLineErrors) {
  TempDir dir;
  dir.Write("utf16.csv", std::string("\xFF\xFE", 2) + "T\0i\0m\0e\0");
  dir.Write("comma_in_dot_file.txt", "Time (s)\tDistance (mm)\tForce (N)\n0.0\t0.0\t0.0\n0.1\t0,5\t1.0\n");
  dir.Write("only_numbers.csv", "0,0,0\n1,1,1\n");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("utf16.csv")}), "UTF-16");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("comma_in_dot_file.txt")}),
                     "comma_in_dot_file.txt:3: column 'Distance (mm)' value '0,5'");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("only_numbers.csv")}), "numbers before any header row");
}

}  // namespace
}  // namespace pelletcal::testing
