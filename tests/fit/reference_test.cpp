// Fits compared with statsmodels (tests/data/fit/make_reference.py wrote the reference data):
// coefficient table, every ANOVA row, lack of fit / pure error and fit statistics, to 1e-9
// relative, for the paper's Table 4 under both axial codings and for generated designs.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fit_test_support.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

using testing::DataPath;
using testing::Near;
using Json = nlohmann::json;

constexpr double kRel = 1e-9;

const Json& Reference() {
  static const Json data = [] {
    std::ifstream in(DataPath("reference_fits.json"));
    if (!in.good()) return Json::object({{"cases", Json::array()}});
    return Json::parse(in);
  }();
  return data;
}

std::vector<std::string> CaseNames() {
  std::vector<std::string> names;
  for (const Json& c : Reference()["cases"]) names.push_back(c["name"].get<std::string>());
  return names;
}

const Json& Case(const std::string& name) {
  for (const Json& c : Reference()["cases"])
    if (c["name"] == name) return c;
  static const Json empty;
  ADD_FAILURE() << "no reference case " << name;
  return empty;
}

double Value(const Json& v) {
  return v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
}

ModelOrder Order(const std::string& text) {
  if (text == "linear") return ModelOrder::kLinear;
  if (text == "2fi") return ModelOrder::kTwoFactorInteraction;
  return ModelOrder::kQuadratic;
}

TEST(ReferenceData, HasAllCases) {
  // Paper: 4 responses x 2 codings; generated designs: k=2 replicated factorial, k=4 CCD with
  // three model orders, face-centred k=3 with two, one backward elimination.
  EXPECT_EQ(CaseNames().size(), 15u) << "regenerate tests/data/fit/reference_fits.json";
}

class StatsmodelsReference : public ::testing::TestWithParam<std::string> {};

TEST_P(StatsmodelsReference, MatchesToOneInABillion) {
  const Json& c = Case(GetParam());
  const Json& xs = c["x"];
  Eigen::MatrixXd x(static_cast<Eigen::Index>(xs.size()), static_cast<Eigen::Index>(xs[0].size()));
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index k = 0; k < x.cols(); ++k) x(r, k) = xs[static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].get<double>();
  const Eigen::VectorXd y = testing::ToVector(c["y"].get<std::vector<double>>());

  FitOptions options;
  options.order = Order(c["order"].get<std::string>());
  options.confidence = c["confidence"].get<double>();
  options.backward_elimination = c["backward_elimination"].get<bool>();
  options.elimination_p = c["elimination_p"].get<double>();
  const FitReport report = FitResponseSurface(
      x, y, c["factor_names"].get<std::vector<std::string>>(), c["response"].get<std::string>(), options);
  ASSERT_TRUE(report.ok()) << report.message;
  EXPECT_EQ(report.removed_terms, c["removed_terms"].get<std::vector<std::string>>());

  const Json& coefs = c["coefficients"];
  ASSERT_EQ(report.coefficients.size(), coefs.size());
  for (std::size_t j = 0; j < coefs.size(); ++j) {
    const Coefficient& got = report.coefficients[j];
    const Json& want = coefs[j];
    SCOPED_TRACE("coefficient " + want["term"].get<std::string>());
    EXPECT_EQ(got.term, want["term"].get<std::string>());
    EXPECT_EQ(report.model.terms[j].Name(report.model.factor_names), got.term);
    EXPECT_TRUE(Near(report.model.coefficients[static_cast<Eigen::Index>(j)], Value(want["estimate"]), kRel));
    EXPECT_TRUE(Near(got.estimate, Value(want["estimate"]), kRel)) << "estimate";
    EXPECT_TRUE(Near(got.std_error, Value(want["std_error"]), kRel)) << "std_error";
    // An interval end is b -+ t se: its error is relative to the larger of the two parts, not
    // to the end itself, which may lie close to zero.
    const double ci_scale = std::abs(Value(want["estimate"])) +
                            0.5 * (Value(want["ci_high"]) - Value(want["ci_low"]));
    EXPECT_TRUE(Near(got.ci_low, Value(want["ci_low"]), kRel, kRel * ci_scale)) << "ci_low";
    EXPECT_TRUE(Near(got.ci_high, Value(want["ci_high"]), kRel, kRel * ci_scale)) << "ci_high";
    EXPECT_TRUE(Near(got.t, Value(want["t"]), kRel)) << "t";
    EXPECT_TRUE(Near(got.p, Value(want["p"]), kRel)) << "p";
    EXPECT_TRUE(Near(got.vif, Value(want["vif"]), kRel)) << "vif";
  }

  const Json& rows = c["anova"];
  ASSERT_EQ(report.anova.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const AnovaRow& got = report.anova[i];
    const Json& want = rows[i];
    SCOPED_TRACE("ANOVA row " + want["source"].get<std::string>());
    EXPECT_EQ(got.source, want["source"].get<std::string>());
    EXPECT_EQ(got.df, want["df"].get<int>());
    EXPECT_TRUE(Near(got.ss, Value(want["ss"]), kRel)) << "ss";
    EXPECT_TRUE(Near(got.ms, Value(want["ms"]), kRel)) << "ms";
    EXPECT_TRUE(Near(got.f, Value(want["f"]), kRel)) << "f";
    EXPECT_TRUE(Near(got.p, Value(want["p"]), kRel)) << "p";
    EXPECT_EQ(report.Row(got.source), &got);
  }

  const Json& st = c["statistics"];
  const FitStatistics& s = report.statistics;
  EXPECT_TRUE(Near(s.std_dev, Value(st["std_dev"]), kRel)) << "std_dev";
  EXPECT_TRUE(Near(s.mean, Value(st["mean"]), kRel)) << "mean";
  EXPECT_TRUE(Near(s.cv_percent, Value(st["cv_percent"]), kRel)) << "cv_percent";
  EXPECT_TRUE(Near(s.r2, Value(st["r2"]), kRel)) << "r2";
  EXPECT_TRUE(Near(s.adj_r2, Value(st["adj_r2"]), kRel)) << "adj_r2";
  EXPECT_TRUE(Near(s.pred_r2, Value(st["pred_r2"]), kRel)) << "pred_r2";
  EXPECT_TRUE(Near(s.press, Value(st["press"]), kRel)) << "press";
  EXPECT_TRUE(Near(s.adeq_precision, Value(st["adeq_precision"]), kRel)) << "adeq_precision";

  const std::vector<double> fitted = c["fitted"].get<std::vector<double>>();
  ASSERT_EQ(report.fitted.size(), static_cast<Eigen::Index>(fitted.size()));
  const double y_scale = y.cwiseAbs().maxCoeff();
  for (std::size_t r = 0; r < fitted.size(); ++r) {
    EXPECT_TRUE(Near(report.fitted[static_cast<Eigen::Index>(r)], fitted[r], kRel)) << "run " << r;
    // The fitted surface evaluated at the run reproduces the fitted value.
    EXPECT_TRUE(Near(report.model.Predict(x.row(static_cast<Eigen::Index>(r)).transpose()), fitted[r], 0.0,
                     1e-13 * y_scale));
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, StatsmodelsReference, ::testing::ValuesIn(CaseNames()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param; });

// The paper cases in the reference file are Table 4 itself under the two axial codings.
TEST(ReferenceData, PaperCasesUseTable4) {
  const testing::Table table = testing::ReadCsv(DataPath("doe_10pct_paper_table4.csv"));
  int checked = 0;
  for (const Json& c : Reference()["cases"]) {
    if (!c.contains("paper_axial")) continue;
    const Eigen::MatrixXd x = testing::PaperDesign(table, c["paper_axial"].get<double>());
    const std::vector<double> y = table.Column(c["response"].get<std::string>());
    for (Eigen::Index r = 0; r < x.rows(); ++r) {
      for (Eigen::Index k = 0; k < 3; ++k)
        EXPECT_EQ(x(r, k), c["x"][static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].get<double>());
      EXPECT_EQ(y[static_cast<std::size_t>(r)], c["y"][static_cast<std::size_t>(r)].get<double>());
    }
    ++checked;
  }
  EXPECT_EQ(checked, 8);
}

}  // namespace
}  // namespace pelletcal::fit
