// pelletcal simulate: one DEM double-compression TPA run from a TOML configuration.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "common.h"
#include "hdf5_output.h"
#include "pelletcal/core/simulate.h"
#include "plot_svg.h"
#include "sim_config.h"

namespace pelletcal::cli {
namespace {

struct SimulateOptions {
  std::string config;
  std::vector<std::string> sets;
  Format format = Format::kTable;
  std::string output_h5, curve_csv, plot;
  bool print_config = false;
};

// Percent and remaining time on one stderr line, redrawn in place; only on a terminal.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void Update(double fraction) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::string eta = "--";
    if (fraction > 0.005) eta = Duration(elapsed * (1.0 - fraction) / fraction);
    std::fprintf(stderr, "\rsimulate: %3.0f%%  elapsed %s  ETA %s   ", 100.0 * fraction, Duration(elapsed).c_str(),
                 eta.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void Clear() {
    if (drawn_) std::fprintf(stderr, "\r%60s\r", "");
    drawn_ = false;
  }

 private:
  static std::string Duration(double s) {
    char buffer[32];
    const long total = std::lround(s);
    if (total >= 3600) std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", total / 3600, (total / 60) % 60);
    else std::snprintf(buffer, sizeof buffer, "%ldm%02lds", total / 60, total % 60);
    return buffer;
  }
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
};

void CheckOutputDirectory(const std::string& path, const char* flag) {
  if (path.empty()) return;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw UserError(std::string(flag) + " " + path + ": no directory '" + parent.string() + "'");
  if (std::filesystem::is_directory(path, ec)) throw UserError(std::string(flag) + " " + path + ": is a directory");
}

std::string CurveCsv(const core::SimulationResult& r) {
  std::ostringstream out;
  out << "time_s,gap_m,displacement_m,force_moving_N,force_fixed_N,intact_bonds,kinetic_energy_J,external_work_J\n";
  for (const core::CurveSample& s : r.curve) {
    out << ShortestNumber(s.time_s) << "," << ShortestNumber(s.gap_m) << "," << ShortestNumber(s.displacement_m)
        << "," << ShortestNumber(s.force_moving_n) << "," << ShortestNumber(s.force_fixed_n) << "," << s.intact_bonds
        << "," << ShortestNumber(s.kinetic_energy_j) << "," << ShortestNumber(s.external_work_j) << "\n";
  }
  return out.str();
}

std::string CurvePlotSvg(const SimulateInputs& in, const core::SimulationResult& r) {
  PlotSeries fixed, moving;
  fixed.label = "stationary plate (measured)";
  moving.label = "moving plate";
  moving.color = "#ff7f0e";
  moving.stroke_width_px = 1.0;
  for (const core::CurveSample& s : r.curve) {
    fixed.x.push_back(s.displacement_m * 1e3);
    fixed.y.push_back(s.force_fixed_n);
    moving.x.push_back(s.displacement_m * 1e3);
    moving.y.push_back(s.force_moving_n);
  }
  std::vector<PlotMarker> markers;
  if (r.tpa.ok && !r.curve.empty()) {
    std::size_t peak = 0;
    for (std::size_t i = 1; i < r.curve.size(); ++i)
      if (r.curve[i].force_fixed_n > r.curve[peak].force_fixed_n) peak = i;
    markers.push_back({r.curve[peak].displacement_m * 1e3, r.curve[peak].force_fixed_n,
                       "hardness " + FormatNumber(r.tpa.metrics.hardness_n, 4) + " N"});
  }
  PlotOptions o;
  o.title = "Simulated TPA: " + std::filesystem::path(in.source).filename().string() + " (" +
            std::to_string(r.particles) + " particles)";
  o.x_label = "displacement (mm)";
  o.y_label = "force (N)";
  return LinePlotSvg({moving, fixed}, markers, o);
}

std::pair<int, int> BreakCounts(const core::SimulationResult& r) {
  int tension = 0, shear = 0;
  for (const core::BreakEvent& b : r.breaks) (b.mode == core::BreakMode::kShear ? shear : tension)++;
  return {tension, shear};
}

// The quasi-static evidence with the names of the run file's /quasi_static group.
nlohmann::json QuasiStaticJson(const core::QuasiStaticEvidence& q, const core::QuasiStaticCriteria& criteria,
                               const core::QuasiStaticVerdict& verdict) {
  nlohmann::json j = nlohmann::json::object();
  j["pass"] = verdict.pass;
  j["reason"] = verdict.reason;
  j["criteria"] = {{"max_inertial_number", criteria.max_inertial_number},
                   {"max_force_imbalance", criteria.max_force_imbalance},
                   {"max_kinetic_to_work", criteria.max_kinetic_to_work},
                   {"kinetic_statistic", core::KineticStatisticName(criteria.kinetic_statistic)},
                   {"judge_second_compression", criteria.judge_second_compression}};
  for (const QuasiStaticValueInfo& v : QuasiStaticTotalsTable()) j[v.name] = FiniteOrNull(q.*v.field);
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const core::QuasiStaticSegment& s = q.*info.field;
    nlohmann::json seg = {{"samples", s.samples}};
    for (const QuasiStaticSegmentValueInfo& v : QuasiStaticSegmentValueTable()) seg[v.name] = FiniteOrNull(s.*v.field);
    j[std::string(info.name)] = seg;
  }
  return j;
}

nlohmann::json ResultJson(const SimulateOptions& o, const SimulateInputs& in, const core::SimulationResult& r) {
  const auto [tension, shear] = BreakCounts(r);
  nlohmann::json j = nlohmann::json::object();
  j["program_version"] = kProgramVersion;
  j["config_file"] = o.config;
  j["status"] = core::RunStatusName(r.status);
  j["message"] = r.message;
  j["particles"] = r.particles;
  j["bonds_initial"] = r.bonds_initial;
  j["bonds_final"] = r.bonds_final;
  j["bonds_broken_tension"] = tension;
  j["bonds_broken_shear"] = shear;
  j["mean_bonds_per_particle"] = r.mean_bonds_per_particle;
  j["solid_fraction"] = r.solid_fraction;
  j["specimen_height_m"] = r.specimen_height_m;
  j["steps"] = r.steps;
  j["time_step_s"] = r.time_step_s;
  j["wall_s"] = r.wall_s;
  j["particle_steps_per_s"] = r.particle_steps_per_s;
  j["curve_samples"] = r.curve.size();
  j["snapshots"] = r.snapshots.size();
  j["tpa"] = TpaAnalysisToJson(r.tpa);
  j["quasi_static"] = QuasiStaticJson(r.quasi_static, in.simulation.quasi_static, r.quasi_static_verdict);
  j["config"] = SimulateInputsToJson(in);
  auto path_or_null = [](const std::string& p) { return p.empty() ? nlohmann::json(nullptr) : nlohmann::json(p); };
  j["outputs"] = {{"hdf5", path_or_null(o.output_h5)},
                  {"xdmf", path_or_null(!o.output_h5.empty() && !r.snapshots.empty() ? XdmfPathFor(o.output_h5) : "")},
                  {"curve_csv", path_or_null(o.curve_csv)},
                  {"plot", path_or_null(o.plot)}};
  return j;
}

std::string Row(const std::string& name, const std::string& value) {
  return name + std::string(name.size() < 28 ? 28 - name.size() : 1, ' ') + value + "\n";
}

std::string ResultTable(const SimulateOptions& o, const core::SimulationResult& r) {
  const auto [tension, shear] = BreakCounts(r);
  std::ostringstream out;
  out << "pelletcal simulate " << o.config << "\n";
  out << Row("particles", std::to_string(r.particles) + " (solid fraction " + FormatNumber(r.solid_fraction, 4) +
                              ", height " + FormatNumber(r.specimen_height_m * 1e3, 4) + " mm)");
  out << Row("bonds", std::to_string(r.bonds_initial) + " -> " + std::to_string(r.bonds_final) + " (" +
                          std::to_string(tension) + " tension, " + std::to_string(shear) + " shear breaks; " +
                          FormatNumber(r.mean_bonds_per_particle, 3) + " per particle)");
  out << Row("steps", std::to_string(r.steps) + " x " + FormatNumber(r.time_step_s, 4) + " s");
  out << Row("wall time", FormatNumber(r.wall_s, 3) + " s (" + FormatNumber(r.particle_steps_per_s, 3) +
                              " particle steps/s)");
  const core::QuasiStaticVerdict& verdict = r.quasi_static_verdict;
  out << Row("quasi-static", std::string(verdict.pass ? "pass: " : "FAIL: ") + verdict.reason);
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const core::QuasiStaticSegment& s = r.quasi_static.*info.field;
    std::string label = "  " + std::string(info.name);  // "  before peak", ...
    for (char& c : label) c = c == '_' ? ' ' : c;
    out << Row(label,
               s.samples == 0 ? std::string("no samples")
                              : "KE/work " + FormatNumber(s.kinetic_to_work_max, 3) + ", force imbalance " +
                                    FormatNumber(s.force_imbalance_max, 3) + ", inertial number " +
                                    FormatNumber(s.inertial_number, 3));
  }
  out << "\n";
  if (!r.tpa.ok) out << "TPA analysis failed: " << r.tpa.message << "\n";
  for (const core::MetricInfo& info : core::TpaMetricTable()) {
    const double v = r.tpa.metrics.*info.field * info.report_scale;
    out << Row(MetricReportKey(info), std::isfinite(v) ? FormatNumber(v) : "none");
  }
  return out.str();
}

int RunSimulate(const SimulateOptions& o) {
  const SimulateInputs inputs = LoadSimulateConfig(o.config, o.sets);
  if (o.print_config) {
    std::cout << (o.format == Format::kJson ? SimulateInputsToJson(inputs).dump(2) + "\n"
                                            : SimulateInputsToToml(inputs));
    return 0;
  }
  CheckOutputDirectory(o.output_h5, "-o");
  CheckOutputDirectory(o.curve_csv, "--curve-csv");
  CheckOutputDirectory(o.plot, "--plot");

  InterruptGuard interrupt_guard;
  Progress progress(StderrIsTerminal());
  core::RunCallbacks callbacks;
  callbacks.on_progress = [&progress](double fraction) { progress.Update(fraction); };
  callbacks.should_cancel = [] { return InterruptRequested(); };
  core::SimulationResult result = core::RunTpaSimulation(inputs.simulation, callbacks);
  progress.Clear();

  if (result.status == core::RunStatus::kCancelled || InterruptRequested()) {
    std::cerr << "pelletcal: interrupted; no output written\n";
    return 130;
  }
  if (result.status == core::RunStatus::kInvalidConfig)
    throw UserError(o.config + ": invalid configuration: " + result.message);
  if (result.status != core::RunStatus::kCompleted)
    throw std::runtime_error("simulation " + core::RunStatusName(result.status) + ": " + result.message);

  if (!result.tpa.ok) std::cerr << "pelletcal: warning: TPA analysis of the simulated curve failed: " << result.tpa.message << "\n";
  else if (result.tpa.message != "ok") std::cerr << "pelletcal: warning: simulated curve: " << result.tpa.message << "\n";

  if (!o.output_h5.empty() && !WriteSimulationFile(o.output_h5, inputs, result, InterruptRequested)) {
    std::cerr << "pelletcal: interrupted; no output written\n";
    return 130;
  }
  if (!o.curve_csv.empty()) WriteFileAtomic(o.curve_csv, CurveCsv(result));
  if (!o.plot.empty()) WriteFileAtomic(o.plot, CurvePlotSvg(inputs, result));

  if (o.format == Format::kJson) std::cout << ResultJson(o, inputs, result).dump(2) << "\n";
  else std::cout << ResultTable(o, result);
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Run one DEM double-compression TPA of a bonded-particle pellet from a TOML configuration");
  cmd->add_option("--config", options->config, "Configuration file (TOML; keys in docs/simulate.md)")->required();
  cmd->add_option("--set", options->sets, "Override one key: section.key=value (repeatable), e.g. --set tpa.strain=0.3");
  AddFormatOption(cmd, &options->format, /*allow_csv=*/false, /*allow_md=*/false);
  cmd->add_option("-o,--output", options->output_h5, "Write the run to this HDF5 file (plus an .xmf beside it for snapshots)");
  cmd->add_option("--curve-csv", options->curve_csv, "Write the force-displacement-time curve as CSV");
  cmd->add_option("--plot", options->plot, "Write a force-displacement plot (SVG)");
  cmd->add_flag("--print-config", options->print_config,
                "Print the resolved configuration (TOML, or JSON with --format json) and exit without simulating");
  cmd->callback([options] {
    const int code = RunSimulate(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace pelletcal::cli
