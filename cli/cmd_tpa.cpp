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

namespace pelletcal::cli {
namespace {

struct TpaCommandOptions {
  std::string curve;
  Format format = Format::kTable;
  double trigger_force_n = 0.2;
  std::string areas = "down-up";
  double window_s = 0.0;
  double fracturability_drop = 0.05;
  std::string time_column, displacement_column, force_column;
  bool invert_displacement = false;
  std::string output, plot;
};

enum class Quantity { kTime, kDisplacement, kForce };

const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kTime: return "time";
    case Quantity::kDisplacement: return "displacement";
    case Quantity::kForce: return "force";
  }
  return "";
}

const char* ExampleHeaders(Quantity q) {
  switch (q) {
    case Quantity::kTime: return "time_s, time [s] or Time (s)";
    case Quantity::kDisplacement: return "displacement_mm, displacement [mm] or Distance (mm)";
    case Quantity::kForce: return "force_N, force [N] or Force (g)";
  }
  return "";
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

base::Dimension DimensionOf(Quantity q) {
  switch (q) {
    case Quantity::kTime: return base::Dimension::kTime;
    case Quantity::kDisplacement: return base::Dimension::kLength;
    case Quantity::kForce: return base::Dimension::kForce;
  }
  return base::Dimension::kNone;
}

// Units accepted per quantity: those of the unit table, in any case. Texture analysers
// commonly report force in grams (meaning gram-force) or kilograms(-force).
bool UnitToSi(Quantity q, const std::string& unit_text, double* to_si) {
  const base::Unit* unit = base::FindUnit(DimensionOf(q), unit_text);
  if (unit != nullptr) *to_si = unit->to_si;
  return unit != nullptr;
}

std::string UnitList(Quantity q) { return base::UnitList(DimensionOf(q)); }

bool KnownStem(Quantity q, const std::string& stem) {
  static const char* time[] = {"time", "t", "elapsed_time", "test_time"};
  static const char* length[] = {"displacement", "distance", "travel", "deformation", "probe_displacement"};
  // force_fixed is the stationary-plate force of `pelletcal simulate --curve-csv` (the
  // measured force, docs/model.md §0.3, I14); other force columns need --force-column.
  static const char* force[] = {"force", "load", "force_fixed"};
  auto in = [&](const auto& list) { return std::find(std::begin(list), std::end(list), stem) != std::end(list); };
  switch (q) {
    case Quantity::kTime: return in(time);
    case Quantity::kDisplacement: return in(length);
    case Quantity::kForce: return in(force);
  }
  return false;
}

// "Force (N)", "force [N]", "force / N" and "force_N" split into a stem and a unit; a header
// without a unit part returns an empty unit. Returns true for the bracket and slash forms,
// which can only be a unit (the part after '_' may also be part of a name).
bool SplitHeader(const std::string& header, std::string* stem, std::string* unit) {
  const std::string h = Trim(header);
  *unit = "";
  *stem = h;
  bool explicit_unit = false;
  for (const auto& [open, close] : {std::pair{'[', ']'}, std::pair{'(', ')'}}) {
    if (!h.empty() && h.back() == close) {
      const auto at = h.rfind(open);
      if (at != std::string::npos) {
        *stem = Trim(h.substr(0, at));
        *unit = Trim(h.substr(at + 1, h.size() - at - 2));
        explicit_unit = true;
        break;
      }
    }
  }
  if (unit->empty()) {
    const auto slash = h.rfind('/');
    if (slash != std::string::npos) {
      *stem = Trim(h.substr(0, slash));
      *unit = Trim(h.substr(slash + 1));
      explicit_unit = true;
    } else if (const auto underscore = h.rfind('_'); underscore != std::string::npos) {
      *stem = h.substr(0, underscore);
      *unit = h.substr(underscore + 1);
    }
  }
  std::string s = Lower(Trim(*stem));
  std::replace(s.begin(), s.end(), ' ', '_');
  *stem = s;
  return explicit_unit;
}

struct ColumnChoice {
  std::string name;
  double to_si = 1.0;
};

// Finds the column of quantity `q` by its header, or checks the one the user named.
ColumnChoice ChooseColumn(const std::string& path, const std::vector<std::string>& headers, Quantity q,
                          const std::string& requested, const char* flag) {
  auto list_columns = [&] {
    std::string all;
    for (const auto& h : headers) all += (all.empty() ? "" : ", ") + h;
    return all;
  };
  if (!requested.empty()) {
    if (std::find(headers.begin(), headers.end(), requested) == headers.end())
      throw UserError(path + ": no column '" + requested + "' (from " + flag + "; columns: " + list_columns() + ")");
    std::string stem, unit;
    SplitHeader(requested, &stem, &unit);
    ColumnChoice c{requested, 1.0};
    if (unit.empty() || !UnitToSi(q, unit, &c.to_si))
      throw UserError(path + ": column '" + requested + "' has no " + QuantityName(q) + " unit in its name (accepted: " +
                      UnitList(q) + ", e.g. " + ExampleHeaders(q) + ")");
    return c;
  }
  std::vector<ColumnChoice> found;
  for (const std::string& h : headers) {
    std::string stem, unit;
    const bool explicit_unit = SplitHeader(h, &stem, &unit);
    double to_si = 1.0;
    if (KnownStem(q, stem) && !unit.empty() && UnitToSi(q, unit, &to_si)) {
      found.push_back({h, to_si});
    } else if (KnownStem(q, stem) && explicit_unit) {
      throw UserError(path + ": column '" + h + "': unknown " + QuantityName(q) + " unit '" + unit +
                      "' (accepted: " + UnitList(q) + ")");
    } else if (std::string whole = Lower(Trim(h)); KnownStem(q, whole) || (KnownStem(q, stem) && unit.empty())) {
      throw UserError(path + ": column '" + h + "' has no unit; name it like " + ExampleHeaders(q));
    }
  }
  if (found.empty())
    throw UserError(path + ": no " + QuantityName(q) + " column (expected a header like " + ExampleHeaders(q) +
                    "; columns: " + list_columns() + ")");
  if (found.size() > 1)
    throw UserError(path + ": several " + QuantityName(q) + " columns ('" + found[0].name + "', '" + found[1].name +
                    "'); choose one with " + flag);
  return found.front();
}

struct LoadedCurve {
  core::TpaCurve curve;
  std::string time_column, displacement_column, force_column;
};

LoadedCurve LoadCurve(const TpaCommandOptions& o) {
  const std::vector<std::string> headers = ReadCsvHeader(o.curve);
  const ColumnChoice t = ChooseColumn(o.curve, headers, Quantity::kTime, o.time_column, "--time-column");
  const ColumnChoice z =
      ChooseColumn(o.curve, headers, Quantity::kDisplacement, o.displacement_column, "--displacement-column");
  const ColumnChoice f = ChooseColumn(o.curve, headers, Quantity::kForce, o.force_column, "--force-column");
  const Table table = ReadCsvTable(o.curve, {t.name, z.name, f.name});
  LoadedCurve loaded{{}, t.name, z.name, f.name};
  const double sign = o.invert_displacement ? -1.0 : 1.0;
  for (double v : table.Column(t.name)) loaded.curve.time_s.push_back(v * t.to_si);
  for (double v : table.Column(z.name)) loaded.curve.displacement_m.push_back(sign * v * z.to_si);
  for (double v : table.Column(f.name)) loaded.curve.force_n.push_back(v * f.to_si);
  return loaded;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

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
      j["samples"] = loaded.curve.time_s.size();
      j["analysis"] = {{"trigger_force_N", options.trigger_force_n},
                       {"areas", AreaConventionName(options.areas)},
                       {"averaging_window_s", options.averaging_window_s},
                       {"fracturability_drop", options.fracturability_drop},
                       {"displacement_inverted", o.invert_displacement}};
      j["message"] = analysis.message;
      const nlohmann::json metrics = TpaAnalysisToJson(analysis);
      for (const auto& [key, value] : metrics.items())
        if (key != "ok" && key != "message") j[key] = value;
      out << j.dump(2) << "\n";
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
          << FormatNumber(options.trigger_force_n) << " N, areas " << AreaConventionName(options.areas)
          << (options.averaging_window_s > 0 ? ", force averaged over " + FormatNumber(options.averaging_window_s) + " s"
                                             : "")
          << ")\n";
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
  core::TpaAnalysisOptions options;
  options.trigger_force_n = o.trigger_force_n;
  options.averaging_window_s = o.window_s;
  options.fracturability_drop = o.fracturability_drop;
  options.areas = ParseAreaConvention(o.areas, "--areas");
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

  const LoadedCurve loaded = LoadCurve(o);
  const core::TpaAnalysis analysis = core::AnalyzeTpa(loaded.curve, options);
  if (!analysis.ok) throw UserError(o.curve + ": cannot analyse the curve: " + analysis.message);
  if (analysis.message != "ok") std::cerr << "pelletcal: warning: " << o.curve << ": " << analysis.message << "\n";

  const std::string report = Report(o, loaded, options, analysis);
  if (!o.plot.empty())
    WriteFileAtomic(o.plot, CurvePlot("TPA: " + std::filesystem::path(o.curve).filename().string(), loaded.curve,
                                      analysis));
  if (o.output.empty()) std::cout << report;
  else WriteFileAtomic(o.output, report);
  return 0;
}

}  // namespace

void AddTpaCommand(CLI::App& app) {
  auto options = std::make_shared<TpaCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "tpa", "Texture profile analysis of a double-compression curve (CSV with time, displacement and force columns "
             "whose headers carry units, e.g. time_s, displacement [mm], Force (N))");
  cmd->add_option("curve", options->curve, "Curve CSV file")->required();
  AddFormatOption(cmd, &options->format);
  cmd->add_option("--trigger-force", options->trigger_force_n, "Contact trigger force in N (default 0.2)");
  cmd->add_option("--areas", options->areas,
                  "Area convention: down-up (Bourne: positive work of down- and upstroke) or downstroke");
  cmd->add_option("--window", options->window_s,
                  "Average the force over windows of this many seconds for hardness and fracturability (default 0: raw)");
  cmd->add_option("--fracturability-drop", options->fracturability_drop,
                  "Relative force drop after a peak that counts as fracture, in (0, 1) (default 0.05)");
  cmd->add_option("--time-column", options->time_column, "Time column (header with unit), if not found by name");
  cmd->add_option("--displacement-column", options->displacement_column, "Displacement column, if not found by name");
  cmd->add_option("--force-column", options->force_column, "Force column, if not found by name");
  cmd->add_flag("--invert-displacement", options->invert_displacement,
                "The displacement column decreases into the specimen (e.g. probe height): flip its sign");
  cmd->add_option("-o,--output", options->output, "Write the report to this file (atomically)");
  cmd->add_option("--plot", options->plot, "Write a force-displacement plot (SVG)");
  cmd->callback([options] {
    const int code = RunTpa(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace pelletcal::cli
