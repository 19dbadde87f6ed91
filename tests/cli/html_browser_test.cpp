// The HTML reports as a reader sees them: each is opened in headless Chromium (Debian's
// `chromium`; .ci/run installs it, and the tests skip where it is missing) at a 1 400 px wide
// window by tests/cli/support/browser_probe.py, which reports the page width, the plots and
// tables, script and resource errors, and in-page links without a target.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

constexpr int kWindowPx = 1400;

nlohmann::json Probe(const TempDir& dir, const std::string& report) {
  const std::string out = dir.File("probe.json");
  const std::string command = "/usr/bin/python3 " + SourcePath("tests/cli/support/browser_probe.py") + " '" + report +
                              "' --width " + std::to_string(kWindowPx) + " > '" + out + "' 2>&1";
  const int rc = std::system(command.c_str());
  const std::string text = ReadFile(out);
  EXPECT_EQ(rc, 0) << text;
  return nlohmann::json::parse(text, nullptr, false);
}

void ExpectFitsTheWindow(const nlohmann::json& page, int min_svgs, int min_tables) {
  ASSERT_TRUE(page.is_object()) << page.dump();
  EXPECT_LE(page["scroll_width"].get<int>(), kWindowPx) << "too wide: " << page["too_wide"].dump();
  EXPECT_TRUE(page["too_wide"].empty()) << page["too_wide"].dump();
  EXPECT_TRUE(page["errors"].empty()) << page["errors"].dump();
  EXPECT_TRUE(page["broken_links"].empty()) << page["broken_links"].dump();
  EXPECT_GE(page["svgs"].get<int>(), min_svgs);
  EXPECT_GE(page["tables"].get<int>(), min_tables);
}

class HtmlInBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists("/usr/bin/chromium")) GTEST_SKIP() << "Chromium is not installed";
  }
  TempDir dir_;
};

TEST_F(HtmlInBrowser, CalibrationReportFitsA1400PxWindowWithEveryPlot) {
  std::string config = ReadFile(DataPath("calibrate/campaign.toml"));
  config = std::regex_replace(config, std::regex("max_rounds = 3"), "max_rounds = 1");
  dir_.Write("c.toml", config);
  const ProgramOutput r =
      RunPelletcal({"calibrate", "--config", dir_.File("c.toml"), "--measurements", DataPath("calibrate/measured.csv"),
                    "--archive", dir_.File("a.h5"), "--jobs", "2", "--html", dir_.File("report.html")});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const std::string html = ReadFile(dir_.File("report.html"));
  // The contents, the compact tables and the parameter-against-moisture plots.
  for (const char* part : {"<nav>", "id='parameters'", "id='responses'", "id='trends'", "against moisture</text>"})
    EXPECT_NE(html.find(part), std::string::npos) << part;
  // Three parameter plots, a bar chart for each of the 4 responses, the curves of the one
  // moisture content, and each response's 3 contour maps, perturbation plot, 3-D surface and at
  // least 4 diagnostic plots (the fifth, Box-Cox, only for a response positive in every run).
  ExpectFitsTheWindow(Probe(dir_, dir_.File("report.html")), 3 + 4 + 1 + 4 * 9, 3);
}

TEST_F(HtmlInBrowser, AnovaReportFitsA1400PxWindowWithEveryPlot) {
  const ProgramOutput r =
      RunPelletcal({"anova", SourcePath("experiments/paper/table4_doe_10pct.csv"), "--factors", "X1,X2,X3", "--response",
                    "hardness_N", "--recode-axial", "2=1.682", "--html", dir_.File("anova.html")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Three contour maps, the perturbation plot, the 3-D surface and five diagnostic plots.
  ExpectFitsTheWindow(Probe(dir_, dir_.File("anova.html")), 10, 3);
  const std::string html = ReadFile(dir_.File("anova.html"));
  EXPECT_NE(html.find("Perturbation (reference: design centre)"), std::string::npos);
  EXPECT_NE(html.find("(3-D; colour and height:"), std::string::npos);
}

}  // namespace
}  // namespace pelletcal::testing
