// Output paths that cannot clobber data: HDF5 files are judged by pelletcal's marker attributes
// (a foreign HDF5 file at calibrate --archive or simulate -o is refused unless --force, an
// archive and a run file are not each other's kind), and the outputs of `tpa` and
// `anova --diagnostics-csv` follow the same rules as the other commands' (own outputs are
// rewritten, foreign ones need --force, inputs are never replaced). Single bad inputs of each
// are in the corpus (tests/data/bad).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

namespace fs = std::filesystem;

const std::string kCampaign = DataPath("calibrate/campaign.toml");
const std::string kMeasured = DataPath("calibrate/measured.csv");
const std::string kCurve = DataPath("tpa/reference_curve_mm.csv");
const std::string kDesign = SourcePath("experiments/paper/table4_doe_10pct.csv");

// An HDF5 file with the given string attributes on its root group and the given groups.
void WriteHdf5(const std::string& path, const std::vector<std::pair<std::string, std::string>>& attributes,
               const std::vector<std::string>& groups) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0) << path;
  for (const auto& [name, value] : attributes) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, value.size() + 1);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, type, value.c_str());
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
  }
  for (const std::string& g : groups) {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    H5Gclose(H5Gcreate2(file, g.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT));
    H5Pclose(lcpl);
  }
  H5Fclose(file);
}

std::vector<std::string> Calibrate(const std::string& archive) {
  return {"calibrate", "--config", kCampaign, "--measurements", kMeasured, "--archive", archive};
}

TEST(ArchivePath, HdfFilesWithoutTheArchiveMarkersAreRefused) {
  TempDir dir;
  // Almost an archive: the version attribute, a decisions document and /runs, but no
  // campaign_toml.
  WriteHdf5(dir.File("almost.h5"), {{"program_version", "0.2.0"}, {"decisions_json", "{}"}}, {"runs/d1-001"});
  // The version attribute alone.
  WriteHdf5(dir.File("versioned.h5"), {{"program_version", "0.2.0"}}, {"data"});
  for (const char* name : {"almost.h5", "versioned.h5"}) {
    const std::string before = ReadFile(dir.File(name));
    const ProgramOutput r = RunPelletcal(Calibrate(dir.File(name)));
    EXPECT_EQ(r.exit_code, 2) << name;
    ExpectOneLineError(r, "--archive '" + dir.File(name) +
                              "' exists and is an HDF5 file but not a pelletcal campaign archive");
    EXPECT_EQ(ReadFile(dir.File(name)), before) << name << " was changed";
    EXPECT_FALSE(fs::exists(dir.File(std::string(name) + ".runs"))) << "a journal was started for " << name;
  }
}

TEST(ArchivePath, ARunFileIsNotAnArchiveNorAnArchiveARunFile) {
  TempDir dir;
  dir.Write("c.toml",
            "[pellet]\ndiameter_mm = 2.0\nheight_mm = 2.4\nparticle_radius_mm = 0.4\nsolid_fraction = 0.6\npacking = \"mould\"\nseed = 3\n\n"
            "[tpa]\nstrain = 0.3\nplate_speed_m_s = 0.2\ntrigger_force_n = 0.01\n");
  ASSERT_EQ(RunPelletcal({"simulate", "--config", dir.File("c.toml"), "-o", dir.File("run.h5")}).exit_code, 0);
  const std::string run = ReadFile(dir.File("run.h5"));
  const ProgramOutput r = RunPelletcal(Calibrate(dir.File("run.h5")));
  ExpectOneLineError(r, "is an HDF5 file but not a pelletcal campaign archive (it is a pelletcal run file)");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(ReadFile(dir.File("run.h5")), run);
  // The run file is simulate's own output: rewritten without --force.
  EXPECT_EQ(RunPelletcal({"simulate", "--config", dir.File("c.toml"), "-o", dir.File("run.h5")}).exit_code, 0);

  // A foreign HDF5 file at simulate -o is refused, and so is one with an archive's markers but
  // without the program's checksum stamp (only stamped files are opened; a real archive there
  // is refused in ArchivePath.StampedFiles...).
  WriteHdf5(dir.File("archive.h5"),
            {{"program_version", "0.2.0"}, {"campaign_toml", "x"}, {"decisions_json", "{}"}}, {"runs"});
  WriteHdf5(dir.File("foreign.h5"), {}, {"measurements"});
  for (const auto& [name, why] :
       {std::pair<std::string, std::string>{"archive.h5", "(it has no pelletcal checksum stamp: another program's file, or one from before pelletcal 0.2)"},
        {"foreign.h5", "(it has no pelletcal checksum stamp: another program's file, or one from before pelletcal 0.2)"}}) {
    const std::string before = ReadFile(dir.File(name));
    const ProgramOutput s = RunPelletcal({"simulate", "--config", dir.File("c.toml"), "-o", dir.File(name)});
    ExpectOneLineError(s, "-o '" + dir.File(name) + "' exists and is an HDF5 file but not a pelletcal run file " + why);
    EXPECT_EQ(ReadFile(dir.File(name)), before);
    // --force replaces it with a run file.
    ASSERT_EQ(RunPelletcal({"simulate", "--config", dir.File("c.toml"), "-o", dir.File(name), "--force"}).exit_code, 0);
    EXPECT_NE(ReadFile(dir.File(name)), before);
    const ProgramOutput again = RunPelletcal({"simulate", "--config", dir.File("c.toml"), "-o", dir.File(name)});
    EXPECT_EQ(again.exit_code, 0) << "now simulate's own file: " << again.err;
  }
}

TEST(ArchivePath, ForceReplacesAForeignArchiveWithoutCarryingItsGroupsOver) {
  TempDir dir;
  // Looks like an archive to a careless reader (a /runs group with a run-like name and a
  // decisions document) but lacks campaign_toml: with --force it is replaced, and neither its
  // runs nor its decisions end up in the new archive.
  WriteHdf5(dir.File("a.h5"), {{"program_version", "0.2.0"}, {"decisions_json", R"({"moisture_99": {"x": 1}})"}},
            {"runs/foreign-run"});
  std::string config = ReadFile(kCampaign);
  config = std::regex_replace(config, std::regex("max_rounds = 3"), "max_rounds = 1");
  dir.Write("c.toml", config);
  const ProgramOutput r = RunPelletcal({"calibrate", "--config", dir.File("c.toml"), "--measurements", kMeasured,
                                        "--archive", dir.File("a.h5"), "--jobs", "2", "--force", "--format", "json"});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const hid_t file = H5Fopen(dir.File("a.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  EXPECT_GT(H5Aexists(file, "campaign_toml"), 0);
  EXPECT_EQ(H5Lexists(file, "runs/foreign-run", H5P_DEFAULT), 0) << "a foreign group was carried over";
  EXPECT_GT(H5Lexists(file, "runs", H5P_DEFAULT), 0);
  H5Fclose(file);
  // Now it is the campaign's own archive: the same command without --force resumes it.
  const ProgramOutput again = RunPelletcal({"calibrate", "--config", dir.File("c.toml"), "--measurements", kMeasured,
                                            "--archive", dir.File("a.h5"), "--jobs", "2", "--format", "json"});
  EXPECT_EQ(again.exit_code, r.exit_code) << again.err;
  EXPECT_NE(again.out.find("\"runs_simulated\": 0"), std::string::npos) << again.out.substr(0, 400);
}

// Flips one byte of the file at `offset` from its end.
void FlipByteFromEnd(const std::string& path, std::size_t offset) {
  std::string bytes = ReadFile(path);
  ASSERT_GT(bytes.size(), offset);
  bytes[bytes.size() - 1 - offset] = static_cast<char>(bytes[bytes.size() - 1 - offset] ^ 0x5a);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(ArchivePath, StampedFilesThatFailTheirChecksumAreNeverOpened) {
  TempDir dir;
  std::string config = ReadFile(kCampaign);
  config = std::regex_replace(config, std::regex("max_rounds = 3"), "max_rounds = 1");
  dir.Write("c.toml", config);
  const std::vector<std::string> calibrate{"calibrate", "--config", dir.File("c.toml"), "--measurements", kMeasured,
                                           "--archive", dir.File("a.h5"), "--jobs", "2", "--format", "json"};
  const ProgramOutput first = RunPelletcal(calibrate);
  ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 4) << first.err;
  // The stamp (docs/simulate.md): a 512-byte text block at the start, which HDF5 skips, with
  // zlib's CRC-32 and the length of the rest, computed here independently of the program.
  {
    const std::string bytes = ReadFile(dir.File("a.h5"));
    ASSERT_GT(bytes.size(), 512u);
    unsigned long crc = 0, length = 0;
    ASSERT_EQ(std::sscanf(bytes.c_str(), "pelletcal-hdf5-stamp 1\ncrc32 %8lx\nbytes %lu\n", &crc, &length), 2)
        << bytes.substr(0, 80);
    EXPECT_EQ(length, bytes.size() - 512);
    EXPECT_EQ(crc, crc32(0L, reinterpret_cast<const Bytef*>(bytes.data() + 512), static_cast<uInt>(bytes.size() - 512)));
    EXPECT_EQ(bytes.find_first_not_of('\0', bytes.find("\n", bytes.find("bytes ")) + 1), 512u) << "zero padding";
    EXPECT_EQ(bytes.compare(512, 8, "\x89HDF\r\n\x1a\n"), 0) << "the HDF5 signature follows the block";
  }

  // A real archive at simulate -o is refused as an archive.
  const std::string archive = ReadFile(dir.File("a.h5"));
  dir.Write("run.toml",
            "[pellet]\ndiameter_mm = 2.0\nheight_mm = 2.4\nparticle_radius_mm = 0.4\nsolid_fraction = 0.6\npacking = \"mould\"\nseed = 3\n\n"
            "[tpa]\nstrain = 0.3\nplate_speed_m_s = 0.2\ntrigger_force_n = 0.01\n");
  const ProgramOutput s = RunPelletcal({"simulate", "--config", dir.File("run.toml"), "-o", dir.File("a.h5")});
  ExpectOneLineError(s, "is an HDF5 file but not a pelletcal run file (it is a pelletcal campaign archive)");
  EXPECT_EQ(ReadFile(dir.File("a.h5")), archive);

  // One journal file damaged near its end: that run, and only that one, is simulated again.
  std::vector<std::string> journal;
  for (const auto& e : fs::directory_iterator(dir.File("a.h5.runs"))) journal.push_back(e.path().string());
  ASSERT_FALSE(journal.empty());
  std::sort(journal.begin(), journal.end());
  FlipByteFromEnd(journal.front(), 100);
  const ProgramOutput resumed = RunPelletcal(calibrate);
  EXPECT_EQ(resumed.exit_code, first.exit_code) << resumed.err;
  EXPECT_TRUE(std::regex_search(resumed.out, std::regex("\"runs_simulated\": 1[^0-9]"))) << resumed.out.substr(0, 600);

  // The archive damaged: refused with a one-line error that says how to rebuild it; --force
  // rebuilds it from the journal without simulating anything.
  FlipByteFromEnd(dir.File("a.h5"), 1000);
  const std::string damaged = ReadFile(dir.File("a.h5"));
  const ProgramOutput refused = RunPelletcal(calibrate);
  EXPECT_EQ(refused.exit_code, 2);
  ExpectOneLineError(refused, "--archive '" + dir.File("a.h5") +
                                  "' exists and fails its pelletcal checksum (corrupt or truncated); its runs are also in "
                                  "the journal '" + dir.File("a.h5.runs") + "': use --force to rebuild it from them");
  EXPECT_EQ(ReadFile(dir.File("a.h5")), damaged);
  std::vector<std::string> forced = calibrate;
  forced.push_back("--force");
  const ProgramOutput rebuilt = RunPelletcal(forced);
  EXPECT_EQ(rebuilt.exit_code, first.exit_code) << rebuilt.err;
  EXPECT_TRUE(std::regex_search(rebuilt.out, std::regex("\"runs_simulated\": 0[^0-9]"))) << rebuilt.out.substr(0, 600);
  EXPECT_EQ(RunPelletcal(calibrate).exit_code, first.exit_code) << "the rebuilt archive is the campaign's own again";

  // A truncated archive fails its length.
  std::string cut = ReadFile(dir.File("a.h5"));
  cut.resize(cut.size() / 2);
  std::ofstream(dir.File("a.h5"), std::ios::binary | std::ios::trunc) << cut;
  ExpectOneLineError(RunPelletcal(calibrate), "fails its pelletcal checksum (corrupt or truncated)");
}

TEST(TpaOutputs, OwnOutputsAreRewrittenForeignOnesNeedForceInputsNever) {
  TempDir dir;
  fs::copy_file(kCurve, dir.File("curve.csv"));
  for (const char* format : {"csv", "json", "table", "md"}) {
    const std::string out = dir.File(std::string("report.") + format);
    const std::vector<std::string> args{"tpa", dir.File("curve.csv"), "--format", format, "-o", out,
                                        "--plot", dir.File("plot.svg")};
    ASSERT_EQ(RunPelletcal(args).exit_code, 0) << format;
    const ProgramOutput again = RunPelletcal(args);
    EXPECT_EQ(again.exit_code, 0) << format << ": its own output must be replaced: " << again.err;
  }
  EXPECT_EQ(ReadFile(dir.File("report.csv")).rfind("# pelletcal ", 0), 0u) << "the CSV records the version";
  EXPECT_NE(ReadFile(dir.File("plot.svg")).find("<!-- pelletcal "), std::string::npos);
  EXPECT_EQ(ReadFile(dir.File("curve.csv")), ReadFile(kCurve));

  // A measured curve at -o (CSV) and notes at --plot are refused and kept; --force replaces.
  fs::copy_file(kCurve, dir.File("other.csv"));
  dir.Write("notes.svg", "my notes\n");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("curve.csv"), "--format", "csv", "-o", dir.File("other.csv")}),
                     "-o '" + dir.File("other.csv") + "' exists and is not a CSV file written by pelletcal");
  ExpectOneLineError(RunPelletcal({"tpa", dir.File("curve.csv"), "--plot", dir.File("notes.svg")}),
                     "--plot '" + dir.File("notes.svg") + "' exists and is not an SVG file");
  EXPECT_EQ(ReadFile(dir.File("other.csv")), ReadFile(kCurve));
  EXPECT_EQ(ReadFile(dir.File("notes.svg")), "my notes\n");
  ASSERT_EQ(RunPelletcal({"tpa", dir.File("curve.csv"), "--format", "csv", "-o", dir.File("other.csv"), "--plot",
                          dir.File("notes.svg"), "--force"})
                .exit_code,
            0);
  EXPECT_NE(ReadFile(dir.File("other.csv")).find("hardness_N"), std::string::npos);
  EXPECT_NE(ReadFile(dir.File("notes.svg")).find("<svg"), std::string::npos);

  // --force never lets an output replace the curve, under any name.
  fs::create_hard_link(dir.File("curve.csv"), dir.File("link.txt"));
  for (const std::string flag : {"-o", "--plot"}) {
    const ProgramOutput r = RunPelletcal({"tpa", dir.File("curve.csv"), flag, dir.File("link.txt"), "--force"});
    ExpectOneLineError(r, flag + " '" + dir.File("link.txt") + "' is the input file");
    EXPECT_EQ(r.exit_code, 2);
  }
  EXPECT_EQ(ReadFile(dir.File("curve.csv")), ReadFile(kCurve));

  // "-" is standard output for either, not a file named "-".
  const ProgramOutput plot = RunPelletcal({"tpa", dir.File("curve.csv"), "--plot", "-", "-o", dir.File("r.txt")},
                                          dir.path());
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  EXPECT_NE(plot.out.find("<svg"), std::string::npos);
  const ProgramOutput report = RunPelletcal({"tpa", dir.File("curve.csv"), "-o", "-"}, dir.path());
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_NE(report.out.find("hardness"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.File("-")));
}

TEST(AnovaOutputs, DiagnosticsCsvIsCheckedLikeTheOtherOutputs) {
  TempDir dir;
  fs::copy_file(kDesign, dir.File("d.csv"));
  const std::vector<std::string> args{"anova", dir.File("d.csv"), "--factors", "X1,X2,X3", "--response", "hardness_N",
                                      "--diagnostics-csv", dir.File("runs.csv")};
  ASSERT_EQ(RunPelletcal(args).exit_code, 0);
  const ProgramOutput again = RunPelletcal(args);
  EXPECT_EQ(again.exit_code, 0) << "its own diagnostics are replaced: " << again.err;

  dir.Write("measured.csv", "loading,moisture_pct,hardness_N\naxial,10,14.02\n");
  std::vector<std::string> foreign = args;
  foreign.back() = dir.File("measured.csv");
  const ProgramOutput refused = RunPelletcal(foreign);
  ExpectOneLineError(refused, "--diagnostics-csv '" + dir.File("measured.csv") +
                                  "' exists and is not a CSV file written by pelletcal; use --force");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_EQ(ReadFile(dir.File("measured.csv")), "loading,moisture_pct,hardness_N\naxial,10,14.02\n");
  foreign.push_back("--force");
  ASSERT_EQ(RunPelletcal(foreign).exit_code, 0);
  EXPECT_EQ(ReadFile(dir.File("measured.csv")).rfind("program_version,response,", 0), 0u);

  std::vector<std::string> input = args;
  input.back() = dir.File("d.csv");
  input.push_back("--force");
  ExpectOneLineError(RunPelletcal(input), "--diagnostics-csv '" + dir.File("d.csv") + "' is the input file");
  EXPECT_EQ(ReadFile(dir.File("d.csv")), ReadFile(kDesign));

  // Standard output when the report goes to a file.
  std::vector<std::string> dash = args;
  dash.back() = "-";
  dash.insert(dash.end(), {"-o", dir.File("report.txt")});
  const ProgramOutput d = RunPelletcal(dash, dir.path());
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.out.rfind("program_version,response,", 0), 0u) << d.out.substr(0, 200);
  EXPECT_FALSE(fs::exists(dir.File("-")));
}

}  // namespace
}  // namespace pelletcal::testing
