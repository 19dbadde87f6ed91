// The paper's Design-Expert tables (eqs. 10-11, Tables 5-6), as recomputed in docs/model.md
// §7.10 from Table 4, checked to the digits printed there.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "fit_test_support.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

using testing::MatchesPrinted;

const std::vector<std::string> kNames = {"X1", "X2", "X3"};
const std::vector<std::string> kTerms = {"X1", "X2", "X3", "X1*X2", "X1*X3", "X2*X3", "X1^2", "X2^2", "X3^2"};

FitReport FitPaper(const std::string& response, double alpha) {
  const testing::Table table = testing::ReadCsv(testing::DataPath("doe_10pct_paper_table4.csv"));
  return FitResponseSurface(testing::PaperDesign(table, alpha), testing::ToVector(table.Column(response)),
                            kNames, response, FitOptions{});
}

const AnovaRow& RowOf(const FitReport& report, const std::string& source) {
  const AnovaRow* row = report.Row(source);
  static const AnovaRow missing;
  EXPECT_NE(row, nullptr) << source;
  return row != nullptr ? *row : missing;
}

TEST(PaperTable4, HardnessWithAxial1682MatchesTable6AndEquation10) {
  const FitReport r = FitPaper("hardness_N", 1.682);
  ASSERT_TRUE(r.ok()) << r.message;
  const std::vector<std::string> beta = {"13.697",  "3.8344", "2.8548", "3.2217",   "1.5775",
                                         "0.5375",  "-0.0400", "0.2705", "-0.39402", "-0.82878"};
  for (std::size_t j = 0; j < beta.size(); ++j)
    EXPECT_TRUE(MatchesPrinted(r.coefficients[j].estimate, beta[j])) << r.coefficients[j].term;
  const std::vector<std::string> partial = {"200.8", "111.3", "141.8", "19.91", "2.311",
                                            "0.0128", "1.163", "2.468", "10.92"};
  for (std::size_t j = 0; j < partial.size(); ++j)
    EXPECT_TRUE(MatchesPrinted(RowOf(r, kTerms[j]).ss, partial[j])) << kTerms[j];
  // Table 6 p-values of the squares, which only the rounded 1.682 coding reproduces.
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X1^2").p, "0.6958"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X2^2").p, "0.5704"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X3^2").p, "0.2424"));

  const AnovaRow& model = RowOf(r, "Model");
  EXPECT_TRUE(MatchesPrinted(model.ss, "490.67"));
  EXPECT_EQ(model.df, 9);
  EXPECT_TRUE(MatchesPrinted(model.f, "7.49"));
  EXPECT_TRUE(MatchesPrinted(model.p, "7.1e-4"));
  EXPECT_EQ(model.Significance(), "**");
  const AnovaRow& residual = RowOf(r, "Residual");
  EXPECT_TRUE(MatchesPrinted(residual.ss, "94.63"));
  EXPECT_EQ(residual.df, 13);
  EXPECT_TRUE(MatchesPrinted(residual.ms, "7.279"));
  // F of a term uses the residual mean square: 200.81 / 7.279 = 27.59 (model.md §7.5).
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X1").f, "27.59"));
  const AnovaRow& lof = RowOf(r, "Lack of Fit");
  EXPECT_TRUE(MatchesPrinted(lof.ss, "92.39"));
  EXPECT_EQ(lof.df, 5);
  EXPECT_TRUE(MatchesPrinted(lof.f, "65.9"));
  EXPECT_TRUE(MatchesPrinted(lof.p, "2.8e-6"));
  const AnovaRow& pe = RowOf(r, "Pure Error");
  EXPECT_TRUE(MatchesPrinted(pe.ss, "2.244"));
  EXPECT_EQ(pe.df, 8);
  EXPECT_EQ(RowOf(r, "Cor Total").df, 22);

  const FitStatistics& s = r.statistics;
  EXPECT_TRUE(MatchesPrinted(s.r2, "0.8383"));
  EXPECT_TRUE(MatchesPrinted(s.adj_r2, "0.7264"));
  EXPECT_TRUE(MatchesPrinted(s.pred_r2, "-0.2327"));
  EXPECT_TRUE(MatchesPrinted(s.press, "721.5"));
  EXPECT_TRUE(MatchesPrinted(s.adeq_precision, "11.14"));
  EXPECT_TRUE(MatchesPrinted(s.std_dev, "2.698"));
  EXPECT_TRUE(MatchesPrinted(s.mean, "13.13"));
  EXPECT_TRUE(MatchesPrinted(s.cv_percent, "20.55"));

  EXPECT_TRUE(MatchesPrinted(r.coefficients[0].std_error, "0.899"));
  for (std::size_t j = 1; j <= 3; ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].std_error, "0.730"));
  for (std::size_t j = 4; j <= 6; ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].std_error, "0.954"));
  for (std::size_t j = 7; j <= 9; ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].std_error, "0.677"));
  // Near-orthogonal design: VIF 1 for linear and interaction columns, 1.0001 for the squares.
  EXPECT_TRUE(std::isnan(r.coefficients[0].vif));
  for (std::size_t j = 1; j <= 6; ++j) EXPECT_NEAR(r.coefficients[j].vif, 1.0, 1e-12);
  for (std::size_t j = 7; j <= 9; ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].vif, "1.0001"));
}

TEST(PaperTable4, HardnessWithExactRotatableAlphaDiffersInTheFourthDigit) {
  const FitReport r = FitPaper("hardness_N", std::pow(8.0, 0.25));
  ASSERT_TRUE(r.ok()) << r.message;
  const std::vector<std::string> beta = {"13.6976", "3.8346", "2.8549", "3.2218"};
  for (std::size_t j = 0; j < beta.size(); ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].estimate, beta[j]));
  EXPECT_TRUE(MatchesPrinted(r.coefficients[7].estimate, "0.27039"));
  EXPECT_TRUE(MatchesPrinted(r.coefficients[8].estimate, "-0.39429"));
  EXPECT_TRUE(MatchesPrinted(r.coefficients[9].estimate, "-0.82916"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X1^2").ss, "1.162"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X2^2").ss, "2.470"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X1^2").p, "0.6960"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X2^2").p, "0.5702"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X3^2").p, "0.2423"));
  // Interactions do not involve the axial runs.
  EXPECT_TRUE(MatchesPrinted(r.coefficients[4].estimate, "1.5775"));
}

TEST(PaperTable4, ChewinessWithAxial2MatchesTable6AndEquation11) {
  const FitReport r = FitPaper("chewiness_mJ", 2.0);
  ASSERT_TRUE(r.ok()) << r.message;
  const std::vector<std::string> beta = {"12.235", "2.98375", "2.9175", "2.88625", "1.2875",
                                         "1.5600", "0.8850",  "0.69431", "0.59306", "0.0080577"};
  for (std::size_t j = 0; j < beta.size(); ++j)
    EXPECT_TRUE(MatchesPrinted(r.coefficients[j].estimate, beta[j])) << r.coefficients[j].term;
  const std::vector<std::string> partial = {"142.4", "136.2", "133.3", "13.26", "19.47",
                                            "6.266", "13.55", "9.886", "0.001825"};
  for (std::size_t j = 0; j < partial.size(); ++j)
    EXPECT_TRUE(MatchesPrinted(RowOf(r, kTerms[j]).ss, partial[j])) << kTerms[j];
  const AnovaRow& model = RowOf(r, "Model");
  EXPECT_TRUE(MatchesPrinted(model.ss, "472.35"));
  EXPECT_TRUE(MatchesPrinted(model.f, "8.22"));
  EXPECT_TRUE(MatchesPrinted(model.p, "4.4e-4"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "Residual").ss, "83.00"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "Residual").ms, "6.385"));
  const AnovaRow& lof = RowOf(r, "Lack of Fit");
  EXPECT_TRUE(MatchesPrinted(lof.ss, "82.37"));
  EXPECT_EQ(lof.df, 5);
  EXPECT_TRUE(MatchesPrinted(lof.f, "209"));
  EXPECT_TRUE(MatchesPrinted(lof.p, "3.0e-8"));
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "Pure Error").ss, "0.631"));
  EXPECT_EQ(RowOf(r, "Pure Error").df, 8);
  const FitStatistics& s = r.statistics;
  EXPECT_TRUE(MatchesPrinted(s.r2, "0.8505"));
  EXPECT_TRUE(MatchesPrinted(s.adj_r2, "0.7471"));
  EXPECT_TRUE(MatchesPrinted(s.pred_r2, "-0.1589"));
  EXPECT_TRUE(MatchesPrinted(s.press, "643.6"));
  EXPECT_TRUE(MatchesPrinted(s.adeq_precision, "11.74"));
  EXPECT_TRUE(MatchesPrinted(s.std_dev, "2.527"));
  EXPECT_TRUE(MatchesPrinted(s.cv_percent, "19.24"));
  for (std::size_t j = 7; j <= 9; ++j) EXPECT_TRUE(MatchesPrinted(r.coefficients[j].vif, "1.0271"));
  // Table 6 misprints the X3^2 p-value as 0.0022 (model.md I9): its F = 0.0003 needs p = 0.987.
  EXPECT_TRUE(MatchesPrinted(RowOf(r, "X3^2").p, "0.987"));
}

TEST(PaperTable4, ElasticityAndTackinessMatchTable5) {
  const FitReport y2 = FitPaper("elasticity_mm", 1.682);
  ASSERT_TRUE(y2.ok()) << y2.message;
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X1").ss, "2.669e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X1").f, "6.56"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X1").p, "0.0237"));
  EXPECT_EQ(RowOf(y2, "X1").Significance(), "*");
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X2").ss, "1.199e-4"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X1^2").ss, "2.577e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X1^2").p, "0.0258"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X2^2").ss, "1.911e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X2^2").p, "0.0494"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "X3^2").p, "0.1658"));
  EXPECT_EQ(RowOf(y2, "X3^2").Significance(), "");
  EXPECT_TRUE(MatchesPrinted(RowOf(y2, "Model").ss, "9.875e-3"));

  const FitReport exact = FitPaper("elasticity_mm", std::pow(8.0, 0.25));
  ASSERT_TRUE(exact.ok()) << exact.message;
  EXPECT_TRUE(MatchesPrinted(RowOf(exact, "X2").ss, "1.198e-4"));
  EXPECT_TRUE(MatchesPrinted(RowOf(exact, "X1^2").ss, "2.576e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(exact, "X2^2").ss, "1.910e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(exact, "Model").ss, "9.874e-3"));

  const FitReport y3 = FitPaper("tackiness_N", 1.682);
  ASSERT_TRUE(y3.ok()) << y3.message;
  EXPECT_TRUE(MatchesPrinted(RowOf(y3, "Model").ss, "0.01288"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y3, "X1*X2").ss, "5.513e-3"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y3, "X1*X2").p, "0.104"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y3, "X1^2").p, "0.9214"));
  EXPECT_TRUE(MatchesPrinted(RowOf(y3, "X3^2").p, "0.7941"));
}

}  // namespace
}  // namespace pelletcal::fit
