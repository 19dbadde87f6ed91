#include "calibrate_html.h"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <limits>
#include <sstream>

#include "campaign.h"
#include "pelletcal/calibration/curve_band.h"
#include "common.h"
#include "fit_report.h"

namespace pelletcal::cli {
namespace {

using calibration::CampaignPlan;
using calibration::CampaignResult;
using calibration::MoistureResult;
using calibration::ResponseStats;
using calibration::RoundResult;

std::string Anchor(int moisture) { return "m" + std::to_string(moisture); }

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

// Force-displacement curves at the reported point of one moisture content: every verification
// and confirmation run (thin), the mean of their first downstroke with its 95 % band, and the
// measured hardness with its SD at the end of the stroke when hardness is a response.
// `title`: "moisture 10 %" or "moisture 10 %, radial"; `measured` (NaN: none) and its SD: the
// measured hardness drawn at the end of the stroke.
std::string CurvesSvg(const std::vector<calibration::RunRecord>& runs, const std::string& title, double measured,
                      double measured_sd, const MeasuredCurveComparison* curve) {
  const double w = 520, h = 300, left = 55, bottom = 40, top = 25;
  const calibration::CurveBand band = calibration::FirstDownstrokeBand(runs);
  double max_d = 0, max_f = 0;
  for (const auto& run : runs)
    for (std::size_t i = 0; i < run.force_n.size(); ++i) {
      max_d = std::max(max_d, run.displacement_m[i] * 1e3);
      max_f = std::max(max_f, run.force_n[i]);
    }
  if (std::isfinite(measured)) max_f = std::max(max_f, measured + measured_sd);
  if (curve != nullptr)
    for (double f : curve->distance.measured_n) max_f = std::max(max_f, f);
  if (!(max_d > 0)) max_d = 1;
  if (!(max_f > 0)) max_f = 1;
  max_f *= 1.1;
  const double pw = w - left - 10, ph = h - top - bottom;
  auto px = [&](double d) { return left + pw * d / max_d; };
  // Inside the frame: a band whose lower bound is below 0 N (few, scattered pellets) is cut at the axis.
  auto py = [&](double f) { return std::clamp(top + ph * (1 - f / max_f), top, top + ph); };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
    << "' font-family='sans-serif' font-size='11'><text x='" << left << "' y='15'>" << XmlEscape(title) << ": "
    << runs.size() << " runs at the reported point, force on the fixed plate</text>";
  s << "<rect x='" << left << "' y='" << top << "' width='" << pw << "' height='" << ph << "' fill='none' stroke='black'/>";
  for (int t = 0; t <= 4; ++t) {
    s << "<text x='" << px(max_d * t / 4) << "' y='" << h - bottom + 14 << "' text-anchor='middle'>"
      << FormatNumber(max_d * t / 4, 3) << "</text><text x='" << left - 4 << "' y='" << py(max_f * t / 4) + 4
      << "' text-anchor='end'>" << FormatNumber(max_f * t / 4, 3) << "</text>";
  }
  for (const auto& run : runs) {
    s << "<polyline fill='none' stroke-width='0.7' stroke='#3b6fb6' stroke-opacity='0.35' points='";
    for (std::size_t i = 0; i < run.force_n.size(); ++i)
      s << FormatNumber(px(run.displacement_m[i] * 1e3), 5) << "," << FormatNumber(py(run.force_n[i]), 5) << " ";
    s << "'/>";
  }
  if (band.runs >= 2) {  // the 95 % band of the mean first downstroke, then the mean on top
    s << "<polygon class='band' fill='#f0ad4e' fill-opacity='0.45' stroke='none' points='";
    for (std::size_t p = 0; p < band.displacement_m.size(); ++p)
      s << FormatNumber(px(band.displacement_m[p] * 1e3), 5) << "," << FormatNumber(py(band.high_n[p]), 5) << " ";
    for (std::size_t p = band.displacement_m.size(); p-- > 0;)
      s << FormatNumber(px(band.displacement_m[p] * 1e3), 5) << "," << FormatNumber(py(band.low_n[p]), 5) << " ";
    s << "'/>";
  }
  if (band.runs >= 1) {
    s << "<polyline class='mean' fill='none' stroke-width='2' stroke='#c0392b' points='";
    for (std::size_t p = 0; p < band.displacement_m.size(); ++p)
      s << FormatNumber(px(band.displacement_m[p] * 1e3), 5) << "," << FormatNumber(py(band.mean_n[p]), 5) << " ";
    s << "'/>";
  }
  int legend_y = top + 14;
  const double legend_x = left + 8;
  s << "<text x='" << legend_x << "' y='" << legend_y << "' fill='#c0392b'>mean first downstroke of " << band.runs
    << " runs, 95 % band</text>";
  if (std::isfinite(measured) && !band.displacement_m.empty()) {
    const double x = px(band.displacement_m.back() * 1e3);
    s << "<line x1='" << x << "' x2='" << x << "' y1='" << py(measured - measured_sd) << "' y2='"
      << py(measured + measured_sd) << "' stroke='black' stroke-width='1.5'/><circle class='measured' cx='" << x
      << "' cy='" << py(measured) << "' r='4' fill='black'/>";
    legend_y += 14;
    s << "<text x='" << legend_x << "' y='" << legend_y << "'>\u25cf measured hardness " << FormatNumber(measured, 4)
      << " \u00b1 " << FormatNumber(measured_sd, 3) << " N (SD)</text>";
  }
  // The measured curve's first downstroke from its trigger, drawn on the pellets' stroke: the
  // distance compares the two on the normalised stroke s = d / d_turn.
  if (curve != nullptr && !band.displacement_m.empty()) {
    const calibration::CurveDistance& d = curve->distance;
    const double stroke_mm = band.displacement_m.back() * 1e3;
    s << "<polyline class='measured-curve' fill='none' stroke-width='2' stroke='black' stroke-dasharray='5,3' points='";
    for (std::size_t p = 0; p < d.stroke.size(); ++p)
      s << FormatNumber(px(d.stroke[p] * stroke_mm), 5) << "," << FormatNumber(py(d.measured_n[p]), 5) << " ";
    s << "'/>";
    legend_y += 14;
    s << "<text x='" << legend_x << "' y='" << legend_y << "'>- - measured curve "
      << XmlEscape(std::filesystem::path(curve->file).filename().string()) << " (on the pellets' stroke)</text>";
    legend_y += 14;
    s << "<text x='" << legend_x << "' y='" << legend_y << "'>RMS distance of the mean "
      << FormatOrDash(d.relative_percent, 3) << " % of its peak [" << FormatOrDash(d.low_percent, 3) << ", "
      << FormatOrDash(d.high_percent, 3) << "]</text>";
  }
  s << "<text x='" << left + pw / 2 << "' y='" << h - 5 << "' text-anchor='middle'>displacement (mm)</text>"
    << "<text transform='translate(14," << top + ph / 2 << ") rotate(-90)' text-anchor='middle'>force (N)</text></svg>";
  return s.str();
}

// The curves of one moisture content's reported point: one plot, or in a joint calibration one
// per loading direction (each with its own measured hardness); the measured curve is compared
// with the first direction's pellets.
std::string PointCurvesSvg(const RoundResult& r, int moisture, const CampaignPlan& plan,
                           const MeasuredCurveComparison* curve) {
  const std::vector<calibration::RunRecord> runs = r.PelletsAtPoint();
  const auto measured_hardness = [&](bool joint, core::Loading loading, double* mean, double* sd) {
    *mean = std::numeric_limits<double>::quiet_NaN();
    *sd = 0.0;
    for (std::size_t k = 0; k < plan.responses.size() && k < r.responses.size(); ++k) {
      const calibration::ResponseMapping& resp = plan.responses[k];
      if (resp.metric == nullptr || resp.metric->name != "hardness" || resp.joint != joint) continue;
      if (joint && resp.loading != loading) continue;
      *mean = r.responses[k].measured;
      *sd = std::isfinite(r.responses[k].measured_sd) ? r.responses[k].measured_sd : 0.0;
    }
  };
  const std::string title = "moisture " + std::to_string(moisture) + " %";
  double mean = 0, sd = 0;
  if (plan.loadings.size() < 2) {
    measured_hardness(false, core::Loading::kAxial, &mean, &sd);
    return CurvesSvg(runs, title, mean, sd, curve);
  }
  std::string svgs;
  for (std::size_t l = 0; l < plan.loadings.size(); ++l) {
    const std::string name(calibration::LoadingName(plan.loadings[l]));
    std::vector<calibration::RunRecord> direction = runs;
    for (calibration::RunRecord& run : direction) {
      const auto found = run.curves_by_loading.find(name);
      run.displacement_m = found != run.curves_by_loading.end() ? found->second.displacement_m : std::vector<double>{};
      run.force_n = found != run.curves_by_loading.end() ? found->second.force_n : std::vector<double>{};
    }
    measured_hardness(true, plan.loadings[l], &mean, &sd);
    svgs += CurvesSvg(direction, title + ", " + name, mean, sd, l == 0 ? curve : nullptr);
  }
  return svgs;
}

// One factor against moisture: the reported value of each moisture content (filled when
// verified, hollow otherwise) and the least-squares trend line over the verified ones.
std::string ParameterSvg(const CampaignResult& result, const calibration::ParameterTrend* trend, std::size_t f,
                         const calibration::CampaignPlan& plan) {
  const double w = 420, h = 250, left = 70, right = 12, top = 28, bottom = 40;
  const double pw = w - left - right, ph = h - top - bottom;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_lo = kInf, x_hi = -kInf, y_lo = kInf, y_hi = -kInf;
  for (const MoistureResult& m : result.results) {
    const double v = m.Chosen().chosen_actual[f];
    if (!std::isfinite(v)) continue;
    x_lo = std::min(x_lo, double(m.moisture_pct));
    x_hi = std::max(x_hi, double(m.moisture_pct));
    y_lo = std::min(y_lo, v);
    y_hi = std::max(y_hi, v);
  }
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
    << "' font-family='sans-serif' font-size='11'><text x='" << left << "' y='15'>"
    << XmlEscape(std::string(plan.factors[f]->report_name)) << " against moisture</text>";
  if (!std::isfinite(x_lo)) return s.str() + "</svg>";
  if (x_hi - x_lo < 1) { x_lo -= 1; x_hi += 1; }
  const double pad = y_hi > y_lo ? 0.1 * (y_hi - y_lo) : 0.1 * std::max(std::abs(y_hi), 1e-30);
  y_lo -= pad;
  y_hi += pad;
  auto px = [&](double x) { return left + pw * (x - x_lo) / (x_hi - x_lo); };
  auto py = [&](double y) { return top + ph * (1 - (y - y_lo) / (y_hi - y_lo)); };
  s << "<rect x='" << left << "' y='" << top << "' width='" << pw << "' height='" << ph
    << "' fill='none' stroke='#999'/>";
  for (int t = 0; t <= 4; ++t) {
    const double y = y_lo + (y_hi - y_lo) * t / 4;
    s << "<text x='" << left - 4 << "' y='" << py(y) + 4 << "' text-anchor='end'>" << FormatNumber(y, 3) << "</text>";
  }
  for (const MoistureResult& m : result.results)
    s << "<text x='" << px(m.moisture_pct) << "' y='" << top + ph + 14 << "' text-anchor='middle'>" << m.moisture_pct
      << "</text>";
  if (trend != nullptr && trend->line.ok() && trend->based_on_moisture_pct.size() >= 2)
    s << "<line x1='" << px(x_lo) << "' y1='" << py(trend->line.At(x_lo)) << "' x2='" << px(x_hi) << "' y2='"
      << py(trend->line.At(x_hi)) << "' stroke='#3b6fb6' stroke-dasharray='5,3'/><text x='" << left + pw
      << "' y='" << top - 4 << "' text-anchor='end' fill='#3b6fb6'>trend of the verified, R\u00b2 "
      << FormatNumber(trend->line.r2, 3) << "</text>";
  for (const MoistureResult& m : result.results) {
    const double v = m.Chosen().chosen_actual[f];
    if (!std::isfinite(v)) continue;
    s << "<circle cx='" << px(m.moisture_pct) << "' cy='" << py(v) << "' r='4.5' stroke='#3b6fb6' stroke-width='1.5' fill='"
      << (m.verified() ? "#3b6fb6" : "white") << "'><title>" << m.moisture_pct << " %: " << FormatNumber(v, 5) << " ("
      << calibration::MoistureStatusName(m.status) << ")</title></circle>";
  }
  s << "<text x='" << left + pw / 2 << "' y='" << h - 5
    << "' text-anchor='middle'>moisture content (%); filled: verified, hollow: not verified</text></svg>";
  return s.str();
}

std::string ParameterTable(const CampaignResult& result, const calibration::CampaignPlan& plan) {
  std::vector<std::string> header{"moisture (%)", "status"};
  for (const calibration::CalibrationFactor* f : plan.factors) header.emplace_back(f->report_name);
  for (const char* h : {"reported round", "rounds", "runs"}) header.emplace_back(h);
  std::vector<std::vector<std::string>> rows;
  for (const MoistureResult& m : result.results) {
    const RoundResult& r = m.Chosen();
    std::vector<std::string> row{"<a href='#" + Anchor(m.moisture_pct) + "'>" + std::to_string(m.moisture_pct) + "</a>",
                                 std::string(calibration::MoistureStatusName(m.status))};
    for (double v : r.chosen_actual) row.push_back(FormatOrDash(v, 5));
    row.push_back(std::to_string(r.round));
    row.push_back(std::to_string(m.rounds.size()));
    row.push_back(std::to_string(m.runs));
    rows.push_back(row);
  }
  return HtmlTable(header, rows, /*escape_cells=*/false);
}

// One row per moisture content and response, matched or reported only, with the signed delta.
std::string ResponseTable(const CampaignResult& result, const CampaignPlan& plan) {
  const std::string ci = VerdictIntervalText(plan);
  const std::vector<std::string> header{"moisture (%)", "response", "what it is", "matched", "measured",
                                        "surface prediction", "simulated mean \u00b1 SD", "pellets",
                                        "\u03b4 (%) [" + ci + "]", "verdict"};
  std::vector<std::vector<std::string>> rows;
  for (const MoistureResult& m : result.results) {
    const RoundResult& r = m.Chosen();
    for (std::size_t k = 0; k < plan.responses.size(); ++k) {
      const ResponseStats& st = r.responses[k];
      const auto& response = plan.responses[k];
      const std::string verdict(calibration::VerdictName(st.verdict));
      const char* colour = verdict == "inside" ? "#2e7d32" : verdict == "outside" ? "#c62828" : "#8a6d00";
      rows.push_back({std::to_string(m.moisture_pct), XmlEscape(response.column), XmlEscape(std::string(response.metric->label)),
                      response.matched() ? "yes" : "reported", FormatOrDash(st.measured), FormatOrDash(st.predicted),
                      FormatOrDash(st.mean) + " \u00b1 " + FormatOrDash(st.sd, 2), std::to_string(st.n),
                      FormatWithInterval(st.delta_signed_percent, st.delta_low_percent, st.delta_high_percent),
                      std::string("<span style='color:") + colour + "'>" + XmlEscape(verdict) + "</span>"});
    }
  }
  return HtmlTable(header, rows, /*escape_cells=*/false);
}

std::string ResolutionTable(const std::vector<calibration::ResolutionCheck>& checks, const CampaignPlan& plan) {
  const std::vector<std::string> header{"moisture (%)", "sphere radius (mm)", "bond stiffness \u00d7",
                                        "softening ratio \u00d7", "pellets",
                                        "solid fraction", "bonds per sphere", "response", "mean",
                                        "shift vs calibration (%) [" +
                                        FormatNumber(100 * plan.confidence) + " % Welch]", "shift within the tolerance",
                                        "\u03b4 vs measured (%)"};
  std::vector<std::vector<std::string>> rows;
  for (const auto& check : checks)
    for (const auto& level : check.levels)
      for (std::size_t k = 0; k < plan.responses.size(); ++k) {
        const ResponseStats& st = level.responses[k];
        rows.push_back({std::to_string(check.moisture_pct), FormatOrDash(level.particle_radius_m * 1e3, 3),
                        FormatOrDash(level.stiffness_scale, 4), FormatOrDash(level.softening_scale, 4),
                        std::to_string(level.runs.size()), FormatOrDash(level.achieved.solid_fraction, 3),
                        FormatOrDash(level.achieved.bonds_per_particle, 3), XmlEscape(plan.responses[k].column), FormatOrDash(st.mean),
                        FormatWithInterval(level.shift_percent[k], level.shift_low_percent[k], level.shift_high_percent[k]),
                        std::string(calibration::VerdictName(level.shift_verdict[k])) + " (\u00b1" +
                            FormatNumber(plan.responses[k].Tolerance(plan.tolerance_percent)) + " %)",
                        FormatOrDash(st.delta_signed_percent, 3)});
      }
  return HtmlTable(header, rows, /*escape_cells=*/false);
}

std::string RoundsList(const MoistureResult& m, const CampaignPlan& plan) {
  std::ostringstream b;
  b << "<p>" << XmlEscape(MoistureMessage(m, plan)) << "</p><ol>";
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
  b << "</ol>";
  return b.str();
}

}  // namespace

std::string CalibrationHtmlReport(const CampaignResult& result, const CampaignPlan& plan,
                                  const std::vector<calibration::ParameterTrend>& trends,
                                  const std::vector<calibration::ResolutionCheck>& resolution,
                                  const std::string& inputs, const MeasuredCurves& curves) {
  std::ostringstream b;
  b << "<nav><b>Contents</b><ul><li><a href='#parameters'>Calibrated parameters</a></li>"
    << "<li><a href='#responses'>Every response, matched or not</a></li>"
    << "<li><a href='#trends'>Parameters against moisture</a></li>"
    << "<li><a href='#plots'>Responses and curves</a></li>"
    << (resolution.empty() ? "" : "<li><a href='#resolution'>Resolution check</a></li>") << "<li>Per moisture content:";
  for (const MoistureResult& m : result.results)
    b << " <a href='#" << Anchor(m.moisture_pct) << "'>" << m.moisture_pct << " %</a>";
  b << "</li></ul></nav>";
  b << "<details><summary>Inputs</summary><pre>" << XmlEscape(inputs) << "</pre></details>";
  b << "<h2 id='parameters'>Calibrated parameters</h2>" << ParameterTable(result, plan);
  b << "<h2 id='responses'>Every response, matched or not</h2>"
    << "<p>\u03b4 = (simulated mean \u2212 measured) / measured, with its interval from the pellets of the reported "
       "round; a moisture content is verified only when every matched response's interval lies within \u00b1"
    << XmlEscape(ToleranceText(plan)) << ".</p>" << ResponseTable(result, plan);
  b << "<h2 id='trends'>Parameters against moisture</h2><div class='plots'>";
  for (std::size_t f = 0; f < plan.factors.size(); ++f) {
    const calibration::ParameterTrend* trend = nullptr;
    for (const auto& t : trends)
      if (t.parameter == plan.factors[f]->report_name) trend = &t;
    b << ParameterSvg(result, trend, f, plan);
  }
  b << "</div><h2 id='plots'>Measured and simulated responses</h2><div class='plots'>";
  for (std::size_t k = 0; k < plan.responses.size(); ++k) b << BarsSvg(result, k, plan.responses[k].column);
  b << "</div><h3>Force-displacement curves at the reported point</h3><div class='plots'>";
  for (const auto& m : result.results) {
    const auto curve = curves.find(m.moisture_pct);
    b << PointCurvesSvg(m.Chosen(), m.moisture_pct, plan, curve == curves.end() ? nullptr : &curve->second);
  }
  b << "</div>";
  if (!resolution.empty())
    b << "<h2 id='resolution'>Resolution check</h2><p>The reported parameters re-simulated with finer spheres on "
         "packings matched in solid fraction and bonds per sphere, "
      << XmlEscape(ResolutionRuleText(resolution.front()))
      << " (<code>--resolution-transfer</code>, <code>--resolution-softening-exponent</code>); the shift is "
         "against the calibration pellets' mean.</p>"
      << ResolutionTable(resolution, plan);
  for (const MoistureResult& m : result.results) {
    const RoundResult& chosen = m.Chosen();
    // A secant round fits no surfaces of its own: it stepped on the first round's.
    const RoundResult& r = chosen.secant ? m.rounds.front() : chosen;
    b << "<h2 id='" << Anchor(m.moisture_pct) << "'>Moisture " << m.moisture_pct << " % ("
      << XmlEscape(std::string(calibration::MoistureStatusName(m.status))) << ")</h2>" << RoundsList(m, plan);
    b << "<details><summary>Response surfaces of round " << r.round
      << (chosen.secant ? " (the reported round " + std::to_string(chosen.round) + " is a secant step from them)"
                        : std::string())
      << ", ANOVA and diagnostics</summary><p>" << XmlEscape(chosen.search.selection_rule) << "</p>";
    ActualCoding coding;
    for (std::size_t f = 0; f < plan.factors.size(); ++f) {
      coding.centre.push_back(r.levels[f].centre);
      coding.step.push_back(r.levels[f].step);
      coding.names.emplace_back(plan.factors[f]->report_name);
    }
    const double alpha = r.coded.size() > 0 ? r.coded.cwiseAbs().maxCoeff() : 1.0;
    for (const auto& model : r.models) b << FitReportHtmlSection(model, coding, alpha);
    b << "</details>";
  }
  return HtmlPage("Calibration per moisture content", b.str());
}

}  // namespace pelletcal::cli
