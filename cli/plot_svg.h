// Minimal line plots as standalone SVG (no plotting dependency): axes with 1-2-5 ticks, a
// legend, one polyline per series. Used for force-displacement curves.
#pragma once

#include <string>
#include <vector>

namespace pelletcal::cli {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;   // same length; non-finite points are skipped
  std::string color = "#1f77b4";
  double stroke_width_px = 1.5;
};

struct PlotMarker {          // an annotated point, e.g. the hardness peak
  double x = 0.0, y = 0.0;
  std::string label;
};

struct PlotOptions {
  std::string title;
  std::string x_label, y_label;
  int width_px = 800, height_px = 500;
  bool standalone = true;       // an SVG file (XML prolog); false: inline in HTML
  bool y_includes_zero = true;  // force curves: the axis starts at zero so adhesion dips show
};

std::string LinePlotSvg(const std::vector<PlotSeries>& series, const std::vector<PlotMarker>& markers,
                        const PlotOptions& options);

// Tick positions covering [lo, hi] with a 1, 2 or 5 x 10^k step giving about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace pelletcal::cli

namespace pelletcal::cli {

// A small scatter plot for inline use in HTML (no XML prolog): points, optional straight
// reference lines and an optional connected curve (drawn under the points).
struct ScatterOptions {
  std::string title, x_label, y_label;
  int width_px = 420, height_px = 330;
  bool diagonal = false;                    // the line y = x (predicted vs actual)
  std::vector<double> h_lines, v_lines;     // dashed reference lines at these y / x values
  std::vector<std::string> point_labels;    // shown on hover (SVG <title>), one per point
  std::vector<double> curve_x, curve_y;     // a line through these points, e.g. the Box-Cox curve
  bool points_connected = false;            // join the points in order (residuals vs run order)
};
std::string ScatterPlotSvg(const std::vector<double>& x, const std::vector<double>& y, const ScatterOptions& options);

}  // namespace pelletcal::cli
