// pelletcal simulate: one DEM double-compression TPA run from a TOML configuration.
#include <cctype>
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
#include "progress.h"
#include "sim_config.h"

namespace pelletcal::cli {
namespace {

struct SimulateOptions {
  std::string config;
  std::vector<std::string> sets;
  Format format = Format::kTable;
  std::string output_h5, curve_csv, plot;
  bool print_config = false;
  bool force = false;
  std::string max_memory = "4G";
  Verbosity verbosity = Verbosity::kNormal;
};

// "4G", "512M", "2e9" -> bytes (K, M, G, T are powers of 1024; a bare number is bytes).
double ParseMemorySize(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  double scale = 1.0;
  std::string suffix = used == 0 ? text : text.substr(used);
  if (suffix.size() == 2 && (suffix[1] == 'B' || suffix[1] == 'b')) suffix.pop_back();
  if (suffix.size() == 1) {
    switch (std::toupper(static_cast<unsigned char>(suffix[0]))) {
      case 'K': scale = 1024.0; break;
      case 'M': scale = 1024.0 * 1024.0; break;
      case 'G': scale = 1024.0 * 1024.0 * 1024.0; break;
      case 'T': scale = 1024.0 * 1024.0 * 1024.0 * 1024.0; break;
      default: scale = 0.0;
    }
  } else if (!suffix.empty()) {
    scale = 0.0;
  }
  if (used == 0 || scale == 0.0 || !std::isfinite(value) || !(value > 0.0))
    throw UserError("--max-memory '" + text + "' must be a positive size such as 4G, 512M or 2e9 (bytes)");
  return value * scale;
}

std::string Bytes(double bytes) {
  if (bytes >= 1024.0 * 1024.0 * 1024.0) return FormatNumber(bytes / (1024.0 * 1024.0 * 1024.0), 3) + " GiB";
  return FormatNumber(bytes / (1024.0 * 1024.0), 3) + " MiB";
}

nlohmann::json EstimateJson(const core::RunCostEstimate& e, double max_memory) {
  return {{"particles", e.particles},         {"time_step_s", e.time_step_s},
          {"steps", e.steps},                 {"particle_steps", e.particle_steps},
          {"curve_samples", e.curve_samples}, {"snapshots", e.snapshots},
          {"memory_bytes", e.memory_bytes},   {"max_memory_bytes", max_memory},
          {"wall_s", e.wall_s}};
}

std::string EstimateToml(const core::RunCostEstimate& e, double max_memory) {
  std::ostringstream s;
  s << "\n# Estimated cost (before the pellet is built; limits: numerics.max_steps, numerics.max_particle_steps, "
       "--max-memory)\n"
    << "# spheres        " << FormatNumber(e.particles, 6) << "\n"
    << "# time step      " << FormatNumber(e.time_step_s, 4) << " s\n"
    << "# steps          " << FormatNumber(e.steps, 4) << "\n"
    << "# particle-steps " << FormatNumber(e.particle_steps, 4) << " (about " << FormatNumber(e.wall_s, 3)
    << " s on one core)\n"
    << "# memory         " << Bytes(e.memory_bytes) << " of " << Bytes(max_memory) << " allowed\n";
  return s.str();
}

std::string CurveCsv(const SimulateOptions& o, const core::SimulationResult& r) {
  std::ostringstream out;
  out << CsvVersionLine("simulate --config " + o.config);
  out << "time_s,gap_m,displacement_m,force_moving_N,force_fixed_N,intact_bonds,kinetic_energy_J,external_work_J,"
         "profile_time_s,regular\n";
  for (const core::CurveSample& s : r.curve) {
    out << ShortestNumber(s.time_s) << "," << ShortestNumber(s.gap_m) << "," << ShortestNumber(s.displacement_m)
        << "," << ShortestNumber(s.force_moving_n) << "," << ShortestNumber(s.force_fixed_n) << "," << s.intact_bonds
        << "," << ShortestNumber(s.kinetic_energy_j) << "," << ShortestNumber(s.external_work_j) << ","
        << ShortestNumber(s.profile_time_s) << "," << (s.regular ? 1 : 0) << "\n";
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
  j["specimen_weight_N"] = r.specimen_weight_n;
  j["steps"] = r.steps;
  j["time_step_s"] = r.time_step_s;
  j["time_step_limit"] = r.time_step_limit;
  // The largest contact overlap of the run over the mean radius: a run stops as unstable past a
  // quarter of the smallest radius, where the Hertz law has lost its meaning.
  j["max_overlap_ratio"] = r.max_overlap_ratio;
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

// The summary as (quantity, value) rows; an empty row separates the run from the metrics.
using SummaryRow = std::pair<std::string, std::string>;
std::vector<SummaryRow> SummaryRows(const core::SimulationResult& r) {
  const auto [tension, shear] = BreakCounts(r);
  std::vector<SummaryRow> rows;
  rows.emplace_back("particles", std::to_string(r.particles) + " (solid fraction " + FormatNumber(r.solid_fraction, 4) +
                                     ", height " + FormatNumber(r.specimen_height_m * 1e3, 4) + " mm)");
  rows.emplace_back("bonds", std::to_string(r.bonds_initial) + " -> " + std::to_string(r.bonds_final) + " (" +
                                 std::to_string(tension) + " tension, " + std::to_string(shear) + " shear breaks; " +
                                 FormatNumber(r.mean_bonds_per_particle, 3) + " per particle)");
  rows.emplace_back("steps", std::to_string(r.steps) + " x " + FormatNumber(r.time_step_s, 4) + " s (step set by " +
                                 r.time_step_limit + ")");
  rows.emplace_back("wall time", FormatNumber(r.wall_s, 3) + " s (" + FormatNumber(r.particle_steps_per_s, 3) +
                                     " particle steps/s)");
  const core::QuasiStaticVerdict& verdict = r.quasi_static_verdict;
  rows.emplace_back("quasi-static", std::string(verdict.pass ? "pass: " : "FAIL: ") + verdict.reason);
  for (const core::QuasiStaticSegmentInfo& info : core::QuasiStaticSegmentTable()) {
    const core::QuasiStaticSegment& seg = r.quasi_static.*info.field;
    std::string label = "  " + std::string(info.name);  // "  before peak", ...
    for (char& c : label) c = c == '_' ? ' ' : c;
    rows.emplace_back(label, seg.samples == 0 ? std::string("no samples")
                                              : "KE/work " + FormatNumber(seg.kinetic_to_work_max, 3) +
                                                    ", force imbalance " + FormatNumber(seg.force_imbalance_max, 3) +
                                                    ", inertial number " + FormatNumber(seg.inertial_number, 3));
  }
  rows.emplace_back("", "");
  if (!r.tpa.ok) rows.emplace_back("TPA analysis failed", r.tpa.message);
  for (const core::MetricInfo& info : core::TpaMetricTable()) {
    const double v = r.tpa.metrics.*info.field * info.report_scale;
    rows.emplace_back(MetricReportKey(info), std::isfinite(v) ? FormatNumber(v) : "none");
  }
  return rows;
}

std::string ResultTable(const SimulateOptions& o, const core::SimulationResult& r) {
  std::ostringstream out;
  out << "pelletcal simulate " << o.config << "\n";
  for (const auto& [name, value] : SummaryRows(r)) {
    if (name.empty()) {
      out << "\n";
      continue;
    }
    out << name << std::string(name.size() < 28 ? 28 - name.size() : 1, ' ') << value << "\n";
  }
  return out.str();
}

std::string ResultMarkdown(const SimulateOptions& o, const core::SimulationResult& r) {
  std::ostringstream out;
  out << "**pelletcal simulate** `" << o.config << "`\n\n| quantity | value |\n|---|---|\n";
  for (const auto& [name, value] : SummaryRows(r))
    if (!name.empty()) out << "| " << MarkdownCell(name) << " | " << MarkdownCell(value) << " |\n";
  return out.str();
}

// One row per run: the summary's numbers (SI) and every TPA metric (report units).
std::string ResultCsv(const SimulateOptions& o, const core::SimulationResult& r) {
  const auto [tension, shear] = BreakCounts(r);
  std::ostringstream out;
  out << "config_file,status,particles,bonds_initial,bonds_final,bonds_broken_tension,bonds_broken_shear,"
         "mean_bonds_per_particle,solid_fraction,specimen_height_m,steps,time_step_s,wall_s,particle_steps_per_s,"
         "quasi_static_pass";
  for (const core::MetricInfo& info : core::TpaMetricTable()) out << "," << MetricReportKey(info);
  out << "\n"
      << CsvField(o.config) << "," << core::RunStatusName(r.status) << "," << r.particles << "," << r.bonds_initial
      << "," << r.bonds_final << "," << tension << "," << shear << "," << ShortestNumber(r.mean_bonds_per_particle)
      << "," << ShortestNumber(r.solid_fraction) << "," << ShortestNumber(r.specimen_height_m) << "," << r.steps << ","
      << ShortestNumber(r.time_step_s) << "," << ShortestNumber(r.wall_s) << ","
      << ShortestNumber(r.particle_steps_per_s) << "," << (r.quasi_static_verdict.pass ? "true" : "false");
  for (const core::MetricInfo& info : core::TpaMetricTable()) {
    const double v = r.tpa.metrics.*info.field * info.report_scale;
    out << "," << (std::isfinite(v) ? ShortestNumber(v) : "");
  }
  out << "\n";
  return out.str();
}

int RunSimulate(const SimulateOptions& o) {
  const double max_memory = ParseMemorySize(o.max_memory);
  if (IsStdStream(o.output_h5)) throw UserError("-o -: the HDF5 run file needs a file name, not standard output");
  if (IsStdStream(o.curve_csv) && IsStdStream(o.plot))
    throw UserError("--curve-csv - and --plot -: only one output can go to standard output");
  std::vector<OutputPath> outputs{{"-o", o.output_h5, OutputKind::kRunFile},
                                  {"--curve-csv", o.curve_csv, OutputKind::kCsv},
                                  {"--plot", o.plot, OutputKind::kSvg}};
  if (!o.output_h5.empty()) outputs.push_back({"-o (its .xmf)", XdmfPathFor(o.output_h5), OutputKind::kText});
  // Outputs are checked before the configuration is even read, so a typo cannot cost a run.
  CheckOutputPaths(outputs, {o.config}, o.force);

  const SimulateInputs inputs = LoadSimulateConfig(o.config, o.sets);
  const core::RunCostEstimate estimate = core::EstimateRunCost(inputs.simulation);
  if (o.print_config) {
    if (o.format == Format::kJson) {
      nlohmann::json j = SimulateInputsToJson(inputs);
      j["estimate"] = EstimateJson(estimate, max_memory);
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << SimulateInputsToToml(inputs) << EstimateToml(estimate, max_memory);
    }
    return 0;
  }
  if (!(estimate.memory_bytes <= max_memory))
    throw UserError("--max-memory " + o.max_memory + " is exceeded: the run needs about " + Bytes(estimate.memory_bytes) +
                    " (" + FormatNumber(estimate.particles, 4) + " spheres, " + FormatNumber(estimate.curve_samples, 4) +
                    " curve samples, " + FormatNumber(estimate.snapshots, 4) + " snapshots); raise --max-memory to run it");
  const std::string cost_error = core::CheckRunCost(inputs.simulation, estimate);
  if (!cost_error.empty()) throw UserError(o.config + ": " + cost_error);

  InterruptGuard interrupt_guard;
  ProgressLine progress(o.verbosity, StderrIsTerminal());
  core::RunCallbacks callbacks;
  callbacks.on_progress = [&progress](double fraction) {
    std::string eta = "--";
    const double elapsed = progress.elapsed_s();
    if (fraction > 0.005) eta = FormatDuration(elapsed * (1.0 - fraction) / fraction);
    char text[96];
    std::snprintf(text, sizeof text, "simulate: %3.0f%%  elapsed %s  ETA %s", 100.0 * fraction,
                  FormatDuration(elapsed).c_str(), eta.c_str());
    progress.Update(text);
  };
  progress.Event("simulate: " + FormatNumber(estimate.particles, 4) + " spheres, " + FormatNumber(estimate.steps, 4) +
                 " steps of " + FormatNumber(estimate.time_step_s, 3) + " s, about " + FormatDuration(estimate.wall_s) +
                 " on one core");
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
  if (!o.curve_csv.empty()) WriteOutput(o.curve_csv, CurveCsv(o, result));
  if (!o.plot.empty()) WriteOutput(o.plot, SvgWithVersion(CurvePlotSvg(inputs, result), "simulate --config " + o.config));

  // With the curve or the plot on standard output, the summary goes to standard error.
  std::ostream& summary = IsStdStream(o.curve_csv) || IsStdStream(o.plot) ? std::cerr : std::cout;
  switch (o.format) {
    case Format::kJson: summary << ResultJson(o, inputs, result).dump(2) << "\n"; break;
    case Format::kCsv: summary << ResultCsv(o, result); break;
    case Format::kMarkdown: summary << ResultMarkdown(o, result); break;
    case Format::kTable: summary << ResultTable(o, result); break;
  }
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Run one DEM double-compression TPA of a bonded-particle pellet from a TOML configuration");
  cmd->add_option("--config", options->config, "Configuration file (TOML; keys in docs/simulate.md; - reads standard input)")->required();
  cmd->add_option("--set", options->sets, "Override one key: section.key=value (repeatable), e.g. --set tpa.strain=0.3");
  AddFormatOption(cmd, &options->format);
  cmd->add_option("-o,--output", options->output_h5, "Write the run to this HDF5 file (plus an .xmf beside it for snapshots)");
  cmd->add_option("--curve-csv", options->curve_csv, "Write the force-displacement-time curve as CSV (- for standard output)");
  cmd->add_option("--plot", options->plot, "Write a force-displacement plot (SVG; - for standard output)");
  cmd->add_flag("--force", options->force,
                "Replace existing output files even when they are not of the output's kind (never an input)");
  cmd->add_option("--max-memory", options->max_memory,
                  "Refuse a run whose estimated memory exceeds this size, e.g. 8G (default 4G)");
  cmd->add_flag("--print-config", options->print_config,
                "Print the resolved configuration (TOML, or JSON with --format json) and exit without simulating");
  AddVerbosityFlags(cmd, &options->verbosity);
  cmd->callback([options] {
    const int code = RunSimulate(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace pelletcal::cli
