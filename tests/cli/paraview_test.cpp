// Snapshots for ParaView: the HDF5 layout (real per-particle radii with radius_spread, t = 0,
// plates, id / velocity / force / bond state), the XDMF structure (stable grid names,
// poly-vertex connectivity, radius_m on every grid), and, where installed, ParaView's own
// readers (pvbatch runs the documented recipe docs/paraview_spheres.py and checks the glyph
// sizes) and meshio's TimeSeriesReader.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;

const char* kConfig = R"(# A small polydisperse pellet with snapshots.
[pellet]
diameter_mm = 2.0
height_mm = 2.4
particle_radius_mm = 0.4
radius_spread = 0.3
solid_fraction = 0.6
packing = "mould"           # 3 diameters tall: a carved packing jams at ~0.57
seed = 3

[tpa]
strain = 0.3
plate_speed_m_s = 0.2
trigger_force_n = 0.01

[numerics]
snapshot_every_steps = 20000
)";

std::vector<float> Floats(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (d < 0) return {};
  const hid_t s = H5Dget_space(d);
  std::vector<float> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  return v;
}
std::vector<int> Ints(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (d < 0) return {};
  const hid_t s = H5Dget_space(d);
  std::vector<int> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  return v;
}
double Attribute(hid_t file, const std::string& object, const std::string& name) {
  double v = std::nan("");
  const hid_t a = H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return v;
  H5Aread(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  return v;
}

class Snapshots : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    dir_->Write("pellet.toml", kConfig);
    const ProgramOutput r = RunPelletcal({"simulate", "--config", dir_->File("pellet.toml"), "--format", "json", "-o",
                                          dir_->File("run.h5")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    summary_ = new json(json::parse(r.out));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete dir_;
  }
  static TempDir* dir_;
  static json* summary_;
};
TempDir* Snapshots::dir_ = nullptr;
json* Snapshots::summary_ = nullptr;

TEST_F(Snapshots, Hdf5HoldsRealRadiiPlatesAndFieldsFromTimeZero) {
  const hid_t f = H5Fopen(dir_->File("run.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const std::size_t n = (*summary_)["particles"].get<std::size_t>();
  const int count = static_cast<int>(Attribute(f, "/snapshots", "count"));
  ASSERT_GE(count, 3);
  EXPECT_EQ(Attribute(f, "/snapshots/000000", "time_s"), 0.0) << "the first snapshot is t = 0";
  const std::vector<float> radius = Floats(f, "/snapshots/000000/radius_m");
  ASSERT_EQ(radius.size(), n);
  const auto [lo, hi] = std::minmax_element(radius.begin(), radius.end());
  // radius_spread = 0.3 around 0.4 mm: real radii, not the mean everywhere.
  EXPECT_GT(*hi - *lo, 0.1e-3) << "radii " << *lo << ".." << *hi;
  EXPECT_GE(*lo, 0.4e-3 * 0.69);
  EXPECT_LE(*hi, 0.4e-3 * 1.31);
  EXPECT_EQ(Attribute(f, "/snapshots/000000/radius_m", "is_mean_radius"), 0.0);
  const std::vector<int> ids = Ints(f, "/snapshots/particle_id");
  ASSERT_EQ(ids.size(), n);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(ids[i], static_cast<int>(i));
  const std::vector<int> pairs = Ints(f, "/snapshots/bond_pairs");
  EXPECT_EQ(pairs.size() / 2, (*summary_)["bonds_initial"].get<std::size_t>());
  const std::string last = "/snapshots/" + std::string(6 - std::to_string(count - 1).size(), '0') +
                           std::to_string(count - 1);
  for (const std::string& s : {std::string("/snapshots/000000"), last}) {
    EXPECT_EQ(Floats(f, s + "/velocity_m_s").size(), 3 * n) << s;
    EXPECT_EQ(Floats(f, s + "/force_N").size(), 3 * n) << s;
    EXPECT_EQ(Ints(f, s + "/intact_bonds").size(), n) << s;
    EXPECT_EQ(Ints(f, s + "/bond_state").size(), pairs.size() / 2) << s;
    const std::vector<float> corners = Floats(f, s + "/plate_corners_m");
    ASSERT_EQ(corners.size(), 24u) << s;
    EXPECT_NEAR(corners[2], Attribute(f, s, "bottom_plate_z_m"), 1e-6);
    EXPECT_NEAR(corners[14], Attribute(f, s, "top_plate_z_m"), 1e-6);
  }
  // Bond states add up: intact ones per particle count each bond twice.
  const std::vector<int> state = Ints(f, last + "/bond_state");
  const std::vector<int> per_particle = Ints(f, last + "/intact_bonds");
  int intact = 0, broken = 0, sum = 0;
  for (int s : state) (s == 0 ? intact : broken)++;
  for (int c : per_particle) sum += c;
  EXPECT_EQ(sum, 2 * intact);
  EXPECT_EQ(static_cast<std::size_t>(intact), Ints(f, last + "/bonds").size() / 2);
  const std::vector<int> first_state = Ints(f, "/snapshots/000000/bond_state");
  EXPECT_EQ(std::count(first_state.begin(), first_state.end(), 0), static_cast<long>(state.size()))
      << "all bonds intact at t = 0";
  // The top plate moves down during the first compression: some snapshot is below the start.
  EXPECT_LT(Attribute(f, "/snapshots/000001", "top_plate_z_m"), Attribute(f, "/snapshots/000000", "top_plate_z_m"));
  H5Fclose(f);
}

TEST_F(Snapshots, XdmfHasStableGridNamesConnectivityAndRadiiEverywhere) {
  const std::string xmf = ReadFile(dir_->File("run.xmf"));
  const std::regex collection("<Grid Name=\"([a-z]+)\" GridType=\"Collection\" CollectionType=\"Temporal\">");
  std::vector<std::string> names;
  for (std::sregex_iterator it(xmf.begin(), xmf.end(), collection), end; it != end; ++it) names.push_back((*it)[1]);
  EXPECT_EQ(names, (std::vector<std::string>{"bonds", "plates", "particles"}));
  const std::regex step("<Grid Name=\"([a-z]+)\" GridType=\"Uniform\">");
  std::map<std::string, int> steps;
  for (std::sregex_iterator it(xmf.begin(), xmf.end(), step), end; it != end; ++it) ++steps[(*it)[1]];
  ASSERT_EQ(steps.size(), 3u) << "every step grid is named like its collection";
  EXPECT_EQ(steps["bonds"], steps["particles"]);
  EXPECT_EQ(steps["plates"], steps["particles"]);
  std::size_t radius = 0;
  for (std::size_t at = xmf.find("Name=\"radius_m\""); at != std::string::npos; at = xmf.find("Name=\"radius_m\"", at + 1))
    ++radius;
  EXPECT_EQ(radius, static_cast<std::size_t>(3 * steps["particles"])) << "radius_m on every grid of every step";
  EXPECT_NE(xmf.find("TopologyType=\"Polyvertex\" NumberOfElements=\"" +
                     std::to_string((*summary_)["particles"].get<int>()) + "\" NodesPerElement=\"1\"><DataItem"),
            std::string::npos)
      << "poly-vertex cells with connectivity";
  for (const char* field : {"Name=\"id\"", "Name=\"velocity_m_s\"", "Name=\"force_N\"", "Name=\"bond_state\"",
                            "Name=\"intact_bonds\"", "<Time Value=\"0\"/>"})
    EXPECT_NE(xmf.find(field), std::string::npos) << field;
}

bool Available(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()) == 0; }

TEST_F(Snapshots, ParaViewRecipeDrawsSpheresOfTheirOwnSize) {
  if (!std::filesystem::exists("/usr/bin/pvbatch")) GTEST_SKIP() << "ParaView (pvbatch) is not installed";
  const std::string log = dir_->File("pvbatch.log");
  const int rc = std::system(("cd " + dir_->path() + " && /usr/bin/pvbatch " + SourcePath("docs/paraview_spheres.py") +
                              " run.xmf > " + log + " 2>&1")
                                 .c_str());
  const std::string out = ReadFile(log);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("FAIL"), std::string::npos) << out;
  EXPECT_NE(out.find("ok t = 0 s"), std::string::npos) << out;
  EXPECT_NE(out.find("ok Xdmf3ReaderS"), std::string::npos) << out;
}

TEST_F(Snapshots, MeshioReadsTheParticleTimeSeries) {
  if (!Available("/usr/bin/python3 -c 'import meshio'")) GTEST_SKIP() << "meshio is not installed";
  const std::string log = dir_->File("meshio.log");
  const std::string script =
      "import meshio\n"
      "with meshio.xdmf.TimeSeriesReader('run.xmf') as r:\n"
      "    points, cells = r.read_points_cells()\n"
      "    print('points', len(points), 'cells', sum(len(c.data) for c in cells), cells[0].type)\n"
      "    for k in range(r.num_steps):\n"
      "        t, pd, cd = r.read_data(k)\n"
      "        assert pd['radius_m'].shape == (len(points),), pd['radius_m'].shape\n"
      "        assert pd['velocity_m_s'].shape == (len(points), 3)\n"
      "    print('steps', r.num_steps, 'radius', float(pd['radius_m'].min()), float(pd['radius_m'].max()))\n";
  dir_->Write("read.py", script);
  const int rc = std::system(("cd " + dir_->path() + " && /usr/bin/python3 read.py > " + log + " 2>&1").c_str());
  const std::string out = ReadFile(log);
  ASSERT_EQ(rc, 0) << out;
  const std::string n = std::to_string((*summary_)["particles"].get<int>());
  EXPECT_NE(out.find("points " + n + " cells " + n + " vertex"), std::string::npos) << out;
}

}  // namespace
}  // namespace pelletcal::testing
