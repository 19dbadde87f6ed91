#include "pelletcal/fit/line_fit.h"

#include <cstddef>

namespace pelletcal::fit {

LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit line;
  const std::size_t n = x.size() < y.size() ? x.size() : y.size();
  line.points = static_cast<int>(n);
  if (n < 2) return line;
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  if (!(sxx > 0.0)) return line;
  line.slope = sxy / sxx;
  line.intercept = my - line.slope * mx;
  line.r2 = syy > 0.0 ? sxy * sxy / (sxx * syy) : 1.0;
  return line;
}

}  // namespace pelletcal::fit
