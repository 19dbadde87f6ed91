#include "hdf5_output.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "common.h"
#include "hdf5_stamp.h"
#include "xdmf.h"

namespace pelletcal::cli {
namespace {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id_ < 0) throw std::runtime_error("HDF5: cannot " + what);
  }
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  // Closes now and reports failure (for the file, where closing flushes the data).
  void Close(const std::string& what) {
    const herr_t status = close_(id_);
    id_ = -1;
    if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
}

Id CreateGroup(hid_t parent, const std::string& name) {
  return Id(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
            "create group '" + name + "'");
}

void WriteScalarAttribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                          const void* value) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace");
  Id attribute(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               "create attribute '" + name + "'");
  Check(H5Awrite(attribute.get(), memory_type, value), "write attribute '" + name + "'");
}

void WriteAttribute(hid_t object, const std::string& name, double value) {
  WriteScalarAttribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}
void WriteAttribute(hid_t object, const std::string& name, std::int64_t value) {
  WriteScalarAttribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}
void WriteAttribute(hid_t object, const std::string& name, int value) {
  WriteAttribute(object, name, static_cast<std::int64_t>(value));
}
// Variable-length UTF-8, which h5py and ParaView read as text.
void WriteAttribute(hid_t object, const std::string& name, const std::string& value) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "set the string size");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set the string character set");
  const char* text = value.c_str();
  WriteScalarAttribute(object, name, type.get(), type.get(), &text);
}
void WriteAttribute(hid_t object, const std::string& name, const char* value) {
  WriteAttribute(object, name, std::string(value));
}

// A rows x cols dataset (cols == 0: one-dimensional) with a "unit" attribute.
void WriteDataset(hid_t group, const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
                  std::size_t rows, std::size_t cols, const std::string& unit) {
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  Id space(H5Screate_simple(cols == 0 ? 1 : 2, dims, nullptr), H5Sclose, "create the dataspace of '" + name + "'");
  Id dataset(H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose, "create dataset '" + name + "'");
  if (rows > 0)
    Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset '" + name + "'");
  if (!unit.empty()) WriteAttribute(dataset.get(), "unit", unit);
}

void WriteDoubles(hid_t group, const std::string& name, const std::vector<double>& v, const std::string& unit,
                  std::size_t cols = 0) {
  WriteDataset(group, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), cols ? v.size() / cols : v.size(), cols,
               unit);
}
void WriteInts(hid_t group, const std::string& name, const std::vector<int>& v, const std::string& unit,
               std::size_t cols = 0) {
  WriteDataset(group, name, H5T_STD_I32LE, H5T_NATIVE_INT, v.data(), cols ? v.size() / cols : v.size(), cols, unit);
}
void WriteFloats(hid_t group, const std::string& name, const std::vector<float>& v, const std::string& unit,
                 std::size_t cols = 0) {
  WriteDataset(group, name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, v.data(), cols ? v.size() / cols : v.size(), cols,
               unit);
}

void WriteSummary(hid_t group, const core::SimulationResult& r) {
  Id g = CreateGroup(group, "summary");
  WriteAttribute(g.get(), "status", core::RunStatusName(r.status));
  WriteAttribute(g.get(), "message", r.message);
  WriteAttribute(g.get(), "particles", r.particles);
  WriteAttribute(g.get(), "bonds_initial", r.bonds_initial);
  WriteAttribute(g.get(), "bonds_final", r.bonds_final);
  WriteAttribute(g.get(), "mean_bonds_per_particle", r.mean_bonds_per_particle);
  WriteAttribute(g.get(), "solid_fraction", r.solid_fraction);
  WriteAttribute(g.get(), "specimen_height_m", r.specimen_height_m);
  WriteAttribute(g.get(), "specimen_weight_N", r.specimen_weight_n);
  WriteAttribute(g.get(), "steps", static_cast<std::int64_t>(r.steps));
  WriteAttribute(g.get(), "time_step_s", r.time_step_s);
  WriteAttribute(g.get(), "time_step_limit", r.time_step_limit);
  WriteAttribute(g.get(), "max_overlap_ratio", r.max_overlap_ratio);
  WriteAttribute(g.get(), "wall_s", r.wall_s);
  WriteAttribute(g.get(), "particle_steps_per_s", r.particle_steps_per_s);
}

// /quasi_static: the verdict under the run's criteria, the criteria, the whole-test maxima,
// and one subgroup per segment (docs/simulate.md).
void WriteQuasiStatic(hid_t group, const core::QuasiStaticCriteria& criteria, const core::QuasiStaticEvidence& q,
                      const core::QuasiStaticVerdict& verdict) {
  Id g = CreateGroup(group, "quasi_static");
  WriteAttribute(g.get(), "pass", verdict.pass ? 1 : 0);
  WriteAttribute(g.get(), "reason", verdict.reason);
  WriteAttribute(g.get(), "max_inertial_number", criteria.max_inertial_number);
  WriteAttribute(g.get(), "max_force_imbalance", criteria.max_force_imbalance);
  WriteAttribute(g.get(), "max_kinetic_to_work", criteria.max_kinetic_to_work);
  WriteAttribute(g.get(), "kinetic_statistic", std::string(core::KineticStatisticName(criteria.kinetic_statistic)));
  WriteAttribute(g.get(), "judge_second_compression", criteria.judge_second_compression ? 1 : 0);
  for (const QuasiStaticValueInfo& v : QuasiStaticTotalsTable()) WriteAttribute(g.get(), v.name, q.*v.field);
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const core::QuasiStaticSegment& s = q.*info.field;
    Id sg = CreateGroup(g.get(), std::string(info.name));
    WriteAttribute(sg.get(), "description", std::string(info.description));
    WriteAttribute(sg.get(), "samples", s.samples);
    for (const QuasiStaticSegmentValueInfo& v : QuasiStaticSegmentValueTable())
      WriteAttribute(sg.get(), v.name, s.*v.field);
  }
}

void WriteCurve(hid_t group, const core::SimulationResult& r) {
  Id g = CreateGroup(group, "curve");
  const std::size_t n = r.curve.size();
  std::vector<double> column(n);
  auto doubles = [&](const char* name, const char* unit, double core::CurveSample::*field) {
    for (std::size_t i = 0; i < n; ++i) column[i] = r.curve[i].*field;
    WriteDoubles(g.get(), name, column, unit);
  };
  doubles("time_s", "s", &core::CurveSample::time_s);
  doubles("profile_time_s", "s", &core::CurveSample::profile_time_s);
  doubles("gap_m", "m", &core::CurveSample::gap_m);
  doubles("displacement_m", "m", &core::CurveSample::displacement_m);
  doubles("force_moving_N", "N", &core::CurveSample::force_moving_n);
  doubles("force_fixed_N", "N", &core::CurveSample::force_fixed_n);
  doubles("kinetic_energy_J", "J", &core::CurveSample::kinetic_energy_j);
  doubles("specimen_kinetic_energy_J", "J", &core::CurveSample::specimen_kinetic_energy_j);
  doubles("external_work_J", "J", &core::CurveSample::external_work_j);
  doubles("compressive_work_J", "J", &core::CurveSample::compressive_work_j);
  std::vector<int> bonds(n);
  for (std::size_t i = 0; i < n; ++i) bonds[i] = r.curve[i].intact_bonds;
  WriteInts(g.get(), "intact_bonds", bonds, "");
  // 1 on the regular grid, 0 for the second bite's extra samples (docs/dem.md "Curve sampling").
  std::vector<int> regular(n);
  for (std::size_t i = 0; i < n; ++i) regular[i] = r.curve[i].regular ? 1 : 0;
  WriteInts(g.get(), "regular", regular, "");
}

void WriteTpa(hid_t group, const SimulateInputs& inputs, const core::TpaAnalysis& tpa) {
  Id g = CreateGroup(group, "tpa");
  WriteAttribute(g.get(), "ok", tpa.ok ? 1 : 0);
  WriteAttribute(g.get(), "message", tpa.message);
  WriteAttribute(g.get(), "force_signal", "force_fixed_N");
  const core::TpaAnalysisOptions analysis = core::AnalysisOptionsOf(inputs.simulation);
  WriteAttribute(g.get(), "trigger_force_N", analysis.trigger_force_n);
  WriteAttribute(g.get(), "averaging_window_s", analysis.averaging_window_s);
  WriteAttribute(g.get(), "fracturability_drop", analysis.fracturability_drop);
  WriteAttribute(g.get(), "areas", AreaConventionName(analysis.areas));
  WriteAttribute(g.get(), "trigger_position", TriggerPositionName(analysis.trigger_position));
  for (const core::MetricInfo& info : core::TpaMetricTable())
    WriteAttribute(g.get(), MetricSiKey(info), tpa.metrics.*info.field);
}

void WriteBonds(hid_t group, const core::SimulationResult& r) {
  Id g = CreateGroup(group, "bonds");
  int tension = 0, shear = 0;
  for (const core::BreakEvent& b : r.breaks) (b.mode == core::BreakMode::kShear ? shear : tension)++;
  WriteAttribute(g.get(), "bonds_initial", r.bonds_initial);
  WriteAttribute(g.get(), "bonds_final", r.bonds_final);
  WriteAttribute(g.get(), "broken_tension", tension);
  WriteAttribute(g.get(), "broken_shear", shear);
  WriteAttribute(g.get(), "mean_bonds_per_particle", r.mean_bonds_per_particle);
  std::vector<double> history;
  history.reserve(2 * r.curve.size());
  for (const core::CurveSample& s : r.curve) {
    history.push_back(s.time_s);
    history.push_back(s.intact_bonds);
  }
  WriteDoubles(g.get(), "history", history, "", 2);
  Id dataset(H5Dopen2(g.get(), "history", H5P_DEFAULT), H5Dclose, "open dataset 'history'");
  WriteAttribute(dataset.get(), "columns", "time_s,intact_bonds");
}

void WriteBreaks(hid_t group, const core::SimulationResult& r) {
  Id g = CreateGroup(group, "breaks");
  const std::size_t n = r.breaks.size();
  std::vector<double> time(n), position(3 * n);
  std::vector<int> a(n), b(n);
  std::vector<std::int8_t> mode(n);
  for (std::size_t i = 0; i < n; ++i) {
    const core::BreakEvent& e = r.breaks[i];
    time[i] = e.time_s;
    position[3 * i] = e.x_m;
    position[3 * i + 1] = e.y_m;
    position[3 * i + 2] = e.z_m;
    mode[i] = e.mode == core::BreakMode::kShear ? 1 : 0;
    a[i] = e.particle_a;
    b[i] = e.particle_b;
  }
  WriteDoubles(g.get(), "time_s", time, "s");
  WriteDoubles(g.get(), "position_m", position, "m", 3);
  WriteInts(g.get(), "particle_a", a, "");
  WriteInts(g.get(), "particle_b", b, "");
  // An HDF5 enum keeps the mode names with the data (h5py reads them via check_enum_dtype).
  Id type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose, "create the break mode enum");
  const std::int8_t tension = 0, shear = 1;
  Check(H5Tenum_insert(type.get(), "tension", &tension), "define the break mode enum");
  Check(H5Tenum_insert(type.get(), "shear", &shear), "define the break mode enum");
  WriteDataset(g.get(), "mode", type.get(), type.get(), mode.data(), n, 0, "");
}

// Snapshots for viewing (docs/simulate.md "Snapshots and ParaView"). Shared by every step:
// particle_id (the poly-vertex connectivity), bond_pairs (every bond of the first snapshot),
// plate_quads and plate_radius_m; per step: the particle state, the state of every bond and
// the plate corners.
void WriteSnapshots(hid_t group, const SimulateInputs& inputs, const core::SimulationResult& r) {
  if (r.snapshots.empty()) return;
  Id g = CreateGroup(group, "snapshots");
  const SnapshotLayout layout = SnapshotLayoutOf(r);
  const std::size_t n = layout.particles;
  std::vector<int> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<int>(i);
  WriteInts(g.get(), "particle_id", ids, "");
  WriteInts(g.get(), "bond_pairs", layout.bond_pairs, "", 2);
  WriteInts(g.get(), "plate_quads", {0, 1, 2, 3, 4, 5, 6, 7}, "", 4);
  WriteFloats(g.get(), "plate_radius_m", std::vector<float>(8, 0.0f), "m");
  WriteAttribute(g.get(), "count", static_cast<std::int64_t>(r.snapshots.size()));
  WriteAttribute(g.get(), "plate_half_width_m", layout.plate_half_width_m);

  // Bond state per bond of bond_pairs: 0 intact, 1 broken in tension, 2 broken in shear.
  std::map<std::pair<int, int>, std::pair<double, int>> broken;  // pair -> (time, state)
  for (const core::BreakEvent& b : r.breaks)
    broken[std::minmax(b.particle_a, b.particle_b)] = {b.time_s, b.mode == core::BreakMode::kShear ? 2 : 1};
  for (std::size_t s = 0; s < r.snapshots.size(); ++s) {
    const core::Snapshot& snap = r.snapshots[s];
    Id sg = CreateGroup(g.get(), SnapshotName(s));
    WriteAttribute(sg.get(), "time_s", snap.time_s);
    WriteAttribute(sg.get(), "bottom_plate_z_m", snap.bottom_plate_z_m);
    WriteAttribute(sg.get(), "top_plate_z_m", snap.top_plate_z_m);
    WriteFloats(sg.get(), "position_m", snap.xyz_m, "m", 3);
    // Engines may omit radii for a monodisperse pellet; then every particle has the mean.
    std::vector<float> radius = snap.radius_m;
    const bool exact = radius.size() == n;
    if (!exact) radius.assign(n, static_cast<float>(inputs.simulation.pellet.particle_radius_m));
    WriteFloats(sg.get(), "radius_m", radius, "m");
    Id rd(H5Dopen2(sg.get(), "radius_m", H5P_DEFAULT), H5Dclose, "open dataset 'radius_m'");
    WriteAttribute(rd.get(), "is_mean_radius", exact ? 0 : 1);
    std::vector<float> velocity = snap.velocity_m_s, force = snap.force_n;
    velocity.resize(3 * n, 0.0f);
    force.resize(3 * n, 0.0f);
    WriteFloats(sg.get(), "velocity_m_s", velocity, "m/s", 3);
    WriteFloats(sg.get(), "force_N", force, "N", 3);
    WriteInts(sg.get(), "bonds", snap.bond_pairs, "", 2);
    std::set<std::pair<int, int>> intact;
    std::vector<int> intact_per_particle(n, 0);
    for (std::size_t k = 0; k + 1 < snap.bond_pairs.size(); k += 2) {
      intact.insert(std::minmax(snap.bond_pairs[k], snap.bond_pairs[k + 1]));
      for (int end : {snap.bond_pairs[k], snap.bond_pairs[k + 1]})
        if (end >= 0 && static_cast<std::size_t>(end) < n) ++intact_per_particle[static_cast<std::size_t>(end)];
    }
    WriteInts(sg.get(), "intact_bonds", intact_per_particle, "");
    std::vector<int> state;
    for (std::size_t k = 0; k + 1 < layout.bond_pairs.size(); k += 2) {
      const auto pair = std::minmax(layout.bond_pairs[k], layout.bond_pairs[k + 1]);
      const auto it = broken.find(pair);
      state.push_back(intact.count(pair) ? 0 : it != broken.end() && it->second.first <= snap.time_s ? it->second.second : 1);
    }
    WriteInts(sg.get(), "bond_state", state, "");
    std::vector<float> corners;
    for (double z : {snap.bottom_plate_z_m, snap.top_plate_z_m})
      for (const auto& [sx, sy] : {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}}) {
        corners.push_back(static_cast<float>(layout.centre_x_m + sx * layout.plate_half_width_m));
        corners.push_back(static_cast<float>(layout.centre_y_m + sy * layout.plate_half_width_m));
        corners.push_back(static_cast<float>(z));
      }
    WriteFloats(sg.get(), "plate_corners_m", corners, "m", 3);
  }
}

void FsyncPath(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw UserError("cannot write '" + path + "': " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool flushed = std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok || !flushed) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace

void WriteSimulationGroup(hid_t group, const SimulateInputs& inputs, const core::SimulationResult& result) {
  WriteAttribute(group, "program_version", kProgramVersion);
  WriteAttribute(group, "config_toml", SimulateInputsToToml(inputs));
  WriteAttribute(group, "config_json", SimulateInputsToJson(inputs).dump());
  for (const Setting& s : FlattenSimulateInputs(inputs))
    std::visit([&](const auto& v) { WriteAttribute(group, s.key, v); }, s.value);
  WriteSummary(group, result);
  WriteQuasiStatic(group, inputs.simulation.quasi_static, result.quasi_static, result.quasi_static_verdict);
  WriteCurve(group, result);
  WriteTpa(group, inputs, result.tpa);
  WriteBonds(group, result);
  WriteBreaks(group, result);
  WriteSnapshots(group, inputs, result);
}

std::string XdmfPathFor(const std::string& h5_path) {
  return std::filesystem::path(h5_path).replace_extension(".xmf").string();
}

bool WriteSimulationFile(const std::string& path, const SimulateInputs& inputs, const core::SimulationResult& result,
                         bool (*interrupted)()) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // failures become exceptions with our message
  const std::string tmp = TemporaryPathFor(path);
  const bool with_xdmf = !result.snapshots.empty();
  const std::string xmf = XdmfPathFor(path);
  const std::string xmf_tmp = with_xdmf ? TemporaryPathFor(xmf) : "";
  auto cleanup = [&] {
    std::remove(tmp.c_str());
    if (with_xdmf) std::remove(xmf_tmp.c_str());
  };
  try {
    Id fcpl(StampedFileCreationProperties(), H5Pclose, "create file properties");
    const hid_t file_id = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT);
    if (file_id < 0) {
      const std::string parent = std::filesystem::path(path).parent_path().string();
      throw UserError("cannot create HDF5 file '" + path + "'" +
                      (parent.empty() || std::filesystem::is_directory(parent) ? "" : ": no directory '" + parent + "'"));
    }
    Id file(file_id, H5Fclose, "create '" + path + "'");
    WriteSimulationGroup(file.get(), inputs, result);
    file.Close("write '" + path + "'");
    StampHdf5File(tmp);
    FsyncPath(tmp);
    if (with_xdmf)
      WriteTextFile(xmf_tmp, SnapshotsXdmf(std::filesystem::path(path).filename().string(), "/", result));
    if (interrupted != nullptr && interrupted()) {
      cleanup();
      return false;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw UserError("cannot rename the temporary file to '" + path + "': " + std::strerror(errno));
    if (with_xdmf && std::rename(xmf_tmp.c_str(), xmf.c_str()) != 0)
      throw UserError("cannot rename the temporary file to '" + xmf + "': " + std::strerror(errno));
  } catch (...) {
    cleanup();
    throw;
  }
  return true;
}

const std::vector<QuasiStaticSegmentValueInfo>& QuasiStaticSegmentValueTable() {
  static const std::vector<QuasiStaticSegmentValueInfo> table = {
      {"peak_force_N", &core::QuasiStaticSegment::peak_force_n},
      {"reference_force_N", &core::QuasiStaticSegment::reference_force_n},
      {"kinetic_to_work_max", &core::QuasiStaticSegment::kinetic_to_work_max},
      {"kinetic_to_work_mean", &core::QuasiStaticSegment::kinetic_to_work_mean},
      {"force_imbalance_max", &core::QuasiStaticSegment::force_imbalance_max},
      {"inertial_number", &core::QuasiStaticSegment::inertial_number},
  };
  return table;
}

const std::vector<QuasiStaticValueInfo>& QuasiStaticTotalsTable() {
  static const std::vector<QuasiStaticValueInfo> table = {
      {"kinetic_to_work_max", &core::QuasiStaticEvidence::kinetic_to_work_max},
      {"force_imbalance_max", &core::QuasiStaticEvidence::force_imbalance_max},
      {"inertial_number_max", &core::QuasiStaticEvidence::inertial_number_max},
  };
  return table;
}

}  // namespace pelletcal::cli
