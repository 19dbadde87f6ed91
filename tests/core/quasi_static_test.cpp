// Quasi-static evidence over the whole test (docs/model.md §3.4, docs/dem.md): which samples
// of a synthetic curve each segment takes, and the verdict of CheckQuasiStatic on hand-made
// evidence. Whole-pellet runs at a slow and a fast plate are in physics_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "pelletcal/core/simulate.h"

namespace pelletcal::core::testing {
namespace {

// v / h0 = 1 1/s and d sqrt(rho / P) = 1e-3 sqrt(1000 / (F / 1e-4)): I = that for a peak force F.
QuasiStaticInputs SyntheticInputs() {
  QuasiStaticInputs in;
  in.plate_speed_m_s = 0.01;
  in.specimen_height_m = 0.01;
  in.stroke_time_s = 0.10;
  in.wait_s = 0.05;
  in.trigger_force_n = 0.1;
  in.grain_diameter_m = 1e-3;
  in.density_kg_m3 = 1000.0;
  in.loaded_area_m2 = 1e-4;
  return in;
}

double ExpectedInertialNumber(double force_n) { return 1.0 * 1e-3 * std::sqrt(1000.0 / (force_n / 1e-4)); }

struct Row {
  double t, f_moving, f_fixed, ke, work;
};

// Every 0.01 s: down1 [0, 0.1], up1 (0.1, 0.2], wait (0.2, 0.25], down2 (0.25, 0.35], up2.
std::vector<CurveSample> SyntheticCurve() {
  const std::vector<Row> rows = {
      // first downstroke
      {0.00, 0.0, 0.0, 0.0, 0.0},
      {0.01, 0.1, 0.1, 1e-6, 1e-6},     // toe: KE/W = 1 (below half the peak: not a KE sample)
      {0.02, 0.33, 0.3, 1e-8, 3e-6},    // toe: imbalance 0.03 counts
      {0.03, 0.6, 0.6, 6e-8, 6e-6},     // KE/W 0.01
      {0.04, 1.0, 1.0, 5e-8, 1e-5},     // the peak, KE/W 0.005
      {0.05, 0.4, 0.4, 1.4e-7, 1.4e-5}, // after the peak: KE/W 0.01
      {0.06, 0.2, 0.2, 3.2e-7, 1.6e-5}, // KE/W 0.02
      {0.07, 0.1, 0.1, 1.7e-7, 1.7e-5}, // KE/W 0.01
      {0.08, 0.05, 0.05, 7e-7, 1.75e-5},// at 5 % of the peak: KE/W 0.04 counts
      {0.09, 0.08, 0.0, 1e-8, 1.8e-5},  // only the moving plate touches: imbalance 0.08
      {0.10, 0.0, 0.0, 1e-5, 1.8e-5},   // no contact: KE ignored
      // first upstroke and wait: never evaluated
      {0.11, 5.0, 0.0, 1.0, 1.7e-5},
      {0.15, 0.0, 0.0, 1.0, 1.5e-5},
      {0.20, 0.0, 0.0, 1e-9, 1.5e-5},
      {0.25, 0.0, 0.0, 1e-9, 1.5e-5},   // start of the second downstroke: W0 = 1.5e-5
      // second downstroke
      {0.26, 0.0, 0.0, 1e-6, 1.5e-5},   // no contact
      {0.27, 0.1, 0.1, 1e-7, 1.51e-5},  // toe: KE/(W - W0) = 1, not a KE sample
      {0.28, 0.26, 0.25, 1e-9, 1.53e-5},// half the second peak; imbalance 0.01 / 0.5 = 0.02
      {0.29, 0.5, 0.5, 1.2e-8, 1.56e-5},// the second peak: KE / (W - W0) = 0.02, KE / W = 7.7e-4
      {0.30, 0.3, 0.3, 2e-9, 1.6e-5},   // 0.002
      {0.35, 0.0, 0.0, 0.0, 1.6e-5},
      // second upstroke
      {0.36, 3.0, 0.0, 1.0, 1.6e-5},
  };
  std::vector<CurveSample> curve;
  for (const Row& r : rows) {
    CurveSample s{};
    s.time_s = r.t;
    s.profile_time_s = r.t;
    s.force_moving_n = r.f_moving;
    s.force_fixed_n = r.f_fixed;
    s.kinetic_energy_j = r.ke;
    s.specimen_kinetic_energy_j = r.ke;
    s.external_work_j = r.work;
    s.compressive_work_j = r.work;
    curve.push_back(s);
  }
  return curve;
}

TEST(QuasiStaticEvidence, SegmentsTakeTheDocumentedSamples) {
  const QuasiStaticEvidence e = EvaluateQuasiStatic(SyntheticCurve(), SyntheticInputs());

  const QuasiStaticSegment& a = e.before_peak;
  EXPECT_EQ(a.samples, 4);  // 0.01 (the trigger) ... 0.04, the peak included
  EXPECT_EQ(a.peak_force_n, 1.0);
  EXPECT_EQ(a.reference_force_n, 1.0);
  EXPECT_NEAR(a.force_imbalance_max, 0.03, 1e-12) << "the toe counts for the imbalance";
  EXPECT_NEAR(a.kinetic_to_work_max, 0.01, 1e-12) << "but not for KE/W";
  EXPECT_NEAR(a.kinetic_to_work_mean, 0.0075, 1e-12);
  EXPECT_NEAR(a.inertial_number, ExpectedInertialNumber(1.0), 1e-15);

  const QuasiStaticSegment& b = e.after_peak;
  EXPECT_EQ(b.samples, 5);  // 0.05 ... 0.09; 0.10 has no contact
  EXPECT_EQ(b.peak_force_n, 0.4);
  EXPECT_EQ(b.reference_force_n, 1.0) << "normalised by the hardness peak";
  EXPECT_NEAR(b.force_imbalance_max, 0.08, 1e-12) << "a sample where only the moving plate pushes";
  EXPECT_NEAR(b.kinetic_to_work_max, 0.04, 1e-12) << "low-force crumbling counts";
  EXPECT_NEAR(b.inertial_number, ExpectedInertialNumber(0.4), 1e-15);

  const QuasiStaticSegment& c = e.second_compression;
  EXPECT_EQ(c.samples, 4);  // 0.27 (the trigger) ... 0.30
  EXPECT_EQ(c.peak_force_n, 0.5);
  EXPECT_EQ(c.reference_force_n, 0.5);
  EXPECT_NEAR(c.force_imbalance_max, 0.02, 1e-12);
  EXPECT_NEAR(c.kinetic_to_work_max, 0.02, 1e-12) << "work since the second stroke began";
  EXPECT_NEAR(c.inertial_number, ExpectedInertialNumber(0.5), 1e-15);

  EXPECT_NEAR(e.kinetic_to_work_max, 0.04, 1e-12);
  EXPECT_NEAR(e.force_imbalance_max, 0.08, 1e-12);
  EXPECT_NEAR(e.inertial_number_max, ExpectedInertialNumber(0.4), 1e-15);
}

TEST(QuasiStaticEvidence, DebrisKineticEnergyIsNotJudged) {
  // The same curve with a loose grain's energy (1 J, far above any work) added to the total
  // kinetic energy only: the specimen's is what the ratio takes.
  std::vector<CurveSample> curve = SyntheticCurve();
  for (CurveSample& s : curve) s.kinetic_energy_j += 1.0;
  const QuasiStaticEvidence with_debris = EvaluateQuasiStatic(curve, SyntheticInputs());
  const QuasiStaticEvidence clean = EvaluateQuasiStatic(SyntheticCurve(), SyntheticInputs());
  EXPECT_EQ(with_debris.before_peak.kinetic_to_work_max, clean.before_peak.kinetic_to_work_max);
  EXPECT_EQ(with_debris.second_compression.kinetic_to_work_mean, clean.second_compression.kinetic_to_work_mean);
  // ... and the specimen's own energy is.
  for (CurveSample& s : curve) s.specimen_kinetic_energy_j += 1.0;
  EXPECT_GT(EvaluateQuasiStatic(curve, SyntheticInputs()).before_peak.kinetic_to_work_max, 1.0);
}

// A plate that pulls on grains stuck to it (liquid bridges, docs/model.md §1.8) does negative
// work: in the second downstroke its net work stays below the stroke's start, which read as
// kinetic energy without work (an infinite ratio). The ratio takes the compressive work.
TEST(QuasiStaticEvidence, APullingPlatesNegativeWorkIsNotTheLoad) {
  std::vector<CurveSample> curve = SyntheticCurve();
  for (CurveSample& s : curve)
    if (s.time_s > 0.25) s.external_work_j -= 1e-4;  // pulled before it pushed
  const QuasiStaticEvidence pulled = EvaluateQuasiStatic(curve, SyntheticInputs());
  const QuasiStaticEvidence clean = EvaluateQuasiStatic(SyntheticCurve(), SyntheticInputs());
  EXPECT_TRUE(std::isfinite(pulled.second_compression.kinetic_to_work_mean));
  EXPECT_EQ(pulled.second_compression.kinetic_to_work_mean, clean.second_compression.kinetic_to_work_mean);
  // The compressive work is the one judged.
  for (CurveSample& s : curve)
    if (s.time_s > 0.25) s.compressive_work_j = curve[14].compressive_work_j;  // no compressive work since W0
  EXPECT_FALSE(std::isfinite(EvaluateQuasiStatic(curve, SyntheticInputs()).second_compression.kinetic_to_work_max));
}

TEST(QuasiStaticEvidence, SamplesBeforeTheTriggerAreNotMeasured) {
  std::vector<CurveSample> curve = SyntheticCurve();
  QuasiStaticInputs in = SyntheticInputs();
  in.trigger_force_n = 0.35;  // first compression from 0.03, second from 0.29
  const QuasiStaticEvidence e = EvaluateQuasiStatic(curve, in);
  EXPECT_EQ(e.before_peak.samples, 2);
  EXPECT_EQ(e.before_peak.force_imbalance_max, 0.0) << "the toe imbalance at 0.02 is before the trigger";
  EXPECT_EQ(e.second_compression.samples, 2);
  EXPECT_EQ(e.after_peak.samples, 5) << "after the peak every contact sample counts";
}

TEST(QuasiStaticEvidence, SecondStrokeBelowTheTriggerIsNotEvaluated) {
  // A crushed pellet pressing lightly on the stationary plate while the moving plate never
  // meets it again: AnalyzeTpa reports no second contact, and there is no segment to judge.
  std::vector<CurveSample> curve = SyntheticCurve();
  for (CurveSample& s : curve) {
    if (s.time_s > 0.25 && s.time_s <= 0.35) {
      s.force_moving_n = 0.0;
      s.force_fixed_n = std::min(s.force_fixed_n, 0.05);
      s.external_work_j = s.compressive_work_j = 1.5e-5;
    }
  }
  const QuasiStaticEvidence e = EvaluateQuasiStatic(curve, SyntheticInputs());
  EXPECT_EQ(e.second_compression.samples, 0);
  EXPECT_TRUE(std::isnan(e.second_compression.inertial_number));
  EXPECT_GT(e.before_peak.samples, 0);

  // The same pellet above the trigger, its particles moving (they still touch one another, so
  // their energy is the specimen's): measured, no work done by the stroke: KE/W = inf.
  for (CurveSample& s : curve) {
    if (s.time_s > 0.25 && s.time_s <= 0.35 && s.force_fixed_n > 0.0) s.force_fixed_n *= 10.0;
  }
  const QuasiStaticEvidence loud = EvaluateQuasiStatic(curve, SyntheticInputs());
  EXPECT_GT(loud.second_compression.samples, 0);
  EXPECT_EQ(loud.second_compression.kinetic_to_work_max, std::numeric_limits<double>::infinity());
  EXPECT_EQ(loud.second_compression.force_imbalance_max, 1.0);
  EXPECT_FALSE(CheckQuasiStatic(loud).pass);
}

TEST(QuasiStaticEvidence, UnloadedCurveHasNoEvidenceAndFails) {
  std::vector<CurveSample> curve = SyntheticCurve();
  for (CurveSample& s : curve) s.force_fixed_n = s.force_moving_n = 0.0;
  const QuasiStaticEvidence e = EvaluateQuasiStatic(curve, SyntheticInputs());
  EXPECT_EQ(e.before_peak.samples, 0);
  EXPECT_EQ(e.after_peak.samples, 0);
  EXPECT_EQ(e.second_compression.samples, 0);
  EXPECT_TRUE(std::isnan(e.inertial_number_max));
  const QuasiStaticVerdict v = CheckQuasiStatic(e);
  EXPECT_FALSE(v.pass);
  EXPECT_EQ(v.reason, "no quasi-static evidence: the first compression never reaches the trigger force");
  EXPECT_FALSE(CheckQuasiStatic(QuasiStaticEvidence{}).pass) << "a run that was not evaluated";
}

TEST(QuasiStaticEvidence, PeakAtTheEndOfTheStrokeLeavesAfterPeakEmpty) {
  std::vector<CurveSample> curve;
  for (int k = 0; k <= 10; ++k) {  // a monotonic loading branch, then nothing
    CurveSample s{};
    s.time_s = s.profile_time_s = 0.01 * k;
    s.force_fixed_n = s.force_moving_n = 0.1 * k;
    s.external_work_j = s.compressive_work_j = 1e-6 * k * k;
    curve.push_back(s);
  }
  const QuasiStaticEvidence e = EvaluateQuasiStatic(curve, SyntheticInputs());
  EXPECT_EQ(e.before_peak.samples, 10);
  EXPECT_EQ(e.after_peak.samples, 0);
  EXPECT_EQ(e.second_compression.samples, 0);
  const QuasiStaticVerdict v = CheckQuasiStatic(e);
  EXPECT_TRUE(v.pass) << v.reason;
}

// Evidence that passes every default threshold in every segment.
QuasiStaticEvidence Passing() {
  QuasiStaticSegment s;
  s.samples = 50;
  s.peak_force_n = s.reference_force_n = 10.0;
  s.kinetic_to_work_max = 0.005;
  s.kinetic_to_work_mean = 0.002;
  s.force_imbalance_max = 0.01;
  s.inertial_number = 5e-4;
  QuasiStaticEvidence e;
  e.before_peak = e.after_peak = e.second_compression = s;
  return e;
}

TEST(CheckQuasiStatic, DefaultsAreTheIssueThresholds) {
  const QuasiStaticCriteria c;
  EXPECT_EQ(c.max_inertial_number, 1e-3);
  EXPECT_EQ(c.max_force_imbalance, 0.02);
  EXPECT_EQ(c.max_kinetic_to_work, 0.01);
  EXPECT_EQ(c.kinetic_statistic, KineticStatistic::kMean);
  EXPECT_TRUE(c.judge_second_compression);
  EXPECT_TRUE(c.IsValid(nullptr));
}

TEST(CheckQuasiStatic, NonPositiveLimitsAreInvalidAndNamed) {
  QuasiStaticCriteria c;
  c.max_force_imbalance = 0.0;
  std::string error;
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_EQ(error, "quasi_static.max_force_imbalance = 0: must be a finite number > 0");
  c = QuasiStaticCriteria{};
  c.max_inertial_number = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_NE(error.find("quasi_static.max_inertial_number"), std::string::npos);
}

TEST(CheckQuasiStatic, PassingEvidencePassesWithTheLargestValues) {
  const QuasiStaticVerdict v = CheckQuasiStatic(Passing());
  EXPECT_TRUE(v.pass);
  EXPECT_EQ(v.reason,
            "quasi-static in every judged segment: largest inertial number 0.0005 <= 0.001, "
            "force imbalance 0.01 <= 0.02, mean kinetic energy / work 0.002 <= 0.01");
  EXPECT_EQ(v.reason.find('\n'), std::string::npos);
}

TEST(CheckQuasiStatic, EachThresholdFailsInEachSegmentAndTheReasonNamesIt) {
  struct Case {
    double QuasiStaticSegment::*field;
    double value;
    std::string quantity;
  };
  const std::vector<Case> cases = {
      {&QuasiStaticSegment::inertial_number, 1.5e-3, "inertial number 0.0015 > 0.001"},
      {&QuasiStaticSegment::force_imbalance_max, 0.031, "force imbalance 0.031 > 0.02"},
      {&QuasiStaticSegment::kinetic_to_work_mean, 0.025, "mean kinetic energy / work 0.025 > 0.01"},
  };
  for (const QuasiStaticSegmentInfo& info : QuasiStaticSegmentTable()) {
    for (const Case& c : cases) {
      QuasiStaticEvidence e = Passing();
      (e.*info.field).*c.field = c.value;
      const QuasiStaticVerdict v = CheckQuasiStatic(e);
      EXPECT_FALSE(v.pass) << info.name << ": " << c.quantity;
      EXPECT_EQ(v.reason, c.quantity + " in the " + std::string(info.description));
    }
  }
  // The descriptions the reasons use.
  EXPECT_EQ(QuasiStaticSegmentTable()[0].description, "first compression before the peak");
  EXPECT_EQ(QuasiStaticSegmentTable()[1].description, "first compression after the peak");
  EXPECT_EQ(QuasiStaticSegmentTable()[2].description, "second compression");
}

TEST(CheckQuasiStatic, TheFirstFailureInTimeOrderIsNamed) {
  QuasiStaticEvidence e = Passing();
  e.second_compression.inertial_number = 2e-3;
  e.after_peak.kinetic_to_work_mean = 0.03;
  e.after_peak.force_imbalance_max = 0.05;
  EXPECT_EQ(CheckQuasiStatic(e).reason, "force imbalance 0.05 > 0.02 in the first compression after the peak");
  // A value at the limit passes.
  QuasiStaticEvidence at = Passing();
  at.before_peak.force_imbalance_max = 0.02;
  EXPECT_TRUE(CheckQuasiStatic(at).pass);
}

TEST(CheckQuasiStatic, NonFiniteValueOfALoadedSegmentFails) {
  QuasiStaticEvidence e = Passing();
  e.second_compression.kinetic_to_work_mean = kNoValue;
  const QuasiStaticVerdict v = CheckQuasiStatic(e);
  EXPECT_FALSE(v.pass);
  EXPECT_EQ(v.reason, "mean kinetic energy / work nan (not finite) in the second compression");
}

TEST(CheckQuasiStatic, SegmentsWithoutLoadAreSkipped) {
  QuasiStaticEvidence e = Passing();
  e.after_peak = QuasiStaticSegment{};
  e.second_compression = QuasiStaticSegment{};
  EXPECT_TRUE(CheckQuasiStatic(e).pass);
  e.before_peak = QuasiStaticSegment{};
  EXPECT_FALSE(CheckQuasiStatic(e).pass);
}

TEST(CheckQuasiStatic, FragmentBurstsAreJudgedOnTheSegmentMeanUnlessMaxIsAsked) {
  QuasiStaticEvidence e = Passing();
  e.after_peak.kinetic_to_work_max = 0.03;  // a brittle fragment release, one sample
  const QuasiStaticVerdict v = CheckQuasiStatic(e);
  EXPECT_TRUE(v.pass) << v.reason;
  QuasiStaticCriteria strict;
  strict.kinetic_statistic = KineticStatistic::kMax;
  EXPECT_EQ(CheckQuasiStatic(e, strict).reason, "kinetic energy / work 0.03 > 0.01 in the first compression after the peak");
  // A mean above the limit fails under the default.
  e.after_peak.kinetic_to_work_mean = 0.012;
  EXPECT_EQ(CheckQuasiStatic(e).reason, "mean kinetic energy / work 0.012 > 0.01 in the first compression after the peak");
  // Custom thresholds apply.
  QuasiStaticCriteria loose;
  loose.max_kinetic_to_work = 0.05;
  EXPECT_TRUE(CheckQuasiStatic(e, loose).pass);
  EXPECT_EQ(KineticStatisticName(KineticStatistic::kMean), "mean");
  EXPECT_EQ(KineticStatisticName(KineticStatistic::kMax), "max");
}

TEST(CheckQuasiStatic, SecondCompressionIsSkippedWhenNotJudgedAndTheReasonSaysSo) {
  QuasiStaticEvidence e = Passing();
  e.second_compression.inertial_number = 3e-3;  // a barely loaded second stroke
  EXPECT_FALSE(CheckQuasiStatic(e).pass);
  QuasiStaticCriteria first_only;
  first_only.judge_second_compression = false;
  const QuasiStaticVerdict v = CheckQuasiStatic(e, first_only);
  EXPECT_TRUE(v.pass);
  EXPECT_NE(v.reason.find("(second compression not judged)"), std::string::npos) << v.reason;
  // The first compression is judged either way.
  e.before_peak.force_imbalance_max = 0.03;
  EXPECT_FALSE(CheckQuasiStatic(e, first_only).pass);
}

}  // namespace
}  // namespace pelletcal::core::testing
