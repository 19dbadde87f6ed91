// pelletcal calibrate: the per-moisture calibration campaign end to end.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "calibrate_html.h"
#include "campaign.h"
#include "campaign_archive.h"
#include "commands.h"
#include "common.h"
#include "fit_report.h"
#include "pelletcal/calibration/curve_band.h"
#include "tpa_curve_file.h"

namespace pelletcal::cli {
namespace {

using calibration::CampaignPlan;
using calibration::CampaignResult;
using calibration::ResponseStats;
using calibration::RoundResult;

// Wall time of the resolution checks that followed the campaign (0 without one).
double ResolutionWall(const CampaignRun& run) {
  double wall = 0.0;
  for (const calibration::ResolutionCheck& check : run.resolution) wall += check.wall_s;
  return wall;
}

struct CalibrateOptions {
  std::string config, measurements, archive, html, output, loading;
  std::vector<int> moistures;
  std::vector<double> predict_moisture;
  std::vector<double> resolution_mm;  // --resolution-check radii (mm)
  std::vector<std::string> measured_curves;  // --measured-curve M=FILE
  int resolution_pellets = 0;         // --resolution-pellets (0: the campaign's replicates)
  std::string resolution_transfer;    // --resolution-transfer ("": fixed)
  double resolution_softening_exponent = 0.0;  // --resolution-softening-exponent
  bool resolution_softening_given = false;
  int jobs = 1;
  Format format = Format::kTable;
  std::string command_line;
  bool force = false;
  Verbosity verbosity = Verbosity::kNormal;
};

std::string Fmt(double v, int digits = 4) { return FormatOrDash(v, digits); }

// False when a trend line's value at `moisture` lies outside its factor's physical range.
bool TrendValueInRange(const calibration::ParameterTrend& trend, double moisture, const CampaignPlan& plan) {
  if (!trend.line.ok()) return true;
  for (const calibration::CalibrationFactor* f : plan.factors)
    if (f->report_name == trend.parameter) return f->Physical(trend.line.At(moisture));
  return true;
}

// Rows of the final table: one per moisture content.
std::vector<std::vector<std::string>> SummaryRows(const CampaignResult& result, const CampaignPlan& plan,
                                                  std::vector<std::string>* header, bool full_precision) {
  const auto Fmt = [full_precision](double v, int digits = 4) {
    return std::isfinite(v) ? FormatNumber(v, full_precision ? 17 : digits) : std::string("-");
  };
  *header = {"moisture_pct", "status"};
  for (const calibration::CalibrationFactor* f : plan.factors) header->emplace_back(f->report_name);
  for (const auto& r : plan.responses) {
    header->push_back(r.column + " measured");
    header->push_back(r.column + " predicted");
    header->push_back(r.column + " simulated mean");
    header->push_back(r.column + " simulated sd");
    header->push_back(r.column + " pellets");
    header->push_back(r.column + " delta_signed_percent");
    header->push_back(r.column + " delta_low_percent");
    header->push_back(r.column + " delta_high_percent");
    header->push_back(r.column + " verdict");
  }
  // Wall time is not a column: a resumed campaign must print the same table.
  for (const char* h : {"rounds", "runs"}) header->push_back(h);
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : result.results) {
    const RoundResult& r = m.Chosen();
    std::vector<std::string> row{std::to_string(m.moisture_pct), std::string(calibration::MoistureStatusName(m.status))};
    for (double v : r.chosen_actual) row.push_back(Fmt(v, 5));
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const ResponseStats& s = r.responses[k];
      row.push_back(Fmt(s.measured));
      row.push_back(Fmt(s.predicted));
      row.push_back(Fmt(s.mean));
      row.push_back(Fmt(s.sd, 2));
      row.push_back(std::to_string(s.n));
      row.push_back(Fmt(s.delta_signed_percent, 3));
      row.push_back(Fmt(s.delta_low_percent, 3));
      row.push_back(Fmt(s.delta_high_percent, 3));
      row.push_back(std::string(calibration::VerdictName(s.verdict)));
    }
    row.push_back(std::to_string(m.rounds.size()));
    row.push_back(std::to_string(m.runs));
    rows.push_back(row);
  }
  return rows;
}

// Right-aligned columns two spaces apart.
std::string AlignedColumns(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& row : rows) width[c] = std::max(width[c], row[c].size());
  }
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t c = 0; c < cells.size(); ++c)
      out << (c ? "  " : "") << std::string(width[c] - cells[c].size(), ' ') << cells[c];
    out << "\n";
  };
  line(header);
  for (const auto& row : rows) line(row);
  return out.str();
}

// The terminal tables, narrow enough for a terminal: the parameters, one line per moisture
// content; then every response, matched or reported, one line per moisture content and
// response with its signed delta and interval; then what each response column is.
std::string TerminalTable(const CampaignResult& result, const CampaignPlan& plan) {
  std::vector<std::string> header{"moisture %", "status"};
  for (const calibration::CalibrationFactor* f : plan.factors) header.emplace_back(f->table_header);
  for (const char* h : {"rounds", "runs"}) header.emplace_back(h);
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : result.results) {
    std::vector<std::string> row{std::to_string(m.moisture_pct), std::string(calibration::MoistureStatusName(m.status))};
    for (double v : m.Chosen().chosen_actual) row.push_back(Fmt(v, 4));
    row.push_back(std::to_string(m.rounds.size()));
    row.push_back(std::to_string(m.runs));
    rows.push_back(row);
  }
  std::ostringstream out;
  out << AlignedColumns(header, rows) << "\n";
  // Confirmed rows rest on fresh pellets whose looks are Bonferroni-corrected; with the spending
  // rule every row's interval is at its round's and look's share.
  const std::vector<std::string> response_header{
      "moisture %", "response", "matched", "measured", "simulated (mean +- SD, pellets)",
      "delta % [" + VerdictIntervalText(plan) + "]",
      "verdict"};
  std::vector<std::vector<std::string>> response_rows;
  for (const auto& m : result.results) {
    const RoundResult& r = m.Chosen();
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const ResponseStats& st = r.responses[k];
      response_rows.push_back({std::to_string(m.moisture_pct), plan.responses[k].column,
                               plan.responses[k].matched() ? "yes" : "reported", Fmt(st.measured),
                               Fmt(st.mean) + " +- " + Fmt(st.sd, 2) + " (n " + std::to_string(st.n) + ")",
                               FormatWithInterval(st.delta_signed_percent, st.delta_low_percent, st.delta_high_percent),
                               std::string(calibration::VerdictName(st.verdict))});
    }
  }
  out << AlignedColumns(response_header, response_rows);
  out << "responses:\n";
  for (const auto& response : plan.responses) out << "  " << response.column << " = " << response.metric->label << "\n";
  return out.str();
}

std::string Csv(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream out;
  for (std::size_t c = 0; c < header.size(); ++c) {
    std::string h = header[c];
    std::replace(h.begin(), h.end(), ' ', '_');
    out << (c ? "," : "") << h;
  }
  out << "\n";
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << (row[c] == "-" ? "" : row[c]);
    out << "\n";
  }
  return out.str();
}

int RunCalibrate(const CalibrateOptions& o) {
  CampaignConfig config = LoadCampaignConfig(o.config);
  if (!o.loading.empty()) SetLoadings(config, ParseLoadings(o.loading, "--loading"));
  if (o.jobs < 1) throw UserError("--jobs = " + std::to_string(o.jobs) + " must be >= 1");
  for (double m : o.predict_moisture)
    if (!(m > 0 && m < 100)) throw UserError("--predict-moisture = " + FormatNumber(m) + " must be in (0, 100)");
  // --measured-curve M=FILE: read (and so checked) before anything runs.
  std::map<int, std::pair<std::string, core::TpaCurve>> measured_curves;
  for (const std::string& given : o.measured_curves) {
    const auto eq = given.find('=');
    int moisture = 0;
    bool valid = eq != std::string::npos && eq > 0 && eq + 1 < given.size();
    if (valid) {
      try {
        std::size_t used = 0;
        moisture = std::stoi(given.substr(0, eq), &used);
        valid = used == eq && moisture > 0 && moisture < 100;
      } catch (const std::exception&) {
        valid = false;
      }
    }
    if (!valid)
      throw UserError("--measured-curve '" + given + "' must be MOISTURE=FILE[,test=N][,invert], e.g. 8=curve_8pct.csv");
    if (measured_curves.count(moisture))
      throw UserError("--measured-curve gives moisture " + std::to_string(moisture) + " % twice");
    // FILE, then the reader's choices as `tpa` takes them: which test of a multi-test file,
    // and a displacement recorded away from the specimen.
    std::string file = given.substr(eq + 1);
    CurveFileOptions read;
    for (std::size_t comma; (comma = file.rfind(',')) != std::string::npos;) {
      const std::string option = file.substr(comma + 1);
      if (option == "invert") {
        read.invert_displacement = true;
      } else if (option.rfind("test=", 0) == 0) {
        try {
          std::size_t used = 0;
          read.test = std::stoi(option.substr(5), &used);
          if (used != option.size() - 5 || read.test < 1) throw std::invalid_argument(option);
        } catch (const std::exception&) {
          throw UserError("--measured-curve '" + given + "': " + option + " must be test=N with N >= 1");
        }
      } else {
        break;  // part of the file name
      }
      file.erase(comma);
    }
    if (file.empty())
      throw UserError("--measured-curve '" + given + "' names no file; it must be MOISTURE=FILE[,test=N][,invert]");
    try {
      measured_curves[moisture] = {file, ReadCurveFile(file, read).curve};
    } catch (const UserError& e) {
      // The reader names `tpa`'s flag for the test; here the choice follows the file name.
      std::string message = e.what();
      if (const auto flag = message.find("--test "); flag != std::string::npos)
        message.replace(flag, 7, "--measured-curve " + std::to_string(moisture) + "=" + file + ",test=N, N in ");
      throw UserError(message);
    }
  }
  // Outputs are checked before hours of simulation, not after; none may be an input.
  const std::string archive_path =
      o.archive.empty() ? std::filesystem::path(o.config).stem().string() + ".h5" : o.archive;
  CheckOutputPaths({{"-o", o.output, OutputKindOf(o.format)},
                    {"--html", o.html, OutputKind::kHtml},
                    {"--archive", archive_path, OutputKind::kCampaignArchive}},
                   [&] {
                     std::vector<std::string> inputs{o.config, o.measurements};
                     for (const auto& [moisture, curve] : measured_curves) inputs.push_back(curve.first);
                     return inputs;
                   }(),
                   o.force);
  if (IsStdStream(o.html) && (o.output.empty() || IsStdStream(o.output)))
    throw UserError("--html - and the table both on standard output: give -o FILE for the table");
  {
    std::error_code ec;
    const std::string journal = JournalDirFor(archive_path);
    if (std::filesystem::exists(journal, ec) && !std::filesystem::is_directory(journal, ec))
      throw UserError("--archive '" + archive_path + "': its run journal '" + journal + "' exists and is not a directory");
  }
  // A report killed while being written left its temporary file: the rerun clears it.
  RemoveStaleTemporaries(o.output);
  RemoveStaleTemporaries(o.html);
  std::vector<int> moistures;
  for (int m : o.moistures)
    if (std::find(moistures.begin(), moistures.end(), m) == moistures.end()) moistures.push_back(m);
  std::vector<std::string> skipped;
  const std::vector<calibration::MeasuredRow> measured = LoadMeasurements(o.measurements, config.plan, &skipped);
  for (int m : moistures) {
    bool found = false;
    for (const auto& r : measured) found |= r.moisture_pct == m;
    if (found) continue;
    for (const std::string& why : skipped)
      if (why.find(": moisture " + std::to_string(m) + " % ") != std::string::npos) throw UserError(why);
    throw UserError(o.measurements + ": no measurements for --moisture " + std::to_string(m));
  }
  // Not asked for by --moisture, and left out of a joint calibration: say so, not silently.
  if (moistures.empty())
    for (const std::string& why : skipped) std::cerr << "pelletcal: warning: " << why << "\n";
  for (const auto& [moisture, curve] : measured_curves) {
    const bool calibrated = moistures.empty() ? std::any_of(measured.begin(), measured.end(),
                                                            [&](const auto& r) { return r.moisture_pct == moisture; })
                                              : std::find(moistures.begin(), moistures.end(), moisture) != moistures.end();
    if (!calibrated)
      throw UserError("--measured-curve " + std::to_string(moisture) + "=" + curve.first + ": moisture " +
                      std::to_string(moisture) + " % is not calibrated by this command");
    // The comparison needs a first downstroke above the trigger: say so now, not after the campaign.
    try {
      calibration::CurveDistanceOptions check;
      check.trigger_force_n = config.plan.SimulationFor(moisture).tpa.trigger_force_n;
      calibration::FirstDownstrokeDistance({}, curve.second.displacement_m, curve.second.force_n, check);
    } catch (const std::invalid_argument& e) {
      throw UserError("--measured-curve " + curve.first + ": " + e.what());
    }
  }
  CampaignOptions options;
  options.moistures = moistures;
  options.jobs = o.jobs;
  {
    // More threads than cores make the runs wait on each other at every step barrier
    // (docs/dem.md, Threads): say so before hours of simulation.
    long run_threads = config.plan.simulation.numerics.threads;
    for (const auto& [moisture, simulation] : config.plan.simulation_by_moisture)
      run_threads = std::max<long>(run_threads, simulation.numerics.threads);
    const long cores = static_cast<long>(std::thread::hardware_concurrency());
    if (cores > 0 && o.jobs * run_threads > cores) {
      std::cerr << "pelletcal: warning: --jobs " << o.jobs << " x numerics.threads " << run_threads << " = "
                << o.jobs * run_threads << " threads on " << cores << " cores; for pellets below about 10^4 "
                << "spheres use --jobs " << cores << " with numerics.threads = 1\n";
    }
  }
  options.archive_path = archive_path;
  options.command_line = o.command_line;
  options.measurements_path = o.measurements;
  options.verbosity = o.verbosity;
  options.stderr_is_terminal = StderrIsTerminal();
  // Finer than every moisture content's spheres (a moisture content may have its own).
  double radius_m = config.plan.simulation.pellet.particle_radius_m;
  for (const auto& [moisture, simulation] : config.plan.simulation_by_moisture)
    radius_m = std::min(radius_m, simulation.pellet.particle_radius_m);
  for (double r : o.resolution_mm) {
    if (!(r > 0 && r < radius_m * 1e3))
      throw UserError("--resolution-check " + FormatNumber(r) + " mm must be > 0 and below the calibration's sphere radius " +
                      FormatNumber(radius_m * 1e3) + " mm");
    options.resolution.particle_radii_m.push_back(r * 1e-3);
  }
  if (o.resolution_pellets != 0 && o.resolution_mm.empty())
    throw UserError("--resolution-pellets " + std::to_string(o.resolution_pellets) +
                    " needs --resolution-check (the finer radii to run them at)");
  if (o.resolution_pellets < 0 || o.resolution_pellets > 1000)
    throw UserError("--resolution-pellets " + std::to_string(o.resolution_pellets) +
                    " must be in 0..1000 (0: the campaign's replicates)");
  options.resolution.pellets = o.resolution_pellets;
  if (o.resolution_softening_given) {
    if (o.resolution_mm.empty())
      throw UserError("--resolution-softening-exponent " + FormatNumber(o.resolution_softening_exponent) +
                      " needs --resolution-check (the finer radii to carry the softening ratio to)");
    if (const std::string error = calibration::SofteningExponentError(o.resolution_softening_exponent); !error.empty())
      throw UserError(error);
    options.resolution.softening_exponent = o.resolution_softening_exponent;
  }
  if (!o.resolution_transfer.empty()) {
    if (o.resolution_mm.empty())
      throw UserError("--resolution-transfer " + o.resolution_transfer +
                      " needs --resolution-check (the finer radii to carry the stiffness to)");
    try {
      options.resolution.stiffness = calibration::ParseStiffnessTransfer(o.resolution_transfer);
    } catch (const calibration::PlanError& e) {
      throw UserError(std::string("--resolution-transfer: ") + e.what());
    }
  }

  const CampaignRun run = RunCampaignFromCli(config, measured, options);
  const double resolution_wall_s = ResolutionWall(run);
  const CampaignResult& result = run.result;
  const CampaignPlan& plan = config.plan;
  const std::vector<calibration::ParameterTrend> trends = calibration::FitParameterTrends(result, plan);
  // Each measured curve against the pellets of its moisture content's reported point.
  MeasuredCurves curves;
  for (const auto& m : result.results) {
    const auto given = measured_curves.find(m.moisture_pct);
    if (given == measured_curves.end() || m.chosen_round < 0) continue;
    const std::vector<calibration::RunRecord> pellets = m.Chosen().PelletsAtPoint();
    calibration::CurveDistanceOptions distance;
    distance.trigger_force_n = plan.SimulationFor(m.moisture_pct).tpa.trigger_force_n;
    distance.confidence = plan.confidence;
    distance.seed = plan.seed;
    curves[m.moisture_pct] = {given->second.first,
                              calibration::FirstDownstrokeDistance(pellets, given->second.second.displacement_m,
                                                                   given->second.second.force_n, distance)};
  }
  const auto curve_text = [&](int moisture, const MeasuredCurveComparison& c) {
    const calibration::CurveDistance& d = c.distance;
    return "moisture " + std::to_string(moisture) + " %: measured curve " + c.file +
           ": first downstroke from the trigger on the normalised stroke, RMS distance of the mean of " +
           std::to_string(d.runs) + " pellets " + Fmt(d.relative_percent, 3) + " % of the measured peak " +
           Fmt(d.measured_peak_n, 4) + " N [" + Fmt(d.low_percent, 3) + ", " + Fmt(d.high_percent, 3) + "] (" +
           FormatNumber(100 * d.confidence) + " % bootstrap; reported, not matched)\n";
  };

  std::vector<std::string> header;
  const auto rows = SummaryRows(result, plan, &header, o.format == Format::kCsv);
  std::string text;
  if (o.format == Format::kJson) {
    nlohmann::json j;
    j["results"] = nlohmann::json::array();
    for (const auto& m : result.results) {
      nlohmann::json mj = MoistureResultToJson(m, plan, false);
      if (const auto c = curves.find(m.moisture_pct); c != curves.end()) {
        const calibration::CurveDistance& d = c->second.distance;
        mj["measured_curve"] = {{"file", c->second.file},
                                {"part", "first downstroke from the trigger, normalised stroke"},
                                {"pellets", d.runs},
                                {"measured_peak_N", FiniteOrNull(d.measured_peak_n)},
                                {"rms_distance_N", FiniteOrNull(d.rms_n)},
                                {"rms_distance_percent_of_peak", FiniteOrNull(d.relative_percent)},
                                // The sample mean curve's own distance, before its scatter is taken off.
                                {"raw_rms_distance_percent_of_peak", FiniteOrNull(d.raw_relative_percent)},
                                {"interval_percent", {FiniteOrNull(d.low_percent), FiniteOrNull(d.high_percent)}},
                                {"confidence", d.confidence},
                                {"matched", false}};
      }
      j["results"].push_back(mj);
    }
    j["wall_s"] = result.wall_s + resolution_wall_s;  // the campaign's and its resolution check's
    j["common_packings"] = plan.common_packings;
    j["level_pellets"] = plan.level_pellets;
    if (!run.resolution.empty()) {
      j["resolution_check"] = nlohmann::json::array();
      for (const auto& check : run.resolution) j["resolution_check"].push_back(ResolutionCheckToJson(check, plan));
    }
    j["runs_simulated"] = run.runs_simulated;
    j["runs_resumed"] = run.runs_resumed;
    j["archive"] = options.archive_path;
    nlohmann::json tj = nlohmann::json::array();
    for (const auto& t : trends) {
      nlohmann::json e = {{"parameter", std::string(t.parameter)}, {"based_on_moisture_pct", t.based_on_moisture_pct}};
      e["intercept"] = FiniteOrNull(t.line.intercept);
      e["slope_per_pct"] = FiniteOrNull(t.line.slope);
      e["r2"] = FiniteOrNull(t.line.r2);
      tj.push_back(e);
    }
    j["trends"] = tj;
    if (!o.predict_moisture.empty()) {
      j["predicted_parameters"] = nlohmann::json::array();
      for (double m : o.predict_moisture) {
        nlohmann::json p = {{"moisture_pct", m}};
        nlohmann::json outside = nlohmann::json::array();
        for (const auto& t : trends) {
          p[std::string(t.parameter)] = t.line.ok() ? nlohmann::json(t.line.At(m)) : nlohmann::json(nullptr);
          if (!TrendValueInRange(t, m, plan)) outside.push_back(std::string(t.parameter));
        }
        // A line extrapolated past a factor's physical range (a friction below 0) is no setting.
        p["outside_range"] = outside;
        j["predicted_parameters"].push_back(p);
      }
    }
    j["program_version"] = kProgramVersion;
    j["input"] = {{"config", o.config}, {"measurements", o.measurements}, {"jobs", o.jobs}};
    text = j.dump(2) + "\n";
  } else if (o.format == Format::kCsv) {
    text = Csv(header, rows);
  } else {
    std::ostringstream out;
    out << (o.format == Format::kMarkdown ? MarkdownTable(header, rows, 2) : TerminalTable(result, plan));
    out << "\nParameter trends against moisture content (least-squares line):\n";
    if (trends.empty() || trends[0].based_on_moisture_pct.size() < 2)
      out << "  (needs two or more verified moisture contents)\n";
    else for (const auto& t : trends)
      out << "  " << t.parameter << " = " << Fmt(t.line.intercept, 6) << (t.line.slope < 0 ? " - " : " + ")
          << Fmt(std::abs(t.line.slope), 6) << " * moisture_pct   (R^2 " << Fmt(t.line.r2, 3) << ")\n";
    for (double m : o.predict_moisture) {
      out << "Parameters predicted at " << FormatNumber(m) << " % moisture:";
      for (const auto& t : trends)
        out << " " << t.parameter << " = " << Fmt(t.line.At(m), 5)
            << (TrendValueInRange(t, m, plan) ? "" : " (outside its physical range)");
      out << "\n";
    }
    for (const auto& check : run.resolution) out << ResolutionCheckText(check, plan);
    for (const auto& [moisture, c] : curves) out << curve_text(moisture, c);
    for (const auto& m : result.results)
      for (const auto& r : m.rounds)
        if (r.common_packings > 0)
          out << "moisture " << m.moisture_pct << " %, round " << r.round << ": " << PackingBlocksText(r, plan) << "\n";
    for (const auto& m : result.results)
      out << "moisture " << m.moisture_pct << " %: " << MoistureMessage(m, plan) << " (" << m.runs << " runs"
          << (plan.loadings.size() > 1 ? " of " + std::to_string(plan.loadings.size()) + " simulations each" : std::string())
          << ", "
          << FormatNumber(m.wall_s, 3) << " s)\n";
    out << "runs simulated " << run.runs_simulated << ", resumed " << run.runs_resumed << ", wall "
        << FormatNumber(result.wall_s + resolution_wall_s, 4) << " s"
        << (run.resolution.empty() ? std::string()
                                   : " (resolution check " + FormatNumber(resolution_wall_s, 4) + " s)")
        << "; archive " << options.archive_path << "\n";
    text = out.str();
  }
  if (!o.html.empty()) WriteOutput(o.html, CalibrationHtmlReport(result, plan, trends, run.resolution, o.command_line, curves));
  WriteOutput(o.output, WithVersionRecord(o.format, o.output, o.command_line, text));
  bool all_verified = true;
  for (const auto& m : result.results) all_verified &= m.verified();
  // A calibration that the verification did not confirm is reported, but not as a success.
  if (!all_verified) throw CLI::RuntimeError(4);
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Calibrate the bond parameters per moisture content: design, DEM runs, ANOVA, search, verification");
  cmd->add_option("--config", o->config, "Campaign configuration (TOML; docs/calibrate.md)")->required();
  cmd->add_option("--measurements", o->measurements, "Measured TPA table (CSV: loading, moisture_pct, response columns)")
      ->required();
  cmd->add_option("--moisture", o->moistures, "Moisture content(s) in percent to calibrate (default: all measured)");
  cmd->add_option("--loading", o->loading,
                  "axial, radial, or axial,radial to calibrate one parameter set against both (default: from the configuration)");
  cmd->add_option("--jobs", o->jobs, "Simulations run at once (default 1)");
  cmd->add_option("--archive", o->archive, "Campaign archive (HDF5; default <config name>.h5); rerun to resume");
  cmd->add_option("--predict-moisture", o->predict_moisture, "Also print the parameters the trend lines give at this moisture content");
  cmd->add_option("--html", o->html, "Write a self-contained HTML report (atomically; - for standard output)");
  cmd->add_option("--resolution-check", o->resolution_mm,
                  "After the campaign, re-simulate each moisture content's result with these finer sphere radii (mm, "
                  "comma-separated) on packings matched in solid fraction and bonds per sphere")
      ->delimiter(',');
  cmd->add_option("--resolution-pellets", o->resolution_pellets,
                  "Pellets per finer radius of --resolution-check (default: the campaign's replicates)");
  cmd->add_option("--resolution-softening-exponent", o->resolution_softening_exponent,
                  "With --resolution-check: carry the hardening or softening ratio h to finer spheres as h x (R/R0)^G "
                  "(default 0: as calibrated)")
      ->each([o](const std::string&) { o->resolution_softening_given = true; });
  cmd->add_option("--resolution-transfer", o->resolution_transfer,
                  "How --resolution-check carries the bond stiffness to finer spheres: fixed (k_n, k_t as calibrated; "
                  "default) or modulus (times R0/R, holding the bond modulus k_n (R_i + R_j))");
  cmd->add_option("--measured-curve", o->measured_curves,
                  "MOISTURE=FILE[,test=N][,invert]: a measured TPA curve (any file `tpa` reads; test N of a multi-test "
                  "file, displacement inverted) to compare with the mean first downstroke of that moisture content's "
                  "pellets (repeatable)");
  AddFormatOption(cmd, &o->format);
  cmd->add_option("-o,--output", o->output, "Write the final table to this file (atomically; - for standard output)");
  cmd->add_flag("--force", o->force, "Replace existing output files (or a foreign --archive) even when they are not of their kind");
  AddVerbosityFlags(cmd, &o->verbosity);
  cmd->callback([o, cmd] {
    o->command_line = "pelletcal calibrate";
    for (const auto& opt : cmd->get_options())
      for (const auto& v : opt->results())
        // --format's results hold the mapped enum value; the command line shows the name given.
        o->command_line += " " + opt->get_name() + " " + (opt->get_name() == "--format" ? FormatName(o->format) : v);
    RunCalibrate(*o);
  });
}

}  // namespace pelletcal::cli
