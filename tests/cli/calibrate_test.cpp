// End-to-end checks of `pelletcal calibrate` on a coarse test campaign (tests/data/calibrate):
// every stage runs, a killed campaign resumes to the same table, the decisions (unreachable
// targets, refinement after a missed verification) and bad input.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <set>
#include <thread>
#include <tuple>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kCampaign = DataPath("calibrate/campaign.toml");
const std::string kMeasured = DataPath("calibrate/measured.csv");

std::vector<std::string> CalibrateArgs(const TempDir& dir, const std::string& config = kCampaign,
                                       const std::string& measured = kMeasured) {
  return {"calibrate", "--config", config, "--measurements", measured, "--jobs", "2",
          "--archive", dir.File("campaign.h5"), "--format", "json"};
}

// The campaign text with `replacements` applied (regex -> text), written into `dir`.
std::string VariantConfig(const TempDir& dir, const std::string& name,
                          const std::vector<std::pair<std::string, std::string>>& replacements) {
  std::string text = ReadFile(kCampaign);
  for (const auto& [pattern, value] : replacements) text = std::regex_replace(text, std::regex(pattern), value);
  dir.Write(name, text);
  return dir.File(name);
}

std::vector<std::string> WithArgs(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// The results without the fields that legitimately differ between two runs.
json Comparable(json j) {
  j.erase("wall_s");
  j.erase("runs_simulated");
  j.erase("runs_resumed");
  j.erase("archive");
  j["input"].erase("jobs");
  for (auto& m : j["results"]) m.erase("wall_s");
  return j;
}

int CountRunFiles(const std::string& journal) {
  int n = 0;
  if (!fs::exists(journal)) return 0;
  for (const auto& e : fs::directory_iterator(journal)) n += e.path().extension() == ".h5";
  return n;
}

// A response with its own tolerance_percent is judged against its band, the others against the
// campaign's; the JSON and the decision text say which band each had.
TEST(CalibrateCommand, AResponsesOwnToleranceIsItsBand) {
  TempDir dir;
  const std::string config = VariantConfig(
      dir, "own_band.toml",
      {{R"(elasticity_mm = \{ metric = "springiness", weight = 0\.0 \})",
        R"(elasticity_mm = { metric = "springiness", weight = 1.0, tolerance_percent = 2000 })"},
       {R"(max_rounds = 3)", "max_rounds = 1"}});
  std::vector<std::string> args = CalibrateArgs(dir, config);
  args.insert(args.end(), {"--html", dir.File("report.html")});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json m = json::parse(r.out)["results"][0];
  const json& band = m["delta_interval_percent"];
  EXPECT_EQ(band["elasticity_mm"]["tolerance_percent"].get<double>(), 2000.0);
  EXPECT_EQ(band["hardness_N"]["tolerance_percent"].get<double>(), 5.0);
  EXPECT_EQ(band["tackiness_N"]["tolerance_percent"].get<double>(), 5.0) << "reported only: the campaign's band";
  EXPECT_TRUE(band["elasticity_mm"]["matched"].get<bool>());
  // The verdict follows the 2000 % band, not the campaign's 5 %.
  const double low = band["elasticity_mm"]["low"], high = band["elasticity_mm"]["high"];
  const std::string verdict = band["elasticity_mm"]["verdict"];
  if (low >= -2000.0 && high <= 2000.0) EXPECT_EQ(verdict, "inside") << low << " .. " << high;
  else if (low > 2000.0 || high < -2000.0) EXPECT_EQ(verdict, "outside") << low << " .. " << high;
  else EXPECT_EQ(verdict, "undecided") << low << " .. " << high;
  EXPECT_NE(ReadFile(dir.File("report.html")).find("5 % (elasticity_mm 2000 %)"), std::string::npos)
      << "the report states each band";
}

TEST(CalibrateCommand, RunsEveryStageAndReportsVerifiedParameters) {
  TempDir dir;
  std::vector<std::string> args = CalibrateArgs(dir);
  args.insert(args.end(), {"--html", dir.File("report.html"), "--verbose"});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["results"].size(), 1u);
  const json& m = j["results"][0];
  // --verbose with stderr not a terminal: every finished run and each round's decision logged
  // as lines, then the moisture content's outcome.
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  EXPECT_NE(r.err.find("calibrate: runs 1/"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("calibrate: 10 % moisture, round 1: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("calibrate: 10 % moisture done (" + m["status"].get<std::string>() + "): "), std::string::npos)
      << r.err;
  EXPECT_GE(CountLines(r.err), m["runs"].get<int>());
  EXPECT_EQ(m["moisture_pct"], 10);
  for (const char* key : {"bond_stiffness_N_m3", "critical_stress_Pa", "bond_radius_scale"})
    EXPECT_GT(m["parameters"][key].get<double>(), 0.0) << key;
  for (const char* key : {"X1", "X2", "X3"}) EXPECT_LE(std::abs(m["coded"][key].get<double>()), 1.682 + 1e-9);
  for (const char* resp : {"hardness_N", "chewiness_mJ"}) {
    const double mean = m["verified"][resp]["mean"];
    const double measured = m["measured"][resp]["mean"];
    EXPECT_NEAR(m["delta_percent"][resp].get<double>(), 100.0 * std::abs(mean - measured) / measured, 1e-9);
    EXPECT_TRUE(m["predicted"].contains(resp));
    EXPECT_GE(m["verified"][resp]["sd"].get<double>(), 0.0);
  }
  // A verified status must be backed by the verification itself.
  if (m["status"] == "verified")
    for (const char* resp : {"hardness_N", "chewiness_mJ"}) EXPECT_LE(m["delta_percent"][resp].get<double>(), 5.0);
  else
    EXPECT_EQ(r.exit_code, 4);
  EXPECT_TRUE(j.contains("wall_s"));
  EXPECT_TRUE(fs::exists(dir.File("campaign.h5")));
  // Every round: 23 design runs and 3 verification pellets, plus 3 fresh confirmation pellets
  // when its verification passed; every run has its journal file.
  int runs = 0;
  for (const json& d : m["round_decisions"]) {
    EXPECT_EQ(d["design_run_count"], 23);
    EXPECT_EQ(d["verification_run_count"], 3);
    EXPECT_EQ(d["confirmation_run_count"].get<int>(), d["outcome"] == "verified" || d["decision"].get<std::string>().find("confirmation") != std::string::npos ? 3 : 0);
    runs += d["design_run_count"].get<int>() + d["verification_run_count"].get<int>() + d["confirmation_run_count"].get<int>();
  }
  EXPECT_EQ(CountRunFiles(dir.File("campaign.h5.runs")), runs);
  EXPECT_EQ(m["runs"], runs);
  // The verdict carries its interval: verified only with the whole interval inside +-5 %.
  for (const char* resp : {"hardness_N", "chewiness_mJ"}) {
    const json& ci = m["delta_interval_percent"][resp];
    EXPECT_LE(ci["low"].get<double>(), ci["signed"].get<double>());
    EXPECT_GE(ci["high"].get<double>(), ci["signed"].get<double>());
    if (m["status"] == "verified") {
      EXPECT_GE(ci["low"].get<double>(), -5.0);
      EXPECT_LE(ci["high"].get<double>(), 5.0);
      EXPECT_EQ(ci["verdict"], "inside");
    }
  }
  // The self-contained report: the parameter table as HTML, every response's signed delta, each
  // moisture content's decisions, the plots (tests/cli/html_browser_test.cpp opens it).
  const std::string html = ReadFile(dir.File("report.html"));
  EXPECT_NE(html.find("<h2 id='parameters'>Calibrated parameters</h2><table>"), std::string::npos);
  EXPECT_NE(html.find("<h2 id='responses'>Every response, matched or not</h2>"), std::string::npos);
  for (const auto& result : j["results"])
    EXPECT_NE(html.find("<h2 id='m" + std::to_string(result["moisture_pct"].get<int>()) + "'>Moisture "),
              std::string::npos);
  EXPECT_NE(html.find("--format json"), std::string::npos);  // the command line as typed
  EXPECT_EQ(html.find("| :---"), std::string::npos);         // no Markdown left in the page
  EXPECT_NE(html.find("<svg"), std::string::npos);
  // The curves at the reported point: the mean first downstroke of its pellets (verification
  // and confirmation) with the 95 % band, and the measured hardness with its SD at the end of
  // the stroke.
  EXPECT_NE(html.find("<polygon class='band'"), std::string::npos);
  EXPECT_NE(html.find("<polyline class='mean'"), std::string::npos);
  EXPECT_TRUE(std::regex_search(html, std::regex("mean first downstroke of [36] runs, 95 % band")));
  EXPECT_NE(html.find("<circle class='measured'"), std::string::npos);
  EXPECT_NE(html.find("measured hardness 14.02"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);  // self-contained: no external resources
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));
  EXPECT_GT(m["wall_s"].get<double>(), 0.0);
  EXPECT_LE(m["wall_s"].get<double>(), j["wall_s"].get<double>());
}

TEST(CalibrateCommand, KilledCampaignResumesToTheSameTable) {
  TempDir reference_dir, dir;
  const ProgramOutput reference = RunPelletcal(CalibrateArgs(reference_dir));
  ASSERT_TRUE(reference.exit_code == 0 || reference.exit_code == 4) << reference.err;

  // Start the same campaign elsewhere and kill it (SIGKILL: no clean-up) once some runs are in.
  const pid_t pid = StartPelletcal(CalibrateArgs(dir));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (CountRunFiles(dir.File("campaign.h5.runs")) < 5 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  const int finished_before_kill = CountRunFiles(dir.File("campaign.h5.runs"));
  ASSERT_GE(finished_before_kill, 5);

  const ProgramOutput resumed = RunPelletcal(CalibrateArgs(dir));
  ASSERT_EQ(resumed.exit_code, reference.exit_code) << resumed.err;
  const json a = json::parse(reference.out), b = json::parse(resumed.out);
  EXPECT_GE(b["runs_resumed"].get<int>(), finished_before_kill);
  EXPECT_EQ(Comparable(a), Comparable(b));
  // No temporary file is left behind in the journal.
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs")))
    EXPECT_EQ(e.path().extension(), ".h5") << e.path();
}

TEST(CalibrateCommand, UnreachableTargetIsReportedAsUnreachable) {
  TempDir dir;
  dir.Write("measured.csv",
            "loading,moisture_pct,hardness_N,elasticity_mm,tackiness_N,chewiness_mJ\naxial,10,500,0.11,0.26,400\n");
  const std::string config = VariantConfig(dir, "c.toml", {{"max_rounds = 3", "max_rounds = 1"}});
  const ProgramOutput r = RunPelletcal(CalibrateArgs(dir, config, dir.File("measured.csv")));
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["results"][0]["status"], "unreachable");
  EXPECT_EQ(j["results"][0]["search_status"], "unreachable");
  EXPECT_GT(j["results"][0]["delta_percent"]["hardness_N"].get<double>(), 50.0);
}

TEST(CalibrateCommand, MissedVerificationTriggersARefinementRound) {
  TempDir dir;
  // A tolerance no coarse pellet meets: every round misses, so all rounds run.
  const std::string config = VariantConfig(dir, "c.toml", {{"tolerance_percent = 5.0", "tolerance_percent = 0.001"},
                                                           {"max_rounds = 3", "max_rounds = 2"}});
  const ProgramOutput r = RunPelletcal(CalibrateArgs(dir, config));
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json j = json::parse(r.out);
  const json& m = j["results"][0];
  EXPECT_EQ(m["rounds_run"], 2);
  EXPECT_NE(m["status"], "verified");
  const std::string first = m["round_decisions"][0]["decision"];
  EXPECT_NE(first.find("next round re-centred"), std::string::npos) << first;
  EXPECT_EQ(CountRunFiles(dir.File("campaign.h5.runs")), 2 * 26);
  // Round 2 is centred on round 1's chosen point, where round 1's three verification pellets
  // sit: they (and any other round-1 run inside the new design sphere) enter round 2's fits.
  EXPECT_EQ(m["round_decisions"][0]["pooled_run_count"], 0);
  EXPECT_GE(m["round_decisions"][1]["pooled_run_count"].get<int>(), 3);
  EXPECT_EQ(m["round_decisions"][1]["design_run_count"], 23);
}

TEST(CalibrateCommand, CommonPackingsShareTheDesignPackingsAndResume) {
  TempDir dir;
  const std::string config = VariantConfig(dir, "c.toml", {{"tolerance_percent = 5.0", "tolerance_percent = 0.001"},
                                                           {"max_rounds = 3", "max_rounds = 2\ncommon_packings = 2"}});
  std::vector<std::string> args = CalibrateArgs(dir, config);
  args.insert(args.end(), {"--html", dir.File("report.html")});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_EQ(r.exit_code, 4) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["common_packings"], 2);
  const json& m = j["results"][0];
  ASSERT_EQ(m["rounds_run"], 2);
  for (const json& d : m["round_decisions"]) {
    EXPECT_EQ(d["common_packings"], 2);
    EXPECT_EQ(d["design_run_count"], 30);  // 15 distinct points x 2 packings
    EXPECT_EQ(d["pooled_run_count"], 0);   // raw earlier runs would mix packings
    const json& b = d["packing_blocks"]["hardness_N"];
    EXPECT_EQ(b["points"], 15);
    EXPECT_EQ(b["packings"], 2);
    EXPECT_GE(b["block_sd"].get<double>(), 0.0);
    EXPECT_GE(b["residual_sd"].get<double>(), 0.0);
    EXPECT_EQ(b["unit"], "N");
    EXPECT_NE(d["decision"].get<std::string>().find("common packings"), std::string::npos);
  }
  // Round 2's level rests on round 1's three pellets at its centre as well.
  EXPECT_EQ(m["round_decisions"][0]["packing_blocks"]["hardness_N"]["level_pellets"], 0);
  EXPECT_EQ(m["round_decisions"][1]["packing_blocks"]["hardness_N"]["level_pellets"], 3);
  const std::string journal = dir.File("campaign.h5.runs");
  EXPECT_EQ(CountRunFiles(journal), 2 * 33);
  int first = 0, last = 0;
  for (const auto& e : fs::directory_iterator(journal)) {
    first += e.path().filename().string().rfind("m10-r1-design-01-p1-", 0) == 0;
    last += e.path().filename().string().rfind("m10-r2-design-15-p2-", 0) == 0;
  }
  EXPECT_EQ(first, 1);
  EXPECT_EQ(last, 1);
  EXPECT_NE(ReadFile(dir.File("report.html")).find("2 common packings"), std::string::npos);

  // The same command again reads every run back (keys are unique and stable).
  const ProgramOutput again = RunPelletcal(args);
  ASSERT_EQ(again.exit_code, 4) << again.err;
  const json b = json::parse(again.out);
  EXPECT_EQ(b["runs_simulated"], 0);
  EXPECT_EQ(b["runs_resumed"], 2 * 33);
  EXPECT_EQ(Comparable(j), Comparable(b));
  std::vector<std::string> table = CalibrateArgs(dir, config);
  table.back() = "table";
  const ProgramOutput text = RunPelletcal(table);
  EXPECT_NE(text.out.find("moisture 10 %, round 2: design points on 2 common packings;"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(" hardness_N between-packing SD "), std::string::npos) << text.out;
}

TEST(CalibrateCommand, LevelPelletsSetRoundOnesLevelAndResume) {
  TempDir dir;
  const std::string config =
      VariantConfig(dir, "c.toml", {{"max_rounds = 3", "max_rounds = 1\ncommon_packings = 2\nlevel_pellets = 4"}});
  const std::vector<std::string> args = CalibrateArgs(dir, config);
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json j = json::parse(r.out);
  const json& d = j["results"][0]["round_decisions"][0];
  EXPECT_EQ(d["level_run_count"], 4);
  EXPECT_EQ(d["design_run_count"], 30);
  EXPECT_EQ(d["packing_blocks"]["hardness_N"]["level_pellets"], 4);
  EXPECT_NE(d["decision"].get<std::string>().find("from 4 pellets at the centre"), std::string::npos) << d["decision"];
  const std::string journal = dir.File("campaign.h5.runs");
  int level = 0;
  for (const auto& e : fs::directory_iterator(journal)) level += e.path().filename().string().rfind("m10-r1-level-", 0) == 0;
  EXPECT_EQ(level, 4);
  const ProgramOutput again = RunPelletcal(args);
  ASSERT_EQ(again.exit_code, r.exit_code) << again.err;
  const json b = json::parse(again.out);
  EXPECT_EQ(b["runs_simulated"], 0);
  EXPECT_EQ(Comparable(j), Comparable(b));

  // Without common packings the design's own centre runs set the level: refused, one line.
  const std::string bad = VariantConfig(dir, "bad.toml", {{"max_rounds = 3", "max_rounds = 1\nlevel_pellets = 4"}});
  const ProgramOutput refused = RunPelletcal(CalibrateArgs(dir, bad));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("level_pellets = 4 needs common_packings >= 1"), std::string::npos) << refused.err;
}

// The value of one resolved setting ("particle.youngs_modulus_pa") recorded in a run file.
double RunFileSetting(const std::string& path, const std::string& key) {
  double v = std::nan("");
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return v;
  const hid_t a = H5Aopen_by_name(file, "/", key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
  }
  H5Fclose(file);
  return v;
}

TEST(CalibrateCommand, ResolutionCheckRunsTheAskedPelletsPerRadius) {
  TempDir dir;
  const std::string config = VariantConfig(dir, "c.toml", {{"max_rounds = 3", "max_rounds = 1"}});
  std::vector<std::string> args = CalibrateArgs(dir, config);
  args.insert(args.end(), {"--resolution-check", "0.6,0.5", "--resolution-pellets", "2"});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["resolution_check"].size(), 1u);
  const json& check = j["resolution_check"][0];
  EXPECT_EQ(check["base_particle_radius_m"], 0.7e-3);
  EXPECT_EQ(check["stiffness_transfer"], "fixed");
  // The check's own wall time, and the command's includes it.
  EXPECT_GT(check["wall_s"].get<double>(), 0.0);
  EXPECT_GE(j["wall_s"].get<double>(), check["wall_s"].get<double>());
  ASSERT_EQ(check["levels"].size(), 2u);
  EXPECT_EQ(check["levels"][1]["bond_stiffness_scale"], 1.0);
  EXPECT_NEAR(check["levels"][0]["particle_radius_m"].get<double>(), 0.6e-3, 1e-15);
  EXPECT_NEAR(check["levels"][1]["particle_radius_m"].get<double>(), 0.5e-3, 1e-15);
  for (const json& level : check["levels"]) {
    EXPECT_EQ(level["pellets"], 2);
    EXPECT_TRUE(level["responses"]["hardness_N"]["mean"].is_number());
    const std::string verdict = level["responses"]["hardness_N"]["shift_verdict"].get<std::string>();
    EXPECT_TRUE(verdict == "inside" || verdict == "outside" || verdict == "undecided") << verdict;
    EXPECT_EQ(level["responses"]["hardness_N"]["shift_tolerance_percent"], 5.0);
  }
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs")))
    files += e.path().filename().string().find("-resolution-") != std::string::npos;
  EXPECT_EQ(files, 4);  // 2 per radius (the test campaign repeats no run more slowly)

  // The same check with the bond modulus held: new runs (not the fixed rule's, resumed), each
  // stored with the stiffness it simulated, k_n x R0/R.
  args.insert(args.end(), {"--resolution-transfer", "modulus"});
  const ProgramOutput m = RunPelletcal(args);
  ASSERT_TRUE(m.exit_code == 0 || m.exit_code == 4) << m.err;
  const json moved = json::parse(m.out);
  const json& modulus = moved["resolution_check"][0];
  EXPECT_EQ(modulus["stiffness_transfer"], "modulus");
  EXPECT_NEAR(modulus["levels"][0]["bond_stiffness_scale"].get<double>(), 0.7 / 0.6, 1e-12);
  EXPECT_NEAR(modulus["levels"][1]["bond_stiffness_scale"].get<double>(), 0.7 / 0.5, 1e-12);
  const double calibrated = moved["results"][0]["parameters"]["bond_stiffness_N_m3"].get<double>();
  std::multiset<long long> stored;  // the stiffness of every resolution run file, in units of calibrated / 1e6
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs")))
    if (e.path().filename().string().find("-resolution-") != std::string::npos)
      stored.insert(std::llround(1e6 * RunFileSetting(e.path().string(), "calibration.bond_stiffness_n_m3") / calibrated));
  EXPECT_EQ(stored.size(), 8u) << "the fixed rule's runs are not resumed for the modulus rule";
  EXPECT_EQ(stored.count(1000000), 4u);
  EXPECT_EQ(stored.count(std::llround(1e6 * 0.7 / 0.6)), 2u);
  EXPECT_EQ(stored.count(std::llround(1e6 * 0.7 / 0.5)), 2u);

  // A softening exponent is recorded with its scale per radius; this campaign's bonds neither
  // harden nor soften (h = 0), so the runs are the modulus rule's, resumed.
  args.insert(args.end(), {"--resolution-softening-exponent", "0.5"});
  const ProgramOutput g = RunPelletcal(args);
  ASSERT_TRUE(g.exit_code == 0 || g.exit_code == 4) << g.err;
  const json softened_out = json::parse(g.out);
  const json& softened = softened_out["resolution_check"][0];
  EXPECT_EQ(softened["softening_exponent"], 0.5);
  EXPECT_NEAR(softened["levels"][0]["softening_ratio_scale"].get<double>(), std::sqrt(0.6 / 0.7), 1e-12);
  int after = 0;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs")))
    after += e.path().filename().string().find("-resolution-") != std::string::npos;
  EXPECT_EQ(after, 8);
}

TEST(CalibrateCommand, SecantRoundsStepWithoutDesignsAndResume) {
  TempDir dir;
  const std::string config = VariantConfig(dir, "c.toml", {{"tolerance_percent = 5.0", "tolerance_percent = 0.001"},
                                                           {"max_rounds = 3", "max_rounds = 2\nrefine = \"secant\""}});
  std::vector<std::string> args = CalibrateArgs(dir, config);
  args.insert(args.end(), {"--html", dir.File("report.html")});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_EQ(r.exit_code, 4) << r.err;
  const json j = json::parse(r.out);
  const json& m = j["results"][0];
  ASSERT_EQ(m["rounds_run"], 2);
  EXPECT_EQ(m["round_decisions"][0]["secant"], false);
  EXPECT_EQ(m["round_decisions"][0]["design_run_count"], 23);
  EXPECT_EQ(m["round_decisions"][1]["secant"], true);
  EXPECT_EQ(m["round_decisions"][1]["design_run_count"], 0);
  EXPECT_EQ(m["round_decisions"][1]["verification_run_count"], 3);
  EXPECT_NE(m["round_decisions"][0]["decision"].get<std::string>().find("secant step"), std::string::npos);
  EXPECT_EQ(CountRunFiles(dir.File("campaign.h5.runs")), 23 + 3 + 3);
  EXPECT_NE(ReadFile(dir.File("report.html")).find("secant step (no design runs)"), std::string::npos);
  const ProgramOutput again = RunPelletcal(args);
  ASSERT_EQ(again.exit_code, 4) << again.err;
  const json b = json::parse(again.out);
  EXPECT_EQ(b["runs_simulated"], 0);
  EXPECT_EQ(Comparable(j), Comparable(b));
}

TEST(CalibrateCommand, PoolingCanBeSwitchedOff) {
  TempDir dir;
  const std::string config = VariantConfig(dir, "c.toml", {{"tolerance_percent = 5.0", "tolerance_percent = 0.001"},
                                                           {"max_rounds = 3", "max_rounds = 2\npool_earlier_runs = false"}});
  const ProgramOutput r = RunPelletcal(CalibrateArgs(dir, config));
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json m = json::parse(r.out)["results"][0];
  ASSERT_EQ(m["rounds_run"], 2);
  EXPECT_EQ(m["round_decisions"][1]["pooled_run_count"], 0);
}

TEST(CalibrateCommand, MpiRanksGiveTheSameTableAsThreads) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  TempDir threads_dir, mpi_dir;
  const std::string config = VariantConfig(threads_dir, "c.toml", {{"max_rounds = 3", "max_rounds = 1"}});
  const ProgramOutput threaded = RunPelletcal(CalibrateArgs(threads_dir, config));
  ASSERT_TRUE(threaded.exit_code == 0 || threaded.exit_code == 4) << threaded.err;
  // Rank 0 coordinates and writes; ranks 1 and 2 simulate.
  const std::string command = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "
                              "mpirun -np 3 " + std::string(PELLETCAL_BINARY) + " calibrate --config " + config +
                              " --measurements " + kMeasured + " --archive " + mpi_dir.File("campaign.h5") +
                              " --format json > " + mpi_dir.File("out.json") + " 2> " + mpi_dir.File("err.txt");
  std::system(command.c_str());
  const std::string out = ReadFile(mpi_dir.File("out.json"));
  ASSERT_FALSE(out.empty()) << ReadFile(mpi_dir.File("err.txt"));
  const json a = json::parse(threaded.out), b = json::parse(out);
  EXPECT_EQ(b["runs_simulated"], 26);
  EXPECT_EQ(Comparable(a), Comparable(b));
  EXPECT_EQ(CountRunFiles(mpi_dir.File("campaign.h5.runs")), 26);
}

void ExpectCleanFailure(const ProgramOutput& r, const TempDir& dir, const std::string& must_contain) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(must_contain), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.File("campaign.h5")));
  EXPECT_EQ(CountRunFiles(dir.File("campaign.h5.runs")), 0);
  EXPECT_FALSE(fs::exists(dir.File("campaign.h5.runs"))) << "a refused campaign leaves no empty run journal";
}

// A text setting ("pellet.loading") recorded in a run file; "" when there is none.
std::string RunFileText(const std::string& path, const std::string& key) {
  std::string text;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return text;
  const hid_t a = H5Aopen_by_name(file, "/", key.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    char* value = nullptr;
    if (H5Aread(a, type, &value) >= 0 && value != nullptr) text = value;
    if (value != nullptr) H5free_memory(value);
    H5Tclose(type);
    H5Aclose(a);
  }
  H5Fclose(file);
  return text;
}


// [moisture.N.simulation] replaces [simulation]'s keys for that moisture content only: its
// runs are simulated (and recorded) with the moisture content's own material, the others with
// the shared one, and both keep every key the override does not name.
TEST(CalibrateCommand, AMoistureContentsOwnMaterialIsUsedForItsRunsOnly) {
  TempDir dir;
  std::string text = ReadFile(kCampaign);
  text = std::regex_replace(text, std::regex("max_rounds = 3"), "max_rounds = 1");
  text += "\n[moisture.12.simulation.particle]\nyoungs_modulus_pa = 1.5e9   # [simulation] gives it in GPa\n";
  dir.Write("two.toml", text);
  dir.Write("two.csv", ReadFile(kMeasured) + "axial,12,7.16,0.21,0.18,0.01,0.22,0.02,8.74,0.37\n");
  const ProgramOutput r = RunPelletcal(CalibrateArgs(dir, dir.File("two.toml"), dir.File("two.csv")));
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  ASSERT_EQ(json::parse(r.out)["results"].size(), 2u);
  int m10 = 0, m12 = 0;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs"))) {
    const std::string name = e.path().filename().string(), path = e.path().string();
    const double modulus = RunFileSetting(path, "particle.youngs_modulus_pa");
    EXPECT_EQ(RunFileSetting(path, "particle.friction_sliding"), 0.5) << name;
    EXPECT_EQ(RunFileSetting(path, "particle.density_kg_m3"), 860.0) << name;
    if (name.rfind("m12-", 0) == 0) {
      ++m12;
      EXPECT_EQ(modulus, 1.5e9) << name;
    } else if (name.rfind("m10-", 0) == 0) {
      ++m10;
      EXPECT_EQ(modulus, 3.0e9) << name;
    }
  }
  EXPECT_GT(m10, 20);
  EXPECT_EQ(m12, m10);

  // Mistakes in the override are the file's, named with the moisture content.
  const auto bad = [&](const std::string& name, const std::string& extra, const std::string& needle) {
    TempDir clean;
    clean.Write(name, ReadFile(kCampaign) + extra);
    ExpectCleanFailure(RunPelletcal(CalibrateArgs(clean, clean.File(name), dir.File("two.csv"))), clean, needle);
  };
  bad("negative.toml", "\n[moisture.12.simulation.particle]\nyoungs_modulus_gpa = -1.0\n",
      "[moisture.12.simulation]: invalid configuration: particle.youngs_modulus_pa");
  bad("twice.toml", "\n[moisture.12.simulation.particle]\nyoungs_modulus_gpa = 1.0\nyoungs_modulus_pa = 1e9\n",
      "set the same quantity");
  bad("factor.toml", "\n[moisture.12.simulation.bond]\nnormal_stiffness_n_m3 = 1e9\n",
      "moisture.12.simulation.bond.normal_stiffness_n_m3 is set by the design's factors");
  bad("typo.toml", "\n[moisture.12.simulation.particle]\nyoungs_modulus_gp = 1.0\n", "youngs_modulus_gp");
  bad("preset.toml", "\n[moisture.12.simulation.pellet]\npreset = \"paper\"\n", "moisture.12.simulation");
  // The same holds for the shared [simulation]: the design would replace them without a word.
  bad("base_bond.toml", "\n[simulation.bond]\ndisc_scale = 1.2\n",
      "simulation.bond.disc_scale is set by the design's factors; use [factors.*] instead");
  bad("base_calibration.toml", "\n[simulation.calibration]\nbond_stiffness_n_m3 = 1e9\n",
      "simulation may not have a [calibration] table");
  bad("section.toml", "\n[moisture.12.simulations.particle]\nyoungs_modulus_gpa = 1.0\n", "moisture.12.simulations");
}

// A fourth factor on a sub-model key ([factors.grain_friction]): the k = 4 design varies the
// grains' friction in every run file, and the reports name it; its `simulate` key may then not
// be given a value anywhere in the campaign.
TEST(CalibrateCommand, ASubModelFactorReachesEveryRunAndEveryReport) {
  TempDir dir;
  const std::string four = VariantConfig(
      dir, "four.toml",
      {{"max_rounds = 3", "max_rounds = 1"},
       {"friction_sliding = 0.5\n", "\n"},
       {"\\[responses\\]", "[factors.grain_friction]\ncentre = 0.4\nstep = 0.1\n\n[responses]"}});
  std::vector<std::string> args = CalibrateArgs(dir, four);
  args.insert(args.end(), {"--html", dir.File("report.html")});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json m = json::parse(r.out)["results"][0];
  const double mu = m["parameters"]["grain_friction"].get<double>();
  EXPECT_GE(mu, 0.4 - 2.0 * 0.1 - 1e-12);
  EXPECT_LE(mu, 0.4 + 2.0 * 0.1 + 1e-12);
  EXPECT_LE(std::abs(m["coded"]["X4"].get<double>()), 2.0 + 1e-9);
  std::set<double> frictions;
  int design = 0;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs"))) {
    const std::string name = e.path().filename().string();
    const double f = RunFileSetting(e.path().string(), "particle.friction_sliding");
    if (name.find("-design-") != std::string::npos) {
      ++design;
      frictions.insert(f);
    } else {
      EXPECT_DOUBLE_EQ(f, mu) << name;  // verification pellets at the chosen friction
    }
  }
  EXPECT_EQ(design, 36);  // the orthogonal rotatable CCD for 4 factors
  EXPECT_EQ(frictions.size(), 5u) << "-alpha, -1, 0, +1, +alpha";
  EXPECT_NE(ReadFile(dir.File("report.html")).find("grain_friction"), std::string::npos);

  // Every further factor of the catalogue lands in the run file's own key for it, as
  // `simulate` records it (written out here, not taken from the catalogue): two k = 6 designs.
  const std::vector<std::vector<std::tuple<std::string, std::string, double, double>>> sets = {
      {{"grain_friction", "particle.friction_sliding", 0.4, 0.05},
       {"grain_rolling_friction", "particle.friction_rolling", 0.1, 0.02},
       {"grain_youngs_modulus", "particle.youngs_modulus_pa", 3e9, 0.3e9}},
      {{"bond_yield_ratio", "bond.yield_ratio", 0.5, 0.05},
       {"bond_hardening_ratio", "bond.hardening_ratio", 0.3, 0.05},
       {"plate_liquid_bridge_tension", "plate.liquid_bridge_tension_n_m", 0.02, 0.004}}};
  for (const auto& set : sets) {
    TempDir six;
    const auto text = [](double v) {
      std::ostringstream out;
      out.precision(17);
      out << v;
      return out.str();
    };
    std::string tables;
    for (const auto& [factor, key, centre, step] : set)
      tables += "[factors." + factor + "]\ncentre" + (factor == "grain_youngs_modulus" ? "_pa" : factor == "plate_liquid_bridge_tension" ? "_n_m" : "") +
                " = " + text(centre) + "\nstep" + (factor == "grain_youngs_modulus" ? "_pa" : factor == "plate_liquid_bridge_tension" ? "_n_m" : "") +
                " = " + text(step) + "\n";
    const std::string config = VariantConfig(six, "six.toml",
                                             {{"max_rounds = 3", "max_rounds = 1"},
                                              {"friction_sliding = 0.5\n", "\n"},
                                              {"youngs_modulus_gpa = 3.0\n", "\n"},
                                              {"\\[responses\\]", tables + "\n[responses]"}});
    const ProgramOutput run = RunPelletcal(CalibrateArgs(six, config));
    ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 4) << run.err;
    const json parameters = json::parse(run.out)["results"][0]["parameters"];
    int pellets = 0;
    for (const auto& e : fs::directory_iterator(six.File("campaign.h5.runs"))) {
      if (e.path().filename().string().find("-verify-") == std::string::npos) continue;
      ++pellets;
      for (const auto& [factor, key, centre, step] : set) {
        const std::string report = factor == "grain_youngs_modulus" ? "grain_youngs_modulus_Pa"
                                   : factor == "plate_liquid_bridge_tension" ? "plate_liquid_bridge_tension_N_m"
                                                                             : factor;
        EXPECT_DOUBLE_EQ(RunFileSetting(e.path().string(), key), parameters[report].get<double>()) << factor;
      }
    }
    EXPECT_GT(pellets, 0);
  }

  const auto bad = [&](const std::string& name, const std::vector<std::pair<std::string, std::string>>& edits,
                       const std::string& needle) {
    TempDir clean;
    ExpectCleanFailure(RunPelletcal(CalibrateArgs(clean, VariantConfig(clean, name, edits))), clean, needle);
  };
  // The factor's key given a value as well: the design would silently replace it.
  bad("both.toml", {{"\\[responses\\]", "[factors.grain_friction]\ncentre = 0.4\nstep = 0.1\n\n[responses]"}},
      "simulation.particle.friction_sliding is the design factor grain_friction");
  bad("over.toml",
      {{"friction_sliding = 0.5\n", "\n"},
       {"\\[responses\\]", "[factors.grain_friction]\ncentre = 0.4\nstep = 0.1\n\n[responses]"},
       {"$", "\n[moisture.10.simulation.particle]\nfriction_sliding = 0.3\n"}},
      "moisture.10.simulation.particle.friction_sliding is the design factor grain_friction");
  // A moisture content may re-level the campaign's factors, not add one of its own.
  bad("extra.toml", {{"$", "\n[moisture.10.factors.grain_rolling_friction]\ncentre = 0.1\nstep = 0.02\n"}},
      "'moisture.10.factors.grain_rolling_friction' is not a factor of this campaign");
  bad("unknown.toml", {{"\\[responses\\]", "[factors.grain_frction]\ncentre = 0.4\nstep = 0.1\n\n[responses]"}},
      "unknown factor 'factors.grain_frction'");
  // Friction 0.1 - 2 x 0.1 < 0 at an axial point (alpha = 2 for k = 4).
  bad("negative.toml",
      {{"friction_sliding = 0.5\n", "\n"},
       {"\\[responses\\]", "[factors.grain_friction]\ncentre = 0.1\nstep = 0.1\n\n[responses]"}},
      "factor grain_friction = -0.1 at design point");
}

// A moisture content's fixed residual strength beside a softening ratio the design varies: the
// [moisture.N.simulation] table is complete only with the factor applied, so it is checked at
// the design centre (and every design point before any run), not on its own.
TEST(CalibrateCommand, AFixedResidualBesideASofteningFactorIsCheckedAtTheDesignCentre) {
  const std::string softening =
      "[factors.bond_hardening_ratio]\ncentre = -0.25\nstep = 0.03\n\n[responses]";
  const std::string yielding = "\n[simulation.bond]\nyield_ratio = 0.3\n";
  TempDir dir;
  const std::string good = VariantConfig(dir, "good.toml",
                                         {{"max_rounds = 3", "max_rounds = 1"},
                                          {"\\[responses\\]", softening},
                                          {"$", yielding + "\n[moisture.10.simulation.bond]\nresidual_ratio = 0.07\n"}});
  const ProgramOutput run = RunPelletcal(CalibrateArgs(dir, good));
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 4) << run.err;
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs"))) {
    if (e.path().filename().string().find("-verify-") == std::string::npos) continue;
    ++files;
    EXPECT_DOUBLE_EQ(RunFileSetting(e.path().string(), "bond.residual_ratio"), 0.07);
    EXPECT_LT(RunFileSetting(e.path().string(), "bond.hardening_ratio"), 0.0);
  }
  EXPECT_GT(files, 0);
  // A hardening centre cannot carry a residual strength: refused with the rule, before any run.
  TempDir clean;
  ExpectCleanFailure(
      RunPelletcal(CalibrateArgs(
          clean, VariantConfig(clean, "bad.toml",
                               {{"\\[responses\\]", "[factors.bond_hardening_ratio]\ncentre = 0.2\nstep = 0.03\n\n[responses]"},
                                {"$", yielding + "\n[moisture.10.simulation.bond]\nresidual_ratio = 0.07\n"}}))),
      clean, "[moisture.10.simulation]: invalid configuration at the design centre: bond.residual_ratio = 0.07 needs bond.hardening_ratio < 0");
}

// --measured-curve M=FILE: the reference curve (tests/data/tpa, piecewise linear, its first
// downstroke from the 0.2 N trigger at 0 mm to 15 N at 2 mm) against the reported point's
// pellets: in every report, the same on a resumed run, and refused when it cannot be used.
TEST(CalibrateCommand, AMeasuredCurveIsComparedWithTheReportedPellets) {
  TempDir dir;
  const std::string curve = DataPath("tpa/reference_curve_mm.csv");
  const std::string one_round = VariantConfig(dir, "one.toml", {{"max_rounds = 3", "max_rounds = 1"}});
  std::vector<std::string> args = CalibrateArgs(dir, one_round);
  args.insert(args.end(), {"--measured-curve", "10=" + curve, "--html", dir.File("report.html")});
  const ProgramOutput r = RunPelletcal(args);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json m = json::parse(r.out)["results"][0];
  ASSERT_TRUE(m.contains("measured_curve")) << m.dump();
  const json& c = m["measured_curve"];
  EXPECT_EQ(c["file"], curve);
  EXPECT_DOUBLE_EQ(c["measured_peak_N"].get<double>(), 15.0);
  int pellets = 0;
  for (const json& d : m["round_decisions"])
    if (d["round"] == m["round"])
      pellets = d["verification_run_count"].get<int>() + d["confirmation_run_count"].get<int>();
  EXPECT_GT(pellets, 0);
  EXPECT_EQ(c["pellets"].get<int>(), pellets);
  const double d = c["rms_distance_percent_of_peak"].get<double>();
  EXPECT_GT(d, 0.0);
  EXPECT_LE(c["interval_percent"][0].get<double>(), d);
  EXPECT_GE(c["interval_percent"][1].get<double>(), d);
  EXPECT_EQ(c["matched"], false);
  const std::string html = ReadFile(dir.File("report.html"));
  EXPECT_NE(html.find("class='measured-curve'"), std::string::npos);
  EXPECT_NE(html.find("RMS distance of the mean"), std::string::npos);
  // Resumed from the journal: the same pellets, the same seeded bootstrap.
  const ProgramOutput again = RunPelletcal(args);
  EXPECT_EQ(json::parse(again.out)["results"][0]["measured_curve"], c);
  // The terminal table says it too.
  std::vector<std::string> table = args;
  *std::find(table.begin(), table.end(), "json") = "table";
  const ProgramOutput text = RunPelletcal(table);
  EXPECT_NE(text.out.find("measured curve " + curve), std::string::npos) << text.out;

  TempDir clean;  // nothing may be written by a refused command
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", curve})), clean,
                     "must be MOISTURE=FILE");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "12=" + curve})), clean,
                     "moisture 12 % is not calibrated");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "10=,test=2"})), clean,
                     "'10=,test=2' names no file");
  ExpectCleanFailure(
      RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "10=" + clean.File("none.csv")})), clean,
      "none.csv");
  clean.Write("flat.csv", "time [s],displacement [mm],force [N]\n0,0,0\n1,1,0.1\n2,2,0.1\n");
  ExpectCleanFailure(
      RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "10=" + clean.File("flat.csv")})), clean,
      "no force at or above the trigger 0.2 N");
  // A file of several tests needs the choice after its name; then it is read like `tpa --test`.
  const std::string stacked = DataPath("ta_exports/multi_test_stacked.txt");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "10=" + stacked})), clean,
                     "--measured-curve 10=" + stacked + ",test=N, N in 1..");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--measured-curve", "10=" + stacked + ",test=0"})),
                     clean, "test=0 must be test=N with N >= 1");
  {
    TempDir two;
    const ProgramOutput chosen =
        RunPelletcal(WithArgs(CalibrateArgs(two, one_round), {"--measured-curve", "10=" + stacked + ",test=2"}));
    ASSERT_TRUE(chosen.exit_code == 0 || chosen.exit_code == 4) << chosen.err;
    EXPECT_EQ(json::parse(chosen.out)["results"][0]["measured_curve"]["file"], stacked);
  }
  // An output may not replace the curve it reads.
  clean.Write("mine.csv", ReadFile(curve));
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round),
                                           {"--measured-curve", "10=" + clean.File("mine.csv"), "-o", clean.File("mine.csv")})),
                     clean, "mine.csv");
  EXPECT_EQ(ReadFile(clean.File("mine.csv")), ReadFile(curve));
}

// --loading axial,radial: one parameter set against both rows of the measurements; every run
// file comes in an axial and a radial copy of the same packing, and every response is reported
// per direction.
TEST(CalibrateCommand, BothLoadingDirectionsAreCalibratedTogether) {
  TempDir dir;
  const std::string one_round = VariantConfig(dir, "one.toml", {{"max_rounds = 3", "max_rounds = 1"}});
  const ProgramOutput r =
      RunPelletcal(WithArgs(CalibrateArgs(dir, one_round), {"--loading", "axial,radial", "--html", dir.File("report.html")}));
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json m = json::parse(r.out)["results"][0];
  // The report plots each direction's pellets.
  const std::string html = ReadFile(dir.File("report.html"));
  EXPECT_NE(html.find("moisture 10 %, axial: "), std::string::npos);
  EXPECT_NE(html.find("moisture 10 %, radial: "), std::string::npos);
  for (const char* column : {"axial_hardness_N", "radial_hardness_N", "axial_chewiness_mJ", "radial_chewiness_mJ",
                             "radial_elasticity_mm", "radial_tackiness_N"})
    EXPECT_TRUE(m["delta_interval_percent"].contains(column)) << column << " in " << m["delta_interval_percent"].dump();
  EXPECT_DOUBLE_EQ(m["measured"]["radial_hardness_N"]["mean"].get<double>(), 25.57);
  EXPECT_DOUBLE_EQ(m["measured"]["axial_hardness_N"]["mean"].get<double>(), 14.02);
  int axial = 0, radial = 0;
  std::map<std::string, std::map<std::string, double>> seeds;  // run key -> direction -> packing seed
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs"))) {
    const std::string name = e.path().filename().string();
    std::smatch parts;
    if (!std::regex_match(name, parts, std::regex("(.*)-(axial|radial)-[0-9a-f]+\\.h5"))) continue;
    seeds[parts[1]][parts[2]] = RunFileSetting(e.path().string(), "pellet.seed");
    EXPECT_EQ(RunFileText(e.path().string(), "pellet.loading"), parts[2].str()) << name;
    (parts[2] == "axial" ? axial : radial) += 1;
  }
  for (const auto& [key, by_direction] : seeds) {
    ASSERT_EQ(by_direction.size(), 2u) << key;
    EXPECT_EQ(by_direction.at("axial"), by_direction.at("radial")) << key << ": one packing in both directions";
  }
  EXPECT_GT(axial, 20);
  EXPECT_EQ(axial, radial);
  EXPECT_EQ(m["runs"].get<int>() * 2, axial + radial);
  // The file's own `loading = ["axial", "radial"]` does the same; a file without both rows cannot.
  const std::string both = VariantConfig(dir, "both.toml", {{"max_rounds = 3", "max_rounds = 1"},
                                                            {"loading = \"axial\"", "loading = [\"axial\", \"radial\"]"}});
  const ProgramOutput r2 = RunPelletcal(CalibrateArgs(dir, both));
  ASSERT_TRUE(r2.exit_code == 0 || r2.exit_code == 4) << r2.err;
  EXPECT_EQ(json::parse(r2.out)["results"][0]["measured"], m["measured"]);
  EXPECT_EQ(json::parse(r2.out)["runs_simulated"], 0) << "the same runs, read back from the journal";
  // A moisture content measured in one direction only is not calibrated jointly, and is named.
  TempDir partial;
  partial.Write("partial.csv", ReadFile(kMeasured) + "axial,12,7.16,0.21,0.18,0.01,0.22,0.02,8.74,0.37\n");
  const ProgramOutput skip =
      RunPelletcal(WithArgs(CalibrateArgs(partial, one_round, partial.File("partial.csv")), {"--loading", "axial,radial"}));
  ASSERT_TRUE(skip.exit_code == 0 || skip.exit_code == 4) << skip.err;
  EXPECT_EQ(json::parse(skip.out)["results"].size(), 1u);
  EXPECT_NE(skip.err.find("warning: " + partial.File("partial.csv") + ": moisture 12 % has no radial row"), std::string::npos)
      << skip.err;
  TempDir clean;
  clean.Write("axial_only.csv", "loading,moisture_pct,hardness_N,elasticity_mm,tackiness_N,chewiness_mJ\naxial,10,14,0.1,0.2,13\n");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round, clean.File("axial_only.csv")), {"--loading", "axial,radial"})),
                     clean, "no rows for axial and radial loading");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--loading", "axial,axial"})), clean,
                     "names axial twice");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--loading", "diagonal"})), clean,
                     "--loading = 'diagonal' must be axial, radial or axial,radial");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round), {"--loading", "axial,"})), clean,
                     "--loading = 'axial,' must be axial, radial or axial,radial");
  clean.Write("partial.csv", ReadFile(kMeasured) + "axial,12,7.16,0.21,0.18,0.01,0.22,0.02,8.74,0.37\n");
  ExpectCleanFailure(RunPelletcal(WithArgs(CalibrateArgs(clean, one_round, clean.File("partial.csv")),
                                           {"--loading", "axial, radial", "--moisture", "12"})),
                     clean, "moisture 12 % has no radial row");
}

TEST(CalibrateCommand, BadInputStopsBeforeAnySimulation) {
  TempDir dir;
  std::vector<std::string> args = CalibrateArgs(dir);
  args.push_back("--moisture");
  args.push_back("11");
  ExpectCleanFailure(RunPelletcal(args), dir, "11");

  dir.Write("no_chew.csv", "loading,moisture_pct,hardness_N,elasticity_mm,tackiness_N\naxial,10,14,0.1,0.2\n");
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, kCampaign, dir.File("no_chew.csv"))), dir, "chewiness_mJ");

  dir.Write("negative_sd.csv",
            "loading,moisture_pct,hardness_N,hardness_sd,elasticity_mm,tackiness_N,chewiness_mJ\naxial,10,14,-0.3,0.1,0.2,13\n");
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, kCampaign, dir.File("negative_sd.csv"))), dir, "hardness_sd");

  // A mistake inside [simulation] is reported at its line in the campaign file itself.
  const std::string bad_sim = VariantConfig(dir, "bad_sim.toml", {{"friction_sliding = 0.5", "friction_slidin = 0.5"}});
  const ProgramOutput sim = RunPelletcal(CalibrateArgs(dir, bad_sim));
  ExpectCleanFailure(sim, dir, "friction_slidin");
  std::size_t line = 0;
  {
    std::ifstream in(bad_sim);
    std::string text;
    for (std::size_t n = 1; std::getline(in, text); ++n)
      if (text.find("friction_slidin =") != std::string::npos) line = n;
  }
  EXPECT_NE(sim.err.find("bad_sim.toml:" + std::to_string(line) + ":"), std::string::npos) << sim.err;

  dir.Write("zero.csv", "loading,moisture_pct,hardness_N,elasticity_mm,tackiness_N,chewiness_mJ\naxial,10,0,0.1,0.2,13\n");
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, kCampaign, dir.File("zero.csv"))), dir, "hardness_N");

  // 2e9 - 1.682 * 1.5e9 < 0: the axial point would have a negative stiffness.
  const std::string negative = VariantConfig(dir, "neg.toml", {{"step_n_m3 = 0.5e9", "step_n_m3 = 1.5e9"}});
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, negative)), dir, "bond_stiffness");

  const std::string pool = VariantConfig(dir, "pool.toml", {{"max_rounds = 3", "max_rounds = 3\npool_earlier_runs = 1"}});
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, pool)), dir, "campaign.pool_earlier_runs");

  const std::string unknown = VariantConfig(dir, "unknown.toml", {{"replicates = 3", "replicas = 3"}});
  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, unknown)), dir, "replicas");

  ExpectCleanFailure(RunPelletcal(CalibrateArgs(dir, dir.File("missing.toml"))), dir, "missing.toml");
}

}  // namespace
}  // namespace pelletcal::testing
