// Fits y = 1 + 2 x1 - 3 x2 + x1^2 (exact data on a 3 x 3 grid) with the installed fit library
// and prints the coefficients; the install test checks them.
#include <cstdio>

#include "pelletcal/fit/diagnostics.h"
#include "pelletcal/fit/response_surface.h"

int main() {
  Eigen::MatrixXd x(9, 2);
  Eigen::VectorXd y(9);
  for (int r = 0; r < 9; ++r) {
    x(r, 0) = r / 3 - 1;
    x(r, 1) = r % 3 - 1;
    y[r] = 1 + 2 * x(r, 0) - 3 * x(r, 1) + x(r, 0) * x(r, 0) + 0.01 * (r % 2);
  }
  const pelletcal::fit::FitReport report =
      pelletcal::fit::FitResponseSurface(x, y, {"A", "B"}, "y", pelletcal::fit::FitOptions{});
  if (!report.ok()) {
    std::printf("fit failed: %s\n", report.message.c_str());
    return 1;
  }
  for (const auto& c : report.coefficients) std::printf("%s %.6f\n", c.term.c_str(), c.estimate);
  std::printf("runs %zu\n", pelletcal::fit::RunDiagnostics(report).size());
  return 0;
}
