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
};

std::string LinePlotSvg(const std::vector<PlotSeries>& series, const std::vector<PlotMarker>& markers,
                        const PlotOptions& options);

// Tick positions covering [lo, hi] with a 1, 2 or 5 x 10^k step giving about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace pelletcal::cli
