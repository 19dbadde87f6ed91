#include "pelletcal/fit/mean_interval.h"

#include <gsl/gsl_cdf.h>

#include <cmath>

namespace pelletcal::fit {

double StudentTQuantile(double p, double df) {
  if (!(p > 0.0 && p < 1.0) || !(df > 0.0)) return kNaN;
  return gsl_cdf_tdist_Pinv(p, df);
}

MeanInterval ComputeMeanInterval(const std::vector<double>& values, double confidence) {
  MeanInterval m;
  m.n = static_cast<int>(values.size());
  if (values.empty()) return m;
  double sum = 0.0;
  for (double v : values) sum += v;
  m.mean = sum / static_cast<double>(m.n);
  if (!std::isfinite(m.mean)) {
    m.mean = kNaN;
    return m;
  }
  if (m.n < 2) return m;
  double squares = 0.0;
  for (double v : values) squares += (v - m.mean) * (v - m.mean);
  m.sd = std::sqrt(squares / static_cast<double>(m.n - 1));
  m.half_width = StudentTQuantile(0.5 * (1.0 + confidence), m.n - 1) * m.sd / std::sqrt(static_cast<double>(m.n));
  return m;
}

}  // namespace pelletcal::fit
