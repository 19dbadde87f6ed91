// Confidence interval of a mean from replicate observations (Student's t), for verdicts that
// are only as strong as their interval: the mean of n pellets x_1..x_n with sample SD s lies
// in  mean +- t_{(1+c)/2, n-1} s / sqrt(n)  with confidence c, assuming the pellets scatter
// normally and independently (different packing seeds).
#pragma once

#include <vector>

#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {

// Quantile of Student's t distribution with `df` > 0 degrees of freedom, p in (0, 1).
double StudentTQuantile(double p, double df);

struct MeanInterval {
  int n = 0;
  double mean = kNaN;
  double sd = kNaN;          // sample SD (n - 1 in the denominator); NaN for n < 2
  double half_width = kNaN;  // t * sd / sqrt(n); NaN for n < 2
  double low() const { return mean - half_width; }
  double high() const { return mean + half_width; }
};

// Two-pass mean and SD (no cancellation) and the interval at `confidence` in (0, 1).
// Non-finite values make every field NaN but n.
MeanInterval ComputeMeanInterval(const std::vector<double>& values, double confidence = 0.95);

}  // namespace pelletcal::fit
