// Structure of the central composite designs: run counts, alpha, standard order, fractions,
// coded <-> actual mapping and option validation.
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "pelletcal/doe/design.h"

namespace pelletcal::doe {
namespace {

CcdOptions Options(int k, Fraction fraction = Fraction::kAuto) {
  CcdOptions options;
  options.num_factors = k;
  options.fraction = fraction;
  return options;
}

// ----------------------------------------------------------------------------------------
// Run counts and alpha.

struct ClassicRow {
  int k;
  Fraction fraction;
  int factorial;   // F
  double alpha;    // table value, 3 decimals
  int centres;     // m0
  int runs;        // N
};

// The table of docs/model.md §6.2, plus k = 6 worked by hand from N = (sqrt(F) + 2)^2:
//   half, F = 32: (5.657 + 2)^2 = 58.63 -> m0 = round(58.63 - 32 - 12) = 15, N = 59;
//   full, F = 64: (8 + 2)^2 = 100      -> m0 = 100 - 64 - 12 = 24,        N = 100.
const ClassicRow kClassic[] = {
    {2, Fraction::kAuto, 4, 1.414, 8, 16},   {3, Fraction::kAuto, 8, 1.682, 9, 23},
    {4, Fraction::kAuto, 16, 2.000, 12, 36}, {5, Fraction::kFull, 32, 2.378, 17, 59},
    {5, Fraction::kAuto, 16, 2.000, 10, 36}, {5, Fraction::kHalf, 16, 2.000, 10, 36},
    {6, Fraction::kAuto, 32, 2.378, 15, 59}, {6, Fraction::kFull, 64, 2.828, 24, 100},
};

TEST(CentralComposite, ClassicTableRunCountsAndAlpha) {
  for (const ClassicRow& row : kClassic) {
    SCOPED_TRACE("k = " + std::to_string(row.k) + ", fraction = " + FractionName(row.fraction));
    const Design design = MakeCentralComposite(Options(row.k, row.fraction));
    EXPECT_EQ(design.factorial_points, row.factorial);
    EXPECT_EQ(design.axial_points, 2 * row.k);
    EXPECT_EQ(design.centre_points, row.centres);
    EXPECT_EQ(design.NumRuns(), row.runs);
    EXPECT_EQ(design.NumFactors(), row.k);
    EXPECT_NEAR(design.alpha, row.alpha, 5e-4);
    // Rotatable: alpha^4 = F.
    EXPECT_NEAR(std::pow(design.alpha, 4.0), row.factorial, 1e-13 * row.factorial);
    EXPECT_EQ(static_cast<int>(design.point_type.size()), row.runs);
  }
}

TEST(CentralComposite, DefaultIsThePapersDesign) {
  const CcdOptions options;
  std::string error;
  ASSERT_TRUE(options.IsValid(&error)) << error;
  const Design design = MakeCentralComposite(options);
  EXPECT_EQ(design.NumFactors(), 3);
  EXPECT_EQ(design.NumRuns(), 23);
  EXPECT_EQ(design.centre_points, 9);
  EXPECT_NEAR(design.alpha, 1.6817928305074290, 1e-15);
  EXPECT_EQ(design.run_order_seed, 0u);
  for (int r = 0; r < design.NumRuns(); ++r) EXPECT_EQ(design.run_order[r], r);
  // Default factors: X1..X3, centre 0, step 1, so actual == coded.
  ASSERT_EQ(design.factors.size(), 3u);
  EXPECT_EQ(design.factors[0].name, "X1");
  EXPECT_EQ(design.factors[2].name, "X3");
  EXPECT_TRUE(design.Actual().isApprox(design.coded));
}

TEST(CentralComposite, OrthogonalCentrePointsFormula) {
  // round((sqrt(F) + 2)^2 - F - 2k), at least 1.
  EXPECT_EQ(OrthogonalCentrePoints(2, 4), 8);
  EXPECT_EQ(OrthogonalCentrePoints(3, 8), 9);    // exact 9.31
  EXPECT_EQ(OrthogonalCentrePoints(5, 32), 17);  // exact 16.63
  EXPECT_EQ(OrthogonalCentrePoints(2, 1), 4);    // (1 + 2)^2 - 1 - 4 = 4
  EXPECT_EQ(OrthogonalCentrePoints(6, 1), 1);    // 9 - 1 - 12 < 1 -> clamped
  EXPECT_DOUBLE_EQ(RotatableAlpha(4), std::sqrt(2.0));
  EXPECT_EQ(RotatableAlpha(16), 2.0);
}

TEST(CentralComposite, CentreCountAndAlphaOverrides) {
  CcdOptions options;
  options.centre_points = 0;
  EXPECT_EQ(MakeCentralComposite(options).NumRuns(), 14);
  options.centre_points = 5;
  EXPECT_EQ(MakeCentralComposite(options).NumRuns(), 19);

  options.alpha_rule = AlphaRule::kFaceCentred;
  const Design face = MakeCentralComposite(options);
  EXPECT_EQ(face.alpha, 1.0);
  EXPECT_EQ(face.coded.cwiseAbs().maxCoeff(), 1.0);

  options.alpha_rule = AlphaRule::kCustom;
  options.alpha = 2.0;
  const Design custom = MakeCentralComposite(options);
  EXPECT_EQ(custom.alpha, 2.0);
  EXPECT_EQ(custom.coded(8, 0), 2.0);
  EXPECT_EQ(custom.coded(9, 0), -2.0);
}

// ----------------------------------------------------------------------------------------
// Standard order against the paper's Table 4.

struct PaperRun {
  int run;
  double x[3];
};

std::vector<PaperRun> ReadPaperTable4() {
  std::ifstream in(std::string(PELLETCAL_TEST_DATA_DIR) + "/doe/paper_table4_10pct.csv");
  std::vector<PaperRun> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream cells(line);
    std::string cell;
    PaperRun row{};
    std::getline(cells, cell, ',');
    row.run = std::stoi(cell);
    for (double& x : row.x) {
      std::getline(cells, cell, ',');
      x = std::stod(cell);
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(CentralComposite, StandardOrderMatchesPaperTable4) {
  const std::vector<PaperRun> paper = ReadPaperTable4();
  ASSERT_EQ(paper.size(), 23u);
  const Design design = MakeCentralComposite(CcdOptions{});
  ASSERT_EQ(design.NumRuns(), 23);
  for (int i = 0; i < 23; ++i) {
    SCOPED_TRACE("paper run " + std::to_string(paper[i].run));
    EXPECT_EQ(paper[i].run, i + 1);
    for (int j = 0; j < 3; ++j) {
      // The paper prints the axial level as +-2; the rotatable design puts it at +-alpha.
      const double expected = std::abs(paper[i].x[j]) == 2.0
                                  ? std::copysign(design.alpha, paper[i].x[j])
                                  : paper[i].x[j];
      EXPECT_EQ(design.coded(i, j), expected) << "column X" << j + 1;
    }
    const PointType expected_type = i < 8 ? PointType::kFactorial
                                    : i < 14 ? PointType::kAxial
                                             : PointType::kCentre;
    EXPECT_EQ(design.point_type[i], expected_type);
  }
}

// ----------------------------------------------------------------------------------------
// Factorial block and fractions.

TEST(CentralComposite, FactorialBlockIsEveryCornerOnceLastFactorFastest) {
  for (int k = 2; k <= 6; ++k) {
    const Design design = MakeCentralComposite(Options(k, Fraction::kFull));
    ASSERT_EQ(design.factorial_points, 1 << k);
    std::vector<int> seen(1u << k, 0);
    for (int i = 0; i < design.factorial_points; ++i) {
      int code = 0;  // bit (k-1-j) set when X_j = -1
      for (int j = 0; j < k; ++j) {
        ASSERT_EQ(std::abs(design.coded(i, j)), 1.0);
        if (design.coded(i, j) < 0) code |= 1 << (k - 1 - j);
      }
      // The binary count of the -1 positions equals the row index: the first row is all +1
      // and the last factor alternates fastest.
      EXPECT_EQ(code, i);
      ++seen[code];
    }
    for (int count : seen) EXPECT_EQ(count, 1);
  }
}

TEST(CentralComposite, HalfFractionUsesGeneratorAndFullOrderOfFirstFactors) {
  for (int k : {3, 5, 6}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    const Design half = MakeCentralComposite(Options(k, Fraction::kHalf));
    const Design base = MakeCentralComposite(Options(k - 1, Fraction::kFull));
    ASSERT_EQ(half.factorial_points, 1 << (k - 1));
    for (int i = 0; i < half.factorial_points; ++i) {
      double product = 1.0;
      for (int j = 0; j < k - 1; ++j) {
        EXPECT_EQ(half.coded(i, j), base.coded(i, j));
        product *= half.coded(i, j);
      }
      EXPECT_EQ(half.coded(i, k - 1), product);
    }
  }
}

// Resolution R: every interaction word shorter than R sums to zero over the factorial block
// (its column is orthogonal to the intercept), while the defining word X_1...X_k is +1 on every
// run. R = k for the half fraction: V for k = 5, VI for k = 6.
TEST(CentralComposite, HalfFractionHasResolutionK) {
  for (int k : {3, 5, 6}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    const Design half = MakeCentralComposite(Options(k, Fraction::kHalf));
    for (int subset = 1; subset < (1 << k); ++subset) {
      double sum = 0.0;
      for (int i = 0; i < half.factorial_points; ++i) {
        double word = 1.0;
        for (int j = 0; j < k; ++j) {
          if ((subset >> j) & 1) word *= half.coded(i, j);
        }
        sum += word;
      }
      const bool defining = subset == (1 << k) - 1;
      EXPECT_EQ(sum, defining ? half.factorial_points : 0.0) << "subset " << subset;
    }
  }
}

TEST(CentralComposite, AxialAndCentreBlocks) {
  const Design design = MakeCentralComposite(Options(4));
  for (int j = 0; j < 4; ++j) {
    for (int s = 0; s < 2; ++s) {
      const int row = design.factorial_points + 2 * j + s;
      for (int c = 0; c < 4; ++c) {
        const double expected = c == j ? (s == 0 ? design.alpha : -design.alpha) : 0.0;
        EXPECT_EQ(design.coded(row, c), expected);
      }
      EXPECT_EQ(design.point_type[row], PointType::kAxial);
    }
  }
  for (int row = design.factorial_points + design.axial_points; row < design.NumRuns(); ++row) {
    EXPECT_EQ(design.coded.row(row).cwiseAbs().sum(), 0.0);
    EXPECT_EQ(design.point_type[row], PointType::kCentre);
  }
}

TEST(CentralComposite, CodedColumnsSumToZero) {
  for (int k = 2; k <= 6; ++k) {
    for (Fraction fraction : {Fraction::kFull, Fraction::kHalf}) {
      for (AlphaRule rule : {AlphaRule::kRotatable, AlphaRule::kFaceCentred}) {
        CcdOptions options = Options(k, fraction);
        options.alpha_rule = rule;
        if (!options.IsValid(nullptr)) continue;
        const Design design = MakeCentralComposite(options);
        for (int j = 0; j < k; ++j) EXPECT_NEAR(design.coded.col(j).sum(), 0.0, 1e-12);
        // Odd moments vanish too: sum X_i X_j = 0 (i != j) and sum X_i^3 = 0.
        const Eigen::MatrixXd gram = design.coded.transpose() * design.coded;
        for (int a = 0; a < k; ++a) {
          EXPECT_NEAR(design.coded.col(a).array().cube().sum(), 0.0, 1e-12);
          for (int b = 0; b < k; ++b) {
            if (a != b) {
              EXPECT_NEAR(gram(a, b), 0.0, 1e-12);
            }
          }
        }
      }
    }
  }
}

// ----------------------------------------------------------------------------------------
// Coded <-> actual.

// Worst-case rounding of x = c + s X followed by X' = (x - c)/s. Storing x as a double loses
// up to |x| eps / 2, which is |x| eps / (2 |s|) in coded units; the product, difference and
// quotient add a few ulps of X. No implementation can do better than the first term: the bits
// are gone once x is rounded. For the paper's factors (|x| / |s X| <= 4) the total stays
// below 1e-15 relative; for lambda_B = 1.1 + 0.05 X (|x| / |s X| up to 23) it does not.
double RoundTripBound(const Factor& f, double coded) {
  const double eps = std::numeric_limits<double>::epsilon();
  const double x = std::abs(f.ToActual(coded));
  return eps * (x / std::abs(f.step) + 2.0 * std::abs(coded));
}

// max_relative applies to the first `tight` factors; every factor must meet the bound above.
void ExpectRoundTrip(const std::vector<Factor>& factors, double max_relative, int tight) {
  CcdOptions options;
  const Design design = MakeCentralComposite(options, factors);
  const Eigen::MatrixXd actual = design.Actual();
  for (int i = 0; i < design.NumRuns(); ++i) {
    for (int j = 0; j < 3; ++j) {
      const Factor& f = design.factors[j];
      EXPECT_EQ(actual(i, j), f.centre + f.step * design.coded(i, j));
      const double coded = design.coded(i, j);
      const double back = f.ToCoded(actual(i, j));
      if (coded == 0.0) {
        EXPECT_EQ(back, 0.0);  // centre maps to centre exactly
      } else {
        if (j < tight) {
          EXPECT_LE(std::abs(back - coded), max_relative * std::abs(coded))
              << f.name << " row " << i;
        }
        EXPECT_LE(std::abs(back - coded), RoundTripBound(f, coded));
      }
    }
  }
}

TEST(Factor, RoundTripCentreStepConvention) {
  // The paper's Table 3 with the model.md I1/I2 readings: x1 = 1.0 + 0.4 X1 (1e9 N/m^3),
  // x2 = 40 + 10 X2 (kPa), x3 = lambda_B = 1.1 + 0.05 X3; and the same in SI units.
  ExpectRoundTrip({FactorFromCentreStep("X1", "1e9 N/m^3", 1.0, 0.4),
                   FactorFromCentreStep("X2", "kPa", 40.0, 10.0),
                   FactorFromCentreStep("X3", "", 1.1, 0.05)},
                  1e-15, 2);
  ExpectRoundTrip({FactorFromCentreStep("k_n", "N/m^3", 1.0e9, 0.4e9),
                   FactorFromCentreStep("sigma_c", "Pa", 40.0e3, 10.0e3),
                   FactorFromCentreStep("x3", "", 0.0, -2.5)},
                  1e-15, 2);
}

TEST(Factor, RoundTripLowHighConventions) {
  const double alpha = RotatableAlpha(8);
  // Bounds at the factorial points (coded_at = 1) ...
  ExpectRoundTrip({FactorFromLowHigh("k_n", "N/m^3", 0.6e9, 1.4e9),
                   FactorFromLowHigh("sigma_c", "Pa", 30.0e3, 50.0e3),
                   FactorFromLowHigh("lambda_b", "", 1.05, 1.15)},
                  1e-15, 2);
  // ... and at the axial points (coded_at = alpha), as in Chinese DOE texts.
  ExpectRoundTrip({FactorFromLowHigh("k_n", "N/m^3", 0.2e9, 1.8e9, alpha),
                   FactorFromLowHigh("sigma_c", "Pa", 20.0e3, 60.0e3, alpha),
                   FactorFromLowHigh("lambda_b", "", 1.0, 1.2, alpha)},
                  1e-15, 2);
}

TEST(Factor, LowHighMapsTheBoundsToPlusMinusCodedAt) {
  const double alpha = RotatableAlpha(8);
  for (double coded_at : {1.0, alpha, 2.0}) {
    for (auto [low, high] : {std::pair{0.2e9, 1.8e9}, std::pair{20.0e3, 60.0e3},
                             std::pair{1.0, 1.2}, std::pair{5.0, -3.0}}) {
      const Factor f = FactorFromLowHigh("x", "u", low, high, coded_at);
      EXPECT_EQ(f.centre, (low + high) / 2.0);
      EXPECT_EQ(f.step, (high - low) / (2.0 * coded_at));
      const double scale = std::max(std::abs(low), std::abs(high));
      EXPECT_NEAR(f.ToActual(coded_at), high, 4e-16 * scale);
      EXPECT_NEAR(f.ToActual(-coded_at), low, 4e-16 * scale);
    }
  }
  // The paper's Table 3, X1: 0.2..1.8 at the +-2 levels -> centre 1.0, step 0.4.
  const Factor x1 = FactorFromLowHigh("X1", "1e9 N/m^3", 0.2, 1.8, 2.0);
  EXPECT_DOUBLE_EQ(x1.centre, 1.0);
  EXPECT_DOUBLE_EQ(x1.step, 0.4);
}

TEST(Factor, BuildersRejectDegenerateRanges) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(FactorFromLowHigh("x", "", 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(FactorFromLowHigh("x", "", 0.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(FactorFromLowHigh("x", "", 0.0, 1.0, -1.0), std::invalid_argument);
  EXPECT_THROW(FactorFromLowHigh("x", "", 0.0, 1.0, nan), std::invalid_argument);
  EXPECT_THROW(FactorFromLowHigh("x", "", nan, 1.0), std::invalid_argument);
  EXPECT_THROW(FactorFromCentreStep("x", "", 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(FactorFromCentreStep("x", "", 1.0, nan), std::invalid_argument);
  EXPECT_THROW(FactorFromCentreStep("x", "", std::numeric_limits<double>::infinity(), 1.0),
               std::invalid_argument);
  try {
    FactorFromLowHigh("stiffness", "", 2.0, 2.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("stiffness"), std::string::npos) << message;
    EXPECT_NE(message.find("high = 2"), std::string::npos) << message;
  }
  try {
    FactorFromLowHigh("x", "", 0.0, 1.0, 0.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("coded_at = 0"), std::string::npos) << e.what();
  }
}

// ----------------------------------------------------------------------------------------
// Validation.

void ExpectInvalid(const CcdOptions& options, const std::string& fragment) {
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find(fragment), std::string::npos) << "message: " << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
  EXPECT_FALSE(options.IsValid(nullptr));
  EXPECT_THROW(MakeCentralComposite(options), std::invalid_argument);
}

TEST(CcdOptions, DefaultsAndEveryValidCombinationAreValid) {
  for (int k = 2; k <= 6; ++k) {
    for (Fraction fraction : {Fraction::kAuto, Fraction::kFull}) {
      for (AlphaRule rule : {AlphaRule::kRotatable, AlphaRule::kFaceCentred}) {
        CcdOptions options = Options(k, fraction);
        options.alpha_rule = rule;
        std::string error;
        EXPECT_TRUE(options.IsValid(&error)) << error;
      }
    }
  }
  for (int k : {3, 5, 6}) EXPECT_TRUE(Options(k, Fraction::kHalf).IsValid(nullptr));
  CcdOptions ignored_alpha;  // alpha is read only for the custom rule
  ignored_alpha.alpha = -1.0;
  EXPECT_TRUE(ignored_alpha.IsValid(nullptr));
}

TEST(CcdOptions, RejectionsNameFieldValueAndRule) {
  ExpectInvalid(Options(1), "num_factors = 1 must be in [2, 6]");
  ExpectInvalid(Options(7), "num_factors = 7 must be in [2, 6]");

  CcdOptions custom;
  custom.alpha_rule = AlphaRule::kCustom;
  custom.alpha = -1.0;
  ExpectInvalid(custom, "alpha = -1 must be finite and > 0 (alpha_rule = custom)");
  custom.alpha = 0.0;
  ExpectInvalid(custom, "alpha = 0 must be");
  custom.alpha = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(custom, "alpha = nan");
  custom.alpha = std::numeric_limits<double>::infinity();
  ExpectInvalid(custom, "alpha = inf");

  CcdOptions centres;
  centres.centre_points = -2;
  ExpectInvalid(centres, "centre_points = -2 must be >= 0");

  ExpectInvalid(Options(2, Fraction::kHalf), "fraction = half needs num_factors >= 3");
  ExpectInvalid(Options(4, Fraction::kHalf), "num_factors = 4");
}

TEST(CentralComposite, RejectsWrongNumberOfFactors) {
  std::vector<Factor> two = {FactorFromCentreStep("a", "", 0, 1), FactorFromCentreStep("b", "", 0, 1)};
  EXPECT_THROW(MakeCentralComposite(CcdOptions{}, two), std::invalid_argument);
  two.push_back(FactorFromCentreStep("c", "", 0, 1));
  EXPECT_EQ(MakeCentralComposite(CcdOptions{}, two).factors[2].name, "c");
  two[2].name = "a";  // the exports key columns by name
  EXPECT_THROW(MakeCentralComposite(CcdOptions{}, two), std::invalid_argument);
  two[2].name = "";
  EXPECT_THROW(MakeCentralComposite(CcdOptions{}, two), std::invalid_argument);
}

TEST(Names, EnumNames) {
  EXPECT_EQ(PointTypeName(PointType::kFactorial), "factorial");
  EXPECT_EQ(PointTypeName(PointType::kAxial), "axial");
  EXPECT_EQ(PointTypeName(PointType::kCentre), "centre");
  EXPECT_EQ(FractionName(Fraction::kHalf), "half");
  EXPECT_EQ(AlphaRuleName(AlphaRule::kFaceCentred), "face_centred");
  EXPECT_EQ(ResolvedFraction(Options(4)), Fraction::kFull);
  EXPECT_EQ(ResolvedFraction(Options(5)), Fraction::kHalf);
  EXPECT_EQ(ResolvedFraction(Options(5, Fraction::kFull)), Fraction::kFull);
}

}  // namespace
}  // namespace pelletcal::doe
