#include "pelletcal/doe/design.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "pelletcal/base/format.h"
#include "pelletcal/base/random.h"

namespace pelletcal::doe {
namespace {

constexpr int kMinFactors = 2;
constexpr int kMaxFactors = 6;

// Shortest text that reads back to the same double, for messages.
std::string Num(double value) { return base::ShortestNumber(value); }

int FactorialPoints(int num_factors, Fraction fraction) {
  const int exponent = fraction == Fraction::kHalf ? num_factors - 1 : num_factors;
  return 1 << exponent;
}

double AlphaFor(const CcdOptions& options, int factorial_points) {
  switch (options.alpha_rule) {
    case AlphaRule::kRotatable: return RotatableAlpha(factorial_points);
    case AlphaRule::kFaceCentred: return 1.0;
    case AlphaRule::kCustom: return options.alpha;
  }
  return options.alpha;
}

}  // namespace

Factor FactorFromCentreStep(std::string name, std::string unit, double centre, double step) {
  if (!std::isfinite(centre)) {
    throw std::invalid_argument("factor '" + name + "': centre = " + Num(centre) +
                                " must be finite");
  }
  if (!std::isfinite(step) || step == 0.0) {
    throw std::invalid_argument("factor '" + name + "': step = " + Num(step) +
                                " must be finite and non-zero");
  }
  Factor factor;
  factor.name = std::move(name);
  factor.unit = std::move(unit);
  factor.centre = centre;
  factor.step = step;
  return factor;
}

Factor FactorFromLowHigh(std::string name, std::string unit, double low, double high,
                         double coded_at) {
  if (!std::isfinite(low) || !std::isfinite(high)) {
    throw std::invalid_argument("factor '" + name + "': low = " + Num(low) + ", high = " +
                                Num(high) + " must be finite");
  }
  if (high == low) {
    throw std::invalid_argument("factor '" + name + "': high = " + Num(high) +
                                " must differ from low = " + Num(low));
  }
  if (!std::isfinite(coded_at) || !(coded_at > 0.0)) {
    throw std::invalid_argument("factor '" + name + "': coded_at = " + Num(coded_at) +
                                " must be finite and > 0 (1 = factorial points, alpha = axial "
                                "points)");
  }
  // Halving each bound first keeps the sum finite for bounds near the largest double.
  const double centre = 0.5 * low + 0.5 * high;
  const double step = (high - low) / (2.0 * coded_at);
  return FactorFromCentreStep(std::move(name), std::move(unit), centre, step);
}

bool CcdOptions::IsValid(std::string* error) const {
  auto fail = [error](std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  };
  if (num_factors < kMinFactors || num_factors > kMaxFactors) {
    return fail("num_factors = " + std::to_string(num_factors) + " must be in [" +
                std::to_string(kMinFactors) + ", " + std::to_string(kMaxFactors) + "]");
  }
  if (alpha_rule != AlphaRule::kRotatable && alpha_rule != AlphaRule::kFaceCentred &&
      alpha_rule != AlphaRule::kCustom) {
    return fail("alpha_rule = " + std::to_string(static_cast<int>(alpha_rule)) +
                " is not a known AlphaRule");
  }
  if (alpha_rule == AlphaRule::kCustom && !(std::isfinite(alpha) && alpha > 0.0)) {
    return fail("alpha = " + Num(alpha) + " must be finite and > 0 (alpha_rule = custom)");
  }
  if (fraction != Fraction::kAuto && fraction != Fraction::kFull &&
      fraction != Fraction::kHalf) {
    return fail("fraction = " + std::to_string(static_cast<int>(fraction)) +
                " is not a known Fraction");
  }
  if (fraction == Fraction::kHalf && num_factors < 3) {
    return fail("fraction = half needs num_factors >= 3 (num_factors = " +
                std::to_string(num_factors) + " would alias X2 with X1)");
  }
  if (fraction == Fraction::kHalf && num_factors == 4) {
    return fail("fraction = half is not allowed for num_factors = 4: the resolution IV "
                "fraction aliases X1X2 with X3X4, so the quadratic model is not estimable");
  }
  if (centre_points < -1) {
    return fail("centre_points = " + std::to_string(centre_points) +
                " must be >= 0, or -1 for the orthogonal default");
  }
  return true;
}

Fraction ResolvedFraction(const CcdOptions& options) {
  if (options.fraction != Fraction::kAuto) return options.fraction;
  return options.num_factors >= 5 ? Fraction::kHalf : Fraction::kFull;
}

std::string FractionName(Fraction fraction) {
  switch (fraction) {
    case Fraction::kAuto: return "auto";
    case Fraction::kFull: return "full";
    case Fraction::kHalf: return "half";
  }
  return "unknown";
}

std::string AlphaRuleName(AlphaRule rule) {
  switch (rule) {
    case AlphaRule::kRotatable: return "rotatable";
    case AlphaRule::kFaceCentred: return "face_centred";
    case AlphaRule::kCustom: return "custom";
  }
  return "unknown";
}

std::string PointTypeName(PointType type) {
  switch (type) {
    case PointType::kFactorial: return "factorial";
    case PointType::kAxial: return "axial";
    case PointType::kCentre: return "centre";
  }
  return "unknown";
}

double RotatableAlpha(int factorial_points) {
  // Two square roots instead of pow(F, 0.25): sqrt is correctly rounded, so F = 4, 16, 64
  // give sqrt(2), 2 and 2 sqrt(2) to the last bit on every platform.
  return std::sqrt(std::sqrt(static_cast<double>(factorial_points)));
}

int OrthogonalCentrePoints(int num_factors, int factorial_points) {
  // (sqrt(F) + 2)^2 - F - 2k expanded, so that perfect squares F give exact integers.
  const double exact = 4.0 * std::sqrt(static_cast<double>(factorial_points)) + 4.0 -
                       2.0 * static_cast<double>(num_factors);
  const int rounded = static_cast<int>(std::lround(exact));
  return rounded < 1 ? 1 : rounded;
}

Eigen::MatrixXd Design::Actual() const {
  Eigen::MatrixXd actual(coded.rows(), coded.cols());
  for (Eigen::Index j = 0; j < coded.cols(); ++j) {
    const Factor& factor = factors[static_cast<std::size_t>(j)];
    for (Eigen::Index i = 0; i < coded.rows(); ++i) actual(i, j) = factor.ToActual(coded(i, j));
  }
  return actual;
}

Design MakeCentralComposite(const CcdOptions& options, std::vector<Factor> factors) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("CcdOptions: " + error);
  const int k = options.num_factors;
  if (!factors.empty() && static_cast<int>(factors.size()) != k) {
    throw std::invalid_argument("factors.size() = " + std::to_string(factors.size()) +
                                " must be 0 or num_factors = " + std::to_string(k));
  }
  for (std::size_t j = 0; j < factors.size(); ++j) {
    if (factors[j].name.empty()) {
      throw std::invalid_argument("factors[" + std::to_string(j) + "].name must not be empty");
    }
    for (std::size_t i = 0; i < j; ++i) {
      if (factors[i].name == factors[j].name) {
        throw std::invalid_argument("factors[" + std::to_string(j) + "].name = '" +
                                    factors[j].name + "' repeats factors[" + std::to_string(i) +
                                    "].name; names must be distinct");
      }
    }
  }
  if (factors.empty()) {
    for (int j = 0; j < k; ++j) factors.push_back(Factor{"X" + std::to_string(j + 1), "", 0.0, 1.0});
  }

  const Fraction fraction = ResolvedFraction(options);
  const int num_factorial = FactorialPoints(k, fraction);
  const int num_axial = 2 * k;
  const int num_centre = options.centre_points >= 0 ? options.centre_points
                                                    : OrthogonalCentrePoints(k, num_factorial);
  const int num_runs = num_factorial + num_axial + num_centre;
  const double alpha = AlphaFor(options, num_factorial);

  Design design;
  design.factors = std::move(factors);
  design.coded = Eigen::MatrixXd::Zero(num_runs, k);
  design.point_type.reserve(static_cast<std::size_t>(num_runs));
  design.alpha = alpha;
  design.factorial_points = num_factorial;
  design.axial_points = num_axial;
  design.centre_points = num_centre;

  // Factorial block: row i, free factor j is -1 where bit (m-1-j) of i is set, so row 0 is
  // all +1 and the last free factor changes fastest (the paper's Table 4 order).
  const int num_free = fraction == Fraction::kHalf ? k - 1 : k;
  for (int i = 0; i < num_factorial; ++i) {
    double product = 1.0;
    for (int j = 0; j < num_free; ++j) {
      const double level = ((i >> (num_free - 1 - j)) & 1) != 0 ? -1.0 : 1.0;
      design.coded(i, j) = level;
      product *= level;
    }
    if (num_free < k) design.coded(i, k - 1) = product;  // generator X_k = X_1 ... X_(k-1)
    design.point_type.push_back(PointType::kFactorial);
  }
  for (int j = 0; j < k; ++j) {
    const int row = num_factorial + 2 * j;
    design.coded(row, j) = alpha;
    design.coded(row + 1, j) = -alpha;
    design.point_type.push_back(PointType::kAxial);
    design.point_type.push_back(PointType::kAxial);
  }
  for (int c = 0; c < num_centre; ++c) design.point_type.push_back(PointType::kCentre);

  design.run_order.resize(static_cast<std::size_t>(num_runs));
  for (int r = 0; r < num_runs; ++r) design.run_order[static_cast<std::size_t>(r)] = r;
  design.run_order_seed = 0;
  return design;
}

void RandomizeRunOrder(Design& design, std::uint64_t seed) {
  const int n = design.NumRuns();
  design.run_order.resize(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) design.run_order[static_cast<std::size_t>(r)] = r;
  design.run_order_seed = seed;
  if (seed == 0) return;
  // Fisher-Yates (Durstenfeld): position i takes a uniformly drawn element of [0, i].
  base::Xoshiro256StarStar rng(seed);
  for (int i = n - 1; i > 0; --i) {
    const auto j = static_cast<int>(rng.UniformBelow(static_cast<std::uint64_t>(i) + 1));
    std::swap(design.run_order[static_cast<std::size_t>(i)],
              design.run_order[static_cast<std::size_t>(j)]);
  }
}

}  // namespace pelletcal::doe
