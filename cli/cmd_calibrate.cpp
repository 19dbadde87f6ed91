// pelletcal calibrate: the per-moisture calibration campaign end to end.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "campaign.h"
#include "campaign_archive.h"
#include "commands.h"
#include "common.h"
#include "fit_report.h"

namespace pelletcal::cli {
namespace {

using calibration::CampaignPlan;
using calibration::CampaignResult;
using calibration::FactorTable;
using calibration::ResponseStats;
using calibration::RoundResult;

struct CalibrateOptions {
  std::string config, measurements, archive, html, output, loading;
  std::vector<int> moistures;
  std::vector<double> predict_moisture;
  std::vector<double> resolution_mm;  // --resolution-check radii (mm)
  int resolution_pellets = 0;         // --resolution-pellets (0: the campaign's replicates)
  int jobs = 1;
  Format format = Format::kTable;
  std::string command_line;
  bool force = false;
};

std::string Fmt(double v, int digits = 4) { return std::isfinite(v) ? FormatNumber(v, digits) : "-"; }

// Rows of the final table: one per moisture content.
std::vector<std::vector<std::string>> SummaryRows(const CampaignResult& result, const CampaignPlan& plan,
                                                  std::vector<std::string>* header, bool full_precision) {
  const auto Fmt = [full_precision](double v, int digits = 4) {
    return std::isfinite(v) ? FormatNumber(v, full_precision ? 17 : digits) : std::string("-");
  };
  *header = {"moisture_pct", "status"};
  for (const auto& f : FactorTable()) header->emplace_back(f.report_name);
  for (const auto& r : plan.responses) {
    header->push_back(r.column + " measured");
    header->push_back(r.column + " predicted");
    header->push_back(r.column + " simulated mean");
    header->push_back(r.column + " simulated sd");
    header->push_back(r.column + " pellets");
    header->push_back(r.column + " delta_percent");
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
      row.push_back(Fmt(s.delta_percent, 3));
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

// The terminal table: parameters, then per response "measured", "simulated mean +- sd" and
// delta; responses that are not targets are marked with "(not matched)".
std::string TerminalTable(const CampaignResult& result, const CampaignPlan& plan) {
  std::vector<std::string> header{"moisture %", "status"};
  for (const auto& f : FactorTable()) header.emplace_back(f.table_header);
  for (const auto& r : plan.responses) {
    header.push_back(r.column + (r.weight > 0 ? "" : " (not matched)"));
    header.push_back("simulated");
    // Confirmed rows rest on fresh pellets whose looks are Bonferroni-corrected.
    const double confirmed = plan.LookConfidence(true);
    header.push_back("delta % [" + FormatNumber(100 * plan.confidence) + " % CI" +
                     (confirmed != plan.confidence && plan.confirm_on_fresh_seeds
                          ? "; confirmed " + FormatNumber(100 * confirmed, 4) + " %"
                          : std::string()) +
                     "]");
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : result.results) {
    const RoundResult& r = m.Chosen();
    std::vector<std::string> row{std::to_string(m.moisture_pct), std::string(calibration::MoistureStatusName(m.status))};
    for (double v : r.chosen_actual) row.push_back(Fmt(v, 4));
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const ResponseStats& st = r.responses[k];
      row.push_back(Fmt(st.measured));
      row.push_back(Fmt(st.mean) + " +- " + Fmt(st.sd, 2) + " (n " + std::to_string(st.n) + ")");
      row.push_back(Fmt(st.delta_signed_percent, 3) + " [" + Fmt(st.delta_low_percent, 3) + ", " +
                    Fmt(st.delta_high_percent, 3) + "]");
    }
    rows.push_back(row);
  }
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
  out << "columns:";
  for (std::size_t k = 0; k < plan.responses.size(); ++k)
    out << (k ? ";" : "") << " " << plan.responses[k].column << " = " << plan.responses[k].metric->label;
  out << "\n";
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

// Grouped bars: measured (with SD) and simulated (with SD) per moisture content.
std::string BarsSvg(const CampaignResult& result, std::size_t k, const std::string& name) {
  const double w = 520, h = 280, left = 55, bottom = 40, top = 25;
  double max_v = 0;
  for (const auto& m : result.results) {
    const auto& s = m.Chosen().responses[k];
    for (double v : {s.measured + (std::isfinite(s.measured_sd) ? s.measured_sd : 0), s.mean + (std::isfinite(s.sd) ? s.sd : 0)})
      if (std::isfinite(v)) max_v = std::max(max_v, v);  // a reported-only response may have no measured value
  }
  if (!(max_v > 0)) max_v = 1;
  max_v *= 1.1;
  const double plot_h = h - bottom - top, plot_w = w - left - 10;
  const double group = plot_w / std::max<std::size_t>(1, result.results.size());
  auto y = [&](double v) { return top + plot_h * (1 - v / max_v); };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
    << "' font-family='sans-serif' font-size='11'><text x='" << left << "' y='15'>" << XmlEscape(name)
    << ": measured (grey) and simulated (blue), mean and SD</text>";
  for (int t = 0; t <= 4; ++t) {
    const double v = max_v * t / 4;
    s << "<line x1='" << left << "' x2='" << w - 10 << "' y1='" << y(v) << "' y2='" << y(v) << "' stroke='#ddd'/>"
      << "<text x='" << left - 4 << "' y='" << y(v) + 4 << "' text-anchor='end'>" << FormatNumber(v, 3) << "</text>";
  }
  for (std::size_t i = 0; i < result.results.size(); ++i) {
    const auto& m = result.results[i];
    const auto& st = m.Chosen().responses[k];
    const double x0 = left + group * static_cast<double>(i) + group * 0.15, bw = group * 0.33;
    const double values[2] = {st.measured, st.mean}, sds[2] = {st.measured_sd, st.sd};
    const char* colours[2] = {"#999", "#3b6fb6"};
    for (int b = 0; b < 2; ++b) {
      if (!std::isfinite(values[b])) continue;
      const double x = x0 + b * bw;
      s << "<rect x='" << x << "' y='" << y(values[b]) << "' width='" << bw * 0.95 << "' height='"
        << y(0) - y(values[b]) << "' fill='" << colours[b] << "'/>";
      if (std::isfinite(sds[b]))
        s << "<line x1='" << x + bw * 0.47 << "' x2='" << x + bw * 0.47 << "' y1='" << y(values[b] - sds[b])
          << "' y2='" << y(values[b] + sds[b]) << "' stroke='black'/>";
    }
    s << "<text x='" << x0 + bw << "' y='" << h - bottom + 15 << "' text-anchor='middle'>" << m.moisture_pct
      << " %</text>";
  }
  s << "<text x='" << left + plot_w / 2 << "' y='" << h - 5 << "' text-anchor='middle'>moisture content</text></svg>";
  return s.str();
}

// Force-displacement curves of the verification runs of one moisture content.
std::string CurvesSvg(const RoundResult& r, int moisture) {
  const double w = 520, h = 300, left = 55, bottom = 40, top = 25;
  double max_d = 0, max_f = 0;
  for (const auto& run : r.verification_runs)
    for (std::size_t i = 0; i < run.force_n.size(); ++i) {
      max_d = std::max(max_d, run.displacement_m[i] * 1e3);
      max_f = std::max(max_f, run.force_n[i]);
    }
  if (!(max_d > 0)) max_d = 1;
  if (!(max_f > 0)) max_f = 1;
  max_f *= 1.1;
  const double pw = w - left - 10, ph = h - top - bottom;
  auto px = [&](double d) { return left + pw * d / max_d; };
  auto py = [&](double f) { return top + ph * (1 - f / max_f); };
  const char* colours[] = {"#3b6fb6", "#d9534f", "#5cb85c", "#f0ad4e", "#8e44ad"};
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
    << "' font-family='sans-serif' font-size='11'><text x='" << left << "' y='15'>moisture " << moisture
    << " %: verification runs, force on the fixed plate</text>";
  s << "<rect x='" << left << "' y='" << top << "' width='" << pw << "' height='" << ph << "' fill='none' stroke='black'/>";
  for (int t = 0; t <= 4; ++t) {
    s << "<text x='" << px(max_d * t / 4) << "' y='" << h - bottom + 14 << "' text-anchor='middle'>"
      << FormatNumber(max_d * t / 4, 3) << "</text><text x='" << left - 4 << "' y='" << py(max_f * t / 4) + 4
      << "' text-anchor='end'>" << FormatNumber(max_f * t / 4, 3) << "</text>";
  }
  for (std::size_t c = 0; c < r.verification_runs.size(); ++c) {
    const auto& run = r.verification_runs[c];
    s << "<polyline fill='none' stroke-width='1' stroke='" << colours[c % 5] << "' points='";
    for (std::size_t i = 0; i < run.force_n.size(); ++i)
      s << FormatNumber(px(run.displacement_m[i] * 1e3), 5) << "," << FormatNumber(py(run.force_n[i]), 5) << " ";
    s << "'/>";
  }
  s << "<text x='" << left + pw / 2 << "' y='" << h - 5 << "' text-anchor='middle'>displacement (mm)</text>"
    << "<text transform='translate(14," << top + ph / 2 << ") rotate(-90)' text-anchor='middle'>force (N)</text></svg>";
  return s.str();
}

std::string HtmlReport(const CampaignResult& result, const CampaignPlan& plan, const std::vector<std::string>& header,
                       const std::vector<std::vector<std::string>>& rows, const std::string& inputs) {
  std::ostringstream b;
  b << "<details><summary>Inputs</summary><pre>" << XmlEscape(inputs) << "</pre></details>";
  b << "<h2>Calibrated parameters</h2>" << HtmlTable(header, rows);
  b << "<h2>Decisions</h2><ul>";
  for (const auto& m : result.results) {
    b << "<li>moisture " << m.moisture_pct << " %: " << XmlEscape(MoistureMessage(m, plan)) << "<ol>";
    for (const auto& r : m.rounds)
      b << "<li>" << (r.secant ? std::string("secant step (no design runs)") : std::to_string(r.design_runs.size()) + " design runs")
        << (r.common_packings > 0 ? " (" + std::to_string(r.design_points.rows()) + " points on " +
                                        std::to_string(r.common_packings) + " common packings)"
                                  : std::string())
        << (r.pooled_runs.empty() ? std::string() : " + " + std::to_string(r.pooled_runs.size()) + " pooled earlier runs")
        << (r.level_runs.empty() ? std::string() : ", " + std::to_string(r.level_runs.size()) + " level pellets at the centre")
        << ", " << r.verification_runs.size() << " verification pellets"
        << (r.confirmation_runs.empty() ? std::string()
                                        : ", " + std::to_string(r.confirmation_runs.size()) + " confirmation pellets")
        << ": " << XmlEscape(DecisionText(r, plan)) << "</li>";
    b << "</ol></li>";
  }
  b << "</ul>";
  b << "<h2>Measured and simulated responses</h2><div class='plots'>";
  for (std::size_t k = 0; k < plan.responses.size(); ++k) b << BarsSvg(result, k, plan.responses[k].column);
  b << "</div><h2>Force-displacement curves of the verification runs</h2><div class='plots'>";
  for (const auto& m : result.results) b << CurvesSvg(m.Chosen(), m.moisture_pct);
  b << "</div>";
  for (const auto& m : result.results) {
    const RoundResult& chosen = m.Chosen();
    // A secant round fits no surfaces of its own: it stepped on the first round's.
    const RoundResult& r = chosen.secant ? m.rounds.front() : chosen;
    b << "<h2>Moisture " << m.moisture_pct << " %: response surfaces of round " << r.round << " ("
      << XmlEscape(std::string(calibration::MoistureStatusName(m.status)))
      << (chosen.secant ? "; reported round " + std::to_string(chosen.round) + " is a secant step from them" : std::string())
      << ")</h2><p>" << XmlEscape(chosen.search.selection_rule) << "</p>";
    ActualCoding coding;
    for (std::size_t f = 0; f < FactorTable().size(); ++f) {
      coding.centre.push_back(r.levels[f].centre);
      coding.step.push_back(r.levels[f].step);
      coding.names.emplace_back(FactorTable()[f].report_name);
    }
    const double alpha = r.coded.size() > 0 ? r.coded.cwiseAbs().maxCoeff() : 1.0;
    for (const auto& model : r.models) b << FitReportHtmlSection(model, coding, alpha);
  }
  return HtmlPage("Calibration per moisture content", b.str());
}

int RunCalibrate(const CalibrateOptions& o) {
  CampaignConfig config = LoadCampaignConfig(o.config);
  if (!o.loading.empty()) {
    if (o.loading != "axial" && o.loading != "radial")
      throw UserError("--loading '" + o.loading + "' must be axial or radial");
    SetLoading(config, o.loading == "radial" ? core::Loading::kRadial : core::Loading::kAxial);
  }
  if (o.jobs < 1) throw UserError("--jobs = " + std::to_string(o.jobs) + " must be >= 1");
  for (double m : o.predict_moisture)
    if (!(m > 0 && m < 100)) throw UserError("--predict-moisture = " + FormatNumber(m) + " must be in (0, 100)");
  // Outputs are checked before hours of simulation, not after; none may be an input.
  const std::string archive_path =
      o.archive.empty() ? std::filesystem::path(o.config).stem().string() + ".h5" : o.archive;
  CheckOutputPaths({{"-o", o.output, OutputKindOf(o.format)},
                    {"--html", o.html, OutputKind::kHtml},
                    {"--archive", archive_path, OutputKind::kCampaignArchive}},
                   {o.config, o.measurements}, o.force);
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
  const std::vector<calibration::MeasuredRow> measured = LoadMeasurements(o.measurements, config.plan);
  for (int m : moistures) {
    bool found = false;
    for (const auto& r : measured) found |= r.moisture_pct == m;
    if (!found) throw UserError(o.measurements + ": no measurements for --moisture " + std::to_string(m));
  }
  CampaignOptions options;
  options.moistures = moistures;
  options.jobs = o.jobs;
  {
    // More threads than cores make the runs wait on each other at every step barrier
    // (docs/dem.md, Threads): say so before hours of simulation.
    const long run_threads = config.plan.simulation.numerics.threads;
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
  options.show_progress = StderrIsTerminal();
  for (double r : o.resolution_mm) {
    if (!(r > 0 && r < config.plan.simulation.pellet.particle_radius_m * 1e3))
      throw UserError("--resolution-check " + FormatNumber(r) + " mm must be > 0 and below the calibration's sphere radius " +
                      FormatNumber(config.plan.simulation.pellet.particle_radius_m * 1e3) + " mm");
    options.resolution.particle_radii_m.push_back(r * 1e-3);
  }
  if (o.resolution_pellets != 0 && o.resolution_mm.empty())
    throw UserError("--resolution-pellets " + std::to_string(o.resolution_pellets) +
                    " needs --resolution-check (the finer radii to run them at)");
  if (o.resolution_pellets < 0 || o.resolution_pellets > 1000)
    throw UserError("--resolution-pellets " + std::to_string(o.resolution_pellets) +
                    " must be in 0..1000 (0: the campaign's replicates)");
  options.resolution.pellets = o.resolution_pellets;

  const CampaignRun run = RunCampaignFromCli(config, measured, options);
  const CampaignResult& result = run.result;
  const CampaignPlan& plan = config.plan;
  const std::vector<calibration::ParameterTrend> trends = calibration::FitParameterTrends(result);

  std::vector<std::string> header;
  const auto rows = SummaryRows(result, plan, &header, o.format == Format::kCsv);
  std::string text;
  if (o.format == Format::kJson) {
    nlohmann::json j;
    j["results"] = nlohmann::json::array();
    for (const auto& m : result.results) j["results"].push_back(MoistureResultToJson(m, plan, false));
    j["wall_s"] = result.wall_s;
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
        for (const auto& t : trends)
          p[std::string(t.parameter)] = t.line.ok() ? nlohmann::json(t.line.At(m)) : nlohmann::json(nullptr);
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
      for (const auto& t : trends) out << " " << t.parameter << " = " << Fmt(t.line.At(m), 5);
      out << "\n";
    }
    for (const auto& check : run.resolution) out << ResolutionCheckText(check, plan);
    for (const auto& m : result.results)
      for (const auto& r : m.rounds)
        if (r.common_packings > 0)
          out << "moisture " << m.moisture_pct << " %, round " << r.round << ": " << PackingBlocksText(r, plan) << "\n";
    for (const auto& m : result.results)
      out << "moisture " << m.moisture_pct << " %: " << MoistureMessage(m, plan) << " (" << m.runs << " runs, "
          << FormatNumber(m.wall_s, 3) << " s)\n";
    out << "runs simulated " << run.runs_simulated << ", resumed " << run.runs_resumed << ", wall "
        << FormatNumber(result.wall_s, 4) << " s; archive " << options.archive_path << "\n";
    text = out.str();
  }
  if (!o.html.empty()) {
    const auto html_rows = SummaryRows(result, plan, &header, false);
    WriteOutput(o.html, HtmlReport(result, plan, header, html_rows, o.command_line));
  }
  if (o.format == Format::kCsv && !o.output.empty() && !IsStdStream(o.output)) text = CsvVersionLine(o.command_line) + text;
  WriteOutput(o.output, text);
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
  cmd->add_option("--loading", o->loading, "axial or radial (default: from the configuration)");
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
  AddFormatOption(cmd, &o->format);
  cmd->add_option("-o,--output", o->output, "Write the final table to this file (atomically; - for standard output)");
  cmd->add_flag("--force", o->force, "Replace existing output files (or a foreign --archive) even when they are not of their kind");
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
