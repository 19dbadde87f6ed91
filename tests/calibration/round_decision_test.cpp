// NextRound is a pure function of the round's outcome: every branch, without a simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {
namespace {

// A matched response's statistics: signed delta and the half width of its interval (%).
ResponseStats Delta(double signed_percent, double half_width = 0.0) {
  ResponseStats r;
  r.delta_signed_percent = signed_percent;
  r.delta_percent = std::abs(signed_percent);
  r.delta_low_percent = signed_percent - half_width;
  r.delta_high_percent = signed_percent + half_width;
  return r;
}

RoundState Missed() {
  RoundState s;
  s.round = 1;
  s.max_rounds = 3;
  s.tolerance_percent = 5.0;
  s.shrink = 0.5;
  s.alpha = 1.682;
  s.levels = {{2e9, 0.5e9}, {0.75e6, 0.15e6}, {1.1, 0.05}};
  s.search_status = optimize::SearchStatus::kMatched;
  s.chosen = {2.3e9, 0.7e6, 1.12};
  s.matched = {Delta(1.0, 0.5), Delta(-7.5, 1.0)};
  return s;
}

TEST(NextRound, EveryMatchedDeltaWithinToleranceIsVerified) {
  RoundState s = Missed();
  s.matched = {Delta(4.9), Delta(-3.0, 2.0)};
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kVerified);
  EXPECT_FALSE(d.continues());
  EXPECT_EQ(d.largest_delta_percent, 4.9);
  EXPECT_FALSE(d.undecided);
}

TEST(NextRound, RoundsAreScoredInUnitsOfEachResponsesBand) {
  // Hardness -6.7 % in the round's 5 % band against gumminess +25 % in its own 30 % band: the
  // largest delta is gumminess's, the worst miss is hardness's (a 5 % band overrun by a third).
  RoundState s = Missed();
  ResponseStats hardness = Delta(-6.7, 3.0);
  ResponseStats gumminess = Delta(25.0, 7.0);
  gumminess.tolerance_percent = 30.0;
  s.matched = {hardness, gumminess};
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.largest_delta_percent, 25.0);
  EXPECT_DOUBLE_EQ(d.largest_band_fraction, 6.7 / 5.0);
  // A round with hardness -1.2 % and gumminess +24.7 % scores 0.82: better than the 1.34
  // above, although its largest delta (24.7 %) is the larger of the two rounds'.
  s.matched = {Delta(-1.2, 2.0), gumminess};
  s.matched[1].delta_percent = 24.7;
  EXPECT_DOUBLE_EQ(NextRound(s).largest_band_fraction, 24.7 / 30.0);
  s.matched[0].delta_percent = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isinf(NextRound(s).largest_band_fraction));
}

TEST(NextRound, APointInsideWithAnIntervalAcrossTheEdgeIsUndecided) {
  RoundState s = Missed();
  s.matched = {Delta(1.0, 0.5), Delta(-4.0, 2.0)};  // -6 .. -2: straddles -5
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kRefine);
  EXPECT_TRUE(d.undecided);
  s.matched = {Delta(1.0, 0.5), Delta(-8.0, 2.0)};  // wholly outside: missed, decided
  EXPECT_FALSE(NextRound(s).undecided);
  s.round = s.max_rounds;
  s.matched = {Delta(1.0, 0.5), Delta(-4.0, 2.0)};
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kStop);
  EXPECT_TRUE(NextRound(s).undecided);
}

TEST(NextRound, QuasiStaticFailuresBlockVerification) {
  RoundState s = Missed();
  s.matched = {Delta(0.5), Delta(-1.0)};
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kVerified);
  s.quasi_static_failures = 1;
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kRefine);
  EXPECT_TRUE(d.quasi_static_failed);
}

TEST(JudgeInterval, AgainstTheToleranceBand) {
  EXPECT_EQ(JudgeInterval(-4.9, 4.9, 5.0), Verdict::kInside);
  EXPECT_EQ(JudgeInterval(-5.0, 5.0, 5.0), Verdict::kInside);
  EXPECT_EQ(JudgeInterval(5.1, 9.0, 5.0), Verdict::kOutside);
  EXPECT_EQ(JudgeInterval(-9.0, -5.1, 5.0), Verdict::kOutside);
  EXPECT_EQ(JudgeInterval(4.0, 6.0, 5.0), Verdict::kUndecided);
  EXPECT_EQ(JudgeInterval(-6.0, 6.0, 5.0), Verdict::kUndecided);
  EXPECT_EQ(JudgeInterval(std::nan(""), 1.0, 5.0), Verdict::kUndecided);
}

TEST(NextRound, MissedVerificationRecentresAndHalvesTheStep) {
  const RoundState s = Missed();
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kRefine);
  EXPECT_TRUE(d.continues());
  EXPECT_EQ(d.largest_delta_percent, 7.5);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(d.next_levels[f].centre, s.chosen[f]);
    EXPECT_EQ(d.next_levels[f].step, 0.5 * s.levels[f].step);
  }
}

TEST(NextRound, UnreachableTargetMovesTheRegionAtTheSameSize) {
  RoundState s = Missed();
  s.search_status = optimize::SearchStatus::kUnreachable;
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kRecentre);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(d.next_levels[f].centre, s.chosen[f]);
    EXPECT_EQ(d.next_levels[f].step, s.levels[f].step);
  }
  // An interval straddling the band does not pass either.
  s.matched = {Delta(0.1), Delta(-4.0, 2.0)};
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kRecentre);
}

TEST(NextRound, ThePelletsDecideEvenWhereTheSearchReadTheTargetsOutside) {
  // A step cut at the design's face reads "unreachable", yet its pellets may land inside every
  // band: the point passes on them (and goes on to the confirmation on fresh pellets).
  RoundState s = Missed();
  s.search_status = optimize::SearchStatus::kUnreachable;
  s.matched = {Delta(0.1, 1.0), Delta(-2.0, 2.5)};
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kVerified);
  s.round = s.max_rounds;
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kVerified);
  // ... but not with a pellet of the verdict outside the quasi-static criteria,
  s.round = 1;
  s.quasi_static_failures = 1;
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kRecentre);
  EXPECT_TRUE(NextRound(s).inside);
  EXPECT_TRUE(NextRound(s).quasi_static_failed);
  // nor without a search that gave a point, nor without a matched response.
  s.quasi_static_failures = 0;
  s.search_status = optimize::SearchStatus::kFailure;
  EXPECT_NE(NextRound(s).outcome, RoundOutcome::kVerified);
  s.search_status = optimize::SearchStatus::kMatched;
  s.matched.clear();
  EXPECT_NE(NextRound(s).outcome, RoundOutcome::kVerified);
}

TEST(NextRound, LastRoundStopsOrReportsUnreachable) {
  RoundState s = Missed();
  s.round = s.max_rounds;
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kStop);
  s.search_status = optimize::SearchStatus::kUnreachable;
  EXPECT_EQ(NextRound(s).outcome, RoundOutcome::kUnreachable);
  EXPECT_FALSE(NextRound(s).continues());
}

TEST(NextRound, StepIsCappedSoTheNextDesignStaysPositive) {
  RoundState s = Missed();
  s.chosen[1] = 0.1e6;  // the stress step 0.075 MPa x alpha would reach below zero
  const RoundDecision d = NextRound(s);
  EXPECT_DOUBLE_EQ(d.next_levels[1].step, 0.9 * 0.1e6 / s.alpha);
  EXPECT_GT(d.next_levels[1].centre - s.alpha * d.next_levels[1].step, 0.0);
  // A negative step (a flipped axis) keeps its sign.
  s.levels[1].step = -0.15e6;
  EXPECT_LT(NextRound(s).next_levels[1].step, 0.0);
}

TEST(NextRound, UndefinedDeltaIsNeverWithinTolerance) {
  RoundState s = Missed();
  s.matched = {Delta(1.0), Delta(std::numeric_limits<double>::quiet_NaN())};
  const RoundDecision d = NextRound(s);
  EXPECT_EQ(d.outcome, RoundOutcome::kRefine);
  EXPECT_TRUE(std::isinf(d.largest_delta_percent));
}

TEST(NextRound, OutcomeNamesAreDistinct) {
  EXPECT_EQ(RoundOutcomeName(RoundOutcome::kVerified), "verified");
  EXPECT_EQ(RoundOutcomeName(RoundOutcome::kRefine), "refine");
  EXPECT_EQ(RoundOutcomeName(RoundOutcome::kRecentre), "re-centre");
  EXPECT_EQ(RoundOutcomeName(RoundOutcome::kUnreachable), "unreachable");
  EXPECT_EQ(RoundOutcomeName(RoundOutcome::kStop), "stop");
}

TEST(NextRound, TheNextDesignStaysAboveEachFactorsMinimum) {
  // A fourth factor that may be 0 (the grains' friction): the step is kept below 0.9 of the
  // distance to the minimum over alpha, and a chosen point on the minimum moves the centre in.
  RoundState s = Missed();
  s.levels.push_back({0.3, 0.1});
  s.minimum = {0.0, 0.0, 0.0, 0.0};
  s.chosen.push_back(0.12);
  RoundDecision d = NextRound(s);
  ASSERT_EQ(d.next_levels.size(), 4u);
  EXPECT_DOUBLE_EQ(d.next_levels[3].centre, 0.12);
  EXPECT_DOUBLE_EQ(d.next_levels[3].step, 0.05);  // halved, and 1.682 x 0.05 < 0.9 x 0.12
  s.chosen[3] = 0.05;
  d = NextRound(s);
  EXPECT_DOUBLE_EQ(d.next_levels[3].step, 0.9 * 0.05 / 1.682);
  EXPECT_GT(d.next_levels[3].centre - s.alpha * d.next_levels[3].step, 0.0);
  s.chosen[3] = 0.0;  // on the edge of its range: half the step, the centre moved inwards
  d = NextRound(s);
  EXPECT_DOUBLE_EQ(d.next_levels[3].step, 0.025);
  EXPECT_DOUBLE_EQ(d.next_levels[3].centre, s.alpha * 0.025 / 0.9);
  EXPECT_GT(d.next_levels[3].centre - s.alpha * d.next_levels[3].step, 0.0);
  // Just off the edge the design is the same, not one of zero width (no jump at the edge).
  s.chosen[3] = 1e-9;
  EXPECT_NEAR(NextRound(s).next_levels[3].step, 0.025, 1e-12);
  EXPECT_NEAR(NextRound(s).next_levels[3].centre, s.alpha * 0.025 / 0.9, 1e-12);
  // A minimum other than 0 counts from the minimum.
  s.minimum[3] = 0.04;
  s.chosen[3] = 0.06;
  d = NextRound(s);
  EXPECT_DOUBLE_EQ(d.next_levels[3].step, 0.025);
  EXPECT_DOUBLE_EQ(d.next_levels[3].centre, 0.04 + s.alpha * 0.025 / 0.9);
  // And from a maximum: a yield ratio chosen at 9.99 of at most 10.
  s.levels[3] = {5.0, 1.0};
  s.minimum[3] = 0.0;
  s.maximum = {1e300, 1e300, 1e300, 10.0};
  s.chosen[3] = 9.99;
  d = NextRound(s);
  EXPECT_LE(d.next_levels[3].centre + s.alpha * std::abs(d.next_levels[3].step), 10.0);
  EXPECT_DOUBLE_EQ(d.next_levels[3].step, 0.25);  // half the halved step
  // A range narrower than the design: the step fits it, centred.
  s.minimum[3] = 9.9;
  d = NextRound(s);
  EXPECT_NEAR(d.next_levels[3].step, 0.9 * 0.1 / (2.0 * s.alpha), 1e-15);
  EXPECT_DOUBLE_EQ(d.next_levels[3].centre, 9.95);
}

}  // namespace
}  // namespace pelletcal::calibration
