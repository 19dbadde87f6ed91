// Ordinary least-squares straight line y = intercept + slope * x, used for the trend of a
// calibrated parameter against moisture content.
//
// Centred sums (Sxx, Sxy, Syy about the means) keep the fit accurate when x sits far from
// zero; R^2 = Sxy^2 / (Sxx Syy) is the squared Pearson correlation, 1 when y is constant
// (every point is on the fitted horizontal line).
#pragma once

#include <vector>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {

struct LineFit {
  double intercept = kNaN;
  double slope = kNaN;
  double r2 = kNaN;
  int points = 0;
  // Defined once two or more points with distinct x were fitted.
  bool ok() const { return std::isfinite(slope); }
  double At(double x) const { return intercept + slope * x; }
};

// `x` and `y` of equal length; fewer than two points, or all x equal, give a LineFit with
// NaN coefficients (ok() false), never an exception.
LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace pelletcal::fit
