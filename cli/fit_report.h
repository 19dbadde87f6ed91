// Rendering a fitted response surface and its ANOVA: JSON, terminal table, Markdown, CSV and
// a self-contained HTML report with contour plots. Shared by `anova` and `calibrate`.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::cli {

// Actual-unit context for the equation in actual units (empty when the data were coded).
struct ActualCoding {
  std::vector<double> centre, step;
  std::vector<std::string> names;
  bool empty() const { return centre.empty(); }
};

nlohmann::json FitReportToJson(const fit::FitReport& report, const ActualCoding& coding);
std::string FitReportToTable(const fit::FitReport& report, const ActualCoding& coding);
std::string FitReportToMarkdown(const fit::FitReport& report, const ActualCoding& coding);
std::string FitReportToCsv(const fit::FitReport& report);  // the ANOVA table

// The per-run diagnostics of `anova --diagnostics-csv`: one header, then the rows of each
// report (program_version, response, run, actual, predicted, residual, leverage, the two
// studentised residuals, Cook's distance, DFFITS).
std::string RunDiagnosticsCsvHeader();
std::string RunDiagnosticsCsvRows(const fit::FitReport& report);

// What a contour map may show besides the surface: the design points (coded, N x k) and the
// axes in actual units.
struct ContourExtras {
  const Eigen::MatrixXd* design_points = nullptr;
  const ActualCoding* coding = nullptr;
};

// An SVG contour map of `model` over factors (i, j) in [-extent, extent]^2 with the others
// held at 0 (the design centre), like the paper's Figures 6-7.
std::string ContourSvg(const fit::ResponseSurface& model, int i, int j, double extent,
                       const std::string& response_name);
std::string ContourSvg(const fit::ResponseSurface& model, int i, int j, double extent,
                       const std::string& response_name, const ContourExtras& extras);

// A complete HTML document: for each report the ANOVA and coefficient tables, the equations
// and the contour maps of every factor pair. `title` and `inputs` (shown verbatim) head it.
std::string FitReportsToHtml(const std::vector<fit::FitReport>& reports, const ActualCoding& coding,
                             double extent, const std::string& title, const std::string& inputs);

// A Markdown table: the first `left_columns` columns left-aligned, the others right-aligned.
std::string MarkdownTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                          std::size_t left_columns = 1);
// An HTML table with escaped cells.
// escape_cells = false: the cells are HTML already (links, coloured verdicts); the caller escapes
// their text.
std::string HtmlTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                      bool escape_cells = true);
// One response's tables, equations and contour maps as an HTML fragment.
std::string FitReportHtmlSection(const fit::FitReport& report, const ActualCoding& coding, double extent);
// A complete self-contained page around `body` (styles inline, no external resources).
std::string HtmlPage(const std::string& title, const std::string& body);

}  // namespace pelletcal::cli
