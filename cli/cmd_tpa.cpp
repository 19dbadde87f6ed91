// pelletcal tpa: texture profile analysis of a measured (or exported) double-compression curve.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "common.h"
#include "pelletcal/base/units.h"
#include "pelletcal/core/tpa_analysis.h"
#include "plot_svg.h"
#include "sim_config.h"
#include "tpa_curve_file.h"

namespace pelletcal::cli {
namespace {

struct TpaCommandOptions {
  std::string curve;
  Format format = Format::kTable;
  // The paper's protocol (docs/model.md, TPA row: trigger 0.2 N) and the simulations'
  // default, so measured and simulated curves are analysed alike; an instrument's own 5 g
  // trigger is --trigger-force 5g.
  std::string trigger_force = "0.2N";
  int test = 0;
  std::string areas = "down-up";
  std::string trigger_position = "interpolated";
  double window_s = 0.0;
  double fracturability_drop = 0.05;
  std::string time_column, displacement_column, force_column;
  bool invert_displacement = false;
  std::string output, plot;
  bool force = false;
};

const char* PaperTerm(std::string_view name) {
  if (name == "springiness") return "elasticity";
  if (name == "gumminess") return "tackiness";
  if (name == "area1") return "chewiness";
  return "";
}

std::string Report(const TpaCommandOptions& o, const LoadedCurve& loaded, const core::TpaAnalysisOptions& options,
                   const core::TpaAnalysis& analysis) {
  const auto& table = core::TpaMetricTable();
  std::ostringstream out;
  switch (o.format) {
    case Format::kJson: {
      nlohmann::json j = nlohmann::json::object();
      j["program_version"] = kProgramVersion;
      j["input"] = o.curve;
      j["columns"] = {{"time", loaded.time_column},
                      {"displacement", loaded.displacement_column},
                      {"force", loaded.force_column}};
      const CurveFileDialect& d = loaded.dialect;
      j["file"] = {{"separator", d.separator},      {"decimal_comma", d.decimal_comma},
                   {"byte_order_mark", d.byte_order_mark}, {"header_line", d.header_line},
                   {"units_line", d.units_line == 0 ? nlohmann::json(nullptr) : nlohmann::json(d.units_line)},
                   {"title_lines", d.title_lines}, {"tests", d.tests},
                   {"test", d.test},                {"test_name", d.test_name}};
      j["samples"] = loaded.curve.time_s.size();
      j["analysis"] = {{"trigger_force_N", options.trigger_force_n},
                       {"areas", AreaConventionName(options.areas)},
                       {"trigger_position", TriggerPositionName(options.trigger_position)},
                       {"averaging_window_s", options.averaging_window_s},
                       {"fracturability_drop", options.fracturability_drop},
                       {"displacement_inverted", o.invert_displacement}};
      j["message"] = analysis.message;
      const nlohmann::json metrics = TpaAnalysisToJson(analysis);
      for (const auto& [key, value] : metrics.items())
        if (key != "ok" && key != "message") j[key] = value;
      // Title lines and headers are the file's bytes: invalid UTF-8 there is replaced (U+FFFD),
      // not an internal error (fuzz_tpa_curve found one).
      out << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
      break;
    }
    case Format::kCsv: {
      out << "input";
      for (const core::MetricInfo& info : table) out << "," << MetricReportKey(info);
      out << "\n" << CsvField(o.curve);
      for (const core::MetricInfo& info : table) {
        const double v = analysis.metrics.*info.field * info.report_scale;
        out << "," << (std::isfinite(v) ? ShortestNumber(v) : "");
      }
      out << "\n";
      break;
    }
    case Format::kMarkdown: {
      out << "| metric | value | paper term |\n|---|---:|---|\n";
      for (const core::MetricInfo& info : table) {
        const double v = analysis.metrics.*info.field * info.report_scale;
        out << "| " << MetricReportKey(info) << " | " << (std::isfinite(v) ? FormatNumber(v) : "none") << " | "
            << PaperTerm(info.name) << " |\n";
      }
      break;
    }
    case Format::kTable: {
      out << "TPA of " << o.curve << " (" << loaded.curve.time_s.size() << " samples; trigger "
          << FormatNumber(options.trigger_force_n) << " N at the " << (options.trigger_position == core::TriggerPosition::kSample ? "first sample at or above it" : "interpolated crossing")
          << ", areas " << AreaConventionName(options.areas)
          << (options.averaging_window_s > 0 ? ", force averaged over " + FormatNumber(options.averaging_window_s) + " s"
                                             : "")
          << ")\n";
      {
        const CurveFileDialect& d = loaded.dialect;
        out << "file: " << d.separator << " separated" << (d.decimal_comma ? ", decimal comma" : "")
            << (d.byte_order_mark ? ", byte-order mark" : "") << ", header on line " << d.header_line
            << (d.units_line ? ", units on line " + std::to_string(d.units_line) : std::string())
            << (d.tests > 1 ? ", test " + std::to_string(d.test) + " of " + std::to_string(d.tests) : std::string())
            << (d.test_name.empty() ? std::string() : " (" + d.test_name + ")") << "; columns " << loaded.time_column
            << ", " << loaded.displacement_column << ", " << loaded.force_column << "\n";
      }
      for (const core::MetricInfo& info : table) {
        const double v = analysis.metrics.*info.field * info.report_scale;
        std::string name = MetricReportKey(info);
        const std::string term = PaperTerm(info.name);
        std::string line = name + std::string(name.size() < 28 ? 28 - name.size() : 1, ' ') +
                           (std::isfinite(v) ? FormatNumber(v) : "none");
        if (!term.empty()) line += std::string(line.size() < 44 ? 44 - line.size() : 1, ' ') + "(the paper's " + term + ")";
        out << line << "\n";
      }
      break;
    }
  }
  return out.str();
}

std::string CurvePlot(const std::string& title, const core::TpaCurve& c, const core::TpaAnalysis& analysis) {
  PlotSeries s;
  s.label = "force";
  for (std::size_t i = 0; i < c.time_s.size(); ++i) {
    s.x.push_back(c.displacement_m[i] * 1e3);
    s.y.push_back(c.force_n[i]);
  }
  std::vector<PlotMarker> markers;
  if (analysis.ok) {
    // Mark the raw maximum of the record (the hardness peak on ordinary curves).
    const auto it = std::max_element(c.force_n.begin(), c.force_n.end());
    const std::size_t i = static_cast<std::size_t>(it - c.force_n.begin());
    markers.push_back({c.displacement_m[i] * 1e3, c.force_n[i],
                       "hardness " + FormatNumber(analysis.metrics.hardness_n, 4) + " N"});
  }
  PlotOptions options;
  options.title = title;
  options.x_label = "displacement (mm)";
  options.y_label = "force (N)";
  return LinePlotSvg({s}, markers, options);
}

int RunTpa(const TpaCommandOptions& o) {
  // Outputs are checked before the curve is read: neither may be the curve itself, and an
  // existing file of another kind (a measured curve, notes) is refused unless --force.
  CheckOutputPaths({{"-o", o.output, OutputKindOf(o.format)}, {"--plot", o.plot, OutputKind::kSvg}}, {o.curve},
                   o.force);
  if (IsStdStream(o.plot) && (o.output.empty() || IsStdStream(o.output)))
    throw UserError("--plot - and the report both on standard output: give -o FILE for the report");
  core::TpaAnalysisOptions options;
  options.trigger_force_n = ParseForce(o.trigger_force, "--trigger-force");
  options.averaging_window_s = o.window_s;
  options.fracturability_drop = o.fracturability_drop;
  options.areas = ParseAreaConvention(o.areas, "--areas");
  options.trigger_position = ParseTriggerPosition(o.trigger_position, "--trigger-position");
  std::string error;
  if (!options.IsValid(&error)) {
    // Name the flag the user typed rather than the option field.
    for (const auto& [field, flag] : {std::pair<std::string, std::string>{"trigger_force_n", "--trigger-force"},
                                      {"averaging_window_s", "--window"},
                                      {"fracturability_drop", "--fracturability-drop"}}) {
      if (error.rfind(field, 0) == 0) error = flag + error.substr(field.size());
    }
    throw UserError(error);
  }

  CurveFileOptions file_options;
  file_options.time_column = o.time_column;
  file_options.displacement_column = o.displacement_column;
  file_options.force_column = o.force_column;
  file_options.test = o.test;
  file_options.invert_displacement = o.invert_displacement;
  const LoadedCurve loaded = ReadCurveFile(o.curve, file_options);
  const core::TpaAnalysis analysis = core::AnalyzeTpa(loaded.curve, options);
  if (!analysis.ok) throw UserError(o.curve + ": cannot analyse the curve: " + analysis.message);
  if (analysis.message != "ok") std::cerr << "pelletcal: warning: " << o.curve << ": " << analysis.message << "\n";

  const std::string report = WithVersionRecord(o.format, o.output, "tpa " + o.curve, Report(o, loaded, options, analysis));
  if (!o.plot.empty())
    WriteOutput(o.plot, SvgWithVersion(CurvePlot("TPA: " + std::filesystem::path(o.curve).filename().string(),
                                                 loaded.curve, analysis),
                                       "tpa " + o.curve));
  WriteOutput(o.output, report);
  return 0;
}

}  // namespace

void AddTpaCommand(CLI::App& app) {
  auto options = std::make_shared<TpaCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "tpa", "Texture profile analysis of a double-compression curve: CSV or a texture analyser's text export "
             "(comma, tab or semicolon separated, decimal comma, title lines, units row; headers carry units, e.g. "
             "time_s, displacement [mm], Force (g))");
  cmd->add_option("curve", options->curve, "Curve file (CSV or tab-separated text; - reads standard input)")->required();
  AddFormatOption(cmd, &options->format);
  cmd->add_option("--trigger-force", options->trigger_force,
                  "Contact trigger force, in N or with a unit (5g, 49mN). Default 0.2 N: the paper's protocol and "
                  "the simulations' trigger; a texture analyser's usual 5 g trigger is 0.049 N");
  cmd->add_option("--test", options->test,
                  "Which test of a file holding several (1, 2, ...; required when there are several)");
  cmd->add_option("--areas", options->areas,
                  "Area convention: down-up (Bourne: positive work of down- and upstroke) or downstroke");
  cmd->add_option("--trigger-position", options->trigger_position,
                  "Where a stroke meets the trigger force: interpolated (default: linear between the last sample "
                  "below it and the first at or above it) or sample (the first sample at or above it, as instrument "
                  "software reports; reads the contact late by up to one sample spacing)");
  cmd->add_option("--window", options->window_s,
                  "Average the force over windows of this many seconds for hardness and fracturability (default 0: raw)");
  cmd->add_option("--fracturability-drop", options->fracturability_drop,
                  "Relative force drop after a peak that counts as fracture, in (0, 1) (default 0.05)");
  cmd->add_option("--time-column", options->time_column, "Time column (header with unit), if not found by name");
  cmd->add_option("--displacement-column", options->displacement_column, "Displacement column, if not found by name");
  cmd->add_option("--force-column", options->force_column, "Force column, if not found by name");
  cmd->add_flag("--invert-displacement", options->invert_displacement,
                "The displacement column decreases into the specimen (e.g. probe height): flip its sign");
  cmd->add_option("-o,--output", options->output, "Write the report to this file (atomically; - for standard output)");
  cmd->add_option("--plot", options->plot, "Write a force-displacement plot (SVG, atomically; - for standard output)");
  cmd->add_flag("--force", options->force, "Replace existing output files even when they are not of the output's kind");
  cmd->callback([options] {
    const int code = RunTpa(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace pelletcal::cli
