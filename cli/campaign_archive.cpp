#include "campaign_archive.h"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <utility>

#include "common.h"
#include "hdf5_output.h"
#include "hdf5_stamp.h"

namespace pelletcal::cli {
namespace {

// Closes an HDF5 identifier with the matching function.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

bool ReadDoubleAttribute(hid_t object, const char* name, double* value) {
  if (H5Aexists(object, name) <= 0) return false;
  Handle a(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  return a.valid() && H5Aread(a.get(), H5T_NATIVE_DOUBLE, value) >= 0;
}

bool ReadStringAttribute(hid_t object, const char* name, std::string* value) {
  if (H5Aexists(object, name) <= 0) return false;
  Handle a(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tis_variable_str(type.get()) > 0) {
    // Read with the stored type itself: a UTF-8 string does not convert to the ASCII C type.
    char* text = nullptr;
    if (H5Aread(a.get(), type.get(), &text) < 0) return false;
    *value = text ? text : "";
    H5free_memory(text);
    return true;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string buffer(size, '\0');
  if (H5Aread(a.get(), type.get(), buffer.data()) < 0) return false;
  *value = buffer.c_str();
  return true;
}

std::vector<double> ReadVector(hid_t file, const char* path) {
  std::vector<double> values;
  if (H5Lexists(file, path, H5P_DEFAULT) <= 0) return values;
  Handle d(H5Dopen2(file, path, H5P_DEFAULT), H5Dclose);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0) return values;
  values.resize(static_cast<std::size_t>(n));
  if (H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) values.clear();
  return values;
}

void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* text = value.c_str();
  if (!a.valid() || H5Awrite(a.get(), type.get(), &text) < 0)
    throw std::runtime_error("cannot write HDF5 attribute '" + name + "'");
}

// The quasi-static evidence as campaign metrics (RunRecord::metrics_si, docs/simulate.md):
// "qs_pass" (0/1, the run configuration's quasi_static criteria), the whole-test maxima "qs_<name>" (qs_inertial_number_max,
// qs_force_imbalance_max, qs_kinetic_to_work_max) and per segment "qs_<segment>_<name>"
// (qs_after_peak_kinetic_to_work_max, qs_second_compression_samples, ...), the names of the
// run file's /quasi_static group. The same function fills a fresh and a resumed record.
void AddQuasiStaticMetrics(const core::QuasiStaticEvidence& q, bool pass, std::map<std::string, double>* metrics) {
  (*metrics)["qs_pass"] = pass ? 1.0 : 0.0;
  for (const QuasiStaticValueInfo& v : QuasiStaticTotalsTable()) (*metrics)[std::string("qs_") + v.name] = q.*v.field;
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const core::QuasiStaticSegment& s = q.*info.field;
    const std::string prefix = "qs_" + std::string(info.name) + "_";
    (*metrics)[prefix + "samples"] = s.samples;
    for (const QuasiStaticSegmentValueInfo& v : QuasiStaticSegmentValueTable()) (*metrics)[prefix + v.name] = s.*v.field;
  }
}

// The evidence written by WriteSimulationGroup into /quasi_static. A file without the group (or
// a value) reads back as a run without evidence (NaN, 0 samples), which fails the check.
core::QuasiStaticEvidence ReadQuasiStatic(hid_t file) {
  core::QuasiStaticEvidence q;
  if (H5Lexists(file, "quasi_static", H5P_DEFAULT) <= 0) return q;
  Handle g(H5Gopen2(file, "quasi_static", H5P_DEFAULT), H5Gclose);
  if (!g.valid()) return q;
  for (const QuasiStaticValueInfo& v : QuasiStaticTotalsTable()) ReadDoubleAttribute(g.get(), v.name, &(q.*v.field));
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const std::string name(info.name);
    if (H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) <= 0) continue;
    Handle sg(H5Gopen2(g.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!sg.valid()) continue;
    core::QuasiStaticSegment& s = q.*info.field;
    double samples = 0.0;  // an integer attribute; reading it as double converts
    ReadDoubleAttribute(sg.get(), "samples", &samples);
    s.samples = static_cast<int>(samples);
    for (const QuasiStaticSegmentValueInfo& v : QuasiStaticSegmentValueTable())
      ReadDoubleAttribute(sg.get(), v.name, &(s.*v.field));
  }
  return q;
}

}  // namespace

std::mutex& HdfMutex() {
  static std::mutex mutex;
  return mutex;
}

std::string HashText(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

std::string JournalDirFor(const std::string& archive_path) { return archive_path + ".runs"; }

// Silences HDF5's own error stack printing for a scope: failures are reported by pelletcal.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

RunRecord RecordFromResult(const std::string& key, const std::string& file, const core::SimulationResult& result) {
  RunRecord record;
  record.key = key;
  record.file = file;
  record.ok = result.status == core::RunStatus::kCompleted && result.tpa.ok;
  record.message = result.status != core::RunStatus::kCompleted ? result.message : result.tpa.message;
  for (const core::MetricInfo& info : core::TpaMetricTable())
    record.metrics_si[std::string(info.name)] = result.tpa.metrics.*info.field;
  AddQuasiStaticMetrics(result.quasi_static, result.quasi_static_verdict.pass, &record.metrics_si);
  record.metrics_si["solid_fraction"] = result.solid_fraction;
  record.metrics_si["bonds_per_particle"] = result.mean_bonds_per_particle;
  for (const auto& s : result.curve) {
    record.displacement_m.push_back(s.displacement_m);
    record.force_n.push_back(s.force_fixed_n);
  }
  record.wall_s = result.wall_s;
  return record;
}

RunRecord StoreRun(const std::string& path, const std::string& key, const SimulateInputs& inputs,
                   const core::SimulationResult& result) {
  {
    std::lock_guard<std::mutex> lock(HdfMutex());
    WriteSimulationFile(path, inputs, result);
  }
  return RecordFromResult(key, path, result);
}

bool LoadRun(const std::string& path, const std::string& key, const core::QuasiStaticCriteria& criteria,
             RunRecord* record) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  QuietHdf5 quiet;  // an unreadable file is reported by the return value
  // A run file whose stamp does not match (or has none) never reaches libhdf5: it is
  // unreadable, and the campaign simulates the run again.
  if (CheckHdf5Stamp(path) != StampState::kValid) return false;
  bool ok = false;
  {
    Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (file.valid() && H5Lexists(file.get(), "tpa", H5P_DEFAULT) > 0 &&
        H5Lexists(file.get(), "summary", H5P_DEFAULT) > 0) {
      Handle tpa(H5Gopen2(file.get(), "tpa", H5P_DEFAULT), H5Gclose);
      Handle summary(H5Gopen2(file.get(), "summary", H5P_DEFAULT), H5Gclose);
      RunRecord r;
      r.key = key;
      r.file = path;
      r.resumed = true;
      std::string status, message, tpa_message;
      double tpa_ok = 0.0;
      ReadStringAttribute(summary.get(), "status", &status);
      ReadStringAttribute(summary.get(), "message", &message);
      ReadStringAttribute(tpa.get(), "message", &tpa_message);
      {
        // "ok" is an integer attribute; reading it as double converts.
        ReadDoubleAttribute(tpa.get(), "ok", &tpa_ok);
      }
      ReadDoubleAttribute(summary.get(), "wall_s", &r.wall_s);
      for (const auto& [metric, attribute] : {std::pair<const char*, const char*>{"solid_fraction", "solid_fraction"},
                                              {"bonds_per_particle", "mean_bonds_per_particle"}}) {
        double v = std::nan("");
        ReadDoubleAttribute(summary.get(), attribute, &v);
        r.metrics_si[metric] = v;
      }
      for (const core::MetricInfo& info : core::TpaMetricTable()) {
        double v = std::nan("");
        ReadDoubleAttribute(tpa.get(), MetricSiKey(info).c_str(), &v);
        r.metrics_si[std::string(info.name)] = v;
      }
      const core::QuasiStaticEvidence evidence = ReadQuasiStatic(file.get());
      AddQuasiStaticMetrics(evidence, core::CheckQuasiStatic(evidence, criteria).pass, &r.metrics_si);
      r.displacement_m = ReadVector(file.get(), "curve/displacement_m");
      r.force_n = ReadVector(file.get(), "curve/force_fixed_N");
      r.ok = status == core::RunStatusName(core::RunStatus::kCompleted) && tpa_ok != 0.0;
      r.message = r.ok ? tpa_message : (message.empty() ? tpa_message : message);
      *record = std::move(r);
      ok = !status.empty();
    }
  }
  return ok;
}

namespace {
// ClassifyHdf5File without taking HdfMutex (the caller holds it).
Hdf5FileRole ClassifyLocked(const std::string& path) {
  QuietHdf5 quiet;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Hdf5FileRole::kNotHdf5;
  switch (CheckHdf5Stamp(path)) {
    case StampState::kMismatch: return Hdf5FileRole::kCorruptStamped;
    case StampState::kMissing:
      // Only the signature is looked for: the library never parses an unstamped file.
      return H5Fis_hdf5(path.c_str()) > 0 ? Hdf5FileRole::kForeignHdf5 : Hdf5FileRole::kNotHdf5;
    case StampState::kValid: break;
  }
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return Hdf5FileRole::kNotHdf5;
  auto has_attribute = [&](const char* name) { return H5Aexists(file.get(), name) > 0; };
  auto has_group = [&](const char* name) {
    if (H5Lexists(file.get(), name, H5P_DEFAULT) <= 0) return false;
    Handle group(H5Gopen2(file.get(), name, H5P_DEFAULT), H5Gclose);
    return group.valid();
  };
  if (!has_attribute("program_version")) return Hdf5FileRole::kForeignHdf5;
  if (has_attribute("campaign_toml") && has_attribute("decisions_json") && has_group("runs"))
    return Hdf5FileRole::kCampaignArchive;
  if (has_attribute("config_toml") && has_group("summary")) return Hdf5FileRole::kRunFile;
  return Hdf5FileRole::kForeignHdf5;
}
}  // namespace

Hdf5FileRole ClassifyHdf5File(const std::string& path) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  return ClassifyLocked(path);
}

nlohmann::json ReadArchiveDecisions(const std::string& path) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  QuietHdf5 quiet;
  if (!std::filesystem::exists(path) || ClassifyLocked(path) != Hdf5FileRole::kCampaignArchive)
    return nlohmann::json::object();
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  std::string text;
  if (!file.valid() || !ReadStringAttribute(file.get(), "decisions_json", &text)) return nlohmann::json::object();
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  return j.is_object() ? j : nlohmann::json::object();
}

void WriteArchive(const std::string& path, const ArchiveContents& contents) {
  std::lock_guard<std::mutex> lock(HdfMutex());
  QuietHdf5 quiet;
  const std::string tmp = TemporaryPathFor(path);
  try {
    {
      Handle fcpl(StampedFileCreationProperties(), H5Pclose);
      Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
      if (!file.valid()) throw std::runtime_error("cannot create '" + tmp + "'");
      WriteStringAttribute(file.get(), "program_version", kProgramVersion);
      WriteStringAttribute(file.get(), "campaign_toml", contents.campaign_toml);
      WriteStringAttribute(file.get(), "measurements_csv", contents.measurements_csv);
      WriteStringAttribute(file.get(), "command_line", contents.command_line);
      WriteStringAttribute(file.get(), "decisions_json", contents.decisions.dump(1));
      Handle runs(H5Gcreate2(file.get(), "runs", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      std::set<std::string> keys;
      for (const RunRecord& r : contents.runs) {
        if (!keys.insert(r.key).second) continue;  // the same run listed twice
        Handle src(H5Fopen(r.file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
        if (!src.valid()) throw std::runtime_error("cannot open run file '" + r.file + "'");
        if (H5Ocopy(src.get(), "/", runs.get(), r.key.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
          throw std::runtime_error("cannot copy run '" + r.key + "' into the archive");
      }
      // Carry over the runs of earlier invocations that this one did not redo.
      if (std::filesystem::exists(path) && ClassifyLocked(path) == Hdf5FileRole::kCampaignArchive) {
        Handle old(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
        if (old.valid() && H5Lexists(old.get(), "runs", H5P_DEFAULT) > 0) {
          Handle old_runs(H5Gopen2(old.get(), "runs", H5P_DEFAULT), H5Gclose);
          H5G_info_t info;
          H5Gget_info(old_runs.get(), &info);
          for (hsize_t i = 0; i < info.nlinks; ++i) {
            char name[256];
            if (H5Lget_name_by_idx(old_runs.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT) < 0)
              continue;
            if (keys.count(name)) continue;
            if (H5Ocopy(old_runs.get(), name, runs.get(), name, H5P_DEFAULT, H5P_DEFAULT) >= 0) keys.insert(name);
          }
        }
      }
      TestStopPoint("archive");
      H5Fflush(file.get(), H5F_SCOPE_GLOBAL);
    }
    StampHdf5File(tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename archive to '" + path + "'");
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

}  // namespace pelletcal::cli
