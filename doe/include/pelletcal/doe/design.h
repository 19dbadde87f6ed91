// Central composite designs (CCD) for second-order response surfaces.
//
// A CCD for k factors has F = 2^(k-q) factorial points at +-1 (q = 1, a resolution V half
// fraction, for k >= 5 by default), 2k axial points at +-alpha on each axis and n0 centre
// points: N = F + 2k + n0 runs.
//   * rotatable:  alpha = F^(1/4) (prediction variance depends on ||X|| only);
//   * orthogonal: (F + 2 alpha^2)^2 = F N, i.e. all model columns are mutually orthogonal
//     once the square columns are centred;
//   * both (the "quadratic orthogonal rotatable design"): N = (sqrt(F) + 2)^2, so
//     n0 = round((sqrt(F) + 2)^2 - F - 2k). k = 3 -> alpha 1.682, n0 = 9, N = 23.
// The design holds coded points; Factor maps them to actual units, x = centre + step * X.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pelletcal::doe {

// One design factor with its coded <-> actual mapping x = centre + step * X (the paper's
// Table 3 convention: centre = level 0, step = change per coded unit).
struct Factor {
  std::string name;          // e.g. "X1" or "bond_stiffness"
  std::string unit;          // e.g. "N/m^3"; free text, shown in headers
  double centre = 0.0;       // actual value at X = 0
  double step = 1.0;         // actual change per coded unit; non-zero (negative flips the axis)

  double ToActual(double coded) const { return centre + step * coded; }
  double ToCoded(double actual) const { return (actual - centre) / step; }
};

// Builders for the usual ways a range is given. `coded_at` is the coded value that the low
// and high bounds correspond to: 1 (bounds are the factorial points, Design-Expert's usual
// coding) or alpha (bounds are the axial points, common in Chinese DOE texts):
//   centre = (low + high) / 2,  step = (high - low) / (2 coded_at).
// Example (paper Table 3, X1): FactorFromLowHigh("X1", "1e9 N/m^3", 0.2, 1.8, 2.0) gives
// centre 1.0, step 0.4.
// Both throw std::invalid_argument (message names the argument, its value and the rule)
// when a value is not finite, when step == 0, when high == low or when coded_at <= 0.
// high < low is allowed and flips the axis (negative step).
Factor FactorFromCentreStep(std::string name, std::string unit, double centre, double step);
Factor FactorFromLowHigh(std::string name, std::string unit, double low, double high,
                         double coded_at = 1.0);

enum class AlphaRule {
  kRotatable,    // alpha = F^(1/4)
  kFaceCentred,  // alpha = 1
  kCustom,       // alpha = CcdOptions::alpha
};

enum class Fraction {
  kAuto,  // full factorial for k <= 4, resolution V half fraction for k >= 5
  kFull,
  kHalf,  // 2^(k-1) with the generator X_k = X_1 X_2 ... X_(k-1) (resolution k); k = 3, 5, 6
          // only: k = 2 leaves X2 = X1, and for k = 4 (resolution IV) X1X2 = X3X4 on every
          // run, so the quadratic model could not be estimated
};

enum class PointType { kFactorial, kAxial, kCentre };

struct CcdOptions {
  int num_factors = 3;                       // k, 2..6
  AlphaRule alpha_rule = AlphaRule::kRotatable;
  double alpha = 0.0;                        // used when alpha_rule == kCustom; > 0
  Fraction fraction = Fraction::kAuto;
  // Number of centre points; -1 picks the count that makes a rotatable design orthogonal
  // too (rounded to the nearest integer, at least 1).
  int centre_points = -1;

  // True when the options describe a buildable design; otherwise writes a one-line
  // message naming the field, its value and the rule it breaks, e.g.
  // "alpha = -1 must be finite and > 0 (alpha_rule = custom)". `error` may be null.
  bool IsValid(std::string* error) const;
};

// Fraction actually used: kAuto resolved to kFull (k <= 4) or kHalf (k >= 5).
Fraction ResolvedFraction(const CcdOptions& options);
std::string FractionName(Fraction fraction);  // "auto", "full", "half"
std::string AlphaRuleName(AlphaRule rule);    // "rotatable", "face_centred", "custom"

struct Design {
  std::vector<Factor> factors;        // one per column of `coded`
  Eigen::MatrixXd coded;              // N x k, rows in standard order
  std::vector<PointType> point_type;  // per row
  double alpha = 0.0;                 // axial distance actually used
  int factorial_points = 0;           // F
  int axial_points = 0;               // 2k
  int centre_points = 0;              // n0
  std::vector<int> run_order;         // run_order[r] = standard-order row executed r-th (0-based)
  std::uint64_t run_order_seed = 0;   // seed of the randomisation; 0 when run_order is standard

  int NumRuns() const { return static_cast<int>(coded.rows()); }
  int NumFactors() const { return static_cast<int>(coded.cols()); }
  // Actual values, N x k, computed from the factors' mapping.
  Eigen::MatrixXd Actual() const;
};

// Axial distance for the rotatable design: F^(1/4).
double RotatableAlpha(int factorial_points);
// Centre points that make a rotatable CCD orthogonal too: round((sqrt(F)+2)^2 - F - 2k), >= 1.
int OrthogonalCentrePoints(int num_factors, int factorial_points);

// Builds the design in standard order, as in the paper's Table 4:
//   * factorial points, first row all +1 and the last factor changing fastest:
//     (1,1,1), (1,1,-1), (1,-1,1), ..., (-1,-1,-1); a half fraction runs the same order over
//     X_1..X_(k-1) and sets X_k = X_1 ... X_(k-1);
//   * axial points (+alpha,0,..), (-alpha,0,..), (0,+alpha,..), ...;
//   * centre points.
// run_order starts as the identity (run_order_seed = 0).
// `factors` may be empty (then X1..Xk with centre 0, step 1, no unit) or have exactly k
// entries with distinct, non-empty names (the exports key columns by name). Throws
// std::invalid_argument with the IsValid message when the options are not valid, or when
// the factors break these rules.
Design MakeCentralComposite(const CcdOptions& options, std::vector<Factor> factors = {});

// Replaces design.run_order with a random permutation drawn from `seed` (same seed, same
// order on every platform: a Fisher-Yates shuffle of the standard order driven by
// xoshiro256** seeded through SplitMix64, not std::shuffle). The result depends only on the
// seed and the number of runs, not on the previous run_order. Seed 0 is reserved for the
// standard order: RandomizeRunOrder(design, 0) restores the identity.
void RandomizeRunOrder(Design& design, std::uint64_t seed);

std::string PointTypeName(PointType type);  // "factorial", "axial", "centre"

// Exports, one row per run in run order. Columns:
//   run         1-based position in run order;
//   std_order   1-based standard-order row (the paper's "run" numbering);
//   point_type  PointTypeName;
//   one coded column per factor, headed by the factor name (e.g. "X1");
//   one actual column per factor, headed "name [unit]", or "name_actual" when the unit is
//   empty (so it never collides with the coded column).
// Numbers are printed in the shortest form that reads back to the same double
// (std::to_chars; nlohmann_json's serializer for JSON), independent of the locale.
// CSV follows RFC 4180 (fields with commas, quotes or line breaks are quoted). The JSON
// object holds program_version, design {num_factors, alpha, factorial_points, axial_points,
// centre_points, num_runs, fraction, run_order_seed}, factors [{name, unit, centre, step}]
// and runs [{run, std_order, point_type, coded {name: X}, actual {name: x}}].
std::string ToCsv(const Design& design);
std::string ToJson(const Design& design, const std::string& program_version);
std::string ToMarkdown(const Design& design);

}  // namespace pelletcal::doe
