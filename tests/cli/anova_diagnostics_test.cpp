// `pelletcal anova` per-run diagnostics, Box-Cox and notes in JSON, the diagnostics CSV and
// the HTML report, against statsmodels' OLSInfluence (tests/data/fit/influence_reference.json,
// written by tests/data/fit/make_influence_reference.py) on the paper's Table 4 under both
// axial codings and on a generated four-factor design.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;

json LoadJson(const std::string& relative) {
  std::ifstream in(DataPath(relative));
  return json::parse(in);
}

const json& ReferenceCase(const std::string& file, const std::string& name) {
  static std::map<std::string, json> cache;
  if (!cache.count(file)) cache[file] = LoadJson(file);
  for (const json& c : cache[file]["cases"])
    if (c["name"] == name) return c;
  static const json empty = json::object();
  ADD_FAILURE() << "no case " << name;
  return empty;
}

void ExpectDiagnosticsMatch(const json& report, const std::string& case_name) {
  const json& want = ReferenceCase("fit/influence_reference.json", case_name);
  ASSERT_TRUE(report.contains("run_diagnostics")) << report.dump().substr(0, 300);
  const json& runs = report["run_diagnostics"];
  ASSERT_EQ(runs.size(), want["actual"].size());
  int compared = 0;
  for (const char* key : {"actual", "predicted", "residual", "leverage", "studentized_internal",
                          "studentized_external", "cooks_distance", "dffits"}) {
    double scale = 0.0;
    for (const json& v : want[key]) scale = std::max(scale, std::abs(v.get<double>()));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const double expected = want[key][i].get<double>();
      ASSERT_TRUE(runs[i][key].is_number()) << key << " run " << i + 1;
      EXPECT_NEAR(runs[i][key].get<double>(), expected, 1e-9 * std::abs(expected) + 1e-9 * scale)
          << case_name << " " << key << " run " << i + 1;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 8 * static_cast<int>(runs.size()));
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i]["run"], i + 1);
}

json RunAnovaJson(const std::vector<std::string>& args) {
  const ProgramOutput r = RunPelletcal(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? json::parse(r.out) : json::object();
}

const std::string kPaper = DataPath("fit/doe_10pct_paper_table4.csv");

TEST(AnovaDiagnostics, PaperTable4MatchesStatsmodelsInBothCodings) {
  const json printed = RunAnovaJson({"anova", kPaper, "--factors", "X1,X2,X3", "--response", "hardness_N",
                                     "--format", "json"});
  ExpectDiagnosticsMatch(printed, "paper_table4_a2_hardness_N");
  const json recoded = RunAnovaJson({"anova", kPaper, "--factors", "X1,X2,X3", "--response",
                                     "hardness_N,chewiness_mJ", "--recode-axial", "2=1.682",
                                     "--format", "json"});
  ASSERT_EQ(recoded["responses"].size(), 2u);
  ExpectDiagnosticsMatch(recoded["responses"][0], "paper_table4_a1682_hardness_N");
  ExpectDiagnosticsMatch(recoded["responses"][1], "paper_table4_a1682_chewiness_mJ");
}

TEST(AnovaDiagnostics, AnotherDesignMatchesStatsmodels) {
  // The four-factor CCD of reference_fits.json written out as a data file.
  const json& c = ReferenceCase("fit/reference_fits.json", "ccd_k4_quadratic");
  std::ostringstream csv;
  csv << "X1,X2,X3,X4,y\n";
  for (std::size_t r = 0; r < c["y"].size(); ++r) {
    for (const json& v : c["x"][r]) csv << v.dump() << ",";
    csv << c["y"][r].dump() << "\n";
  }
  TempDir dir;
  dir.Write("ccd4.csv", csv.str());
  const json report = RunAnovaJson({"anova", dir.File("ccd4.csv"), "--factors", "X1,X2,X3,X4", "--response", "y",
                                    "--format", "json"});
  ExpectDiagnosticsMatch(report, "ccd_k4_quadratic");
  const json& want = ReferenceCase("fit/influence_reference.json", "ccd_k4_quadratic")["box_cox"];
  EXPECT_NEAR(report["box_cox"]["lambda"].get<double>(), want["lambda"].get<double>(), 1e-5);
  EXPECT_NEAR(report["box_cox"]["ci_low"].get<double>(), want["ci_low"].get<double>(), 1e-9);
  EXPECT_NEAR(report["box_cox"]["ci_high"].get<double>(), want["ci_high"].get<double>(), 1e-9);
  EXPECT_EQ(report["box_cox"]["recommended_transform"], "none");
}

TEST(AnovaDiagnostics, PaperNotesAndBoxCox) {
  const json j = RunAnovaJson({"anova", kPaper, "--factors", "X1,X2,X3", "--response", "hardness_N",
                               "--format", "json"});
  ASSERT_TRUE(j["notes"].is_array());
  std::string notes;
  for (const json& n : j["notes"]) notes += n.get<std::string>() + "\n";
  EXPECT_NE(notes.find("Lack of fit is significant"), std::string::npos) << notes;
  EXPECT_NE(notes.find("Predicted R^2 is negative"), std::string::npos) << notes;
  const json& want = ReferenceCase("fit/influence_reference.json", "paper_table4_a2_hardness_N")["box_cox"];
  EXPECT_TRUE(j["box_cox"]["available"].get<bool>());
  EXPECT_NEAR(j["box_cox"]["lambda"].get<double>(), want["lambda"].get<double>(), 1e-5);
  EXPECT_NEAR(j["box_cox"]["ci_high"].get<double>(), want["ci_high"].get<double>(), 1e-9);
  EXPECT_EQ(j["box_cox"]["recommended_transform"], "none") << "the interval holds lambda = 1";
  EXPECT_EQ(j["program_version"], "0.2.0");
  const ProgramOutput table = RunPelletcal({"anova", kPaper, "--factors", "X1,X2,X3", "--response", "hardness_N"});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("Ext. Stud. Resid."), std::string::npos);
  EXPECT_NE(table.out.find("Notes:"), std::string::npos);
  EXPECT_NE(table.out.find("Box-Cox: best lambda"), std::string::npos);
}

TEST(AnovaDiagnostics, DiagnosticsCsvAndHtmlPlots) {
  // The paper's design in actual units: x = centre + step X with centre (21.5, 30, 0.5) and
  // step (2.5, 10, 0.1).
  TempDir dir;
  {
    std::istringstream in(ReadFile(kPaper));
    std::ostringstream out;
    std::string row;
    std::getline(in, row);
    out << row << "\n";
    const double centre[3] = {21.5, 30, 0.5}, step[3] = {2.5, 10, 0.1};
    while (std::getline(in, row)) {
      std::istringstream cells(row);
      std::string cell;
      for (int c = 0; std::getline(cells, cell, ','); ++c) {
        if (c > 0) out << ",";
        if (c >= 1 && c <= 3) out << centre[c - 1] + step[c - 1] * std::stod(cell);
        else out << cell;
      }
      out << "\n";
    }
    dir.Write("actual.csv", out.str());
  }
  const ProgramOutput r = RunPelletcal({"anova", dir.File("actual.csv"), "--factors", "X1,X2,X3", "--response",
                                        "hardness_N,chewiness_mJ", "--centre", "21.5,30,0.5", "--step", "2.5,10,0.1",
                                        "--diagnostics-csv", dir.File("runs.csv"), "--html", dir.File("report.html"),
                                        "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream csv(ReadFile(dir.File("runs.csv")));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line,
            "program_version,response,run,actual,predicted,residual,leverage,studentized_internal,"
            "studentized_external,cooks_distance,dffits");
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(line.rfind("0.2.0,", 0), 0u) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 46) << "23 runs x 2 responses";
  const std::string html = ReadFile(dir.File("report.html"));
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = html.find(what); at != std::string::npos; at = html.find(what, at + 1)) ++n;
    return n;
  };
  for (const char* title : {"Normal plot of residuals", "Residuals vs predicted", "Residuals vs run",
                            "Predicted vs actual", "Box-Cox"})
    EXPECT_EQ(count(std::string(">") + title + "<"), 2u) << title;
  EXPECT_EQ(count("class=\"scatter\""), 10u);
  // Three contour maps per response, 23 design points on each.
  EXPECT_EQ(count("class='design-point'"), 2u * 3u * 23u);
  EXPECT_NE(html.find("Lack of fit is significant"), std::string::npos);
  // Axes in actual units: x1 = 21.5 + 2.5 X1, so the coded -2 tick reads 16.5.
  EXPECT_NE(html.find(">16.5<"), std::string::npos);
  EXPECT_EQ(html.find("(coded)"), std::string::npos);
  EXPECT_EQ(dir.List().size(), 3u) << "no temporary files left";
}

}  // namespace
}  // namespace pelletcal::testing
