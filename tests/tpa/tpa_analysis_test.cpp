// AnalyzeTpa on synthetic double-compression curves whose metrics follow in closed form.
//
// The curves are piecewise linear in displacement and are sampled at every knot, so the
// trapezoidal areas (with linear splitting at sign changes) are exact and every metric can be
// written down by hand: the tests compare to ~1e-9 relative.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pelletcal/core/tpa_analysis.h"

namespace pelletcal::core {
namespace {

constexpr double kMm = 1e-3;   // m per mm
constexpr double kMj = 1e-3;   // J per mJ (= N mm)
constexpr double kRel = 1e-9;

// Builds a curve from knots given in mm and N: each call moves the probe linearly from the
// previous knot to the new one in `pieces` equal steps at `speed_mm_s`.
class CurveBuilder {
 public:
  explicit CurveBuilder(double z_mm, double f_n, double speed_mm_s = 1.0) : speed_mm_s_(speed_mm_s) {
    Push(0.0, z_mm, f_n);
  }
  CurveBuilder& To(double z_mm, double f_n, int pieces = 10) {
    const double z0 = z_mm_.back(), f0 = f_.back(), t0 = t_.back();
    const double duration = std::abs(z_mm - z0) / speed_mm_s_;
    for (int k = 1; k <= pieces; ++k) {
      const double s = static_cast<double>(k) / pieces;
      if (k == pieces) Push(t0 + duration, z_mm, f_n);  // knots exactly, not interpolated
      else Push(t0 + s * duration, z0 + s * (z_mm - z0), f0 + s * (f_n - f0));
    }
    return *this;
  }
  CurveBuilder& Hold(double duration_s, int pieces = 10) {
    const double t0 = t_.back();
    for (int k = 1; k <= pieces; ++k) Push(t0 + duration_s * k / pieces, z_mm_.back(), f_.back());
    return *this;
  }
  TpaCurve Build() const {
    TpaCurve c;
    c.time_s = t_;
    c.force_n = f_;
    for (double z : z_mm_) c.displacement_m.push_back(z * kMm);
    return c;
  }

 private:
  void Push(double t, double z_mm, double f) {
    t_.push_back(t);
    z_mm_.push_back(z_mm);
    f_.push_back(f);
  }
  double speed_mm_s_;
  std::vector<double> t_, z_mm_, f_;
};

// The reference curve (mm, N). Cycle 1 starts at the trigger (0.2 N at z = 0), loads
// piecewise linearly to 15 N at z = 2 mm, unloads through zero between two samples into an
// adhesive dip of -0.5 N, and returns to the start. After a 0.5 s wait, cycle 2 rises from
// 0 N at z = 0.8 mm to 1 N at 0.9 mm (its first sample >= 0.2 N), so it reaches the trigger at
// z = 0.82 mm, loads to 8 N at z = 2 mm and unloads.
CurveBuilder ReferenceBuilder() {
  CurveBuilder b(-0.2, 0.0);
  b.To(0.0, 0.2, 1).To(1.5, 12.0).To(2.0, 15.0);                      // down1
  b.To(1.5, -0.5, 1).To(1.2, 0.0, 3).To(-0.2, 0.0);                   // up1
  b.Hold(0.5);                                                        // wait
  b.To(0.8, 0.0).To(0.9, 1.0, 1).To(2.0, 8.0);                        // down2
  b.To(1.7, 0.0).To(-0.2, 0.0);                                       // up2
  return b;
}

struct Expected {
  double w1, up1_pos, adhesive, a2_down, a2_up;  // mJ
  double d1 = 2.0, d2 = 2.0 - 0.82;              // mm (the interpolated trigger crossing)
  double hardness = 15.0;
};
Expected ReferenceExpected() {
  Expected e;
  e.w1 = 0.5 * (0.2 + 12.0) * 1.5 + 0.5 * (12.0 + 15.0) * 0.5;
  // up1 from (2.0, 15) to (1.5, -0.5): zero crossing after 15/15.5 of the 0.5 mm interval.
  const double s = 15.0 / 15.5;
  e.up1_pos = 0.5 * 15.0 * s * 0.5;
  e.adhesive = 0.5 * 0.5 * (1.0 - s) * 0.5 + 0.5 * 0.5 * 0.3;
  e.a2_down = 0.5 * (1.0 + 8.0) * 1.1;  // from the trigger sample at z = 0.9 mm
  e.a2_up = 0.5 * 8.0 * 0.3;
  return e;
}

void ExpectRel(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual, expected, kRel * std::abs(expected) + 1e-300) << what;
}

TEST(TpaAnalysisOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(TpaAnalysisOptions{}.IsValid(&error)) << error;
}

TEST(TpaAnalysisOptions, EachRuleRejectsAndNamesTheField) {
  struct Case {
    TpaAnalysisOptions options;
    const char* field;
  };
  std::vector<Case> cases(5);
  cases[0].options.trigger_force_n = -0.1;
  cases[0].field = "trigger_force_n";
  cases[1].options.fracturability_drop = 0.0;
  cases[1].field = "fracturability_drop";
  cases[2].options.fracturability_drop = 1.0;
  cases[2].field = "fracturability_drop";
  cases[3].options.averaging_window_s = -0.02;
  cases[3].field = "averaging_window_s";
  cases[4].options.averaging_window_s = std::nan("");
  cases[4].field = "averaging_window_s";
  for (const Case& c : cases) {
    std::string error;
    EXPECT_FALSE(c.options.IsValid(&error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    const TpaAnalysis a = AnalyzeTpa(ReferenceBuilder().Build(), c.options);
    EXPECT_FALSE(a.ok);
    EXPECT_NE(a.message.find(c.field), std::string::npos) << a.message;
  }
}

TEST(AnalyzeTpa, PiecewiseLinearCurveMatchesClosedForm) {
  const Expected e = ReferenceExpected();
  const TpaAnalysis a = AnalyzeTpa(ReferenceBuilder().Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok) << a.message;
  const TpaMetrics& m = a.metrics;
  const double a1 = e.w1 + e.up1_pos, a2 = e.a2_down + e.a2_up;
  ExpectRel(m.hardness_n, e.hardness, "hardness");
  ExpectRel(m.hardness_raw_n, e.hardness, "hardness_raw");
  EXPECT_TRUE(std::isnan(m.fracturability_n)) << "monotonic loading has no fracture peak";
  ExpectRel(m.work_first_compression_j, e.w1 * kMj, "W1");
  ExpectRel(m.area1_j, a1 * kMj, "A1");
  ExpectRel(m.area2_j, a2 * kMj, "A2");
  ExpectRel(m.adhesiveness_j, e.adhesive * kMj, "adhesiveness");
  ExpectRel(m.cohesiveness, a2 / a1, "cohesiveness");
  ExpectRel(m.resilience, e.up1_pos / e.w1, "resilience");
  ExpectRel(m.d1_m, e.d1 * kMm, "D1");
  ExpectRel(m.d2_m, e.d2 * kMm, "D2");
  ExpectRel(m.springiness_m, e.d2 * kMm, "springiness");
  ExpectRel(m.springiness_ratio, e.d2 / e.d1, "springiness ratio");
  const double gumminess = e.hardness * a2 / a1;
  ExpectRel(m.gumminess_n, gumminess, "gumminess");
  ExpectRel(m.chewiness_j, gumminess * e.d2 * kMj, "chewiness (N mm = mJ)");
  ExpectRel(m.chewiness_ratio_n, gumminess * e.d2 / e.d1, "chewiness ratio");
}

TEST(AnalyzeTpa, DownstrokeOnlyAreasIgnoreTheUpstrokes) {
  const Expected e = ReferenceExpected();
  TpaAnalysisOptions options;
  options.areas = AreaConvention::kDownstrokeOnly;
  const TpaAnalysis a = AnalyzeTpa(ReferenceBuilder().Build(), options);
  ASSERT_TRUE(a.ok) << a.message;
  ExpectRel(a.metrics.area1_j, e.w1 * kMj, "A1");
  ExpectRel(a.metrics.area2_j, e.a2_down * kMj, "A2");
  ExpectRel(a.metrics.cohesiveness, e.a2_down / e.w1, "cohesiveness");
  // Quantities that do not depend on the convention stay the same.
  ExpectRel(a.metrics.resilience, e.up1_pos / e.w1, "resilience");
  ExpectRel(a.metrics.adhesiveness_j, e.adhesive * kMj, "adhesiveness");
}

TEST(AnalyzeTpa, LinearElasticSpecimenHasUnitCohesivenessAndResilience) {
  // F = k z on loading and unloading in both cycles, contact from the first sample: no energy
  // is dissipated and the specimen recovers fully.
  const double k = 7.0, d = 1.5;  // N/mm, mm
  CurveBuilder b(0.0, 0.0);
  b.To(d, k * d, 15).To(0.0, 0.0, 15).Hold(0.2).To(d, k * d, 15).To(0.0, 0.0, 15);
  TpaAnalysisOptions options;
  options.trigger_force_n = 0.0;
  const TpaAnalysis a = AnalyzeTpa(b.Build(), options);
  ASSERT_TRUE(a.ok) << a.message;
  ExpectRel(a.metrics.work_first_compression_j, 0.5 * k * d * d * kMj, "W1");
  ExpectRel(a.metrics.area1_j, k * d * d * kMj, "A1");
  ExpectRel(a.metrics.cohesiveness, 1.0, "cohesiveness");
  ExpectRel(a.metrics.resilience, 1.0, "resilience");
  ExpectRel(a.metrics.springiness_ratio, 1.0, "springiness ratio");
  ExpectRel(a.metrics.chewiness_j, k * d * d * kMj, "chewiness = H x 1 x D");
  EXPECT_EQ(a.metrics.adhesiveness_j, 0.0);
}

TEST(AnalyzeTpa, FracturePeakIsTheFirstPeakFollowedByADrop) {
  CurveBuilder b(-0.2, 0.0);
  b.To(0.0, 0.2, 1).To(1.0, 10.0).To(1.2, 7.0, 2).To(2.0, 12.0);
  b.To(1.6, 0.0).To(-0.2, 0.0).To(0.5, 0.0).To(1.0, 2.0, 1).To(2.0, 5.0).To(-0.2, 0.0);
  const TpaAnalysis a = AnalyzeTpa(b.Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok) << a.message;
  ExpectRel(a.metrics.fracturability_n, 10.0, "fracturability");
  ExpectRel(a.metrics.hardness_n, 12.0, "hardness is the overall maximum");
  ExpectRel(a.metrics.work_first_compression_j,
            (0.5 * (0.2 + 10.0) * 1.0 + 0.5 * (10.0 + 7.0) * 0.2 + 0.5 * (7.0 + 12.0) * 0.8) * kMj, "W1");
}

TEST(AnalyzeTpa, DropBelowTheThresholdIsNotAFracture) {
  auto curve = [](double dip_n) {
    CurveBuilder b(-0.2, 0.0);
    b.To(0.0, 0.2, 1).To(1.0, 10.0).To(1.2, dip_n, 2).To(2.0, 12.0);
    b.To(1.6, 0.0).To(-0.2, 0.0).To(0.5, 0.0).To(1.0, 2.0, 1).To(2.0, 5.0).To(-0.2, 0.0);
    return b.Build();
  };
  TpaAnalysisOptions options;  // 5 % drop required by default
  const TpaAnalysis small = AnalyzeTpa(curve(9.6), options);  // 4 % drop
  ASSERT_TRUE(small.ok) << small.message;
  EXPECT_TRUE(std::isnan(small.metrics.fracturability_n));
  options.fracturability_drop = 0.03;
  const TpaAnalysis sensitive = AnalyzeTpa(curve(9.6), options);
  ASSERT_TRUE(sensitive.ok) << sensitive.message;
  ExpectRel(sensitive.metrics.fracturability_n, 10.0, "fracturability with a 3 % threshold");
}

TEST(AnalyzeTpa, DropSmallerThanTheTriggerForceIsNotAFracture) {
  // A 43 % relative dip just after contact, but only 0.15 N: below the force resolution the
  // 0.2 N trigger declares.
  CurveBuilder b(-0.2, 0.0);
  b.To(0.0, 0.2, 1).To(0.1, 0.35, 1).To(0.2, 0.2, 1).To(2.0, 12.0);
  b.To(1.6, 0.0).To(-0.2, 0.0).To(0.5, 0.0).To(1.0, 2.0, 1).To(2.0, 5.0).To(-0.2, 0.0);
  const TpaAnalysis a = AnalyzeTpa(b.Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_TRUE(std::isnan(a.metrics.fracturability_n)) << a.metrics.fracturability_n;
}

// Plateau force P with a sinusoidal ripple of amplitude A over the whole record. The window
// spans two ripple periods and the samples divide a period evenly, so the trapezoidal
// window average removes the ripple exactly and leaves P; the raw maximum is P + A (a sample
// sits on every crest).
TEST(AnalyzeTpa, WindowAveragingRemovesSamplingNoiseFromHardness) {
  const double p = 10.0, amplitude = 0.5, period_s = 0.010, dt = 0.0005, speed_mm_s = 1.0;
  std::vector<std::pair<double, double>> knots = {  // (z mm, clean force N)
      {0.0, 0.0}, {1.0, p}, {2.0, p}, {1.7, 0.0}, {0.0, 0.0}, {1.0, 0.0}, {1.2, 3.0}, {2.0, 4.0}, {0.0, 0.0}};
  TpaCurve c;
  double t = 0.0;
  for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
    const auto [z0, f0] = knots[k];
    const auto [z1, f1] = knots[k + 1];
    const int steps = static_cast<int>(std::lround(std::abs(z1 - z0) / speed_mm_s / dt));
    for (int i = (k == 0 ? 0 : 1); i <= steps; ++i) {
      const double s = static_cast<double>(i) / steps;
      const double tk = t + i * dt;
      c.time_s.push_back(tk);
      c.displacement_m.push_back((z0 + s * (z1 - z0)) * kMm);
      c.force_n.push_back(f0 + s * (f1 - f0) + amplitude * std::sin(2.0 * M_PI * tk / period_s));
    }
    t += steps * dt;
  }
  TpaAnalysisOptions options;
  options.averaging_window_s = 2.0 * period_s;
  const TpaAnalysis a = AnalyzeTpa(c, options);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.metrics.hardness_n, p, 1e-9 * p);
  EXPECT_NEAR(a.metrics.hardness_raw_n, p + amplitude, 1e-9 * p);
  // Averaging also keeps the ripple from being read as fracture.
  EXPECT_TRUE(std::isnan(a.metrics.fracturability_n)) << a.metrics.fracturability_n;

  options.averaging_window_s = 0.0;
  const TpaAnalysis raw = AnalyzeTpa(c, options);
  ASSERT_TRUE(raw.ok) << raw.message;
  EXPECT_EQ(raw.metrics.hardness_n, raw.metrics.hardness_raw_n);
  EXPECT_NEAR(raw.metrics.hardness_n, p + amplitude, 1e-9 * p);
}

TEST(AnalyzeTpa, InvariantUnderDisplacementOffsetAndTimeScale) {
  const TpaCurve base = ReferenceBuilder().Build();
  TpaCurve moved = base;
  for (double& z : moved.displacement_m) z += 0.0123;  // another displacement origin
  for (double& t : moved.time_s) t = 3.0 * t + 7.0;    // slower test, later start
  const TpaAnalysis a = AnalyzeTpa(base, TpaAnalysisOptions{});
  const TpaAnalysis b = AnalyzeTpa(moved, TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok && b.ok) << a.message << " / " << b.message;
  for (const MetricInfo& info : TpaMetricTable()) {
    const double x = a.metrics.*info.field, y = b.metrics.*info.field;
    if (std::isnan(x)) {
      EXPECT_TRUE(std::isnan(y)) << info.name;
    } else {
      EXPECT_NEAR(y, x, 1e-7 * std::abs(x)) << info.name;  // z offset costs some round-off
    }
  }
}

TEST(AnalyzeTpa, LeadingRetractionAndThirdCompressionAreIgnored) {
  const TpaAnalysis reference = AnalyzeTpa(ReferenceBuilder().Build(), TpaAnalysisOptions{});
  CurveBuilder b(0.5, 0.0);
  b.To(-0.2, 0.0);  // the probe first retracts to its start height
  b.To(0.0, 0.2, 1).To(1.5, 12.0).To(2.0, 15.0).To(1.5, -0.5, 1).To(1.2, 0.0, 3).To(-0.2, 0.0).Hold(0.5);
  b.To(0.8, 0.0).To(0.9, 1.0, 1).To(2.0, 8.0).To(1.7, 0.0).To(-0.2, 0.0);
  b.To(1.0, 0.0).To(2.0, 30.0).To(-0.2, 0.0);  // a third bite must not change anything
  const TpaAnalysis a = AnalyzeTpa(b.Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(reference.ok && a.ok) << a.message;
  for (const MetricInfo& info : TpaMetricTable()) {
    const double x = reference.metrics.*info.field, y = a.metrics.*info.field;
    if (std::isnan(x)) EXPECT_TRUE(std::isnan(y)) << info.name;
    else EXPECT_NEAR(y, x, kRel * std::abs(x)) << info.name;
  }
}

TEST(AnalyzeTpa, DisplacementJitterDoesNotCreateStrokes) {
  TpaCurve c = ReferenceBuilder().Build();
  // +-2 um alternating jitter on a 2.2 mm stroke (0.1 %): below the reversal hysteresis.
  for (std::size_t i = 0; i < c.displacement_m.size(); ++i) c.displacement_m[i] += (i % 2 ? 2e-6 : -2e-6);
  const TpaAnalysis a = AnalyzeTpa(c, TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.metrics.d1_m, 2.0e-3, 5e-6);
  EXPECT_NEAR(a.metrics.d2_m, 1.18e-3, 5e-6);
  EXPECT_NEAR(a.metrics.hardness_n, 15.0, 1e-12);
}

// The trigger crossing: interpolated, D2 does not depend on where the samples fall; at the
// first sample above the trigger (instrument software) it is short by up to one spacing.
TEST(AnalyzeTpa, InterpolatedTriggerMakesSpringinessIndependentOfTheSampling) {
  // Cycle 2 rises linearly from 0 N at 0.8 mm to 8 N at 2 mm: 0.2 N at 0.83 mm, D2 = 1.17 mm.
  auto curve = [](int pieces) {
    CurveBuilder b(-0.2, 0.0);
    b.To(0.0, 0.2, 1).To(2.0, 15.0).To(-0.2, 0.0);
    b.To(0.8, 0.0).To(2.0, 8.0, pieces).To(-0.2, 0.0);
    return b.Build();
  };
  TpaAnalysisOptions sample;
  sample.trigger_position = TriggerPosition::kSample;
  for (const int pieces : {12, 1200}) {
    const TpaAnalysis a = AnalyzeTpa(curve(pieces), TpaAnalysisOptions{});
    ASSERT_TRUE(a.ok) << a.message;
    ExpectRel(a.metrics.springiness_m, 1.17 * kMm, "interpolated D2");
    const TpaAnalysis s = AnalyzeTpa(curve(pieces), sample);
    ASSERT_TRUE(s.ok) << s.message;
    // The first sample at or above 0.2 N: 0.9 mm with 0.1 mm pieces, 0.83 mm with 1 um ones.
    const double first_sample_mm = pieces == 12 ? 0.9 : 0.83;
    EXPECT_NEAR(s.metrics.springiness_m, (2.0 - first_sample_mm) * kMm, 1e-9) << pieces;
    // Nothing else depends on the trigger position.
    EXPECT_EQ(s.metrics.area2_j, a.metrics.area2_j);
    EXPECT_EQ(s.metrics.hardness_n, a.metrics.hardness_n);
  }
  // The reference curve's first sample of cycle 2 above the trigger is at 0.9 mm.
  const TpaAnalysis s = AnalyzeTpa(ReferenceBuilder().Build(), sample);
  ExpectRel(s.metrics.d2_m, 1.1 * kMm, "D2 at the sample");
  ExpectRel(s.metrics.d1_m, 2.0 * kMm, "D1 at the sample");
}

TEST(AnalyzeTpa, NoContactInTheSecondCompressionGivesZeroSpringiness) {
  CurveBuilder b(-0.2, 0.0);
  b.To(0.0, 0.2, 1).To(2.0, 15.0).To(1.9, 0.0).To(-0.2, 0.0).To(2.0, 0.1).To(-0.2, 0.0);
  const TpaAnalysis a = AnalyzeTpa(b.Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_EQ(a.metrics.d2_m, 0.0);
  EXPECT_EQ(a.metrics.area2_j, 0.0);
  EXPECT_EQ(a.metrics.cohesiveness, 0.0);
  EXPECT_EQ(a.metrics.chewiness_j, 0.0);
}

void ExpectRejected(const TpaCurve& curve, const std::string& fragment) {
  const TpaAnalysis a = AnalyzeTpa(curve, TpaAnalysisOptions{});
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find(fragment), std::string::npos) << a.message;
  EXPECT_EQ(a.message.find('\n'), std::string::npos) << "one-line message: " << a.message;
}

TEST(AnalyzeTpa, RejectsCurvesItCannotAnalyse) {
  {
    CurveBuilder b(0.0, 0.0);
    b.To(2.0, 15.0).To(0.0, 0.0);
    ExpectRejected(b.Build(), "only one compression");
  }
  {
    CurveBuilder b(0.0, 0.0);
    b.To(2.0, 0.1).To(0.0, 0.0).To(2.0, 0.1).To(0.0, 0.0);
    ExpectRejected(b.Build(), "never reaches the trigger");
  }
  {
    TpaCurve c = ReferenceBuilder().Build();
    c.force_n[7] = std::nan("");
    ExpectRejected(c, "non-finite force");
  }
  {
    TpaCurve c = ReferenceBuilder().Build();
    c.displacement_m[3] = INFINITY;
    ExpectRejected(c, "non-finite displacement");
  }
  {
    TpaCurve c = ReferenceBuilder().Build();
    std::swap(c.time_s[10], c.time_s[11]);
    ExpectRejected(c, "time is not strictly increasing at sample 11");
  }
  {
    TpaCurve c = ReferenceBuilder().Build();
    c.force_n.pop_back();
    ExpectRejected(c, "different lengths");
  }
  {
    CurveBuilder b(1.0, 5.0);
    b.Hold(1.0);
    ExpectRejected(b.Build(), "never changes");
  }
  {
    CurveBuilder b(1.0, 0.0);
    b.To(0.0, 0.0);
    ExpectRejected(b.Build(), "no compression");
  }
  ExpectRejected(TpaCurve{}, "samples");
}

TEST(TpaMetricTable, NamesUnitsAndAliases) {
  for (const MetricInfo& info : TpaMetricTable()) {
    const double expected_scale = (info.report_unit == "mm" || info.report_unit == "mJ") ? 1e3 : 1.0;
    EXPECT_EQ(info.report_scale, expected_scale) << info.name;
    EXPECT_EQ(FindMetric(info.name), &info) << info.name;
  }
  EXPECT_EQ(FindMetric("elasticity"), FindMetric("springiness"));
  EXPECT_EQ(FindMetric("tackiness"), FindMetric("gumminess"));
  EXPECT_EQ(FindMetric("paper_chewiness"), FindMetric("area1"));
  EXPECT_EQ(FindMetric("chewiness")->field, &TpaMetrics::chewiness_j);
  EXPECT_EQ(FindMetric("work_first_compression")->field, &TpaMetrics::work_first_compression_j);
  EXPECT_EQ(FindMetric("no_such_metric"), nullptr);
  // The table reads the analysis: the paper's tackiness of the reference curve is hardness x
  // cohesiveness.
  const TpaAnalysis a = AnalyzeTpa(ReferenceBuilder().Build(), TpaAnalysisOptions{});
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.metrics.*FindMetric("tackiness")->field, a.metrics.hardness_n * a.metrics.cohesiveness);
}

}  // namespace
}  // namespace pelletcal::core
