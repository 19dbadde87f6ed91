#include "fit_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common.h"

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

std::string ContourSvg(const fit::ResponseSurface& model, int fi, int fj, double extent,
                       const std::string& response_name) {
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
  for (int t = 0; t <= 4; ++t) {
    const double value = -extent + 2.0 * extent * t / 4.0;
    const double pos = kSize * t / 4.0;
    svg << "<text x='" << FormatNumber(kLeft + pos, 6) << "' y='" << kTop + kSize + 14
        << "' text-anchor='middle'>" << FormatNumber(value, 3) << "</text>";
    svg << "<text x='" << kLeft - 5 << "' y='" << FormatNumber(kTop + kSize - pos + 4, 6)
        << "' text-anchor='end'>" << FormatNumber(value, 3) << "</text>";
  }
  svg << "<text x='" << kLeft + kSize / 2 << "' y='" << kTop + kSize + 30 << "' text-anchor='middle'>"
      << XmlEscape(model.factor_names[static_cast<std::size_t>(fi)]) << " (coded)</text>";
  svg << "<text transform='translate(14," << kTop + kSize / 2 << ") rotate(-90)' text-anchor='middle'>"
      << XmlEscape(model.factor_names[static_cast<std::size_t>(fj)]) << " (coded)</text>";
  // Colour bar: the same bands as the map.
  constexpr int kBands = kLevels + 1;
  for (int s = 0; s < kBands; ++s)
    svg << "<rect x='370' y='" << FormatNumber(kTop + kSize - (s + 1) * kSize / kBands, 6) << "' width='14' height='"
        << FormatNumber(kSize / kBands + 0.3, 4) << "' fill='" << Colour((s + 0.5) / kBands) << "'/>";
  svg << "<text x='388' y='" << kTop + 8 << "'>" << FormatNumber(hi, 4) << "</text>";
  svg << "<text x='388' y='" << kTop + kSize << "'>" << FormatNumber(lo, 4) << "</text>";
  svg << "<text x='370' y='" << kTop - 6 << "'>" << XmlEscape(response_name) << "</text>";
  svg << "</svg>";
  return svg.str();
}

std::string HtmlTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream t;
  t << "<table><tr>";
  for (const auto& h : header) t << "<th>" << XmlEscape(h) << "</th>";
  t << "</tr>";
  for (const auto& row : rows) {
    t << "<tr>";
    for (const auto& cell : row) t << "<td>" << XmlEscape(cell) << "</td>";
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
    << ".plots{display:flex;flex-wrap:wrap;gap:8px}pre{background:#f6f6f6;padding:8px;overflow:auto}</style></head><body>"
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
  h << "<h3>Response surface (other factors at the centre)</h3><div class='plots'>";
  const int k = static_cast<int>(r.model.factor_names.size());
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j) h << ContourSvg(r.model, i, j, extent, r.response_name);
  h << "</div>";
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
