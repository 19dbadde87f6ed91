// Per-run diagnostics against statsmodels' OLSInfluence and the Box-Cox analysis against a
// scipy search (tests/data/fit/make_influence_reference.py wrote the reference), on every case
// of reference_fits.json: the paper's Table 4 under both codings and the generated designs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "fit_test_support.h"
#include "pelletcal/fit/diagnostics.h"

namespace pelletcal::fit {
namespace {

using Json = nlohmann::json;
using testing::DataPath;

const Json& Load(const std::string& file) {
  static std::map<std::string, Json> cache;
  auto it = cache.find(file);
  if (it == cache.end()) {
    std::ifstream in(DataPath(file));
    it = cache.emplace(file, in.good() ? Json::parse(in) : Json::object({{"cases", Json::array()}})).first;
  }
  return it->second;
}

ModelOrder Order(const std::string& text) {
  if (text == "linear") return ModelOrder::kLinear;
  if (text == "2fi") return ModelOrder::kTwoFactorInteraction;
  return ModelOrder::kQuadratic;
}

FitReport FitCase(const Json& c) {
  const Json& xs = c["x"];
  Eigen::MatrixXd x(static_cast<Eigen::Index>(xs.size()), static_cast<Eigen::Index>(xs[0].size()));
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index k = 0; k < x.cols(); ++k)
      x(r, k) = xs[static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].get<double>();
  FitOptions options;
  options.order = Order(c["order"].get<std::string>());
  options.confidence = c["confidence"].get<double>();
  options.backward_elimination = c["backward_elimination"].get<bool>();
  options.elimination_p = c["elimination_p"].get<double>();
  return FitResponseSurface(x, testing::ToVector(c["y"].get<std::vector<double>>()),
                            c["factor_names"].get<std::vector<std::string>>(), c["response"].get<std::string>(),
                            options);
}

std::vector<std::string> CaseNames() {
  std::vector<std::string> names;
  for (const Json& c : Load("influence_reference.json")["cases"]) names.push_back(c["name"].get<std::string>());
  return names;
}

TEST(InfluenceReference, CoversEveryFitCase) {
  EXPECT_EQ(CaseNames().size(), Load("reference_fits.json")["cases"].size())
      << "regenerate tests/data/fit/influence_reference.json";
  EXPECT_GE(CaseNames().size(), 15u);
}

class Influence : public ::testing::TestWithParam<std::string> {};

TEST_P(Influence, MatchesStatsmodelsOlsInfluenceToOneInABillion) {
  const Json* fit_case = nullptr;
  for (const Json& c : Load("reference_fits.json")["cases"])
    if (c["name"] == GetParam()) fit_case = &c;
  const Json* want = nullptr;
  for (const Json& c : Load("influence_reference.json")["cases"])
    if (c["name"] == GetParam()) want = &c;
  ASSERT_TRUE(fit_case != nullptr && want != nullptr);
  const FitReport report = FitCase(*fit_case);
  ASSERT_TRUE(report.ok()) << report.message;
  std::vector<std::string> terms;
  for (const Term& t : report.model.terms) terms.push_back(t.Name(report.model.factor_names));
  EXPECT_EQ(terms, (*want)["terms"].get<std::vector<std::string>>());

  const std::vector<RunDiagnostic> runs = RunDiagnostics(report);
  ASSERT_EQ(runs.size(), (*want)["actual"].size());
  const std::pair<const char*, double RunDiagnostic::*> fields[] = {
      {"actual", &RunDiagnostic::actual},
      {"predicted", &RunDiagnostic::predicted},
      {"residual", &RunDiagnostic::residual},
      {"leverage", &RunDiagnostic::leverage},
      {"studentized_internal", &RunDiagnostic::studentized_internal},
      {"studentized_external", &RunDiagnostic::studentized_external},
      {"cooks_distance", &RunDiagnostic::cooks_distance},
      {"dffits", &RunDiagnostic::dffits},
  };
  for (const auto& [name, field] : fields) {
    const std::vector<double> expected = (*want)[name].get<std::vector<double>>();
    // Relative 1e-9, with a floor of 1e-9 of the column's largest magnitude for values near 0
    // (a residual of 1e-17 has no relative accuracy in either program).
    double scale = 0.0;
    for (double v : expected) scale = std::max(scale, std::abs(v));
    for (std::size_t i = 0; i < runs.size(); ++i)
      EXPECT_TRUE(testing::Near(runs[i].*field, expected[i], 1e-9, 1e-9 * scale)) << name << " run " << i + 1;
  }
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].run, static_cast<int>(i) + 1);
}

TEST_P(Influence, BoxCoxMatchesTheScipySearch) {
  const Json* fit_case = nullptr;
  for (const Json& c : Load("reference_fits.json")["cases"])
    if (c["name"] == GetParam()) fit_case = &c;
  const Json* want = nullptr;
  for (const Json& c : Load("influence_reference.json")["cases"])
    if (c["name"] == GetParam()) want = &c;
  ASSERT_TRUE(fit_case != nullptr && want != nullptr);
  const FitReport report = FitCase(*fit_case);
  const BoxCoxResult bc = BoxCox(report, (*fit_case)["confidence"].get<double>());
  if (!want->contains("box_cox")) {
    EXPECT_FALSE(bc.ok);
    EXPECT_NE(bc.message.find("<= 0"), std::string::npos) << bc.message;
    return;
  }
  ASSERT_TRUE(bc.ok) << bc.message;
  const Json& b = (*want)["box_cox"];
  EXPECT_TRUE(testing::Near(bc.geometric_mean, b["geometric_mean"].get<double>(), 1e-12));
  EXPECT_TRUE(testing::Near(bc.ss_at_current, b["ss_at_1"].get<double>(), 1e-9));
  // The minimum is flat: lambda itself is known to about sqrt(machine epsilon) in both searches,
  // so the minimum SS (and the threshold built on it) agree to ~1e-9 relative, not to round-off
  // (2.2e-9 between compiler optimisation levels on the k = 4 design), and the interval ends,
  // found where SS crosses that threshold, to ~1e-8.
  EXPECT_TRUE(testing::Near(bc.ss_min, b["ss_min"].get<double>(), 1e-7));
  EXPECT_TRUE(testing::Near(bc.ss_threshold, b["ss_threshold"].get<double>(), 1e-7));
  const double lambda = b["lambda"].get<double>();
  if (std::abs(lambda) < 2.999) EXPECT_NEAR(bc.lambda, lambda, 1e-5);
  else EXPECT_NEAR(bc.lambda, lambda, 1e-3) << "at the edge of [-3, 3]";
  for (const auto& [key, got] : {std::pair{"ci_low", bc.ci_low}, std::pair{"ci_high", bc.ci_high}}) {
    if (b[key].is_null()) EXPECT_TRUE(std::isnan(got)) << key << " beyond [-3, 3]";
    else EXPECT_NEAR(got, b[key].get<double>(), 1e-6) << key;
  }
  const bool holds_one = (std::isnan(bc.ci_low) || bc.ci_low <= 1) && (std::isnan(bc.ci_high) || bc.ci_high >= 1);
  EXPECT_EQ(bc.recommended == "none", holds_one);
  EXPECT_EQ(bc.grid_lambda.size(), bc.grid_ln_ss.size());
}

INSTANTIATE_TEST_SUITE_P(Cases, Influence, ::testing::ValuesIn(CaseNames()),
                         [](const ::testing::TestParamInfo<std::string>& case_info) { return case_info.param; });

TEST(FitNotes, PaperHardnessHasSignificantLackOfFitAndNegativePredictedR2) {
  const Json* fit_case = nullptr;
  for (const Json& c : Load("reference_fits.json")["cases"])
    if (c["name"] == "paper_table4_a2_hardness_N") fit_case = &c;
  ASSERT_NE(fit_case, nullptr);
  const FitReport report = FitCase(*fit_case);
  ASSERT_TRUE(report.ok());
  ASSERT_LT(report.Row("Lack of Fit")->p, 0.05);
  ASSERT_LT(report.statistics.pred_r2, 0.0);
  const auto runs = RunDiagnostics(report);
  const std::vector<std::string> notes = FitNotes(report, runs, BoxCox(report));
  auto has = [&](const std::string& text) {
    return std::any_of(notes.begin(), notes.end(), [&](const std::string& n) { return n.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("Lack of fit is significant")) << ::testing::PrintToString(notes);
  EXPECT_TRUE(has("Predicted R^2 is negative")) << ::testing::PrintToString(notes);
}

TEST(FitNotes, AGoodFitHasNone) {
  // y = 1 + x1 + x2 + small deterministic noise on a replicated 3x3 grid: no note applies.
  Eigen::MatrixXd x(18, 2);
  Eigen::VectorXd y(18);
  for (int r = 0; r < 18; ++r) {
    x(r, 0) = (r % 9) / 3 - 1;
    x(r, 1) = (r % 9) % 3 - 1;
    y[r] = 10 + 2 * x(r, 0) + 3 * x(r, 1) + x(r, 0) * x(r, 0) + 0.01 * ((r * 7) % 5 - 2);
  }
  const FitReport report = FitResponseSurface(x, y, {"A", "B"}, "y", FitOptions{});
  ASSERT_TRUE(report.ok()) << report.message;
  const auto notes = FitNotes(report, RunDiagnostics(report), BoxCox(report));
  EXPECT_TRUE(notes.empty()) << ::testing::PrintToString(notes);
}

TEST(RunDiagnostics, AnalyticLeverageOfAStraightLine) {
  // y = b0 + b1 x on x = -1, 0, 1: leverage 1/3 + x^2/2.
  Eigen::MatrixXd x(3, 1);
  x << -1, 0, 1;
  Eigen::VectorXd y(3);
  y << 1, 3, 2;
  FitOptions options;
  options.order = ModelOrder::kLinear;
  const FitReport report = FitResponseSurface(x, y, {"A"}, "y", options);
  ASSERT_TRUE(report.ok()) << report.message;
  const auto runs = RunDiagnostics(report);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_NEAR(runs[0].leverage, 1.0 / 3 + 0.5, 1e-14);
  EXPECT_NEAR(runs[1].leverage, 1.0 / 3, 1e-14);
  // One residual degree of freedom: the deleted residual is undefined.
  EXPECT_TRUE(std::isnan(runs[1].studentized_external));
}

}  // namespace
}  // namespace pelletcal::fit
