// End-to-end checks of `pelletcal doe`, `anova` and `optimize` as a user runs them: the
// output contracts other tools rely on, and one-line errors for bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;

const std::string kTable4 = SourcePath("experiments/paper/table4_doe_10pct.csv");


TEST(DoeCommand, CsvHas23RunsForThreeFactors) {
  const ProgramOutput r = RunPelletcal({"doe", "--factors", "3", "--format", "csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(CountLines(r.out), 24);  // header + 23 runs
  EXPECT_NE(r.out.find("X1"), std::string::npos);
}

TEST(DoeCommand, JsonCarriesActualValuesAndVersion) {
  const ProgramOutput r = RunPelletcal({"doe", "--factors", "3", "--names", "k,sigma,lambda", "--units",
                                        "N/m^3,Pa,-", "--centre", "1e9,40e3,1.1", "--step", "0.4e9,10e3,0.05",
                                        "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["program_version"], "0.2.0");
  ASSERT_EQ(j["runs"].size(), 23u);
  // Every run's actual value follows x = centre + step * X.
  for (const auto& run : j["runs"]) {
    ASSERT_TRUE(run.contains("coded") && run.contains("actual")) << run.dump();
    const double coded = run["coded"]["sigma"];
    const double actual = run["actual"]["sigma"];
    EXPECT_NEAR(actual, 40e3 + 10e3 * coded, 1e-6);
  }
}

TEST(DoeCommand, ClassicRunCounts) {
  const std::pair<int, int> cases[] = {{2, 16}, {4, 36}, {5, 36}};
  for (auto [k, n] : cases) {
    const ProgramOutput r = RunPelletcal({"doe", "--factors", std::to_string(k), "--format", "csv"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(CountLines(r.out), n + 1) << "k = " << k;
  }
}

TEST(DoeCommand, RejectsNonPositiveAlphaAndUnknownOption) {
  ExpectOneLineError(RunPelletcal({"doe", "--alpha", "-1"}), "alpha");
  ExpectOneLineError(RunPelletcal({"doe", "--alpha", "0"}), "alpha");
  ExpectOneLineError(RunPelletcal({"doe", "--factors", "9"}), "9");
  ExpectOneLineError(RunPelletcal({"doe", "--colour", "red"}), "--colour");
}

TEST(DoeCommand, OutputFileIsWrittenAtomically) {
  TempDir dir;
  ProgramOutput r = RunPelletcal({"doe", "--format", "md", "-o", dir.File("design.md")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(dir.List(), std::vector<std::string>{"design.md"});
  r = RunPelletcal({"doe", "--alpha", "-2", "-o", dir.File("bad.md")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(dir.List(), std::vector<std::string>{"design.md"});
}

TEST(AnovaCommand, JsonContractOnPaperTable4) {
  const ProgramOutput r = RunPelletcal({"anova", kTable4, "--factors", "X1,X2,X3", "--response", "hardness_N",
                                        "--recode-axial", "2=1.682", "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* key : {"Intercept", "X1", "X2", "X3", "X1*X2", "X1*X3", "X2*X3", "X1^2", "X2^2", "X3^2"})
    EXPECT_TRUE(j["coefficients"].contains(key)) << key;
  // Equation (10) of the paper (docs/model.md §7.10).
  EXPECT_NEAR(j["coefficients"]["Intercept"].get<double>(), 13.697, 5e-4);
  EXPECT_NEAR(j["coefficients"]["X1"].get<double>(), 3.8344, 5e-4);
  EXPECT_NEAR(j["coefficients"]["X3^2"].get<double>(), -0.82878, 5e-4);
  std::vector<std::string> sources;
  for (const auto& row : j["anova"]) {
    sources.push_back(row["source"]);
    for (const char* key : {"source", "ss", "df", "ms", "f", "p"}) EXPECT_TRUE(row.contains(key)) << key;
  }
  const std::vector<std::string> expected{"Model", "X1",       "X2",         "X3",         "X1*X2", "X1*X3",
                                          "X2*X3", "X1^2",     "X2^2",       "X3^2",       "Residual",
                                          "Lack of Fit", "Pure Error", "Cor Total"};
  EXPECT_EQ(sources, expected);
  const json& fit = j["fit"];
  for (const char* key : {"r2", "adj_r2", "pred_r2", "press", "adeq_precision", "std_dev", "mean", "cv_percent"})
    EXPECT_TRUE(fit.contains(key)) << key;
  EXPECT_NEAR(fit["r2"].get<double>(), 0.8383, 1e-4);
  EXPECT_NEAR(fit["pred_r2"].get<double>(), -0.2327, 1e-4);
  EXPECT_NEAR(fit["adeq_precision"].get<double>(), 11.14, 5e-3);
}

TEST(AnovaCommand, HtmlReportIsSelfContainedWithPlots) {
  TempDir dir;
  const ProgramOutput r = RunPelletcal({"anova", kTable4, "--response", "hardness_N,chewiness_mJ", "--html",
                                        dir.File("report.html"), "--format", "md"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(dir.File("report.html"));
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("Lack of Fit"), std::string::npos);
  EXPECT_EQ(html.find("http://cdn"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  std::size_t plots = 0;
  for (std::size_t pos = html.find("<svg"); pos != std::string::npos; pos = html.find("<svg", pos + 1)) ++plots;
  // Per response: three factor-pair contours, the perturbation plot, the 3-D surface, four
  // residual plots, Box-Cox.
  EXPECT_EQ(plots, 20u);
}

TEST(AnovaCommand, BadInputGivesOneLineErrors) {
  TempDir dir;
  ExpectOneLineError(RunPelletcal({"anova", dir.File("missing.csv"), "--response", "y"}), "missing.csv");
  ExpectOneLineError(RunPelletcal({"anova", kTable4, "--response", "hardnes_N"}), "hardnes_N");
  ExpectOneLineError(RunPelletcal({"anova", kTable4, "--factors", "X1,X2,X4", "--response", "hardness_N"}), "X4");

  dir.Write("text.csv", "X1,X2,y\n1,1,3\n-1,1,abc\n1,-1,2\n-1,-1,1\n");
  ExpectOneLineError(RunPelletcal({"anova", dir.File("text.csv"), "--factors", "X1,X2", "--response", "y",
                                   "--model", "linear"}),
                     "abc");
  dir.Write("empty.csv", "X1,X2,y\n1,1,3\n-1,1,\n1,-1,2\n-1,-1,1\n");
  ExpectOneLineError(RunPelletcal({"anova", dir.File("empty.csv"), "--factors", "X1,X2", "--response", "y",
                                   "--model", "linear"}),
                     "empty");
  dir.Write("nan.csv", "X1,X2,y\n1,1,3\n-1,1,nan\n1,-1,2\n-1,-1,1\n");
  ExpectOneLineError(RunPelletcal({"anova", dir.File("nan.csv"), "--factors", "X1,X2", "--response", "y",
                                   "--model", "linear"}),
                     "nan");
  // Six runs cannot carry a ten-term quadratic in three factors.
  dir.Write("few.csv", "X1,X2,X3,y\n1,1,1,1\n-1,1,1,2\n1,-1,1,3\n1,1,-1,4\n0,0,0,5\n-1,-1,-1,6\n");
  ExpectOneLineError(RunPelletcal({"anova", dir.File("few.csv"), "--response", "y"}), "y");
  // X2 is constant: the model matrix is singular.
  dir.Write("singular.csv", "X1,X2,y\n1,0,3\n-1,0,1\n1,0,2.5\n-1,0,1.5\n0,0,2\n0,0,2.1\n");
  const ProgramOutput singular =
      RunPelletcal({"anova", dir.File("singular.csv"), "--factors", "X1,X2", "--response", "y", "--model", "linear"});
  ExpectOneLineError(singular, "rank");
  ExpectOneLineError(RunPelletcal({"anova", kTable4, "--response", "hardness_N", "--bogus"}), "--bogus");
}

TEST(AnovaCommand, NoOutputFileOnError) {
  TempDir dir;
  const ProgramOutput r =
      RunPelletcal({"anova", kTable4, "--response", "nope", "-o", dir.File("out.json"), "--html", dir.File("r.html")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(dir.List().empty());
}

TEST(OptimizeCommand, PaperTargetsAreMatchedWithAlternatives) {
  const ProgramOutput r = RunPelletcal({"optimize", kTable4, "--factors", "X1,X2,X3", "--target", "hardness_N=14.02",
                                        "--target", "chewiness_mJ=13.41", "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.contains("x") && j.contains("predicted") && j.contains("alternatives"));
  for (const char* f : {"X1", "X2", "X3"}) {
    const double x = j["x"][f];
    EXPECT_LE(std::abs(x), 2.0 + 1e-9);
  }
  EXPECT_NEAR(j["predicted"]["hardness_N"].get<double>(), 14.02, 0.005 * 14.02);
  EXPECT_NEAR(j["predicted"]["chewiness_mJ"].get<double>(), 13.41, 0.005 * 13.41);
  EXPECT_TRUE(j["solutions_not_unique"].get<bool>());
  EXPECT_GE(j["alternatives"].size(), 1u);
}

TEST(OptimizeCommand, UnreachableTargetIsReportedNotFaked) {
  const ProgramOutput r = RunPelletcal({"optimize", kTable4, "--target", "hardness_N=500", "--format", "json"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "unreachable");
  EXPECT_LT(j["predicted"]["hardness_N"].get<double>(), 100.0);
}

TEST(OptimizeCommand, ModelFilesOfThePaperEquationsGiveTheMinimumNormSolution) {
  // docs/model.md §8.2: on Equations (10)-(11) the exact solution nearest the centre is
  // X = (-0.350, 0.640, 0.109).
  const ProgramOutput r = RunPelletcal({"optimize", "--model-file", SourcePath("experiments/paper/eq10_hardness.json"),
                                        "--model-file", SourcePath("experiments/paper/eq11_chewiness.json"), "--alpha",
                                        "2", "--target", "hardness_N=14.02", "--target", "chewiness_mJ=13.41",
                                        "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["x"]["X1"].get<double>(), -0.350, 2e-3);
  EXPECT_NEAR(j["x"]["X2"].get<double>(), 0.640, 2e-3);
  EXPECT_NEAR(j["x"]["X3"].get<double>(), 0.109, 2e-3);
  EXPECT_NEAR(j["predicted"]["hardness_N"].get<double>(), 14.02, 1e-6);
}

TEST(OptimizeCommand, ModelFileFromAnovaRoundTrips) {
  TempDir dir;
  ProgramOutput r = RunPelletcal({"anova", kTable4, "--response", "hardness_N", "--format", "json", "-o",
                                  dir.File("h.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ProgramOutput from_file = RunPelletcal({"optimize", "--model-file", dir.File("h.json"), "--alpha", "2",
                                                "--target", "hardness_N=12", "--format", "json"});
  const ProgramOutput from_data = RunPelletcal({"optimize", kTable4, "--target", "hardness_N=12", "--format", "json"});
  ASSERT_EQ(from_file.exit_code, 0) << from_file.err;
  ASSERT_EQ(from_data.exit_code, 0) << from_data.err;
  // Same model, terms summed in another order: equal to round-off.
  const json a = json::parse(from_file.out)["x"], b = json::parse(from_data.out)["x"];
  for (const char* f : {"X1", "X2", "X3"}) EXPECT_NEAR(a[f].get<double>(), b[f].get<double>(), 1e-8) << f;
  ExpectOneLineError(RunPelletcal({"optimize", "--model-file", dir.File("nope.json"), "--alpha", "2", "--target",
                                   "hardness_N=12"}),
                     "nope.json");
}

TEST(OptimizeCommand, BadTargets) {
  ExpectOneLineError(RunPelletcal({"optimize", kTable4, "--target", "hardness_N"}), "NAME=VALUE");
  ExpectOneLineError(RunPelletcal({"optimize", kTable4, "--target", "hardness_N=abc"}), "abc");
  ExpectOneLineError(RunPelletcal({"optimize", kTable4, "--target", "hard=3"}), "hard");
  ExpectOneLineError(RunPelletcal({"optimize", kTable4, "--target", "hardness_N=14", "--alpha", "-1"}), "alpha");
}

}  // namespace
}  // namespace pelletcal::testing
