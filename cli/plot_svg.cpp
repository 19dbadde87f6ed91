#include "plot_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "common.h"

namespace pelletcal::cli {
namespace {

std::string TickLabel(double value, double step) {
  // Enough decimals to tell neighbouring ticks apart, no more.
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(value) < 0.5 * step ? 0.0 : value);
  return buffer;
}

std::string Px(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", v);
  return buffer;
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, target - 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(t);
  return ticks;
}

std::string LinePlotSvg(const std::vector<PlotSeries>& series, const std::vector<PlotMarker>& markers,
                        const PlotOptions& o) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const PlotSeries& s : series) {
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  }
  if (!std::isfinite(x_lo)) {
    x_lo = 0.0;
    x_hi = 1.0;
    y_lo = 0.0;
    y_hi = 1.0;
  }
  if (o.y_includes_zero) y_lo = std::min(y_lo, 0.0);
  if (!(x_hi > x_lo)) x_hi = x_lo + 1.0;
  if (!(y_hi > y_lo)) y_hi = y_lo + 1.0;
  // Headroom so that peaks, markers and the legend do not sit on the frame.
  const double x_pad = 0.02 * (x_hi - x_lo), y_pad = 0.08 * (y_hi - y_lo);
  x_lo -= x_pad;
  x_hi += x_pad;
  y_hi += y_pad;
  if (y_lo < 0.0) y_lo -= 0.02 * (y_hi - y_lo);
  const std::vector<double> x_ticks = NiceTicks(x_lo, x_hi), y_ticks = NiceTicks(y_lo, y_hi);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1.0;
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1.0;

  const double left = 70, right = 20, top = o.title.empty() ? 20 : 45, bottom = 55;
  const double w = o.width_px - left - right, h = o.height_px - top - bottom;
  auto sx = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * w; };
  auto sy = [&](double y) { return top + (y_hi - y) / (y_hi - y_lo) * h; };

  std::ostringstream svg;
  if (o.standalone) svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width_px << "\" height=\"" << o.height_px
      << "\" viewBox=\"0 0 " << o.width_px << " " << o.height_px
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!o.title.empty())
    svg << "<text x=\"" << Px(left + w / 2) << "\" y=\"25\" text-anchor=\"middle\" font-size=\"15\">"
        << XmlEscape(o.title) << "</text>\n";
  svg << "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  for (double t : x_ticks)
    svg << "<line x1=\"" << Px(sx(t)) << "\" y1=\"" << Px(top) << "\" x2=\"" << Px(sx(t)) << "\" y2=\""
        << Px(top + h) << "\"/>\n";
  for (double t : y_ticks)
    svg << "<line x1=\"" << Px(left) << "\" y1=\"" << Px(sy(t)) << "\" x2=\"" << Px(left + w) << "\" y2=\""
        << Px(sy(t)) << "\"/>\n";
  svg << "</g>\n";
  if (y_lo < 0.0 && y_hi > 0.0)
    svg << "<line x1=\"" << Px(left) << "\" y1=\"" << Px(sy(0)) << "\" x2=\"" << Px(left + w) << "\" y2=\""
        << Px(sy(0)) << "\" stroke=\"#888888\" stroke-width=\"1\"/>\n";
  svg << "<rect x=\"" << Px(left) << "\" y=\"" << Px(top) << "\" width=\"" << Px(w) << "\" height=\"" << Px(h)
      << "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : x_ticks)
    svg << "<text x=\"" << Px(sx(t)) << "\" y=\"" << Px(top + h + 16) << "\" text-anchor=\"middle\">"
        << TickLabel(t, x_step) << "</text>\n";
  for (double t : y_ticks)
    svg << "<text x=\"" << Px(left - 6) << "\" y=\"" << Px(sy(t) + 4) << "\" text-anchor=\"end\">"
        << TickLabel(t, y_step) << "</text>\n";
  svg << "<text x=\"" << Px(left + w / 2) << "\" y=\"" << Px(o.height_px - 15) << "\" text-anchor=\"middle\">"
      << XmlEscape(o.x_label) << "</text>\n";
  svg << "<text transform=\"translate(18," << Px(top + h / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
      << XmlEscape(o.y_label) << "</text>\n";

  for (const PlotSeries& s : series) {
    svg << "<polyline fill=\"none\" stroke=\"" << XmlEscape(s.color) << "\" stroke-width=\"" << Px(s.stroke_width_px)
        << "\" stroke-linejoin=\"round\" points=\"";
    // Very long records are thinned to about two points per horizontal pixel.
    const std::size_t n = std::min(s.x.size(), s.y.size());
    const std::size_t stride = std::max<std::size_t>(1, n / (4 * static_cast<std::size_t>(o.width_px)));
    for (std::size_t i = 0; i < n; i += stride) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      svg << Px(sx(s.x[i])) << "," << Px(sy(s.y[i])) << " ";
    }
    svg << "\"/>\n";
  }
  for (const PlotMarker& m : markers) {
    if (!std::isfinite(m.x) || !std::isfinite(m.y)) continue;
    // Labels right of the point, or left of it in the right half of the plot.
    const bool left_of_point = sx(m.x) > left + 0.5 * w;
    svg << "<circle cx=\"" << Px(sx(m.x)) << "\" cy=\"" << Px(sy(m.y)) << "\" r=\"4\" fill=\"none\" stroke=\"#d62728\""
        << " stroke-width=\"1.5\"/>\n"
        << "<text x=\"" << Px(sx(m.x) + (left_of_point ? -8 : 8)) << "\" y=\"" << Px(sy(m.y) - 6) << "\" fill=\"#d62728\""
        << (left_of_point ? " text-anchor=\"end\"" : "") << ">" << XmlEscape(m.label) << "</text>\n";
  }
  // Legend: its size is estimated from the label lengths (about 7 px per character at 12 px).
  // It goes to the first corner (upper left, where a compression curve starts low, then upper
  // right, lower right, lower left) where it covers no marker nor the marker's label.
  std::size_t longest = 0, entries = 0;
  for (const PlotSeries& s : series) {
    if (s.label.empty()) continue;
    longest = std::max(longest, s.label.size());
    ++entries;
  }
  if (entries > 0) {
    const double box_w = 45 + 7.0 * static_cast<double>(longest), box_h = 8 + 16.0 * static_cast<double>(entries);
    auto covers_a_marker = [&](double bx, double by) {
      for (const PlotMarker& m : markers) {
        if (!std::isfinite(m.x) || !std::isfinite(m.y)) continue;
        const bool left_of_point = sx(m.x) > left + 0.5 * w;
        const double label_w = 7.0 * static_cast<double>(m.label.size());
        const double x0 = left_of_point ? sx(m.x) - 8 - label_w : sx(m.x) - 5;
        const double x1 = left_of_point ? sx(m.x) + 5 : sx(m.x) + 8 + label_w;
        const double y0 = sy(m.y) - 20, y1 = sy(m.y) + 5;
        if (x0 < bx + box_w && x1 > bx && y0 < by + box_h && y1 > by) return true;
      }
      return false;
    };
    const double corners[4][2] = {{left + 10, top + 8},
                                  {left + w - 10 - box_w, top + 8},
                                  {left + w - 10 - box_w, top + h - 8 - box_h},
                                  {left + 10, top + h - 8 - box_h}};
    double box_x = corners[0][0], box_y = corners[0][1];
    for (const auto& c : corners)
      if (!covers_a_marker(c[0], c[1])) {
        box_x = c[0];
        box_y = c[1];
        break;
      }
    svg << "<rect x=\"" << Px(box_x) << "\" y=\"" << Px(box_y) << "\" width=\"" << Px(box_w) << "\" height=\""
        << Px(box_h) << "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#cccccc\"/>\n";
    double legend_y = box_y + 18;
    for (const PlotSeries& s : series) {
      if (s.label.empty()) continue;
      svg << "<line x1=\"" << Px(box_x + 8) << "\" y1=\"" << Px(legend_y - 4) << "\" x2=\"" << Px(box_x + 33)
          << "\" y2=\"" << Px(legend_y - 4) << "\" stroke=\"" << XmlEscape(s.color) << "\" stroke-width=\"2\"/>\n"
          << "<text x=\"" << Px(box_x + 38) << "\" y=\"" << Px(legend_y) << "\">" << XmlEscape(s.label) << "</text>\n";
      legend_y += 16;
    }
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace pelletcal::cli

namespace pelletcal::cli {

std::string ScatterPlotSvg(const std::vector<double>& x, const std::vector<double>& y, const ScatterOptions& o) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  auto extend = [&](double px, double py) {
    if (!std::isfinite(px) || !std::isfinite(py)) return;
    x_lo = std::min(x_lo, px);
    x_hi = std::max(x_hi, px);
    y_lo = std::min(y_lo, py);
    y_hi = std::max(y_hi, py);
  };
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) extend(x[i], y[i]);
  for (std::size_t i = 0; i < std::min(o.curve_x.size(), o.curve_y.size()); ++i) extend(o.curve_x[i], o.curve_y[i]);
  if (!std::isfinite(x_lo)) {
    x_lo = y_lo = 0.0;
    x_hi = y_hi = 1.0;
  }
  for (double h : o.h_lines)
    if (std::isfinite(h)) y_lo = std::min(y_lo, h), y_hi = std::max(y_hi, h);
  for (double v : o.v_lines)
    if (std::isfinite(v)) x_lo = std::min(x_lo, v), x_hi = std::max(x_hi, v);
  if (o.diagonal) x_lo = y_lo = std::min(x_lo, y_lo), x_hi = y_hi = std::max(x_hi, y_hi);
  if (!(x_hi > x_lo)) x_lo -= 0.5, x_hi += 0.5;
  if (!(y_hi > y_lo)) y_lo -= 0.5, y_hi += 0.5;
  const double xp = 0.05 * (x_hi - x_lo), yp = 0.05 * (y_hi - y_lo);
  x_lo -= xp, x_hi += xp, y_lo -= yp, y_hi += yp;
  const std::vector<double> x_ticks = NiceTicks(x_lo, x_hi, 5), y_ticks = NiceTicks(y_lo, y_hi, 5);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1.0;
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1.0;
  const double left = 60, right = 15, top = o.title.empty() ? 12 : 30, bottom = 45;
  const double w = o.width_px - left - right, h = o.height_px - top - bottom;
  auto sx = [&](double v) { return left + (v - x_lo) / (x_hi - x_lo) * w; };
  auto sy = [&](double v) { return top + (y_hi - v) / (y_hi - y_lo) * h; };
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"scatter\" width=\"" << o.width_px << "\" height=\""
      << o.height_px << "\" viewBox=\"0 0 " << o.width_px << " " << o.height_px
      << "\" font-family=\"sans-serif\" font-size=\"11\">";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>";
  if (!o.title.empty())
    svg << "<text x=\"" << Px(left + w / 2) << "\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">"
        << XmlEscape(o.title) << "</text>";
  svg << "<g stroke=\"#e4e4e4\">";
  for (double t : x_ticks)
    svg << "<line x1=\"" << Px(sx(t)) << "\" y1=\"" << Px(top) << "\" x2=\"" << Px(sx(t)) << "\" y2=\"" << Px(top + h)
        << "\"/>";
  for (double t : y_ticks)
    svg << "<line x1=\"" << Px(left) << "\" y1=\"" << Px(sy(t)) << "\" x2=\"" << Px(left + w) << "\" y2=\"" << Px(sy(t))
        << "\"/>";
  svg << "</g>";
  for (double t : x_ticks)
    svg << "<text x=\"" << Px(sx(t)) << "\" y=\"" << Px(top + h + 14) << "\" text-anchor=\"middle\">"
        << TickLabel(t, x_step) << "</text>";
  for (double t : y_ticks)
    svg << "<text x=\"" << Px(left - 5) << "\" y=\"" << Px(sy(t) + 4) << "\" text-anchor=\"end\">"
        << TickLabel(t, y_step) << "</text>";
  svg << "<text x=\"" << Px(left + w / 2) << "\" y=\"" << Px(o.height_px - 8) << "\" text-anchor=\"middle\">"
      << XmlEscape(o.x_label) << "</text>";
  svg << "<text transform=\"translate(14," << Px(top + h / 2) << ") rotate(-90)\" text-anchor=\"middle\">"
      << XmlEscape(o.y_label) << "</text>";
  svg << "<rect x=\"" << Px(left) << "\" y=\"" << Px(top) << "\" width=\"" << Px(w) << "\" height=\"" << Px(h)
      << "\" fill=\"none\" stroke=\"black\"/>";
  for (double v : o.h_lines)
    if (std::isfinite(v))
      svg << "<line x1=\"" << Px(left) << "\" y1=\"" << Px(sy(v)) << "\" x2=\"" << Px(left + w) << "\" y2=\"" << Px(sy(v))
          << "\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>";
  for (double v : o.v_lines)
    if (std::isfinite(v))
      svg << "<line x1=\"" << Px(sx(v)) << "\" y1=\"" << Px(top) << "\" x2=\"" << Px(sx(v)) << "\" y2=\"" << Px(top + h)
          << "\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>";
  if (o.diagonal)
    svg << "<line x1=\"" << Px(sx(x_lo)) << "\" y1=\"" << Px(sy(x_lo)) << "\" x2=\"" << Px(sx(x_hi)) << "\" y2=\""
        << Px(sy(x_hi)) << "\" stroke=\"#888888\"/>";
  auto polyline = [&](const std::vector<double>& px, const std::vector<double>& py, const char* colour) {
    svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.3\" points=\"";
    for (std::size_t i = 0; i < std::min(px.size(), py.size()); ++i)
      if (std::isfinite(px[i]) && std::isfinite(py[i])) svg << Px(sx(px[i])) << "," << Px(sy(py[i])) << " ";
    svg << "\"/>";
  };
  if (!o.curve_x.empty()) polyline(o.curve_x, o.curve_y, "#1f77b4");
  if (o.points_connected) polyline(x, y, "#9ecae1");
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    svg << "<circle cx=\"" << Px(sx(x[i])) << "\" cy=\"" << Px(sy(y[i])) << "\" r=\"3.5\" fill=\"#1f77b4\" stroke=\"white\""
        << " stroke-width=\"0.8\">";
    if (i < o.point_labels.size()) svg << "<title>" << XmlEscape(o.point_labels[i]) << "</title>";
    svg << "</circle>";
  }
  svg << "</svg>";
  return svg.str();
}

}  // namespace pelletcal::cli
