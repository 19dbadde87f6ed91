#include "fit_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <sstream>

#include "common.h"
#include "pelletcal/fit/diagnostics.h"
#include "plot_svg.h"

namespace pelletcal::cli {
namespace {

std::string Sci(double v, int digits = 4) {
  if (!std::isfinite(v)) return std::isnan(v) ? "" : (v > 0 ? "Inf" : "-Inf");
  return FormatNumber(v, digits);
}

std::string PValue(double p) {
  if (!std::isfinite(p)) return "";
  if (p < 1e-4) return "< 0.0001";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4f", p);
  return buffer;
}

std::string PadRight(const std::string& s, std::size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}
std::string PadLeft(const std::string& s, std::size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

// Plain-text table with right-aligned numeric columns.
std::string TextTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  std::ostringstream out;
  for (std::size_t c = 0; c < header.size(); ++c)
    out << (c ? "  " : "") << (c ? PadLeft(header[c], width[c]) : PadRight(header[c], width[c]));
  out << "\n";
  std::size_t total = 0;
  for (auto w : width) total += w + 2;
  out << std::string(total - 2, '-') << "\n";
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c)
      out << (c ? "  " : "") << (c ? PadLeft(row[c], width[c]) : PadRight(row[c], width[c]));
    out << "\n";
  }
  return out.str();
}

const std::vector<std::string> kAnovaHeader{"Source", "Sum of Squares", "df", "Mean Square", "F Value", "p-value", ""};
const std::vector<std::string> kCoefHeader{"Term", "Estimate", "Std. Error", "95% CI Low", "95% CI High", "t", "p-value", "VIF"};

std::vector<std::vector<std::string>> AnovaRows(const fit::FitReport& r) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& a : r.anova)
    rows.push_back({a.source, Sci(a.ss), std::to_string(a.df), Sci(a.ms), Sci(a.f), PValue(a.p), a.Significance()});
  return rows;
}

std::vector<std::vector<std::string>> CoefRows(const fit::FitReport& r) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& c : r.coefficients)
    rows.push_back({c.term, Sci(c.estimate, 5), Sci(c.std_error), Sci(c.ci_low, 5), Sci(c.ci_high, 5), Sci(c.t),
                    PValue(c.p), c.term == "Intercept" ? "" : Sci(c.vif, 5)});
  return rows;
}

std::vector<std::vector<std::string>> StatRows(const fit::FitReport& r) {
  const auto& s = r.statistics;
  return {{"Std. Dev.", Sci(s.std_dev)},   {"Mean", Sci(s.mean)},         {"C.V. %", Sci(s.cv_percent)},
          {"R-Squared", Sci(s.r2)},        {"Adj R-Squared", Sci(s.adj_r2)}, {"Pred R-Squared", Sci(s.pred_r2)},
          {"PRESS", Sci(s.press)},         {"Adeq Precision", Sci(s.adeq_precision)}};
}

std::string ActualEq(const fit::FitReport& r, const ActualCoding& coding) {
  if (coding.empty()) return "";
  return fit::ActualEquation(r.model, coding.centre, coding.step, coding.names, r.response_name, 6);
}

// Per-run diagnostics, Box-Cox and notes of one report (computed on demand; cheap).
struct Diagnosis {
  std::vector<fit::RunDiagnostic> runs;
  fit::BoxCoxResult box_cox;
  std::vector<std::string> notes;
};
Diagnosis Diagnose(const fit::FitReport& r) {
  Diagnosis d;
  if (!r.ok()) return d;
  d.runs = fit::RunDiagnostics(r);
  d.box_cox = fit::BoxCox(r);
  d.notes = fit::FitNotes(r, d.runs, d.box_cox);
  return d;
}

const std::vector<std::string> kRunHeader{"Run", "Actual", "Predicted", "Residual", "Leverage",
                                          "Int. Stud. Resid.", "Ext. Stud. Resid.", "Cook's D", "DFFITS"};

std::vector<std::vector<std::string>> RunRows(const Diagnosis& d) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& x : d.runs)
    rows.push_back({std::to_string(x.run), Sci(x.actual, 5), Sci(x.predicted, 5), Sci(x.residual, 4), Sci(x.leverage, 3),
                    Sci(x.studentized_internal, 3), Sci(x.studentized_external, 3), Sci(x.cooks_distance, 3),
                    Sci(x.dffits, 3)});
  return rows;
}

std::string BoxCoxLine(const fit::BoxCoxResult& b) {
  if (!b.ok) return "Box-Cox: not available (" + b.message + ")";
  return "Box-Cox: best lambda " + Sci(b.lambda, 3) + ", " + FormatNumber(100 * b.confidence, 3) + " % interval [" +
         (std::isnan(b.ci_low) ? std::string("< -3") : Sci(b.ci_low, 3)) + ", " +
         (std::isnan(b.ci_high) ? std::string("> 3") : Sci(b.ci_high, 3)) + "], current lambda 1; recommended transform: " +
         b.recommended;
}

// Viridis-like colour ramp (five stops, linear in between).
std::string Colour(double t) {
  static const std::array<std::array<double, 3>, 5> stops{{{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const auto i = static_cast<std::size_t>(std::min(t, 3.999));
  const double f = t - static_cast<double>(i);
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x",
                static_cast<int>(stops[i][0] + f * (stops[i + 1][0] - stops[i][0])),
                static_cast<int>(stops[i][1] + f * (stops[i + 1][1] - stops[i][1])),
                static_cast<int>(stops[i][2] + f * (stops[i + 1][2] - stops[i][2])));
  return buffer;
}

}  // namespace

std::string MarkdownTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                          std::size_t left_columns) {
  std::ostringstream out;
  out << "|";
  for (const auto& h : header) out << " " << h << " |";
  out << "\n|";
  for (std::size_t c = 0; c < header.size(); ++c) out << (c < left_columns ? " :--- |" : " ---: |");
  out << "\n";
  for (const auto& row : rows) {
    out << "|";
    for (const auto& cell : row) out << " " << cell << " |";
    out << "\n";
  }
  return out.str();
}

nlohmann::json FitReportToJson(const fit::FitReport& r, const ActualCoding& coding) {
  nlohmann::json j;
  j["response"] = r.response_name;
  j["status"] = fit::FitStatusName(r.status);
  j["message"] = r.message;
  j["runs"] = r.num_runs;
  j["rank"] = r.rank;
  nlohmann::json coefficients = nlohmann::json::object();
  nlohmann::json table = nlohmann::json::array();
  for (const auto& c : r.coefficients) {
    coefficients[c.term] = FiniteOrNull(c.estimate);
    table.push_back({{"term", c.term}, {"estimate", FiniteOrNull(c.estimate)}, {"std_error", FiniteOrNull(c.std_error)},
                     {"ci_low", FiniteOrNull(c.ci_low)}, {"ci_high", FiniteOrNull(c.ci_high)}, {"t", FiniteOrNull(c.t)}, {"p", FiniteOrNull(c.p)},
                     {"vif", FiniteOrNull(c.vif)}});
  }
  j["coefficients"] = coefficients;
  j["coefficient_table"] = table;
  nlohmann::json anova = nlohmann::json::array();
  for (const auto& a : r.anova)
    anova.push_back({{"source", a.source}, {"ss", FiniteOrNull(a.ss)}, {"df", a.df}, {"ms", FiniteOrNull(a.ms)}, {"f", FiniteOrNull(a.f)},
                     {"p", FiniteOrNull(a.p)}, {"significance", a.Significance()}});
  j["anova"] = anova;
  const auto& s = r.statistics;
  j["fit"] = {{"r2", FiniteOrNull(s.r2)},         {"adj_r2", FiniteOrNull(s.adj_r2)},   {"pred_r2", FiniteOrNull(s.pred_r2)},
              {"press", FiniteOrNull(s.press)},   {"adeq_precision", FiniteOrNull(s.adeq_precision)},
              {"std_dev", FiniteOrNull(s.std_dev)}, {"mean", FiniteOrNull(s.mean)},     {"cv_percent", FiniteOrNull(s.cv_percent)}};
  j["removed_terms"] = r.removed_terms;
  const Diagnosis d = Diagnose(r);
  // Per-run diagnostics: actual, predicted and residual in the response's unit (its column
  // name), the others dimensionless.
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& x : d.runs)
    runs.push_back({{"run", x.run}, {"actual", FiniteOrNull(x.actual)}, {"predicted", FiniteOrNull(x.predicted)},
                    {"residual", FiniteOrNull(x.residual)}, {"leverage", FiniteOrNull(x.leverage)},
                    {"studentized_internal", FiniteOrNull(x.studentized_internal)},
                    {"studentized_external", FiniteOrNull(x.studentized_external)},
                    {"cooks_distance", FiniteOrNull(x.cooks_distance)}, {"dffits", FiniteOrNull(x.dffits)}});
  j["run_diagnostics"] = runs;
  if (r.ok()) {
    const fit::BoxCoxResult& b = d.box_cox;
    j["box_cox"] = {{"available", b.ok},
                    {"message", b.message},
                    {"lambda", FiniteOrNull(b.lambda)},
                    {"ci_low", FiniteOrNull(b.ci_low)},
                    {"ci_high", FiniteOrNull(b.ci_high)},
                    {"confidence", b.confidence},
                    {"current_lambda", 1.0},
                    {"recommended_lambda", FiniteOrNull(b.recommended_lambda)},
                    {"recommended_transform", b.recommended},
                    {"ln_residual_ss_min", FiniteOrNull(b.ok ? std::log(b.ss_min) : fit::kNaN)},
                    {"ln_residual_ss_threshold", FiniteOrNull(b.ok ? std::log(b.ss_threshold) : fit::kNaN)},
                    {"ln_residual_ss_current", FiniteOrNull(b.ok ? std::log(b.ss_at_current) : fit::kNaN)}};
  }
  j["notes"] = d.notes;
  if (r.ok()) {
    j["equation_coded"] = r.model.Equation(r.response_name, 6);
    if (!coding.empty()) {
      j["equation_actual"] = ActualEq(r, coding);
      const Eigen::VectorXd a = fit::ToActualCoefficients(r.model, coding.centre, coding.step);
      nlohmann::json actual = nlohmann::json::object();
      for (std::size_t t = 0; t < r.model.terms.size(); ++t)
        actual[r.model.terms[t].Name(coding.names)] = FiniteOrNull(a[static_cast<Eigen::Index>(t)]);
      j["coefficients_actual"] = actual;
    }
  }
  return j;
}

std::string FitReportToTable(const fit::FitReport& r, const ActualCoding& coding) {
  std::ostringstream out;
  out << "Response: " << r.response_name << "  (" << r.num_runs << " runs";
  if (!r.removed_terms.empty()) {
    out << "; removed by backward elimination:";
    for (const auto& t : r.removed_terms) out << " " << t;
  }
  out << ")\n\n";
  if (!r.ok()) {
    out << "Fit failed: " << r.message << "\n";
    return out.str();
  }
  out << "ANOVA for the response surface model (partial sums of squares, Type III)\n"
      << TextTable(kAnovaHeader, AnovaRows(r)) << "** p < 0.01, * p < 0.05\n\n"
      << TextTable({"Statistic", "Value"}, StatRows(r)) << "\n"
      << TextTable(kCoefHeader, CoefRows(r)) << "\n"
      << "Final equation in terms of coded factors:\n  " << r.model.Equation(r.response_name, 6) << "\n";
  if (!coding.empty()) out << "Final equation in terms of actual factors:\n  " << ActualEq(r, coding) << "\n";
  const Diagnosis d = Diagnose(r);
  out << "\nDiagnostics per run (actual, predicted, residual in " << r.response_name << ")\n"
      << TextTable(kRunHeader, RunRows(d)) << BoxCoxLine(d.box_cox) << "\n";
  if (!d.notes.empty()) {
    out << "\nNotes:\n";
    for (const auto& n : d.notes) out << "  - " << n << "\n";
  }
  return out.str();
}

std::string FitReportToMarkdown(const fit::FitReport& r, const ActualCoding& coding) {
  std::ostringstream out;
  out << "## " << r.response_name << "\n\n";
  if (!r.ok()) {
    out << "Fit failed: " << r.message << "\n";
    return out.str();
  }
  out << MarkdownTable(kAnovaHeader, AnovaRows(r)) << "\n"
      << MarkdownTable({"Statistic", "Value"}, StatRows(r)) << "\n"
      << MarkdownTable(kCoefHeader, CoefRows(r)) << "\n"
      << "Coded: `" << r.model.Equation(r.response_name, 6) << "`\n";
  if (!coding.empty()) out << "\nActual: `" << ActualEq(r, coding) << "`\n";
  const Diagnosis d = Diagnose(r);
  out << "\n" << MarkdownTable(kRunHeader, RunRows(d)) << "\n" << BoxCoxLine(d.box_cox) << "\n";
  if (!d.notes.empty()) {
    out << "\n";
    for (const auto& n : d.notes) out << "* " << n << "\n";
  }
  return out.str();
}

std::string FitReportToCsv(const fit::FitReport& r) {
  std::ostringstream out;
  out << "response,source,ss,df,ms,f,p\n";
  auto num = [](double v) { return std::isfinite(v) ? FormatNumber(v, 17) : std::string(); };
  for (const auto& a : r.anova)
    out << r.response_name << "," << a.source << "," << num(a.ss) << "," << a.df << "," << num(a.ms) << ","
        << num(a.f) << "," << num(a.p) << "\n";
  return out.str();
}

std::string RunDiagnosticsCsvHeader() {
  return "program_version,response,run,actual,predicted,residual,leverage,studentized_internal,studentized_external,"
         "cooks_distance,dffits\n";
}

std::string RunDiagnosticsCsvRows(const fit::FitReport& r) {
  std::ostringstream out;
  auto num = [](double v) { return std::isfinite(v) ? ShortestNumber(v) : std::string(); };
  for (const auto& x : fit::RunDiagnostics(r))
    out << kProgramVersion << "," << r.response_name << "," << x.run << "," << num(x.actual) << "," << num(x.predicted)
        << "," << num(x.residual) << "," << num(x.leverage) << "," << num(x.studentized_internal) << ","
        << num(x.studentized_external) << "," << num(x.cooks_distance) << "," << num(x.dffits) << "\n";
  return out.str();
}

std::string ContourSvg(const fit::ResponseSurface& model, int fi, int fj, double extent,
                       const std::string& response_name) {
  return ContourSvg(model, fi, fj, extent, response_name, ContourExtras{});
}

std::string ContourSvg(const fit::ResponseSurface& model, int fi, int fj, double extent,
                       const std::string& response_name, const ContourExtras& extras) {
  constexpr int kCells = 48;
  constexpr double kSize = 300.0, kLeft = 55.0, kTop = 20.0;
  const auto k = static_cast<Eigen::Index>(model.factor_names.size());
  std::vector<double> grid((kCells + 1) * (kCells + 1));
  auto coord = [&](int index) { return -extent + 2.0 * extent * index / kCells; };
  double lo = 1e300, hi = -1e300;
  for (int a = 0; a <= kCells; ++a)
    for (int b = 0; b <= kCells; ++b) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(k);
      x[fi] = coord(a);
      x[fj] = coord(b);
      const double y = model.Predict(x);
      grid[static_cast<std::size_t>(a * (kCells + 1) + b)] = y;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
  if (!(hi > lo)) hi = lo + 1.0;
  auto at = [&](int a, int b) { return grid[static_cast<std::size_t>(a * (kCells + 1) + b)]; };
  const double cell = kSize / kCells;
  auto px = [&](double a) { return kLeft + a * cell; };            // a along factor i (x axis)
  auto py = [&](double b) { return kTop + kSize - b * cell; };     // b along factor j (y axis)
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='430' height='375' font-family='sans-serif' font-size='11'>";
  // Filled bands between the iso-lines: each cell takes the colour of its band, and runs of
  // equal colour along a row are one rectangle (a report holds dozens of these maps).
  constexpr int kLevels = 10;
  auto band = [&](int a, int b) {
    const double mean = 0.25 * (at(a, b) + at(a + 1, b) + at(a, b + 1) + at(a + 1, b + 1));
    return std::clamp(static_cast<int>((mean - lo) / (hi - lo) * (kLevels + 1)), 0, kLevels);
  };
  for (int b = 0; b < kCells; ++b)
    for (int a = 0; a < kCells;) {
      const int colour = band(a, b);
      int end = a + 1;
      while (end < kCells && band(end, b) == colour) ++end;
      svg << "<rect x='" << FormatNumber(px(a), 6) << "' y='" << FormatNumber(py(b + 1), 6) << "' width='"
          << FormatNumber((end - a) * cell + 0.3, 5) << "' height='" << FormatNumber(cell + 0.3, 4) << "' fill='"
          << Colour((colour + 0.5) / (kLevels + 1)) << "'/>";
      a = end;
    }
  // Iso-lines by marching squares at the band edges.
  for (int l = 1; l <= kLevels; ++l) {
    const double level = lo + (hi - lo) * l / (kLevels + 1);
    std::ostringstream path;
    for (int a = 0; a < kCells; ++a)
      for (int b = 0; b < kCells; ++b) {
        const double v[4] = {at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b + 1)};
        const double ca[4] = {0, 1, 1, 0}, cb[4] = {0, 0, 1, 1};
        std::vector<std::pair<double, double>> crossings;
        for (int e = 0; e < 4; ++e) {
          const int f = (e + 1) % 4;
          if ((v[e] < level) != (v[f] < level)) {
            const double t = (level - v[e]) / (v[f] - v[e]);
            crossings.emplace_back(a + ca[e] + t * (ca[f] - ca[e]), b + cb[e] + t * (cb[f] - cb[e]));
          }
        }
        for (std::size_t c = 0; c + 1 < crossings.size(); c += 2)
          path << "M" << FormatNumber(px(crossings[c].first), 6) << " " << FormatNumber(py(crossings[c].second), 6)
               << "L" << FormatNumber(px(crossings[c + 1].first), 6) << " "
               << FormatNumber(py(crossings[c + 1].second), 6);
      }
    const std::string d = path.str();
    if (!d.empty()) svg << "<path d='" << d << "' stroke='white' stroke-width='0.8' fill='none' opacity='0.8'/>";
  }
  svg << "<rect x='" << kLeft << "' y='" << kTop << "' width='" << kSize << "' height='" << kSize
      << "' fill='none' stroke='black'/>";
  // Design points: filled where the run lies in this slice (the other factors at the centre),
  // hollow where it is projected onto it.
  if (extras.design_points != nullptr) {
    const Eigen::MatrixXd& xd = *extras.design_points;
    for (Eigen::Index r = 0; r < xd.rows(); ++r) {
      bool in_slice = true;
      for (Eigen::Index f = 0; f < xd.cols(); ++f)
        if (f != fi && f != fj && std::abs(xd(r, f)) > 1e-9) in_slice = false;
      const double cx = kLeft + (xd(r, fi) + extent) / (2 * extent) * kSize;
      const double cy = kTop + kSize - (xd(r, fj) + extent) / (2 * extent) * kSize;
      svg << "<circle class='design-point' cx='" << FormatNumber(cx, 6) << "' cy='" << FormatNumber(cy, 6)
          << "' r='3.2' stroke='#d62728' stroke-width='1.3' fill='" << (in_slice ? "#d62728" : "none") << "'><title>run "
          << r + 1 << "</title></circle>";
    }
  }
  // Axes in actual units when the coding is known (ticks at the coded positions -a, ..., a).
  const ActualCoding* coding = extras.coding;
  const bool actual = coding != nullptr && !coding->empty() &&
                      coding->centre.size() == model.factor_names.size() && coding->step.size() == model.factor_names.size();
  auto tick = [&](int factor, double coded) {
    const auto f = static_cast<std::size_t>(factor);
    return FormatNumber(actual ? coding->centre[f] + coding->step[f] * coded : coded, actual ? 4 : 3);
  };
  auto axis_name = [&](int factor) {
    const auto f = static_cast<std::size_t>(factor);
    if (!actual) return model.factor_names[f] + " (coded)";
    const std::string name = f < coding->names.size() ? coding->names[f] : model.factor_names[f];
    return name == model.factor_names[f] ? name + " (actual)" : name + " (" + model.factor_names[f] + ")";
  };
  for (int t = 0; t <= 4; ++t) {
    const double value = -extent + 2.0 * extent * t / 4.0;
    const double pos = kSize * t / 4.0;
    svg << "<text x='" << FormatNumber(kLeft + pos, 6) << "' y='" << kTop + kSize + 14
        << "' text-anchor='middle'>" << tick(fi, value) << "</text>";
    svg << "<text x='" << kLeft - 5 << "' y='" << FormatNumber(kTop + kSize - pos + 4, 6)
        << "' text-anchor='end'>" << tick(fj, value) << "</text>";
  }
  svg << "<text x='" << kLeft + kSize / 2 << "' y='" << kTop + kSize + 30 << "' text-anchor='middle'>"
      << XmlEscape(axis_name(fi)) << "</text>";
  svg << "<text transform='translate(12," << kTop + kSize / 2 << ") rotate(-90)' text-anchor='middle'>"
      << XmlEscape(axis_name(fj)) << "</text>";
  // Colour bar: the same bands as the map.
  constexpr int kBands = kLevels + 1;
  for (int s = 0; s < kBands; ++s)
    svg << "<rect x='370' y='" << FormatNumber(kTop + kSize - (s + 1) * kSize / kBands, 6) << "' width='14' height='"
        << FormatNumber(kSize / kBands + 0.3, 4) << "' fill='" << Colour((s + 0.5) / kBands) << "'/>";
  svg << "<text x='388' y='" << kTop + 8 << "'>" << FormatNumber(hi, 4) << "</text>";
  svg << "<text x='388' y='" << kTop + kSize << "'>" << FormatNumber(lo, 4) << "</text>";
  // The response's name above the map, where a long name has room (beside the bar it was clipped).
  svg << "<text x='" << kLeft << "' y='" << kTop - 6 << "'>" << XmlEscape(response_name) << "</text>";
  svg << "</svg>";
  return svg.str();
}

namespace {

// Predicted response with every factor at the centre but `f`, which is at coded `value`.
double PredictAlong(const fit::ResponseSurface& model, int f, double value, int g = -1, double other = 0.0) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.factor_names.size()));
  x[f] = value;
  if (g >= 0) x[g] = other;
  return model.Predict(x);
}

// Design-Expert's perturbation plot: the response along each factor through the design
// centre (the reference point), the other factors held there; steep lines are strong factors,
// curved ones quadratic.
std::string PerturbationSvg(const fit::ResponseSurface& model, double extent, const std::string& response_name) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  std::vector<PlotSeries> series;
  for (std::size_t f = 0; f < model.factor_names.size(); ++f) {
    PlotSeries s;
    s.label = model.factor_names[f];
    s.color = kColours[f % 6];
    for (int i = 0; i <= 40; ++i) {
      const double d = -extent + 2.0 * extent * i / 40.0;
      s.x.push_back(d);
      s.y.push_back(PredictAlong(model, static_cast<int>(f), d));
    }
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.title = "Perturbation (reference: design centre)";
  o.x_label = "deviation from the reference point, in design steps";
  o.y_label = response_name;
  o.width_px = 420;
  o.height_px = 330;
  o.standalone = false;
  o.y_includes_zero = false;
  return LinePlotSvg(series, {}, o);
}

// The surface over factors (fi, fj), the others at the centre, as a shaded height field seen
// from 45 degrees azimuth and 30 degrees elevation (quads painted back to front).
std::string Surface3dSvg(const fit::ResponseSurface& model, int fi, int fj, double extent,
                         const std::string& response_name, const ActualCoding& coding) {
  constexpr int kN = 24;
  constexpr double kW = 420, kH = 330, kScale = 120, kHeight = 0.9;
  const double az = 0.25 * std::numbers::pi, el = std::numbers::pi / 6.0;
  std::vector<double> z((kN + 1) * (kN + 1));
  double lo = 1e300, hi = -1e300;
  for (int a = 0; a <= kN; ++a)
    for (int b = 0; b <= kN; ++b) {
      const double v = PredictAlong(model, fi, -extent + 2.0 * extent * a / kN, fj, -extent + 2.0 * extent * b / kN);
      z[static_cast<std::size_t>(a * (kN + 1) + b)] = v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(hi > lo)) hi = lo + 1.0;
  struct Point { double x, y, depth; };
  auto project = [&](double u, double v, double height) {  // u, v in [-1, 1], height in [0, 1]
    const double x1 = u * std::cos(az) - v * std::sin(az), y1 = u * std::sin(az) + v * std::cos(az);
    const double h = (height - 0.5) * kHeight;
    return Point{kW / 2 + kScale * x1, kH / 2 + 20 - kScale * (h * std::cos(el) + y1 * std::sin(el)), y1};
  };
  auto node = [&](int a, int b) {
    const double t = (z[static_cast<std::size_t>(a * (kN + 1) + b)] - lo) / (hi - lo);
    return project(-1.0 + 2.0 * a / kN, -1.0 + 2.0 * b / kN, t);
  };
  struct Quad { double depth, level; Point p[4]; };
  std::vector<Quad> quads;
  for (int a = 0; a < kN; ++a)
    for (int b = 0; b < kN; ++b) {
      Quad q{0.0, 0.0, {node(a, b), node(a + 1, b), node(a + 1, b + 1), node(a, b + 1)}};
      for (const Point& p : q.p) q.depth += p.depth / 4;
      q.level = 0.25 * (z[static_cast<std::size_t>(a * (kN + 1) + b)] + z[static_cast<std::size_t>((a + 1) * (kN + 1) + b)] +
                        z[static_cast<std::size_t>((a + 1) * (kN + 1) + b + 1)] + z[static_cast<std::size_t>(a * (kN + 1) + b + 1)]);
      quads.push_back(q);
    }
  std::sort(quads.begin(), quads.end(), [](const Quad& l, const Quad& r) { return l.depth > r.depth; });
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << kW << "' height='" << kH
      << "' font-family='sans-serif' font-size='11'><text x='10' y='15'>" << XmlEscape(response_name)
      << " over " << XmlEscape(model.factor_names[static_cast<std::size_t>(fi)]) << " and "
      << XmlEscape(model.factor_names[static_cast<std::size_t>(fj)]) << " (3-D; colour and height: "
      << FormatNumber(lo, 4) << " to " << FormatNumber(hi, 4) << ")</text>";
  // The floor of the box, under the surface.
  const Point c[4] = {project(-1, -1, 0), project(1, -1, 0), project(1, 1, 0), project(-1, 1, 0)};
  svg << "<polygon points='";
  for (const Point& p : c) svg << FormatNumber(p.x, 5) << "," << FormatNumber(p.y, 5) << " ";
  svg << "' fill='#f4f4f4' stroke='#999'/>";
  for (const Quad& q : quads) {
    svg << "<polygon points='";
    for (const Point& p : q.p) svg << FormatNumber(p.x, 5) << "," << FormatNumber(p.y, 5) << " ";
    svg << "' fill='" << Colour((q.level - lo) / (hi - lo)) << "' stroke='#ffffff' stroke-width='0.3'/>";
  }
  // Axis names (and their range) at the middle of the two front edges of the floor.
  auto axis = [&](int f) {
    const auto i = static_cast<std::size_t>(f);
    const bool actual = i < coding.names.size() && i < coding.centre.size() && i < coding.step.size();
    if (!actual) return model.factor_names[i] + " (coded, " + FormatNumber(-extent, 4) + " to " + FormatNumber(extent, 4) + ")";
    return coding.names[i] + " (" + FormatNumber(coding.centre[i] - extent * coding.step[i], 4) + " to " +
           FormatNumber(coding.centre[i] + extent * coding.step[i], 4) + ")";
  };
  const Point ex = project(0, -1.25, 0), ey = project(1.25, 0, 0);
  // Kept inside the picture: the left edge's name starts at its left border, the right one's
  // ends at its right border.
  svg << "<text x='5' y='" << FormatNumber(std::min(kH - 4, ex.y + 8), 5) << "'>" << XmlEscape(axis(fi))
      << "</text><text x='" << kW - 5 << "' y='" << FormatNumber(std::min(kH - 4, ey.y + 22), 5)
      << "' text-anchor='end'>" << XmlEscape(axis(fj)) << "</text></svg>";
  return svg.str();
}

}  // namespace

std::string HtmlTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                      bool escape_cells) {
  std::ostringstream t;
  t << "<table><tr>";
  for (const auto& h : header) t << "<th>" << XmlEscape(h) << "</th>";
  t << "</tr>";
  for (const auto& row : rows) {
    t << "<tr>";
    for (const auto& cell : row) t << "<td>" << (escape_cells ? XmlEscape(cell) : cell) << "</td>";
    t << "</tr>";
  }
  t << "</table>";
  return t.str();
}

namespace {
}  // namespace

std::string HtmlPage(const std::string& title, const std::string& body) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>" << XmlEscape(title) << "</title><style>"
    << "body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;color:#222}"
    << "table{border-collapse:collapse;margin:0.5em 0 1.2em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
    << "td:first-child,th:first-child{text-align:left}th{background:#f2f2f2}code{background:#f6f6f6;padding:2px 4px}"
    << ".plots{display:flex;flex-wrap:wrap;gap:8px}.notes{background:#fff6e0;border-left:4px solid #e0a000;padding:2px 12px}pre{background:#f6f6f6;padding:8px;overflow:auto}</style></head><body>"
    << "<h1>" << XmlEscape(title) << "</h1><p>pelletcal " << kProgramVersion << "</p>" << body << "</body></html>\n";
  return h.str();
}

std::string FitReportHtmlSection(const fit::FitReport& r, const ActualCoding& coding, double extent) {
  std::ostringstream h;
  h << "<h2>" << XmlEscape(r.response_name) << "</h2>";
  if (!r.ok()) {
    h << "<p>Fit failed: " << XmlEscape(r.message) << "</p>";
    return h.str();
  }
  h << "<h3>ANOVA (partial sums of squares)</h3>" << HtmlTable(kAnovaHeader, AnovaRows(r))
    << "<p>** p &lt; 0.01, * p &lt; 0.05</p>";
  h << "<h3>Fit statistics</h3>" << HtmlTable({"Statistic", "Value"}, StatRows(r));
  h << "<h3>Coefficients (coded factors)</h3>" << HtmlTable(kCoefHeader, CoefRows(r));
  h << "<p>Coded: <code>" << XmlEscape(r.model.Equation(r.response_name, 6)) << "</code></p>";
  if (!coding.empty()) h << "<p>Actual: <code>" << XmlEscape(ActualEq(r, coding)) << "</code></p>";
  const Diagnosis d = Diagnose(r);
  if (!d.notes.empty()) {
    h << "<div class='notes'><h3>Notes</h3><ul>";
    for (const auto& n : d.notes) h << "<li>" << XmlEscape(n) << "</li>";
    h << "</ul></div>";
  }
  h << "<h3>Response surface (other factors at the centre; design points in red, filled when in the slice)</h3>"
    << "<div class='plots'>";
  const int k = static_cast<int>(r.model.factor_names.size());
  ContourExtras extras;
  extras.design_points = r.x_coded.rows() > 0 ? &r.x_coded : nullptr;
  extras.coding = &coding;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j) h << ContourSvg(r.model, i, j, extent, r.response_name, extras);
  h << "</div><div class='plots'>" << PerturbationSvg(r.model, extent, r.response_name);
  if (k >= 2) {
    // The 3-D view of the two factors that move the response most along their own axis.
    std::vector<std::pair<double, int>> reach;
    for (int f = 0; f < k; ++f) {
      double lo = 1e300, hi = -1e300;
      for (int i = 0; i <= 20; ++i) {
        const double v = PredictAlong(r.model, f, -extent + 2.0 * extent * i / 20.0);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      reach.emplace_back(hi - lo, f);
    }
    std::sort(reach.begin(), reach.end(), std::greater<>());
    h << Surface3dSvg(r.model, std::min(reach[0].second, reach[1].second), std::max(reach[0].second, reach[1].second),
                      extent, r.response_name, coding);
  }
  h << "</div>";
  h << "<h3>Diagnostics</h3><div class='plots diagnostics'>";
  std::vector<double> run, actual, predicted, external;
  std::vector<std::string> labels;
  for (const auto& x : d.runs) {
    run.push_back(x.run);
    actual.push_back(x.actual);
    predicted.push_back(x.predicted);
    external.push_back(x.studentized_external);
    labels.push_back("run " + std::to_string(x.run));
  }
  {
    // Normal probability plot: sorted externally studentised residuals against normal scores.
    std::vector<std::size_t> order(external.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return external[a] < external[b]; });
    std::vector<double> sorted, scores = fit::NormalScores(order.size());
    std::vector<std::string> sorted_labels;
    for (std::size_t i : order) {
      sorted.push_back(external[i]);
      sorted_labels.push_back(labels[i]);
    }
    ScatterOptions o;
    o.title = "Normal plot of residuals";
    o.x_label = "externally studentised residual";
    o.y_label = "normal score";
    o.point_labels = sorted_labels;
    o.curve_x = {-3.0, 3.0};
    o.curve_y = {-3.0, 3.0};
    h << ScatterPlotSvg(sorted, scores, o);
  }
  {
    ScatterOptions o;
    o.title = "Residuals vs predicted";
    o.x_label = "predicted " + r.response_name;
    o.y_label = "externally studentised residual";
    o.h_lines = {-3.5, 0.0, 3.5};
    o.point_labels = labels;
    h << ScatterPlotSvg(predicted, external, o);
  }
  {
    ScatterOptions o;
    o.title = "Residuals vs run";
    o.x_label = "run number";
    o.y_label = "externally studentised residual";
    o.h_lines = {-3.5, 0.0, 3.5};
    o.points_connected = true;
    o.point_labels = labels;
    h << ScatterPlotSvg(run, external, o);
  }
  {
    ScatterOptions o;
    o.title = "Predicted vs actual";
    o.x_label = "actual " + r.response_name;
    o.y_label = "predicted " + r.response_name;
    o.diagonal = true;
    o.point_labels = labels;
    h << ScatterPlotSvg(actual, predicted, o);
  }
  if (d.box_cox.ok) {
    ScatterOptions o;
    o.title = "Box-Cox";
    o.x_label = "lambda";
    o.y_label = "ln(residual SS)";
    for (std::size_t i = 0; i < d.box_cox.grid_lambda.size(); i += 5) {
      o.curve_x.push_back(d.box_cox.grid_lambda[i]);
      o.curve_y.push_back(d.box_cox.grid_ln_ss[i]);
    }
    o.h_lines = {std::log(d.box_cox.ss_threshold)};
    o.v_lines = {d.box_cox.ci_low, d.box_cox.ci_high};
    o.point_labels = {"best lambda " + Sci(d.box_cox.lambda, 3), "current lambda 1"};
    h << ScatterPlotSvg({d.box_cox.lambda, 1.0}, {std::log(d.box_cox.ss_min), std::log(d.box_cox.ss_at_current)}, o);
  }
  h << "</div><p>" << XmlEscape(BoxCoxLine(d.box_cox)) << "</p>";
  h << "<details><summary>Per-run diagnostics</summary>" << HtmlTable(kRunHeader, RunRows(d)) << "</details>";
  return h.str();
}

std::string FitReportsToHtml(const std::vector<fit::FitReport>& reports, const ActualCoding& coding,
                             double extent, const std::string& title, const std::string& inputs) {
  std::ostringstream body;
  body << "<details><summary>Inputs</summary><pre>" << XmlEscape(inputs) << "</pre></details>";
  for (const auto& r : reports) body << FitReportHtmlSection(r, coding, extent);
  return HtmlPage(title, body.str());
}

}  // namespace pelletcal::cli
