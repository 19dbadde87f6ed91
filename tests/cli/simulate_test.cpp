// End-to-end checks of `pelletcal simulate`: the JSON report, the HDF5 archive read back with
// the HDF5 C API, the curve CSV read back by `pelletcal tpa`, and one-line errors for bad
// configurations that leave no file behind. The pellet is tiny (a 2 x 2.4 mm cylinder of
// ~17 spheres at 0.2 m/s) so that each run takes well under a second.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;


// Reads HDF5 objects back for the checks; every call fails the test on a missing object.
class H5File {
 public:
  explicit H5File(const std::string& path) : id_(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~H5File() {
    if (id_ >= 0) H5Fclose(id_);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  bool ok() const { return id_ >= 0; }

  // Dimensions of a dataset; empty if absent.
  std::vector<hsize_t> Dims(const std::string& name) const {
    const hid_t d = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
    if (d < 0) return {};
    const hid_t s = H5Dget_space(d);
    std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
    H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
    return dims;
  }
  std::vector<double> Doubles(const std::string& name) const {
    const std::vector<hsize_t> dims = Dims(name);
    if (dims.empty()) return {};
    std::vector<double> v(dims[0] * (dims.size() > 1 ? dims[1] : 1));
    const hid_t d = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    return v;
  }
  double DoubleAttribute(const std::string& object, const std::string& name) const {
    double v = std::nan("");
    const hid_t a = H5Aopen_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return v;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
  }
  std::string StringAttribute(const std::string& object, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return "<missing>";
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    char* text = nullptr;
    std::string value = "<unreadable>";
    if (H5Aread(a, type, &text) >= 0 && text != nullptr) {
      value = text;
      H5free_memory(text);
    }
    H5Tclose(type);
    H5Aclose(a);
    return value;
  }

 private:
  hid_t id_;
};

// Speed work on the engine must not change a bit of what it computes: a full TPA of the
// sample pellet with yielding, hardening bonds that break, gravity and mass scaling gives
// exactly the numbers the engine of commit d7a5506 gave (before the eight-lane bond law,
// the vector square roots, the skipped flow rule and the register-held force rows), on a
// processor with AVX-512 (eight lanes) as on one without (four). Gumminess changed on purpose
// when the second bite came to be sampled twenty times more densely (docs/dem.md "Curve
// sampling"): its second-cycle work is now resolved, not read off four samples. Hardness,
// work and gumminess changed on purpose when the fixed plate's force came to be tared with the
// pellet resting on it (its mass-scaled weight, 0.033 N here, no longer counts as test force);
// the step count and the bonds, which the tare does not touch, did not.
TEST(SimulateCommand, AFullRunGivesThePreviousEnginesNumbersBitForBit) {
  const TempDir dir;
  dir.Write("pellet.toml", R"([pellet]
preset = "sample"
seed = 8001
[particle]
youngs_modulus_gpa = 9.0
[bond]
yield_ratio = 0.22
hardening_ratio = 0.35
[tpa]
strain = 0.3
plate_speed_mm_s = 100.0
[numerics]
gravity_m_s2 = 9.81
mass_scaling = 100.0
[calibration]
bond_stiffness_n_m3 = 2.4e11
critical_stress_pa = 0.73e6
bond_radius_scale = 0.92
)");
  const ProgramOutput r = RunPelletcal({"simulate", "--config", dir.File("pellet.toml"), "--format", "json", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = json::parse(r.out);
  EXPECT_EQ(report["steps"].get<long>(), 108647);
  EXPECT_EQ(report["bonds_final"].get<int>(), 350);
  EXPECT_EQ(report["tpa"]["hardness_N"].get<double>(), 15.121780384115148);
  EXPECT_EQ(report["tpa"]["area1_mJ"].get<double>(), 22.822837666331846);
  EXPECT_EQ(report["tpa"]["gumminess_N"].get<double>(), 0.3163624284414662);
}

TEST(SimulateCommand, JsonReportHasTheDocumentedKeys) {
  TempDir dir;
  dir.Write("tiny.toml", kTinyPelletToml);
  const ProgramOutput r = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* key : {"particles", "bonds_initial", "bonds_final", "steps", "time_step_s", "wall_s",
                          "particle_steps_per_s", "tpa", "quasi_static", "config", "program_version"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"hardness_N", "chewiness_mJ", "area1_mJ", "springiness_mm", "cohesiveness"})
    EXPECT_TRUE(j["tpa"].contains(key)) << key;
  EXPECT_EQ(j["program_version"], "0.2.0");
  EXPECT_EQ(j["status"], "completed");
  EXPECT_GT(j["particles"].get<int>(), 5);
  EXPECT_GT(j["steps"].get<long long>(), 0);
  EXPECT_LE(j["bonds_final"].get<int>(), j["bonds_initial"].get<int>()) << "bonds only break";
  EXPECT_EQ(j["bonds_initial"].get<int>() - j["bonds_final"].get<int>(),
            j["bonds_broken_tension"].get<int>() + j["bonds_broken_shear"].get<int>());
  EXPECT_TRUE(j["tpa"]["ok"].get<bool>()) << j["tpa"].dump();
  EXPECT_GT(j["tpa"]["hardness_N"].get<double>(), 0.01) << "the specimen resists compression";
  // D1 is the probe travel after contact: at most the 30 % stroke of the 2.4 mm specimen.
  EXPECT_LE(j["tpa"]["d1_mm"].get<double>(), 0.3 * 2.4 + 1e-9);
  // The resolved configuration is in SI whatever unit the file used.
  EXPECT_DOUBLE_EQ(j["config"]["pellet"]["diameter_m"].get<double>(), 2.0e-3);
  EXPECT_DOUBLE_EQ(j["config"]["pellet"]["height_m"].get<double>(), 2.4e-3);
  EXPECT_DOUBLE_EQ(j["config"]["tpa"]["plate_speed_m_s"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(j["config"]["particle"]["density_kg_m3"].get<double>(), 860.0) << "defaults are recorded too";
  // Quasi-static evidence over the whole test, with its verdict (docs/simulate.md).
  const json& q = j["quasi_static"];
  for (const char* key : {"pass", "reason", "criteria", "kinetic_to_work_max", "force_imbalance_max",
                          "inertial_number_max", "before_peak", "after_peak", "second_compression"})
    EXPECT_TRUE(q.contains(key)) << key;
  for (const char* segment : {"before_peak", "after_peak", "second_compression"})
    for (const char* key : {"samples", "peak_force_N", "reference_force_N", "kinetic_to_work_max",
                            "kinetic_to_work_mean", "force_imbalance_max", "inertial_number"})
      EXPECT_TRUE(q[segment].contains(key)) << segment << "." << key;
  EXPECT_GT(q["before_peak"]["samples"].get<int>(), 0);
  EXPECT_DOUBLE_EQ(q["criteria"]["max_inertial_number"].get<double>(), 1e-3);
  // 0.2 m/s on 0.4 mm grains of a 2.4 mm specimen is far from quasi-static.
  EXPECT_FALSE(q["pass"].get<bool>());
  EXPECT_NE(q["reason"].get<std::string>().find(" in the "), std::string::npos) << q["reason"];
}

// stderr is a pipe here, as in a batch job's log: --verbose logs the run's size and its
// progress as whole lines (no carriage returns), a short run without it says nothing (the
// log's first line comes after a minute), and --quiet leaves only warnings.
TEST(SimulateCommand, ProgressIsLoggedAsLinesWhenStderrIsNotATerminal) {
  TempDir dir;
  dir.Write("tiny.toml", kTinyPelletToml);
  const ProgramOutput verbose = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json", "-v"});
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  EXPECT_EQ(verbose.err.find('\r'), std::string::npos);
  EXPECT_NE(verbose.err.find("simulate: "), std::string::npos) << verbose.err;
  EXPECT_NE(verbose.err.find(" spheres, "), std::string::npos) << verbose.err;
  EXPECT_NE(verbose.err.find("simulate: 100%"), std::string::npos) << verbose.err;
  EXPECT_GT(CountLines(verbose.err), 10);
  const ProgramOutput normal = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json"});
  ASSERT_EQ(normal.exit_code, 0) << normal.err;
  EXPECT_EQ(normal.err.find("simulate: "), std::string::npos) << normal.err;
  const ProgramOutput quiet = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json", "--quiet"});
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("simulate: "), std::string::npos) << quiet.err;
  EXPECT_EQ(json::parse(quiet.out)["tpa"], json::parse(verbose.out)["tpa"]) << "verbosity changes nothing else";
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "-q", "-v"}), "--quiet excludes --verbose");
}

TEST(SimulateCommand, Hdf5ArchiveHoldsTheRunAndNoTemporaryFile) {
  TempDir dir;
  dir.Write("tiny.toml", kTinyPelletToml);
  const ProgramOutput r = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json", "-o",
                                        dir.File("run.h5"), "--set", "numerics.snapshot_every_steps=10000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  std::vector<std::string> files = dir.List();
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"run.h5", "run.xmf", "tiny.toml"}));

  H5File h5(dir.File("run.h5"));
  ASSERT_TRUE(h5.ok());
  const std::vector<hsize_t> dims = h5.Dims("/curve/time_s");
  ASSERT_EQ(dims.size(), 1u);
  EXPECT_EQ(dims[0], j["curve_samples"].get<hsize_t>());
  EXPECT_GT(dims[0], 100u);
  for (const char* name : {"/curve/gap_m", "/curve/displacement_m", "/curve/force_moving_N", "/curve/force_fixed_N",
                           "/curve/intact_bonds", "/curve/kinetic_energy_J", "/curve/specimen_kinetic_energy_J",
                           "/curve/external_work_J"})
    EXPECT_EQ(h5.Dims(name), dims) << name;
  // The specimen's kinetic energy is a part of every particle's.
  const std::vector<double> ke = h5.Doubles("/curve/kinetic_energy_J"), ke_specimen = h5.Doubles("/curve/specimen_kinetic_energy_J");
  for (std::size_t k = 0; k < ke.size(); ++k) EXPECT_LE(ke_specimen[k], ke[k]) << k;
  // Samples are in time order and displacement = h0 - gap.
  const std::vector<double> t = h5.Doubles("/curve/time_s"), gap = h5.Doubles("/curve/gap_m"),
                            z = h5.Doubles("/curve/displacement_m");
  ASSERT_EQ(t.size(), dims[0]);
  const double h0 = h5.DoubleAttribute("/summary", "specimen_height_m");
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (i > 0) {
      ASSERT_GT(t[i], t[i - 1]) << i;
    }
    ASSERT_NEAR(z[i], h0 - gap[i], 1e-12) << i;
  }
  EXPECT_EQ(h5.StringAttribute("/", "program_version"), "0.2.0");
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/", "pellet.diameter_m"), 2.0e-3);
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/", "tpa.strain"), 0.3);
  EXPECT_NE(h5.StringAttribute("/", "config_toml").find("diameter_m = 0.002"), std::string::npos);
  EXPECT_EQ(json::parse(h5.StringAttribute("/", "config_json")), j["config"]);
  // /tpa stores SI values: the JSON reports hardness in N and area1 in mJ.
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/tpa", "hardness_N"), j["tpa"]["hardness_N"].get<double>());
  EXPECT_NEAR(h5.DoubleAttribute("/tpa", "area1_J") * 1e3, j["tpa"]["area1_mJ"].get<double>(),
              1e-12 * j["tpa"]["area1_mJ"].get<double>());
  const std::size_t breaks = static_cast<std::size_t>(j["bonds_broken_tension"].get<int>() +
                                                      j["bonds_broken_shear"].get<int>());
  EXPECT_EQ(h5.Dims("/breaks/time_s"), std::vector<hsize_t>{breaks});
  if (breaks > 0) {
    EXPECT_EQ(h5.Dims("/breaks/position_m"), (std::vector<hsize_t>{breaks, 3}));
  }
  EXPECT_EQ(h5.Dims("/bonds/history"), (std::vector<hsize_t>{dims[0], 2}));
  // /quasi_static holds the JSON report's values under the same names.
  EXPECT_EQ(h5.DoubleAttribute("/quasi_static", "pass"), j["quasi_static"]["pass"].get<bool>() ? 1.0 : 0.0);
  EXPECT_EQ(h5.StringAttribute("/quasi_static", "reason"), j["quasi_static"]["reason"].get<std::string>());
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/quasi_static", "max_force_imbalance"), 0.02);
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/quasi_static", "inertial_number_max"),
                   j["quasi_static"]["inertial_number_max"].get<double>());
  EXPECT_DOUBLE_EQ(h5.DoubleAttribute("/quasi_static/before_peak", "kinetic_to_work_max"),
                   j["quasi_static"]["before_peak"]["kinetic_to_work_max"].get<double>());
  EXPECT_EQ(h5.DoubleAttribute("/quasi_static/before_peak", "samples"),
            j["quasi_static"]["before_peak"]["samples"].get<double>());
  EXPECT_EQ(h5.StringAttribute("/quasi_static/after_peak", "description"), "first compression after the peak");

  ASSERT_GT(j["snapshots"].get<int>(), 0);
  const hsize_t n = j["particles"].get<hsize_t>();
  EXPECT_EQ(h5.Dims("/snapshots/000000/position_m"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(h5.Dims("/snapshots/000000/radius_m"), std::vector<hsize_t>{n});
  const std::string xmf = ReadFile(dir.File("run.xmf"));
  EXPECT_NE(xmf.find("run.h5:/snapshots/000000/position_m"), std::string::npos);
  EXPECT_NE(xmf.find("CollectionType=\"Temporal\""), std::string::npos);
}

TEST(SimulateCommand, CurveCsvReanalysedByTpaGivesTheSameMetrics) {
  TempDir dir;
  dir.Write("tiny.toml", kTinyPelletToml);
  const ProgramOutput sim = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--format", "json",
                                          "--curve-csv", dir.File("curve.csv"), "--plot", dir.File("curve.svg")});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const json s = json::parse(sim.out)["tpa"];
  const ProgramOutput tpa =
      RunPelletcal({"tpa", dir.File("curve.csv"), "--format", "json", "--trigger-force", "0.01"});
  ASSERT_EQ(tpa.exit_code, 0) << tpa.err;
  const json t = json::parse(tpa.out);
  EXPECT_EQ(t["columns"]["force"], "force_fixed_N") << "the stationary plate carries the measured force";
  int compared = 0;
  for (const auto& [key, value] : s.items()) {
    if (!value.is_number()) continue;
    ASSERT_TRUE(t.contains(key)) << key;
    EXPECT_NEAR(t[key].get<double>(), value.get<double>(), 1e-12 * std::abs(value.get<double>())) << key;
    ++compared;
  }
  EXPECT_GE(compared, 10);
  EXPECT_NE(ReadFile(dir.File("curve.svg")).find("<polyline"), std::string::npos);
}

TEST(SimulateCommand, PrintConfigRoundTripsAndOverridesApply) {
  TempDir dir;
  dir.Write("tiny.toml", kTinyPelletToml);
  const ProgramOutput toml = RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--print-config", "--set",
                                           "pellet.diameter_m=0.0025", "--set", "pellet.loading=radial"});
  ASSERT_EQ(toml.exit_code, 0) << toml.err;
  dir.Write("resolved.toml", toml.out);
  const ProgramOutput a =
      RunPelletcal({"simulate", "--config", dir.File("resolved.toml"), "--print-config", "--format", "json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const json j = json::parse(a.out);
  // --set replaced the file's diameter_mm (a different unit of the same key).
  EXPECT_DOUBLE_EQ(j["pellet"]["diameter_m"].get<double>(), 2.5e-3);
  EXPECT_EQ(j["pellet"]["loading"], "radial");
  EXPECT_DOUBLE_EQ(j["pellet"]["height_m"].get<double>(), 2.4e-3);
}

TEST(SimulateCommand, CalibrationFactorsMapToBondParameters) {
  TempDir dir;
  dir.Write("cal.toml", std::string(kTinyPelletToml) +
                            "\n[calibration]\nbond_stiffness_n_m3 = 1.66e9\ncritical_stress_kpa = 31.1\n"
                            "bond_radius_scale = 1.0825\n");
  const ProgramOutput r = RunPelletcal({"simulate", "--config", dir.File("cal.toml"), "--print-config", "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json b = json::parse(r.out)["bond"];
  EXPECT_DOUBLE_EQ(b["normal_stiffness_n_m3"].get<double>(), 1.66e9);
  EXPECT_DOUBLE_EQ(b["shear_stiffness_n_m3"].get<double>(), 1.66e9);
  EXPECT_DOUBLE_EQ(b["critical_normal_stress_pa"].get<double>(), 31.1e3);
  EXPECT_DOUBLE_EQ(b["critical_shear_stress_pa"].get<double>(), 31.1e3);
  EXPECT_DOUBLE_EQ(b["disc_scale"].get<double>(), 1.0825);
  // Giving the same bond quantity in [bond] as well is ambiguous.
  dir.Write("both.toml", std::string(kTinyPelletToml) +
                             "\n[calibration]\nbond_stiffness_n_m3 = 1e9\ncritical_stress_pa = 4e4\n"
                             "bond_radius_scale = 1.1\n[bond]\nnormal_stiffness_n_m3 = 2e9\n");
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("both.toml")}), "bond.normal_stiffness_n_m3");
}

std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(SimulateCommand, BadConfigurationsFailWithOneLineAndLeaveNoFile) {
  const std::string tiny = kTinyPelletToml;
  const std::vector<std::pair<std::string, std::string>> cases = {  // (config, expected in the message)
      {Replaced(tiny, "particle_radius_mm = 0.4", "particle_radius_mm = -0.4"), "pellet.particle_radius_m = -0.0004"},
      {Replaced(tiny, "strain = 0.3", "strain = 1.5"), "tpa.strain = 1.5"},
      {Replaced(tiny, "diameter_mm", "diamter_mm"), "unknown key 'pellet.diamter_mm'; did you mean 'pellet.diameter_mm'"},
      {Replaced(tiny, "strain = 0.3", "strain = nan"), "tpa.strain = nan is not a finite number"},
      {Replaced(tiny, "height_mm = 2.4", "height_mm = \"tall\""), "pellet.height_mm = 'tall' must be a number"},
      {Replaced(tiny, "seed = 3", "seed = -3"), "pellet.seed = -3 is out of range"},
      {tiny + "[pelet]\nseed = 1\n", "unknown section [pelet]"},
      {tiny + "[tpa\n", "TOML syntax error"},
      {tiny + "[pellet]\n", "TOML syntax error"},  // a section defined twice
      {tiny + "[numerics]\ntime_step_s = 1e-7\ntime_step_us = 0.1\n", "set the same quantity"},
  };
  for (const auto& [config, expected] : cases) {
    SCOPED_TRACE(expected);
    TempDir dir;
    dir.Write("bad.toml", config);
    const ProgramOutput r = RunPelletcal({"simulate", "--config", dir.File("bad.toml"), "-o", dir.File("run.h5")});
    ExpectOneLineError(r, expected);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(dir.List(), std::vector<std::string>{"bad.toml"}) << "no .h5 and no temporary file";
  }
  TempDir dir;
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("missing.toml"), "-o", dir.File("run.h5")}),
                     "missing.toml: no such file");
  EXPECT_TRUE(dir.List().empty());
  dir.Write("tiny.toml", kTinyPelletToml);
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--set", "tpa.strain=1.5"}),
                     "tpa.strain = 1.5");
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "--set", "tpa.strian=0.2"}),
                     "did you mean 'tpa.strain'");
  ExpectOneLineError(RunPelletcal({"simulate", "--config", dir.File("tiny.toml"), "-o", dir.File("no/such/dir/run.h5")}),
                     "no directory");
}

}  // namespace
}  // namespace pelletcal::testing
