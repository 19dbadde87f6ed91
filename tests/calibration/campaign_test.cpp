// Whole campaigns on a fake executor whose "simulation" is an analytic function of the bond
// parameters it receives: the campaign logic (design, fits, search, verification, rounds,
// pooling, seeds) is checked without a DEM run or the program.
#include "pelletcal/calibration/campaign.h"
#include "pelletcal/calibration/joint_loading.h"
#include "pelletcal/calibration/resolution.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <regex>
#include <numeric>
#include <set>

#include "pelletcal/base/random.h"

namespace pelletcal::calibration {
namespace {

// Responses in SI of the factors as they arrive in the simulation configuration.
struct Responses {
  double hardness_n, area1_j;
};
using Model = std::function<Responses(double k_n_m3, double sigma_pa, double lambda)>;

// Quadratic in the factors, so the second-order surfaces are exact.
Responses Quadratic(double k, double sigma, double lambda) {
  const double u1 = k / 1e9, u2 = sigma / 1e6, u3 = lambda;
  return {2 + 10 * u2 + 4 * u3 + 0.5 * u1 + 1.0 * u2 * u3,
          (3 + 12 * u2 + 2 * u1 * u2 - 0.5 * u1 + 5 * u3 * u3) * 1e-3};
}

// A cubic term the quadratic surfaces cannot follow: a first round's prediction misses.
Responses Cubic(double k, double sigma, double lambda) {
  Responses r = Quadratic(k, sigma, lambda);
  r.hardness_n += 400.0 * std::pow(sigma / 1e6 - 0.6, 3);
  return r;
}

class FakeExecutor : public RunExecutor {
 public:
  // `scatter`: relative SD of a uniform per-pellet factor drawn from the packing seed, as the
  // packings of a coarse pellet scatter its responses.
  explicit FakeExecutor(Model model, double scatter = 0.0) : model_(std::move(model)), scatter_(scatter) {}
  std::vector<RunRecord> Run(const std::vector<PlannedRun>& runs) override {
    std::vector<RunRecord> records;
    for (const PlannedRun& run : runs) {
      const auto& bond = run.config.bond;
      stiffness_of[run.key] = {bond.normal_stiffness_n_m3, bond.shear_stiffness_n_m3};
      hardening_of[run.key] = bond.hardening_ratio;
      EXPECT_EQ(bond.normal_stiffness_n_m3, run.factors[0]);
      EXPECT_EQ(bond.critical_normal_stress_pa, run.factors[1]);
      EXPECT_EQ(bond.disc_scale, run.factors[2]);
      EXPECT_TRUE(keys.insert(run.key).second) << "key used twice: " << run.key;
      seed_of[run.key] = run.config.pellet.seed;
      factors_of[run.key] = run.factors;
      // A quasi-static rerun repeats its run's packing on purpose, and so do the design runs
      // on common packings ("-design-NN-pS"); nothing else may.
      const bool rerun = run.key.find("-slow") != std::string::npos;
      const bool common = std::regex_search(run.key, std::regex("-design-[0-9]+-p[0-9]+"));
      // A joint calibration simulates each pellet in every direction: the radial one shares its
      // axial twin's seed (checked by the joint test) and no other.
      const bool other_direction = run.key.size() > 7 && run.key.compare(run.key.size() - 7, 7, "-radial") == 0;
      if (other_direction) {
        const std::string twin = run.key.substr(0, run.key.size() - 7) + "-axial";
        EXPECT_TRUE(seed_of.count(twin) && seed_of.at(twin) == run.config.pellet.seed) << run.key;
      }
      EXPECT_TRUE(seeds.insert(run.config.pellet.seed).second || rerun || common || other_direction)
          << "seed used twice: " << run.key;
      loading_of[run.key] = run.config.pellet.loading;
      if (rerun) rerun_speeds.push_back(run.config.tpa.plate_speed_m_s);
      if (rerun) rerun_windows.push_back(run.config.analysis.averaging_window_s);
      for (std::size_t f = 3; f < run.factors.size(); ++f) sub_model_values[run.key].push_back(run.factors[f]);
      Responses r = model_(bond.normal_stiffness_n_m3, bond.critical_normal_stress_pa, bond.disc_scale);
      if (sub_model) sub_model(run.config, r);
      // Finer spheres do 10 % more work per 0.1 mm of radius removed (a resolution effect).
      r.area1_j *= 1.0 + (0.4e-3 - run.config.pellet.particle_radius_m) / 1e-3;
      base::Xoshiro256StarStar rng(run.config.pellet.seed);
      r.hardness_n *= 1.0 + scatter_ * std::sqrt(3.0) * (2.0 * rng.Uniform() - 1.0);
      r.area1_j *= 1.0 + scatter_ * std::sqrt(3.0) * (2.0 * rng.Uniform() - 1.0);
      if (run.key.find("-verify-") != std::string::npos)
        r.hardness_n *= 1.0 + verification_scatter * std::sqrt(3.0) * (2.0 * rng.Uniform() - 1.0);
      // An additive effect of the packing (the same on every run of that seed) and a small
      // noise of each run of its own (a hash of its key), both uniform with the given SD.
      base::Xoshiro256StarStar packing(run.config.pellet.seed ^ 0x5eedULL);
      const double offset_n = packing_offset_n * std::sqrt(3.0) * (2.0 * packing.Uniform() - 1.0);
      const double offset_j = packing_offset_j * std::sqrt(3.0) * (2.0 * packing.Uniform() - 1.0);
      r.hardness_n += offset_n;
      r.area1_j += offset_j;
      offsets_of_seed[run.config.pellet.seed] = {offset_n, offset_j * 1e3};
      std::uint64_t h = 1469598103934665603ULL;
      for (char c : run.key) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
      base::Xoshiro256StarStar own(h);
      r.hardness_n += run_noise_n * std::sqrt(3.0) * (2.0 * own.Uniform() - 1.0);
      r.area1_j += run_noise_j * std::sqrt(3.0) * (2.0 * own.Uniform() - 1.0);
      RunRecord rec;
      rec.key = run.key;
      rec.ok = true;
      rec.metrics_si["hardness"] = r.hardness_n;
      rec.metrics_si["area1"] = r.area1_j;  // springiness left undefined: reported-only
      rec.metrics_si["solid_fraction"] = run.config.pellet.solid_fraction - 0.01;  // a jammed mould
      rec.metrics_si["bonds_per_particle"] = run.config.bond.coordination > 0 ? run.config.bond.coordination : 5.5;
      rec.metrics_si["qs_pass"] = quasi_static && run.config.tpa.plate_speed_m_s <= quasi_static_speed ? 1.0 : 0.0;
      if (failing_keys.count(run.key.substr(0, run.key.find("-slow")))) {
        // A run that did not complete (as the engine reports an overlap past the contact law's
        // range): no metrics. (Failed runs are not repeated slower; a "-slow" key fails the same.)
        rec.ok = false;
        rec.message = "unstable: overlap 0.25 R_min";
        for (auto& [name, value] : rec.metrics_si) value = std::numeric_limits<double>::quiet_NaN();
      }
      records.push_back(rec);
    }
    return records;
  }
  void ExpectRuns(int count) override { expected += count; }
  void MoistureUpdated(const MoistureResult&) override { ++updates; }

  std::set<std::string> keys;
  std::set<std::uint64_t> seeds;
  std::map<std::string, std::uint64_t> seed_of;  // packing seed of every run, by key
  std::map<std::string, FactorValues> factors_of;  // actual factor values of every run, by key
  std::map<std::string, std::array<double, 2>> stiffness_of;  // k_n, k_t simulated, N/m^3, by key
  std::map<std::string, double> hardening_of;                 // h simulated, by key
  // Responses of a sub-model setting (a fourth factor), applied after the bond model.
  std::function<void(const core::SimulationConfig&, Responses&)> sub_model;
  std::map<std::string, FactorValues> sub_model_values;  // factors X4.. of every run, by key
  std::map<std::string, core::Loading> loading_of;       // loading direction of every run, by key
  std::map<std::uint64_t, std::array<double, 2>> offsets_of_seed;  // packing effect: hardness N, work mJ
  double packing_offset_n = 0.0, packing_offset_j = 0.0;  // SD of the additive packing effect
  double run_noise_n = 0.0, run_noise_j = 0.0;            // SD of each run's own noise
  int expected = 0, updates = 0;
  bool quasi_static = true;                 // false: no run is quasi-static
  std::set<std::string> failing_keys;       // runs (and their slower repeats) that do not complete
  double verification_scatter = 0.0;        // relative SD of the hardness of verification pellets only
  double quasi_static_speed = 1e9;          // runs faster than this (m/s) are not
  std::vector<double> rerun_speeds, rerun_windows;

 private:
  Model model_;
  double scatter_;
};

CampaignPlan Plan() {
  CampaignPlan plan;
  plan.source = "test.toml";
  plan.design.num_factors = 3;
  plan.default_levels = {{2e9, 0.5e9}, {0.75e6, 0.15e6}, {1.1, 0.05}};
  plan.responses = {{"hardness_N", core::FindMetric("hardness"), 1.0},
                    {"chewiness_mJ", core::FindMetric("paper_chewiness"), 1.0},
                    {"springiness_mm", core::FindMetric("springiness"), 0.0}};
  plan.replicates = 3;
  plan.tolerance_percent = 1.0;
  plan.max_rounds = 3;
  plan.seed = 7;
  return plan;
}

MeasuredRow Target(int moisture, const Responses& r) {
  MeasuredRow row;
  row.moisture_pct = moisture;
  row.mean = {{"hardness_N", r.hardness_n}, {"chewiness_mJ", r.area1_j * 1e3}, {"springiness_mm", 0.1}};
  row.sd = {{"hardness_N", 1.0}};
  return row;
}

TEST(Campaign, ReachableTargetIsVerifiedInRoundOne) {
  const CampaignPlan plan = Plan();
  FakeExecutor executor(Quadratic);
  const Responses truth = Quadratic(2.2e9, 0.8e6, 1.12);
  const CampaignResult result = RunCampaign(plan, {Target(10, truth)}, {}, executor);
  ASSERT_EQ(result.results.size(), 1u);
  const MoistureResult& m = result.results[0];
  EXPECT_EQ(m.status, MoistureStatus::kVerified);
  ASSERT_EQ(m.rounds.size(), 1u);
  const RoundResult& r = m.Chosen();
  EXPECT_EQ(r.design_runs.size(), 23u);  // the orthogonal rotatable CCD for 3 factors
  EXPECT_EQ(r.verification_runs.size(), 3u);
  EXPECT_EQ(r.confirmation_runs.size(), 3u);  // fresh pellets confirm the pass
  EXPECT_EQ(m.runs, 29);
  EXPECT_EQ(r.search.status, optimize::SearchStatus::kMatched);
  // Exact surfaces: prediction and verification both hit the targets.
  EXPECT_NEAR(r.responses[0].mean, truth.hardness_n, 1e-6 * truth.hardness_n);
  EXPECT_NEAR(r.responses[1].mean, truth.area1_j * 1e3, 1e-6 * truth.area1_j * 1e3);
  EXPECT_NEAR(r.responses[0].predicted, truth.hardness_n, 1e-6 * truth.hardness_n);
  EXPECT_EQ(r.responses[0].sd, 0.0);        // identical replicates
  EXPECT_EQ(r.responses[0].measured_sd, 1.0);
  EXPECT_TRUE(std::isnan(r.responses[2].mean));  // undefined reported-only response
  EXPECT_LT(r.decision.largest_delta_percent, 1e-4);
  EXPECT_EQ(r.responses[0].verdict, Verdict::kInside);
  EXPECT_EQ(r.responses[0].n, 3);
  EXPECT_EQ(executor.expected, 29);
  EXPECT_EQ(executor.updates, 1);
}

TEST(Campaign, NoisyPelletsAreAddedUntilTheIntervalDecides) {
  CampaignPlan plan = Plan();
  plan.tolerance_percent = 5.0;
  plan.max_rounds = 1;
  plan.replicates = 4;
  plan.max_replicates = 60;
  FakeExecutor executor(Quadratic, 0.06);  // 6 % per-pellet scatter
  const Responses truth = Quadratic(2.2e9, 0.8e6, 1.12);
  const MoistureResult m = RunCampaign(plan, {Target(10, truth)}, {}, executor).results[0];
  const RoundResult& r = m.Chosen();
  // Four pellets at 6 % scatter give a +-10 % interval: more are needed before it decides.
  EXPECT_GT(r.verification_runs.size(), 4u);
  EXPECT_LE(r.verification_runs.size(), 60u);
  EXPECT_EQ(r.verification_runs.size() % 4, 0u);
  for (const ResponseStats& st : r.verification) {
    if (std::isnan(st.mean)) continue;  // the reported-only response
    EXPECT_EQ(st.n, static_cast<int>(r.verification_runs.size()));
    EXPECT_NEAR(st.delta_high_percent - st.delta_signed_percent, st.delta_signed_percent - st.delta_low_percent, 1e-9);
  }
  if (m.verified()) {
    ASSERT_FALSE(r.confirmation_runs.empty());
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(r.responses[k].verdict, Verdict::kInside);
      EXPECT_GE(r.responses[k].delta_low_percent, -5.0);
      EXPECT_LE(r.responses[k].delta_high_percent, 5.0);
    }
  }
}

TEST(Campaign, AnIntervalThatCannotDecideIsNeverVerified) {
  CampaignPlan plan = Plan();
  plan.tolerance_percent = 1.0;  // far below what 3 pellets at 10 % scatter can resolve
  plan.max_rounds = 1;
  plan.max_replicates = 6;
  FakeExecutor executor(Quadratic, 0.10);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  EXPECT_EQ(m.status, MoistureStatus::kUndecided);
  EXPECT_FALSE(m.verified());
  // 6 pellets at 10 % scatter cannot bring a 1 % band inside: stopped after the first look.
  EXPECT_EQ(m.Chosen().verification_runs.size(), 3u);
  EXPECT_FALSE(m.Chosen().verification_futile.empty());
  EXPECT_TRUE(m.Chosen().confirmation_runs.empty());
  plan.futility_stop = false;  // then the pellets run out at the cap
  FakeExecutor again(Quadratic, 0.10);
  const MoistureResult n = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, again).results[0];
  EXPECT_EQ(n.status, MoistureStatus::kUndecided);
  EXPECT_EQ(n.Chosen().verification_runs.size(), 6u);
  EXPECT_TRUE(n.Chosen().verification_futile.empty());
}

TEST(Campaign, FutilityNeedsTheIntervalBeyondWhatTheCapCanCertify) {
  // 10 % SD per pellet; 120 pellets would give a half width t(0.975, 119) * 10 / sqrt(120).
  const double half = fit::StudentTQuantile(0.975, 119.0) * 10.0 / std::sqrt(120.0);
  const double band = 5.0 - half;  // ~3.19 %: what 120 pellets could still certify
  ResponseStats s;
  s.measured = 10.0;
  s.sd = 1.0;
  s.verdict = Verdict::kUndecided;
  s.tolerance_percent = 5.0;
  s.delta_low_percent = -8.9;
  s.delta_high_percent = -band - 0.01;  // the bound nearest zero just beyond the band
  EXPECT_TRUE(CannotBeCertified(s, 120, 0.95));
  s.delta_high_percent = -band + 0.01;  // just inside: more pellets might still certify it
  EXPECT_FALSE(CannotBeCertified(s, 120, 0.95));
  s.delta_low_percent = band + 0.01;  // the same on the other side
  s.delta_high_percent = 9.0;
  EXPECT_TRUE(CannotBeCertified(s, 120, 0.95));
  s.verdict = Verdict::kOutside;  // decided intervals are never futile
  EXPECT_FALSE(CannotBeCertified(s, 120, 0.95));
  s.verdict = Verdict::kUndecided;
  s.sd = 10.0;  // 100 % scatter: no cap of 120 can certify +-5 %
  s.delta_low_percent = -1.0;
  s.delta_high_percent = 1.0;
  EXPECT_TRUE(CannotBeCertified(s, 120, 0.95));
  s.tolerance_percent = 30.0;  // the same scatter within a response's own wider band
  s.sd = 1.0;
  s.delta_low_percent = -20.0;
  s.delta_high_percent = -8.0;
  EXPECT_FALSE(CannotBeCertified(s, 120, 0.95));
}

TEST(Campaign, EachResponseIsJudgedAgainstItsOwnTolerance) {
  // A springiness 20 % [12, 28] off: outside a 5 % campaign band, inside its own 30 %.
  MeasuredRow measured;
  measured.mean["elasticity_mm"] = 0.05;
  measured.mean["hardness_N"] = 10.0;
  std::vector<ResponseMapping> responses(2);
  responses[0].column = "hardness_N";
  responses[0].metric = core::FindMetric("hardness");
  responses[0].weight = 1.0;
  responses[1].column = "elasticity_mm";
  responses[1].metric = core::FindMetric("springiness");
  responses[1].weight = 1.0;
  responses[1].tolerance_percent = 30.0;
  std::vector<RunRecord> runs;
  for (double d : {-0.04, -0.02, 0.0, 0.02, 0.04}) {
    RunRecord run;
    run.ok = true;
    run.metrics_si["hardness"] = 10.0 * (1.0 + 0.01 * d) / responses[0].metric->report_scale;
    run.metrics_si["springiness"] = 0.05 * (1.2 + d) / responses[1].metric->report_scale;
    runs.push_back(run);
  }
  const auto stats = SummarizeVerification(runs, responses, measured, {}, Eigen::VectorXd(), 0.95, 5.0);
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats[0].tolerance_percent, 5.0);
  EXPECT_EQ(stats[0].verdict, Verdict::kInside);
  EXPECT_EQ(stats[1].tolerance_percent, 30.0);
  EXPECT_NEAR(stats[1].delta_signed_percent, 20.0, 1e-9);
  EXPECT_EQ(stats[1].verdict, Verdict::kInside);
  responses[1].tolerance_percent = 0.0;  // the campaign's 5 %: the same pellets are outside
  EXPECT_EQ(SummarizeVerification(runs, responses, measured, {}, Eigen::VectorXd(), 0.95, 5.0)[1].verdict,
            Verdict::kOutside);
}

// One moisture content of Plan() with batches of 3 pellets up to 12 (4 looks), `rounds` rounds and
// pellets that scatter by 0.1 %.
MoistureResult SmallSequentialCampaign(VerificationRule rule, int rounds) {
  CampaignPlan plan = Plan();
  plan.verification = rule;
  plan.max_rounds = rounds;
  plan.replicates = 3;
  plan.max_replicates = 12;
  FakeExecutor executor(Quadratic, 0.001);
  return RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
}

TEST(Campaign, ConfirmationLooksAreBonferroniCorrected) {
  CampaignPlan plan = Plan();
  plan.replicates = 30;
  plan.max_replicates = 120;
  EXPECT_EQ(plan.SequentialLooks(), 4);
  EXPECT_DOUBLE_EQ(plan.LookConfidence(true), 1.0 - 0.05 / 4);
  EXPECT_DOUBLE_EQ(plan.LookConfidence(false), 0.95);
  plan.max_replicates = 100;
  EXPECT_EQ(plan.SequentialLooks(), 4);  // 30, 60, 90, 100
  plan.max_replicates = 0;
  EXPECT_EQ(plan.SequentialLooks(), 1);
  EXPECT_DOUBLE_EQ(plan.LookConfidence(true), 0.95);
  plan.max_replicates = 120;
  plan.correct_confirmation_looks = false;
  EXPECT_DOUBLE_EQ(plan.LookConfidence(true), 0.95);

  // A campaign whose confirmation may look 4 times reports its interval at 98.75 %.
  const MoistureResult m = SmallSequentialCampaign(VerificationRule::kConfirm, 1);
  ASSERT_TRUE(m.verified());
  const RoundResult& r = m.Chosen();
  ASSERT_FALSE(r.confirmation_runs.empty());
  const ResponseStats& h = r.confirmation[0];
  const double expected = fit::StudentTQuantile(0.5 * (1.0 + (1.0 - 0.05 / 4)), h.n - 1.0) * h.sd / std::sqrt(h.n) /
                          h.measured * 100.0;
  EXPECT_NEAR(h.delta_high_percent - h.delta_signed_percent, expected, 1e-9 * expected);
  const ResponseStats& v = r.verification[0];  // the screening verification stays at 95 %
  const double screen = fit::StudentTQuantile(0.975, v.n - 1.0) * v.sd / std::sqrt(v.n) / v.measured * 100.0;
  EXPECT_NEAR(v.delta_high_percent - v.delta_signed_percent, screen, 1e-9 * screen);
}

TEST(Campaign, SpendingJudgesEachRoundsOwnPelletsAtItsShareAndConfirmsNothing) {
  CampaignPlan plan = Plan();
  plan.verification = VerificationRule::kSpend;
  plan.replicates = 30;
  plan.max_replicates = 120;
  plan.max_rounds = 4;
  // 4 rounds x 4 looks share the 5 %: each look at 1 - 0.05 / 16.
  EXPECT_DOUBLE_EQ(plan.LookConfidence(false), 1.0 - 0.05 / 16);
  EXPECT_DOUBLE_EQ(plan.VerdictConfidence(), 1.0 - 0.05 / 16);
  plan.verification = VerificationRule::kConfirm;
  EXPECT_DOUBLE_EQ(plan.VerdictConfidence(), 1.0 - 0.05 / 4);
  plan.confirm_on_fresh_seeds = false;
  EXPECT_DOUBLE_EQ(plan.VerdictConfidence(), 0.95);

  const MoistureResult m = SmallSequentialCampaign(VerificationRule::kSpend, 2);
  ASSERT_TRUE(m.verified());
  const RoundResult& r = m.Chosen();
  EXPECT_TRUE(r.confirmation_runs.empty());  // the verification pellets decide
  EXPECT_EQ(m.runs, static_cast<int>(r.design_runs.size() + r.verification_runs.size()));
  const ResponseStats& h = r.responses[0];
  EXPECT_EQ(h.n, static_cast<int>(r.verification_runs.size()));
  const double share = 1.0 - 0.05 / (2 * 4);  // 2 rounds x 4 looks
  const double expected = fit::StudentTQuantile(0.5 * (1.0 + share), h.n - 1.0) * h.sd / std::sqrt(h.n) / h.measured * 100.0;
  EXPECT_NEAR(h.delta_high_percent - h.delta_signed_percent, expected, 1e-9 * expected);
}

// Hardness can nowhere come nearer its target than +5 %, the band's edge: any verified moisture
// content is a false certification. The spending rule keeps their rate within the one-sided
// (1 - confidence) / 2 = 2.5 % over all rounds and looks; judging every look of every round at
// the plain 95 % (no confirmation) does not.
TEST(Campaign, SpendingKeepsFalseCertificationsAcrossRoundsWithinTheStatedConfidence) {
  const Responses truth = Quadratic(2.2e9, 0.8e6, 1.12);
  const Model edge = [&](double k, double sigma, double lambda) {
    const double u = (sigma - 0.75e6) / 0.15e6;
    Responses r = Quadratic(k, sigma, lambda);
    r.hardness_n = truth.hardness_n * (1.05 + 0.01 * u * u);  // >= +5 % everywhere
    return r;
  };
  auto false_rate = [&](VerificationRule rule, bool confirm, int campaigns) {
    int verified = 0;
    for (int c = 0; c < campaigns; ++c) {
      CampaignPlan plan = Plan();
      plan.verification = rule;
      plan.confirm_on_fresh_seeds = confirm;
      plan.refine = RefineMethod::kSecant;
      plan.tolerance_percent = 5.0;
      plan.max_rounds = 4;
      plan.replicates = 10;
      plan.max_replicates = 40;
      plan.seed = 1000 + static_cast<std::uint64_t>(c);
      FakeExecutor executor(edge, 0.04);
      verified += RunCampaign(plan, {Target(10, truth)}, {}, executor).results[0].verified() ? 1 : 0;
    }
    return static_cast<double>(verified) / campaigns;
  };
  constexpr int kCampaigns = 300;
  const double spend = false_rate(VerificationRule::kSpend, false, kCampaigns);
  const double plain = false_rate(VerificationRule::kConfirm, false, kCampaigns);
  // 2.5 % plus three binomial standard errors of 300 campaigns.
  EXPECT_LE(spend, 0.025) << "spend " << spend << ", plain " << plain;  // measured 0.33 %
  EXPECT_GT(plain, 0.025 + 3.0 * std::sqrt(0.025 * 0.975 / kCampaigns)) << "spend " << spend << ", plain " << plain;
}

TEST(Campaign, ConditionalPowerIsTheChanceTheCapCertifiesTheCurrentDeltas) {
  ResponseStats s;
  s.measured = 10.0;
  s.sd = 1.0;  // 10 % per pellet
  s.n = 30;
  s.delta_signed_percent = 2.0;
  s.tolerance_percent = 5.0;
  s.verdict = Verdict::kUndecided;
  // 120 pellets: half width h = t(0.975, 119) 10 / sqrt(120), certifiable |delta| <= 5 - h; the
  // cap's mean lies around +2 % with SD 10 sqrt(90) / 120.
  const double band = 5.0 - fit::StudentTQuantile(0.975, 119.0) * 10.0 / std::sqrt(120.0);
  const double spread = 10.0 * std::sqrt(90.0) / 120.0;
  auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  EXPECT_NEAR(ConditionalPower(s, 120, 0.95), phi((band - 2.0) / spread) - phi((-band - 2.0) / spread), 1e-12);
  EXPECT_GT(ConditionalPower(s, 120, 0.95), 0.9);
  s.delta_signed_percent = -4.8;  // beyond what 120 pellets can certify: unlikely, not impossible
  EXPECT_LT(ConditionalPower(s, 120, 0.95), 0.05);
  EXPECT_GT(ConditionalPower(s, 120, 0.95), 0.0);
  EXPECT_EQ(ConditionalPower(s, 30, 0.95), 0.0);  // no pellets left
  s.verdict = Verdict::kInside;
  EXPECT_EQ(ConditionalPower(s, 120, 0.95), 1.0);
  s.verdict = Verdict::kOutside;
  EXPECT_EQ(ConditionalPower(s, 120, 0.95), 0.0);
}

// Hardness +4 % off at every point: 120 pellets of 8 % scatter certify only |delta| <~ 3.5 %, so
// the cap passes such a point only when its pellets come out low. The interval rule cannot tell
// until its nearest bound has passed 3.5 % and draws pellets on; the conditional power sees it at
// the first look, and the round moves on.
TEST(Campaign, LowConditionalPowerEndsAHopelessVerificationEarly) {
  const Responses truth = Quadratic(2.2e9, 0.75e6, 1.12);  // work is matched where hardness is least off
  const Model off = [&](double k, double sigma, double lambda) {
    const double u = (sigma - 0.75e6) / 0.15e6;
    Responses r = Quadratic(k, sigma, lambda);
    r.hardness_n = truth.hardness_n * (1.04 + 0.01 * u * u);
    return r;
  };
  auto verification_pellets = [&](double power, double* futile_power) {
    CampaignPlan plan = Plan();
    plan.tolerance_percent = 5.0;
    plan.max_rounds = 1;
    plan.replicates = 30;
    plan.max_replicates = 120;
    plan.futility_power = power;
    FakeExecutor executor(off);
    executor.verification_scatter = 0.08;  // exact surfaces, scattered pellets
    const MoistureResult m = RunCampaign(plan, {Target(10, truth)}, {}, executor).results[0];
    EXPECT_TRUE(power == 0.0 || !m.verified());
    *futile_power = m.Chosen().futile_power;
    return m.Chosen().verification_runs.size();
  };
  double without = 0.0, with = 0.0;
  const std::size_t plain = verification_pellets(0.0, &without);
  const std::size_t curtailed = verification_pellets(0.2, &with);
  EXPECT_TRUE(std::isnan(without));
  EXPECT_LT(curtailed, plain);
  EXPECT_EQ(curtailed, 30u);
  EXPECT_LT(with, 0.2);
}

// A pellet whose run does not complete (the soft grains of a wet pellet crushed past the Hertz
// law's range) neither stops the campaign nor enters a mean; the round it belongs to cannot be
// verified, and the next round goes on from the pellets that did complete.
TEST(Campaign, APelletThatDoesNotCompleteBlocksItsRoundButNotTheCampaign) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 2;
  plan.refine = RefineMethod::kSecant;
  plan.quasi_static_reruns = 1;
  FakeExecutor executor(Quadratic);
  executor.failing_keys = {"m10-r1-verify-2"};
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  ASSERT_EQ(m.rounds.size(), 2u);
  const RoundResult& first = m.rounds[0];
  EXPECT_FALSE(first.verified());
  EXPECT_TRUE(first.decision.pellets_failed);
  EXPECT_TRUE(first.decision.inside);  // the other pellets' intervals were inside
  EXPECT_EQ(first.FailedPellets().count, 1);
  EXPECT_NE(first.FailedPellets().first.find("m10-r1-verify-2"), std::string::npos);
  EXPECT_EQ(first.verification[0].n, static_cast<int>(first.verification_runs.size()) - 1);
  EXPECT_TRUE(std::isfinite(first.verification[0].mean));
  EXPECT_TRUE(m.verified());  // round 2's pellets all completed
  EXPECT_EQ(m.Chosen().round, 2);

  // No pellet of round 1 completes: there is no delta for a secant step, so the content ends
  // there, not verified (and no NaN point is ever simulated).
  FakeExecutor none(Quadratic);
  none.failing_keys = {"m10-r1-verify-1", "m10-r1-verify-2", "m10-r1-verify-3"};
  const MoistureResult n = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, none).results[0];
  ASSERT_EQ(n.rounds.size(), 1u);
  EXPECT_FALSE(n.verified());
  EXPECT_EQ(n.rounds[0].decision.outcome, RoundOutcome::kStop);
  EXPECT_EQ(n.rounds[0].FailedPellets().count, 3);
}

TEST(Campaign, PelletsThatAreNotQuasiStaticCannotVerify) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  FakeExecutor executor(Quadratic);
  executor.quasi_static = false;
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  EXPECT_FALSE(m.verified());
  EXPECT_TRUE(m.Chosen().decision.quasi_static_failed);
  EXPECT_EQ(m.Chosen().responses[0].verdict, Verdict::kInside);  // the numbers alone would pass
  EXPECT_EQ(CountQuasiStaticFailures(m.Chosen().verification_runs), 3);
  plan.require_quasi_static = false;
  FakeExecutor lenient(Quadratic);
  lenient.quasi_static = false;
  EXPECT_TRUE(RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, lenient).results[0].verified());
}

TEST(Campaign, RunsThatAreNotQuasiStaticAreRepeatedAtHalfTheSpeedOnTheSamePacking) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.simulation.tpa.plate_speed_m_s = 0.0125;
  plan.simulation.analysis.averaging_window_s = 3.2e-3;
  FakeExecutor executor(Quadratic);
  executor.quasi_static_speed = 0.007;  // every run fails at 12.5 mm/s and passes at 6.25 mm/s
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  EXPECT_TRUE(m.verified());
  const RoundResult& r = m.Chosen();
  EXPECT_EQ(r.quasi_static_reruns, 23 + 3 + 3);
  EXPECT_EQ(CountQuasiStaticFailures(r.design_runs), 0);
  EXPECT_EQ(r.design_runs[6].key, "m10-r1-design-07-slow1");  // the slower record replaces the first
  ASSERT_EQ(executor.rerun_speeds.size(), 29u);
  for (double v : executor.rerun_speeds) EXPECT_DOUBLE_EQ(v, 0.00625);
  for (double w : executor.rerun_windows) EXPECT_DOUBLE_EQ(w, 6.4e-3);  // the same displacement window

  // Without reruns the failures stand and the round cannot verify.
  plan.quasi_static_reruns = 0;
  FakeExecutor strict(Quadratic);
  strict.quasi_static_speed = 0.007;
  const MoistureResult s = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, strict).results[0];
  EXPECT_FALSE(s.verified());
  EXPECT_EQ(s.Chosen().quasi_static_reruns, 0);
  EXPECT_TRUE(s.Chosen().decision.quasi_static_failed);

  // Two reruns: a run still failing at half speed is tried at a quarter.
  plan.quasi_static_reruns = 2;
  FakeExecutor slow(Quadratic);
  slow.quasi_static_speed = 0.004;
  const MoistureResult q = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, slow).results[0];
  EXPECT_TRUE(q.verified());
  EXPECT_EQ(q.Chosen().design_runs[0].key, "m10-r1-design-01-slow2");
  EXPECT_EQ(q.Chosen().quasi_static_reruns, 2 * (23 + 3 + 3));
}

TEST(Campaign, AReportedOnlyResponseWithoutMeasurementIsSimulatedAndNotJudged) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.responses.push_back({"work_downstroke_mJ", core::FindMetric("area1"), 0.0});  // no measured column
  FakeExecutor executor(Quadratic);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  EXPECT_TRUE(m.verified()) << "the unmeasured response does not block the verdict";
  const ResponseStats& s = m.Chosen().responses.back();
  EXPECT_EQ(s.verdict, Verdict::kNotMeasured);
  EXPECT_TRUE(std::isnan(s.measured));
  EXPECT_TRUE(std::isnan(s.delta_percent));
  EXPECT_NEAR(s.mean, Quadratic(2.2e9, 0.8e6, 1.12).area1_j * 1e3, 1e-6);
}

TEST(ResolutionCheck, FinerSpheresOnMatchedPackingsReportTheShiftWithItsInterval) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  FakeExecutor executor(Quadratic, 0.05);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  ResolutionOptions options;
  options.particle_radii_m = {0.3e-3, 0.2e-3};
  options.pellets = 40;
  const ResolutionCheck check = RunResolutionCheck(plan, m, options, executor);  // seeds must be new
  EXPECT_EQ(check.moisture_pct, 10);
  EXPECT_DOUBLE_EQ(check.base_particle_radius_m, 0.4e-3);
  EXPECT_NEAR(check.base.solid_fraction, 0.59, 1e-12) << "the fake mould jams 0.01 below the request";
  EXPECT_DOUBLE_EQ(check.base.bonds_per_particle, 5.5);
  ASSERT_EQ(check.levels.size(), 2u);
  for (std::size_t l = 0; l < 2; ++l) {
    const ResolutionLevel& level = check.levels[l];
    EXPECT_EQ(level.runs.size(), 40u);
    // The finer packings are asked for what the calibration's reached, and get it.
    EXPECT_NEAR(level.requested.solid_fraction, 0.59, 1e-12);
    EXPECT_NEAR(level.achieved.solid_fraction, 0.58, 1e-12);
    EXPECT_DOUBLE_EQ(level.achieved.bonds_per_particle, 5.5) << "coordination targeted";
    const double expected_work_shift = 100.0 * (0.4e-3 - level.particle_radius_m) / 1e-3;  // +10 %, +20 %
    // Hardness does not depend on the radius in the fake; work does. Intervals cover the truth
    // (5 % scatter, 40 pellets against the base's 3: wide but finite).
    EXPECT_LT(level.shift_low_percent[0], 0.0);
    EXPECT_GT(level.shift_high_percent[0], 0.0);
    EXPECT_LT(level.shift_low_percent[1], expected_work_shift);
    EXPECT_GT(level.shift_high_percent[1], expected_work_shift);
    EXPECT_NEAR(level.shift_percent[1], expected_work_shift, 8.0);
    EXPECT_EQ(level.runs.front().key, l == 0 ? "m10-resolution-0.3mm-1" : "m10-resolution-0.2mm-1");
    EXPECT_NEAR(level.responses[0].measured, Quadratic(2.2e9, 0.8e6, 1.12).hardness_n, 1e-9);
  }
  EXPECT_EQ(VerdictName(Verdict::kNotMeasured), "not measured");
  options.particle_radii_m = {-1e-3};
  EXPECT_THROW(RunResolutionCheck(plan, m, options, executor), PlanError);
}

// The rule of the resolution study: finer spheres must move each response by less than its
// tolerance, judged on the shift's interval. The fake's work rises 10 % per 0.1 mm of radius
// removed and its hardness does not move.
TEST(ResolutionCheck, AShiftIsJudgedAgainstTheToleranceOnItsInterval) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.tolerance_percent = 5.0;
  FakeExecutor exact(Quadratic);  // no scatter: every interval is its point
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, exact).results[0];
  ResolutionOptions options;
  options.particle_radii_m = {0.38e-3, 0.3e-3};  // work +2 %, +10 % against the 5 % tolerance
  options.pellets = 3;
  const ResolutionCheck check = RunResolutionCheck(plan, m, options, exact);
  ASSERT_EQ(check.levels.size(), 2u);
  EXPECT_EQ(check.levels[0].shift_verdict[0], Verdict::kInside);   // hardness, 0 %
  EXPECT_EQ(check.levels[0].shift_verdict[1], Verdict::kInside);   // work, +2 %
  EXPECT_EQ(check.levels[1].shift_verdict[0], Verdict::kInside);
  EXPECT_EQ(check.levels[1].shift_verdict[1], Verdict::kOutside);  // work, +10 %
  EXPECT_NEAR(check.levels[1].shift_percent[1], 10.0, 1e-6 * 100);

  // A response's own tolerance is its band: work given 1.5 %, +2 % is outside it.
  plan.responses[1].tolerance_percent = 1.5;
  FakeExecutor again(Quadratic);  // the same check's keys and seeds once more
  EXPECT_EQ(RunResolutionCheck(plan, m, options, again).levels[0].shift_verdict[1], Verdict::kOutside);
  plan.responses[1].tolerance_percent = 0.0;

  // With scatter, +2 % on a handful of pellets cannot be told from +-5 %: undecided.
  FakeExecutor noisy(Quadratic, 0.05);
  const MoistureResult mn = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, noisy).results[0];
  options.particle_radii_m = {0.38e-3};
  const ResolutionCheck wide = RunResolutionCheck(plan, mn, options, noisy);
  const ResolutionLevel& level = wide.levels.at(0);
  EXPECT_LT(level.shift_low_percent[1], -5.0);
  EXPECT_EQ(level.shift_verdict[1], Verdict::kUndecided);
}

TEST(ResolutionCheck, TheModulusTransferScalesBothBondStiffnessesByTheRadiusRatio) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  FakeExecutor executor(Quadratic);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  const double calibrated = m.Chosen().chosen_actual[0];
  ResolutionOptions options;
  options.particle_radii_m = {0.3e-3, 0.2e-3};
  options.pellets = 2;
  EXPECT_EQ(options.stiffness, StiffnessTransfer::kFixed) << "the default keeps the calibrated stiffness";
  const ResolutionCheck fixed = RunResolutionCheck(plan, m, options, executor);
  EXPECT_EQ(fixed.stiffness_transfer, StiffnessTransfer::kFixed);
  EXPECT_EQ(fixed.levels.at(1).stiffness_scale, 1.0);
  EXPECT_EQ(executor.stiffness_of.at("m10-resolution-0.2mm-1")[0], calibrated);

  FakeExecutor fresh(Quadratic);  // the same check's keys and seeds again
  options.stiffness = StiffnessTransfer::kModulus;
  const ResolutionCheck modulus = RunResolutionCheck(plan, m, options, fresh);
  EXPECT_EQ(modulus.stiffness_transfer, StiffnessTransfer::kModulus);
  // R0 = 0.4 mm: x 4/3 at 0.3 mm, x 2 at 0.2 mm, normal and shear alike.
  const double scale[] = {0.4 / 0.3, 2.0};
  for (int l = 0; l < 2; ++l) {
    const ResolutionLevel& level = modulus.levels.at(l);
    EXPECT_NEAR(level.stiffness_scale, scale[l], 1e-12);
    for (const RunRecord& run : level.runs) {
      EXPECT_NEAR(fresh.stiffness_of.at(run.key)[0], calibrated * scale[l], 1e-6 * calibrated) << run.key;
      EXPECT_NEAR(fresh.stiffness_of.at(run.key)[1], calibrated * scale[l], 1e-6 * calibrated) << run.key;
      // The run's recorded factor is what it simulated (journal keys, MPI workers and run files
      // are built from it), the other factors as calibrated.
      EXPECT_EQ(fresh.factors_of.at(run.key)[0], fresh.stiffness_of.at(run.key)[0]);
      for (std::size_t f = 1; f < m.Chosen().chosen_actual.size(); ++f)
        EXPECT_EQ(fresh.factors_of.at(run.key)[f], m.Chosen().chosen_actual[f]);
    }
  }
  // The fake's hardness rises with k_n (0.5 N per 10^9 N/m^3): the stiffer finer pellets show it.
  EXPECT_GT(modulus.levels[1].responses[0].mean, fixed.levels[1].responses[0].mean + 0.4 * calibrated / 1e9);
  EXPECT_EQ(StiffnessTransferName(ParseStiffnessTransfer("modulus")), "modulus");
  EXPECT_EQ(StiffnessTransferName(ParseStiffnessTransfer("fixed")), "fixed");
  EXPECT_THROW(ParseStiffnessTransfer("Modulus"), PlanError);
}

// A softening ratio carried as h x (R/R0)^g, whether the design varied it or the simulation
// fixed it; g = 0 keeps it; the recorded factor is what was simulated.
TEST(ResolutionCheck, TheSofteningExponentCarriesTheSofteningRatio) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.simulation.bond.yield_ratio = 0.3;
  plan.simulation.bond.hardening_ratio = -0.3;  // fixed
  FakeExecutor executor(Quadratic);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  ResolutionOptions options;
  options.particle_radii_m = {0.2e-3};
  options.pellets = 2;
  options.softening_exponent = 0.5;
  const ResolutionCheck check = RunResolutionCheck(plan, m, options, executor);
  EXPECT_EQ(check.softening_exponent, 0.5);
  EXPECT_NEAR(check.levels.at(0).softening_scale, std::sqrt(0.5), 1e-15);
  for (const RunRecord& run : check.levels[0].runs)
    EXPECT_NEAR(executor.hardening_of.at(run.key), -0.3 * std::sqrt(0.5), 1e-15) << run.key;
  EXPECT_EQ(executor.hardening_of.at(m.Chosen().verification_runs.front().key), -0.3) << "the campaign's own runs";
  options.softening_exponent = 2.5;
  EXPECT_THROW(RunResolutionCheck(plan, m, options, executor), PlanError);

  // The ratio as a design factor: its recorded value is the carried one.
  CampaignPlan factor_plan = Plan();
  factor_plan.max_rounds = 1;
  factor_plan.simulation.bond.yield_ratio = 0.3;
  factor_plan.factors = MakeFactorSet({"bond_hardening_ratio"});
  factor_plan.design.num_factors = 4;
  factor_plan.default_levels.push_back({-0.3, 0.02});
  FakeExecutor with_factor(Quadratic);
  const MoistureResult mf =
      RunCampaign(factor_plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, with_factor).results[0];
  options.softening_exponent = 1.0;
  const ResolutionCheck carried = RunResolutionCheck(factor_plan, mf, options, with_factor);
  const double calibrated = mf.Chosen().chosen_actual[3];
  for (const RunRecord& run : carried.levels.at(0).runs) {
    EXPECT_NEAR(with_factor.hardening_of.at(run.key), calibrated * 0.5, 1e-12) << run.key;
    EXPECT_EQ(with_factor.factors_of.at(run.key)[3], with_factor.hardening_of.at(run.key));
  }
}

TEST(ResolutionCheck, FinerPelletsFollowTheQuasiStaticRules) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.quasi_static_reruns = 1;
  FakeExecutor executor(Quadratic);
  const MoistureResult m = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0];
  ASSERT_TRUE(m.verified());
  // From now on only runs at half the campaign's speed pass the check.
  executor.quasi_static_speed = 0.5 * plan.simulation.tpa.plate_speed_m_s;
  ResolutionOptions options;
  options.particle_radii_m = {0.3e-3};
  options.pellets = 4;
  const ResolutionCheck check = RunResolutionCheck(plan, m, options, executor);
  const ResolutionLevel& level = check.levels.at(0);
  EXPECT_EQ(level.quasi_static_reruns, 4);
  EXPECT_EQ(level.quasi_static_failures, 0);
  EXPECT_EQ(level.runs.front().key, "m10-resolution-0.3mm-1-slow1");
  // Slower still: one repeat is not enough, and the failures are counted (a new executor: the
  // same check again uses the same seeds).
  FakeExecutor stricter(Quadratic);
  stricter.quasi_static_speed = 0.2 * plan.simulation.tpa.plate_speed_m_s;
  const ResolutionCheck strict = RunResolutionCheck(plan, m, options, stricter);
  EXPECT_EQ(strict.levels.at(0).quasi_static_reruns, 4);
  EXPECT_EQ(strict.levels.at(0).quasi_static_failures, 4);
}

TEST(Campaign, UnreachableTargetIsReportedUnreachable) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 2;
  FakeExecutor executor(Quadratic);
  Responses far = Quadratic(2e9, 0.75e6, 1.1);
  far.hardness_n *= 20.0;  // no design point comes near
  const CampaignResult result = RunCampaign(plan, {Target(12, far)}, {}, executor);
  const MoistureResult& m = result.results[0];
  EXPECT_EQ(m.status, MoistureStatus::kUnreachable);
  EXPECT_FALSE(m.verified());
  ASSERT_EQ(m.rounds.size(), 2u);
  EXPECT_EQ(m.rounds[0].decision.outcome, RoundOutcome::kRecentre);
  EXPECT_EQ(m.rounds[1].decision.outcome, RoundOutcome::kUnreachable);
  // Re-centred on the closest point, same step.
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(m.rounds[1].levels[f].centre, m.rounds[0].chosen_actual[f]);
    EXPECT_EQ(m.rounds[1].levels[f].step, m.rounds[0].levels[f].step);
  }
  EXPECT_EQ(executor.expected, 52);
}

TEST(Campaign, MissedVerificationHalvesTheStepAndPoolsEarlierRuns) {
  CampaignPlan plan = Plan();
  plan.tolerance_percent = 0.01;
  plan.max_rounds = 2;
  FakeExecutor executor(Cubic);
  const CampaignResult result = RunCampaign(plan, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, executor);
  const MoistureResult& m = result.results[0];
  ASSERT_EQ(m.rounds.size(), 2u);
  const RoundResult& first = m.rounds[0];
  const RoundResult& second = m.rounds[1];
  EXPECT_EQ(first.decision.outcome, RoundOutcome::kRefine);
  EXPECT_GT(first.decision.largest_delta_percent, plan.tolerance_percent);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(second.levels[f].centre, first.chosen_actual[f]);
    EXPECT_EQ(second.levels[f].step, 0.5 * first.levels[f].step);
  }
  // The first round's verification pellets sit at the new centre: pooled, at X = 0.
  ASSERT_GE(second.pooled_runs.size(), first.verification_runs.size());
  ASSERT_EQ(second.pooled_coded.rows(), static_cast<Eigen::Index>(second.pooled_runs.size()));
  int at_centre = 0;
  for (Eigen::Index i = 0; i < second.pooled_coded.rows(); ++i) {
    EXPECT_LE(second.pooled_coded.row(i).norm(), 1.682 * (1 + 1e-9));
    at_centre += second.pooled_coded.row(i).norm() < 1e-9;
  }
  EXPECT_EQ(at_centre, 3);
  // The fits used the pooled runs: 23 design runs + the pooled ones.
  EXPECT_EQ(second.models[0].num_runs, 23 + static_cast<int>(second.pooled_runs.size()));
  // The zoomed second round gets closer.
  EXPECT_LT(second.decision.largest_delta_percent, first.decision.largest_delta_percent);
}

TEST(Campaign, PoolingCanBeSwitchedOff) {
  CampaignPlan plan = Plan();
  plan.tolerance_percent = 0.01;
  plan.max_rounds = 2;
  plan.pool_earlier_runs = false;
  FakeExecutor executor(Cubic);
  const CampaignResult result = RunCampaign(plan, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, executor);
  ASSERT_EQ(result.results[0].rounds.size(), 2u);
  EXPECT_TRUE(result.results[0].rounds[1].pooled_runs.empty());
  EXPECT_EQ(result.results[0].rounds[1].models[0].num_runs, 23);
}

TEST(PoolEarlierRuns, KeepsRunsInsideTheDesignSphereWithDefinedMatchedResponses) {
  const CampaignPlan plan = Plan();
  const doe::Design design = MakeRoundDesign(plan, plan.default_levels);
  auto run = [](double hardness) {
    RunRecord r;
    r.ok = true;
    r.metrics_si["hardness"] = hardness;
    r.metrics_si["area1"] = 0.01;
    return r;
  };
  const std::vector<EarlierRun> earlier{
      {{2e9, 0.75e6, 1.1}, run(5.0)},                         // centre: in
      {{2e9 + 1.6 * 0.5e9, 0.75e6, 1.1}, run(6.0)},           // ||X|| = 1.6 < alpha: in
      {{2e9 + 1.3 * 0.5e9, 0.75e6 + 1.3 * 0.15e6, 1.1}, run(7.0)},  // ||X|| = 1.84 > alpha: out
      {{2e9, 0.75e6, 1.1}, run(std::nan(""))},                // undefined matched response: out
  };
  const PooledRuns pooled = PoolEarlierRuns(earlier, design, plan.responses);
  ASSERT_EQ(pooled.runs.size(), 2u);
  EXPECT_EQ(pooled.runs[0].metrics_si.at("hardness"), 5.0);
  EXPECT_EQ(pooled.runs[1].metrics_si.at("hardness"), 6.0);
  EXPECT_NEAR(pooled.coded(1, 0), 1.6, 1e-12);
  EXPECT_NEAR(pooled.coded(0, 0), 0.0, 1e-12);
}

TEST(Campaign, SameInputsGiveTheSameNumbers) {
  const CampaignPlan plan = Plan();
  FakeExecutor a(Quadratic), b(Quadratic);
  const MeasuredRow target = Target(10, Quadratic(2.1e9, 0.7e6, 1.13));
  const CampaignResult ra = RunCampaign(plan, {target}, {}, a);
  const CampaignResult rb = RunCampaign(plan, {target}, {}, b);
  EXPECT_EQ(ra.results[0].Chosen().chosen_actual, rb.results[0].Chosen().chosen_actual);
  EXPECT_EQ(a.seeds, b.seeds);
}

TEST(Campaign, BadDesignPointsStopBeforeAnyRun) {
  CampaignPlan plan = Plan();
  plan.default_levels[1] = {0.1e6, 0.15e6};  // centre - alpha * step < 0
  FakeExecutor executor(Quadratic);
  try {
    RunCampaign(plan, {Target(10, Quadratic(2e9, 0.1e6, 1.1))}, {}, executor);
    FAIL() << "expected PlanError";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("critical_stress_Pa"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.toml"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(executor.keys.empty());
  EXPECT_THROW(RunCampaign(plan, {Target(10, Quadratic(2e9, 0.1e6, 1.1))}, {12}, executor), PlanError);  // no row for 12 %
}

// A fourth factor on a sub-model key: the grains' friction. In the fake pellet the work depends
// on the friction alone (the bond factors move only hardness), so the target is reachable only
// by the friction being found. The design is the k = 4 CCD, every run carries its friction in
// its configuration, and the campaign verifies at the true friction.
TEST(Campaign, ASubModelFactorIsDesignedAppliedAndCalibrated) {
  CampaignPlan plan = Plan();
  plan.factors = MakeFactorSet({"grain_friction"});
  plan.design.num_factors = 4;
  plan.default_levels.push_back({0.35, 0.1});
  const Model bond_only_hardness = [](double k, double sigma, double lambda) {
    Responses r = Quadratic(k, sigma, lambda);
    r.area1_j = 3e-3;
    return r;
  };
  FakeExecutor executor(bond_only_hardness);
  executor.sub_model = [](const core::SimulationConfig& c, Responses& r) {
    const double mu = c.particle.friction_sliding;
    r.hardness_n *= 1.0 + 0.8 * (mu - 0.35);
    r.area1_j *= 1.0 - 1.5 * (mu - 0.35) + 2.0 * (mu - 0.35) * (mu - 0.35);
  };
  Responses truth = bond_only_hardness(2.2e9, 0.8e6, 1.12);
  core::SimulationConfig at_truth;
  at_truth.particle.friction_sliding = 0.41;
  executor.sub_model(at_truth, truth);
  const CampaignResult result = RunCampaign(plan, {Target(10, truth)}, {}, executor);
  const MoistureResult& m = result.results.at(0);
  EXPECT_EQ(m.status, MoistureStatus::kVerified);
  const RoundResult& r = m.Chosen();
  const doe::Design design = MakeRoundDesign(plan, plan.default_levels);
  EXPECT_EQ(design.coded.cols(), 4);
  EXPECT_EQ(r.design_runs.size(), static_cast<std::size_t>(design.coded.rows()));
  EXPECT_EQ(r.design_runs.size(), 36u);  // 16 factorial + 8 axial + 12 centre points (orthogonal rotatable, k = 4)
  ASSERT_EQ(r.chosen_actual.size(), 4u);
  EXPECT_NEAR(r.chosen_actual[3], 0.41, 0.005);  // the work's target pins the friction
  // Every design run got its friction from the design: the coded X4 column, in actual units.
  std::set<double> frictions;
  for (Eigen::Index i = 0; i < design.coded.rows(); ++i) {
    const std::string key = r.design_runs[static_cast<std::size_t>(i)].key;
    ASSERT_EQ(executor.sub_model_values.at(key).size(), 1u);
    EXPECT_DOUBLE_EQ(executor.sub_model_values.at(key)[0], 0.35 + 0.1 * design.coded(i, 3)) << key;
    frictions.insert(executor.sub_model_values.at(key)[0]);
  }
  EXPECT_EQ(frictions.size(), 5u);  // -alpha, -1, 0, +1, +alpha
  EXPECT_LT(r.decision.largest_delta_percent, plan.tolerance_percent);
  for (const RunRecord& run : r.confirmation_runs)
    EXPECT_EQ(executor.sub_model_values.at(run.key)[0], r.chosen_actual[3]);
  // The trends name the fourth factor by its report name.
  const std::vector<ParameterTrend> trends = FitParameterTrends(result, plan);
  ASSERT_EQ(trends.size(), 4u);
  EXPECT_EQ(trends[3].parameter, "grain_friction");
}

TEST(Campaign, ASubModelDesignPointOutsideItsRangeStopsBeforeAnyRun) {
  CampaignPlan plan = Plan();
  plan.factors = MakeFactorSet({"grain_friction"});
  plan.design.num_factors = 4;
  plan.default_levels.push_back({0.1, 0.1});  // friction 0.1 - 2 x 0.1 < 0 at the axial points
  FakeExecutor executor(Quadratic);
  try {
    RunCampaign(plan, {Target(10, Quadratic(2e9, 0.75e6, 1.1))}, {}, executor);
    FAIL() << "expected PlanError";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("grain_friction"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("X4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(">= 0"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(executor.keys.empty());
  // Levels that do not match the factors, and a yield ratio that a yield stress would override.
  plan.default_levels.pop_back();
  std::string error;
  EXPECT_FALSE(plan.IsValid(&error));
  EXPECT_NE(error.find("one per factor"), std::string::npos) << error;
  plan = Plan();
  plan.factors = MakeFactorSet({"bond_yield_ratio"});
  plan.design.num_factors = 4;
  plan.default_levels.push_back({0.2, 0.02});
  EXPECT_TRUE(plan.IsValid(&error)) << error;
  plan.simulation.bond.yield_stress_pa = 1e5;
  EXPECT_FALSE(plan.IsValid(&error));
  EXPECT_NE(error.find("bond_yield_ratio"), std::string::npos) << error;
}

// One parameter set against both loading directions: a fake pellet that is harder and works
// more across its diameter, in a way the three bond factors reach together (radial hardness
// 1.8 x axial + 2 lambda_B N). Every run is simulated axially and radially on the same packing,
// the six responses are matched per direction, and the point found is the one that makes both
// rows true.
TEST(Campaign, BothLoadingDirectionsAreCalibratedWithOneParameterSet) {
  CampaignPlan plan = WithJointLoadings(Plan(), {core::Loading::kAxial, core::Loading::kRadial});
  ASSERT_EQ(plan.responses.size(), 6u);
  EXPECT_EQ(plan.responses[0].column, "axial_hardness_N");
  EXPECT_EQ(plan.responses[3].column, "radial_hardness_N");
  EXPECT_EQ(plan.responses[3].MeasuredColumn(), "hardness_N");
  EXPECT_EQ(plan.responses[3].MetricKey(), "radial_hardness");
  std::string error;
  ASSERT_TRUE(plan.IsValid(&error)) << error;
  plan.tolerance_percent = 2.0;
  const auto radial = [](const core::SimulationConfig& c, Responses& r) {
    if (c.pellet.loading != core::Loading::kRadial) return;
    r.hardness_n = 1.8 * r.hardness_n + 2.0 * c.bond.disc_scale;
    r.area1_j = 1.5 * r.area1_j + 1e-3 * c.bond.critical_normal_stress_pa / 1e6;
  };
  FakeExecutor executor(Quadratic);
  executor.sub_model = radial;
  core::SimulationConfig truth_config;
  truth_config.bond.disc_scale = 1.12;
  truth_config.bond.critical_normal_stress_pa = 0.8e6;
  const Responses axial = Quadratic(2.2e9, 0.8e6, 1.12);
  Responses across = axial;
  truth_config.pellet.loading = core::Loading::kRadial;
  radial(truth_config, across);
  MeasuredRow target = Target(10, axial);
  MeasuredRow both;
  both.moisture_pct = 10;
  for (const auto& [column, value] : target.mean) both.mean["axial_" + column] = value;
  const MeasuredRow target_radial = Target(10, across);
  for (const auto& [column, value] : target_radial.mean) both.mean["radial_" + column] = value;
  const CampaignResult result = RunCampaign(plan, {both}, {}, executor);
  const MoistureResult& m = result.results.at(0);
  const RoundResult& r = m.Chosen();
  EXPECT_EQ(m.status, MoistureStatus::kVerified) << r.decision.largest_delta_percent;
  ASSERT_EQ(r.responses.size(), 6u);
  EXPECT_NEAR(r.responses[3].mean, across.hardness_n, 0.02 * across.hardness_n);
  EXPECT_NEAR(r.responses[4].mean, across.area1_j * 1e3, 0.02 * across.area1_j * 1e3);
  // Every campaign run was simulated in both directions, on one packing, at one speed.
  EXPECT_EQ(executor.keys.size(), 2 * static_cast<std::size_t>(m.runs));
  for (const RunRecord& run : r.design_runs) {
    EXPECT_EQ(executor.loading_of.at(run.key + "-axial"), core::Loading::kAxial);
    EXPECT_EQ(executor.loading_of.at(run.key + "-radial"), core::Loading::kRadial);
    EXPECT_EQ(executor.seed_of.at(run.key + "-axial"), executor.seed_of.at(run.key + "-radial"));
    EXPECT_TRUE(run.metrics_si.count("radial_hardness"));
  }
  EXPECT_EQ(executor.expected, 2 * m.runs);
}

TEST(JointLoading, AMergedRunIsQuasiStaticAndOkOnlyWhenEveryDirectionIs) {
  RunRecord axial, radial;
  axial.ok = radial.ok = true;
  axial.metrics_si = {{"hardness", 10.0}, {"qs_pass", 1.0}, {"solid_fraction", 0.6}};
  radial.metrics_si = {{"hardness", 20.0}, {"qs_pass", 1.0}};
  axial.wall_s = 1.0;
  radial.wall_s = 2.0;
  const std::vector<core::Loading> both{core::Loading::kAxial, core::Loading::kRadial};
  RunRecord m = MergeLoadings("k", both, {axial, radial});
  EXPECT_EQ(m.key, "k");
  EXPECT_TRUE(m.ok);
  EXPECT_EQ(m.metrics_si.at("axial_hardness"), 10.0);
  EXPECT_EQ(m.metrics_si.at("radial_hardness"), 20.0);
  EXPECT_EQ(m.metrics_si.at("solid_fraction"), 0.6);  // the first direction's own
  EXPECT_EQ(m.metrics_si.at("qs_pass"), 1.0);
  EXPECT_EQ(m.wall_s, 3.0);
  radial.displacement_m = {0.0, 1e-3};
  radial.force_n = {0.0, 5.0};
  m = MergeLoadings("k", both, {axial, radial});
  ASSERT_EQ(m.curves_by_loading.count("radial"), 1u);
  EXPECT_EQ(m.curves_by_loading.at("radial").force_n, radial.force_n);
  EXPECT_TRUE(m.force_n.empty());  // the record's own curve is the first direction's
  radial.metrics_si["qs_pass"] = 0.0;
  EXPECT_EQ(MergeLoadings("k", both, {axial, radial}).metrics_si.at("qs_pass"), 0.0);
  radial.metrics_si.erase("qs_pass");  // no verdict: not quasi-static
  EXPECT_EQ(MergeLoadings("k", both, {axial, radial}).metrics_si.at("qs_pass"), 0.0);
  radial.ok = false;
  radial.message = "diverged";
  m = MergeLoadings("k", both, {axial, radial});
  EXPECT_FALSE(m.ok);
  EXPECT_EQ(m.message, "radial: diverged");
  EXPECT_THROW(MergeLoadings("k", both, {axial}), std::invalid_argument);
  EXPECT_THROW(WithJointLoadings(Plan(), {core::Loading::kAxial, core::Loading::kAxial}), PlanError);
  EXPECT_THROW(WithJointLoadings(Plan(), {core::Loading::kAxial}), PlanError);
  CampaignPlan joint = WithJointLoadings(Plan(), both);
  EXPECT_THROW(WithJointLoadings(joint, both), PlanError);
  joint.loadings.pop_back();
  std::string error;
  EXPECT_FALSE(joint.IsValid(&error));
  EXPECT_NE(error.find("loadings"), std::string::npos) << error;
  joint.loadings = {core::Loading::kAxial, core::Loading::kAxial};
  EXPECT_FALSE(joint.IsValid(&error));
  EXPECT_NE(error.find("twice"), std::string::npos) << error;
  // Only the packing's figures and the joint verdict stay unprefixed.
  const RunRecord merged = MergeLoadings("k", both, {axial, axial});
  EXPECT_EQ(merged.metrics_si.count("hardness"), 0u);
  EXPECT_EQ(merged.metrics_si.count("solid_fraction"), 1u);
}

// Targets the design cannot reach together (hardness of a far-high point, work of a far-low
// one): the search's compromise counts each miss in units of its band, so with work judged
// within 30 % and hardness within 1 % it gives up work for hardness; weighing the relative
// errors alike (search_in_band_units = false) splits the misses instead.
TEST(Campaign, AnUnreachableCompromiseIsWeighedInUnitsOfEachBand) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.responses[1].tolerance_percent = 30.0;
  MeasuredRow target = Target(10, Quadratic(3.5e9, 1.1e6, 1.25));
  target.mean["chewiness_mJ"] = Quadratic(0.8e9, 0.4e6, 0.95).area1_j * 1e3;
  FakeExecutor band_executor(Quadratic), equal_executor(Quadratic);
  const RoundResult band = RunCampaign(plan, {target}, {}, band_executor).results.at(0).Chosen();
  plan.search_in_band_units = false;
  const RoundResult equal = RunCampaign(plan, {target}, {}, equal_executor).results.at(0).Chosen();
  ASSERT_EQ(band.search.best.relative_error.size(), 2u);
  ASSERT_EQ(equal.search.best.relative_error.size(), 2u);
  const double band_h = band.search.best.relative_error[0], band_w = band.search.best.relative_error[1];
  const double equal_h = equal.search.best.relative_error[0], equal_w = equal.search.best.relative_error[1];
  EXPECT_GT(equal_h, 0.01) << "the targets must conflict for the test to mean anything";
  EXPECT_LT(band_h, 0.5 * equal_h);
  EXPECT_GT(band_w, equal_w);
  // In band units the compromise is the better one: its worst miss is the smaller fraction of its band.
  EXPECT_LT(std::max(band_h / 0.01, band_w / 0.30), std::max(equal_h / 0.01, equal_w / 0.30));
}

TEST(RunSeed, IsStableAndDistinct) {
  // The packings of every earlier campaign depend on these values: they must not change.
  EXPECT_EQ(RunSeed(2021, 10, 1, 0, 0), 7311472938431769405ULL);
  EXPECT_EQ(RunSeed(2021, 8, 2, 1, 29), 5914268498124901536ULL);
  std::set<std::uint64_t> seen;
  for (int kind : {0, 1, 2, 3, kCommonPackingSeedKind, kLevelPelletSeedKind})
    for (int i = 0; i < 50; ++i) EXPECT_TRUE(seen.insert(RunSeed(1, 10, 1, kind, i)).second);
  for (std::uint64_t s : seen) EXPECT_LT(s, 1ULL << 63);
}

// ---- Common packings (CampaignPlan::common_packings) ----------------------------------------

// A packing effect of ~10 % of the responses at the centre (hardness ~16 N, first-cycle work
// ~20 mJ), the same on every run of that packing, and 0.1 % of noise of every run's own.
void AddPackingScatter(FakeExecutor& executor) {
  executor.packing_offset_n = 1.5;
  executor.packing_offset_j = 2e-3;
  executor.run_noise_n = 0.015;
  executor.run_noise_j = 2e-5;
}

// The largest error of the shape (every coefficient but the intercept) against `truth`.
double ShapeError(const fit::FitReport& fitted, const fit::FitReport& truth) {
  double worst = 0.0;
  for (std::size_t t = 0; t < truth.model.terms.size(); ++t)
    if (!truth.model.terms[t].IsIntercept())
      worst = std::max(worst, std::abs(fitted.model.coefficients[static_cast<Eigen::Index>(t)] -
                                       truth.model.coefficients[static_cast<Eigen::Index>(t)]));
  return worst;
}

TEST(CommonPackings, SurfacesSeeTheParametersNotThePackings) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  const MeasuredRow target = Target(10, Quadratic(2.2e9, 0.8e6, 1.12));
  FakeExecutor exact(Quadratic);  // the analytic surfaces, exactly
  const RoundResult truth = RunCampaign(plan, {target}, {}, exact).results[0].rounds[0];

  FakeExecutor own(Quadratic);  // today: every design run on a packing of its own
  AddPackingScatter(own);
  const RoundResult today = RunCampaign(plan, {target}, {}, own).results[0].rounds[0];

  plan.common_packings = 2;
  FakeExecutor shared(Quadratic);
  AddPackingScatter(shared);
  const RoundResult crn = RunCampaign(plan, {target}, {}, shared).results[0].rounds[0];
  ASSERT_EQ(crn.blocks.size(), plan.responses.size());
  const double scale[2] = {1.0, 2.0};  // hardness in N, first-cycle work in mJ (~16 N, ~20 mJ)
  for (std::size_t k = 0; k < 2; ++k) {
    // Each packing's effect sits in every design point of today's fit; the common packings
    // leave only each run's own 0.1 % noise in the shape.
    EXPECT_GT(ShapeError(today.models[k], truth.models[k]), 0.1 * scale[k]) << k;
    EXPECT_LT(ShapeError(crn.models[k], truth.models[k]), 0.05 * scale[k]) << k;
    // The packing is a block: its effect is not in the surface's residual (a fit of the raw
    // runs would leave the ~10 % packing scatter there).
    EXPECT_LT(crn.models[k].statistics.std_dev, 0.03 * scale[k]) << k;
    EXPECT_GT(today.models[k].statistics.std_dev, 0.5 * scale[k]) << k;
    const PackingBlocks& b = crn.blocks[k];
    EXPECT_EQ(b.points, 15);
    EXPECT_EQ(b.packings, 2);
    // The between-packing SD is the SD of the two packings' effects (within the runs' noise).
    const double e0 = shared.offsets_of_seed.at(RunSeed(plan.seed, 10, 1, kCommonPackingSeedKind, 0))[k];
    const double e1 = shared.offsets_of_seed.at(RunSeed(plan.seed, 10, 1, kCommonPackingSeedKind, 1))[k];
    EXPECT_NEAR(b.block_sd, std::abs(e0 - e1) / std::sqrt(2.0), 0.01 * scale[k]) << k;
    EXPECT_NEAR(b.residual_sd, 0.015 * scale[k], 0.01 * scale[k]) << k;  // the runs' own noise
    EXPECT_EQ(b.level_pellets, 0);  // round 1: no earlier pellets at the centre
    EXPECT_EQ(b.level_shift, 0.0);
  }
  // The block model's fit of the 30 runs: the 2 packings' effects absorb 1 df, and its pure
  // error is the point x packing interaction, the residual SD of the two-way layout.
  EXPECT_EQ(crn.models[0].num_runs, 30);
  EXPECT_EQ(crn.models[0].Row("Residual")->df, 30 - 10 - 1);
  EXPECT_EQ(crn.models[0].Row("Pure Error")->df, 14);
  EXPECT_EQ(crn.models[0].Row("Lack of Fit")->df, 5);
  EXPECT_NEAR(std::sqrt(crn.models[0].Row("Pure Error")->ms), crn.blocks[0].residual_sd, 1e-12);
  EXPECT_EQ(crn.design_runs.size(), 30u);
  EXPECT_TRUE(crn.blocks[2].points == 0 || std::isnan(crn.blocks[2].block_sd));  // springiness undefined
  EXPECT_FALSE(crn.models[2].ok());
}

TEST(CommonPackings, DesignRunsShareKSeedsThatNoPelletUses) {
  CampaignPlan plan = Plan();
  plan.common_packings = 3;
  plan.tolerance_percent = 0.01;
  plan.max_rounds = 2;
  FakeExecutor executor(Cubic);
  const MoistureResult m = RunCampaign(plan, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, executor).results[0];
  ASSERT_EQ(m.rounds.size(), 2u);
  std::set<std::uint64_t> design_seeds, pellet_seeds;
  for (const RoundResult& r : m.rounds) {
    ASSERT_EQ(r.design_points.rows(), 15);  // 8 factorial + 6 axial + the centre once
    ASSERT_EQ(r.design_runs.size(), 45u);
    ASSERT_EQ(r.coded.rows(), 45);
    EXPECT_EQ(r.design_runs[7].key, "m08-r" + std::to_string(r.round) + "-design-03-p2");  // point 3, packing 2
    std::set<std::uint64_t> round_seeds;
    for (Eigen::Index p = 0; p < 15; ++p)
      for (int s = 0; s < 3; ++s) {
        const RunRecord& run = r.design_runs[static_cast<std::size_t>(p * 3 + s)];
        EXPECT_EQ(r.coded.row(p * 3 + s), r.design_points.row(p));
        // The same k seeds at every point, of their own kind, per round.
        EXPECT_EQ(executor.seed_of.at(run.key), RunSeed(plan.seed, 8, r.round, kCommonPackingSeedKind, s)) << run.key;
        round_seeds.insert(executor.seed_of.at(run.key));
      }
    EXPECT_EQ(round_seeds.size(), 3u);
    design_seeds.insert(round_seeds.begin(), round_seeds.end());
    for (const auto* runs : {&r.verification_runs, &r.confirmation_runs})
      for (const RunRecord& run : *runs) pellet_seeds.insert(executor.seed_of.at(run.key));
  }
  EXPECT_EQ(design_seeds.size(), 6u);  // a new set of packings each round
  EXPECT_FALSE(pellet_seeds.empty());
  for (std::uint64_t seed : pellet_seeds) EXPECT_EQ(design_seeds.count(seed), 0u);
  // The planned count knows the smaller design: 45 design runs + 3 pellets per round.
  EXPECT_EQ(executor.expected, 2 * (45 + 3));
  EXPECT_EQ(m.runs, 2 * (45 + 3));
}

TEST(CommonPackings, ZeroKeepsTodaysRunsAndSeeds) {
  CampaignPlan plan = Plan();
  plan.max_rounds = 1;
  plan.common_packings = 0;
  FakeExecutor executor(Quadratic);
  const RoundResult r = RunCampaign(plan, {Target(10, Quadratic(2.2e9, 0.8e6, 1.12))}, {}, executor).results[0].rounds[0];
  ASSERT_EQ(r.design_runs.size(), 23u);
  for (int i = 0; i < 23; ++i) {
    char key[32];
    std::snprintf(key, sizeof key, "m10-r1-design-%02d", i + 1);
    EXPECT_EQ(r.design_runs[static_cast<std::size_t>(i)].key, key);
    EXPECT_EQ(executor.seed_of.at(key), RunSeed(7, 10, 1, 0, i));
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(executor.seed_of.at("m10-r1-verify-" + std::to_string(i + 1)), RunSeed(7, 10, 1, 1, i));
  EXPECT_EQ(executor.keys.size(), 29u);
  EXPECT_TRUE(r.blocks.empty());
  EXPECT_EQ(r.common_packings, 0);
  EXPECT_EQ(r.design_points.rows(), 0);
  EXPECT_EQ(r.models[0].num_runs, 23);
}

TEST(CommonPackings, EarlierPelletsAtTheCentreSetTheLevel) {
  CampaignPlan plan = Plan();
  plan.common_packings = 2;
  plan.tolerance_percent = 0.01;
  plan.max_rounds = 2;
  FakeExecutor executor(Cubic);
  AddPackingScatter(executor);
  const MoistureResult m = RunCampaign(plan, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, executor).results[0];
  ASSERT_EQ(m.rounds.size(), 2u);
  const RoundResult& first = m.rounds[0];
  const RoundResult& second = m.rounds[1];
  EXPECT_TRUE(second.pooled_runs.empty()) << "raw earlier runs would mix packings into the shape";
  EXPECT_EQ(second.models[0].num_runs, 30);
  ASSERT_TRUE(first.confirmation_runs.empty());
  for (std::size_t k = 0; k < 2; ++k) {
    const PackingBlocks& b = second.blocks[k];
    // The first round's pellets sit at the second round's centre.
    std::vector<double> pellets;
    double sum = 0.0;
    for (const RunRecord& run : first.verification_runs) {
      pellets.push_back(MetricValue(run, plan.responses[k]));
      sum += pellets.back();
    }
    ASSERT_EQ(b.level_pellets, 3);
    EXPECT_NEAR(b.level_mean, sum / 3.0, 1e-12 * std::abs(sum));
    // k = 2 packings' value and 3 pellets, each one pellet's worth: (2 f + sum) / 5.
    const double level = (2.0 * b.fitted_centre + sum) / 5.0;
    EXPECT_NEAR(CorrectedCentreLevel(b.fitted_centre, 2, pellets), level, 1e-12 * std::abs(level));
    EXPECT_NEAR(second.models[k].model.Predict(Eigen::VectorXd::Zero(3)), level, 1e-9 * std::abs(level));
    EXPECT_NEAR(b.level_shift, level - b.fitted_centre, 1e-9 * std::abs(level));
    EXPECT_NE(b.level_shift, 0.0);
    EXPECT_NEAR(second.models[k].coefficients[0].estimate, level, 1e-9 * std::abs(level));
  }
  // Many pellets make the level their mean; none leave the fitted one.
  EXPECT_NEAR(CorrectedCentreLevel(10.0, 2, std::vector<double>(98, 12.0)), 11.96, 1e-12);
  EXPECT_EQ(CorrectedCentreLevel(10.0, 1, {}), 10.0);
  EXPECT_EQ(CorrectedCentreLevel(10.0, 1, {std::nan(""), 12.0}), 11.0);

  plan.pool_earlier_runs = false;  // switches the level correction off too
  FakeExecutor off(Cubic);
  AddPackingScatter(off);
  const MoistureResult n = RunCampaign(plan, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, off).results[0];
  ASSERT_EQ(n.rounds.size(), 2u);
  EXPECT_EQ(n.rounds[1].blocks[0].level_pellets, 0);
  EXPECT_EQ(n.rounds[1].blocks[0].level_shift, 0.0);
}

TEST(CommonPackings, LevelPelletsSetRoundOnesLevel) {
  CampaignPlan plan = Plan();
  plan.common_packings = 2;
  plan.level_pellets = 20;
  plan.max_rounds = 1;
  const MeasuredRow target = Target(10, Quadratic(2.2e9, 0.8e6, 1.12));
  FakeExecutor executor(Quadratic);
  AddPackingScatter(executor);
  const MoistureResult m = RunCampaign(plan, {target}, {}, executor).results[0];
  const RoundResult& r = m.rounds[0];
  ASSERT_EQ(r.level_runs.size(), 20u);
  std::set<std::uint64_t> design_seeds, level_seeds, pellet_seeds;
  for (const RunRecord& run : r.design_runs) design_seeds.insert(executor.seed_of.at(run.key));
  for (const RunRecord& run : r.verification_runs) pellet_seeds.insert(executor.seed_of.at(run.key));
  for (int i = 0; i < 20; ++i) {
    const std::string key = "m10-r1-level-" + std::to_string(i + 1);
    EXPECT_EQ(r.level_runs[static_cast<std::size_t>(i)].key, key);
    EXPECT_EQ(executor.seed_of.at(key), RunSeed(plan.seed, 10, 1, kLevelPelletSeedKind, i));
    level_seeds.insert(executor.seed_of.at(key));
  }
  EXPECT_EQ(level_seeds.size(), 20u);  // fresh packings, none a design or verification one
  for (std::uint64_t seed : level_seeds) EXPECT_EQ(design_seeds.count(seed) + pellet_seeds.count(seed), 0u);
  // They stand at the design centre.
  const doe::Design design = MakeRoundDesign(plan, plan.default_levels);
  const FactorValues centre = ToActual(design.factors, Eigen::VectorXd::Zero(3));
  for (std::size_t f = 0; f < 3; ++f) EXPECT_EQ(executor.factors_of.at("m10-r1-level-1")[f], centre[f]);
  for (std::size_t k = 0; k < 2; ++k) {
    const PackingBlocks& b = r.blocks[k];
    std::vector<double> pellets;
    for (const RunRecord& run : r.level_runs) pellets.push_back(MetricValue(run, plan.responses[k]));
    ASSERT_EQ(b.level_pellets, 20);
    const double level = CorrectedCentreLevel(b.fitted_centre, 2, pellets);
    EXPECT_NEAR(level, (2.0 * b.fitted_centre + std::accumulate(pellets.begin(), pellets.end(), 0.0)) / 22.0,
                1e-12 * std::abs(level));
    EXPECT_NEAR(r.models[k].model.Predict(Eigen::VectorXd::Zero(3)), level, 1e-9 * std::abs(level));
    EXPECT_NE(b.level_shift, 0.0);
  }
  // The level of 22 packings is nearer the packing-free truth than that of the 2 design packings.
  FakeExecutor exact(Quadratic);
  CampaignPlan plain = plan;
  plain.level_pellets = 0;
  const RoundResult truth = RunCampaign(plain, {target}, {}, exact).results[0].rounds[0];
  const double true_centre = truth.models[0].model.Predict(Eigen::VectorXd::Zero(3));
  EXPECT_LT(std::abs(r.models[0].model.Predict(Eigen::VectorXd::Zero(3)) - true_centre),
            std::abs(r.blocks[0].fitted_centre - true_centre));
  EXPECT_EQ(m.runs, 30 + 20 + 3);
  EXPECT_EQ(executor.expected, 30 + 20 + 3);

  // Later rounds have the previous round's pellets at their centre and run no level pellets;
  // without pooling every round runs its own. The progress total counts exactly what ran.
  for (const bool pool : {true, false}) {
    CampaignPlan two = plan;
    two.max_rounds = 2;
    two.tolerance_percent = 0.01;
    two.pool_earlier_runs = pool;
    FakeExecutor e2(Cubic);
    AddPackingScatter(e2);
    const MoistureResult t = RunCampaign(two, {Target(8, Cubic(2.2e9, 0.85e6, 1.12))}, {}, e2).results[0];
    ASSERT_EQ(t.rounds.size(), 2u);
    EXPECT_EQ(t.rounds[0].level_runs.size(), 20u);
    EXPECT_EQ(t.rounds[1].level_runs.size(), pool ? 0u : 20u) << pool;
    EXPECT_EQ(t.rounds[1].blocks[0].level_pellets, pool ? static_cast<int>(t.rounds[0].verification_runs.size()) : 20);
    EXPECT_EQ(e2.expected, static_cast<int>(e2.keys.size())) << pool;
    EXPECT_EQ(t.runs, static_cast<int>(e2.keys.size())) << pool;
  }

  std::string error;
  plan.common_packings = 0;
  EXPECT_FALSE(plan.IsValid(&error));
  EXPECT_NE(error.find("level_pellets = 20 needs common_packings >= 1"), std::string::npos) << error;
  plan.common_packings = 2;
  plan.level_pellets = 501;
  EXPECT_FALSE(plan.IsValid(&error));
  EXPECT_EQ(error, "level_pellets = 501 must be in 0..500");
}

// ---- Secant refinement (CampaignPlan::refine = kSecant) -------------------------------------

TEST(Secant, BroydenMatchesTheObservedChangeWhereItIsNotNoise) {
  Eigen::MatrixXd b(2, 3);
  b << 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3d dx(1, 0, 0);
  const Eigen::Vector2d de(2.0, 0.5);
  std::vector<bool> updated;
  Eigen::MatrixXd next = BroydenUpdate(b, dx, de, Eigen::Vector2d(0.1, 0.1), &updated);
  EXPECT_TRUE(updated[0] && updated[1]);
  EXPECT_NEAR((next * dx - de).norm(), 0.0, 1e-15);  // the secant condition B+ dx = de
  EXPECT_NEAR((next - b).col(1).norm() + (next - b).col(2).norm(), 0.0, 1e-15);  // only along dx
  EXPECT_DOUBLE_EQ(next(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(next(1, 0), 0.5);
  // A change within twice its standard error leaves that row alone.
  next = BroydenUpdate(b, dx, de, Eigen::Vector2d(0.1, 0.3), &updated);
  EXPECT_TRUE(updated[0]);
  EXPECT_FALSE(updated[1]);
  EXPECT_EQ(next.row(1), b.row(1));
  EXPECT_EQ(BroydenUpdate(b, Eigen::Vector3d::Zero(), de, Eigen::Vector2d(0.1, 0.1)), b);  // no step, no slope
}

TEST(Secant, TheStepIsTheShortestSolutionInsideTheBox) {
  Eigen::MatrixXd b(2, 3);
  b << 0.2, 0.3, 0.05, -0.1, 0.25, 0.1;
  const Eigen::Vector3d x(0.2, -0.4, 0.1);
  const Eigen::Vector2d e(0.06, -0.03);
  const SecantStep step = SecantStepFrom(b, x, e, 1.682);
  EXPECT_DOUBLE_EQ(step.fraction, 1.0);
  const Eigen::Vector3d s = step.x - x;
  EXPECT_NEAR((b * s + e).norm(), 0.0, 1e-14);
  // Minimum norm: s lies in the row space of b (orthogonal to its null space).
  const Eigen::Vector3d r0 = b.row(0).transpose(), r1 = b.row(1).transpose();
  const Eigen::Vector3d null = r0.cross(r1);
  EXPECT_NEAR(s.dot(null), 0.0, 1e-14);
  // A step that would leave the box |x_i| <= alpha stops on its face.
  const SecantStep cut = SecantStepFrom(b, x, 20.0 * e, 1.682);
  EXPECT_LT(cut.fraction, 1.0);
  EXPECT_NEAR(cut.x.cwiseAbs().maxCoeff(), 1.682, 1e-12);
}

// A point on the box's face whose full step pushes further out: that factor is held on the
// face and the others move, instead of a zero step that would re-verify the same point.
TEST(Secant, AFactorOnTheFaceIsHeldAndTheOthersMove) {
  Eigen::MatrixXd b(2, 3);
  b << 0.3, 0.1, 0.05, 0.25, 0.12, -0.02;  // factor 0 dominates both targets
  const Eigen::Vector3d x(1.682, 0.2, -0.3);
  const Eigen::Vector2d e(-0.05, -0.04);     // both low: the full step raises factor 0 further
  ASSERT_GT(b.completeOrthogonalDecomposition().solve(-e)[0], 0.0);
  const SecantStep step = SecantStepFrom(b, x, e, 1.682);
  EXPECT_DOUBLE_EQ(step.x[0], 1.682) << "held on its face";
  EXPECT_GT((step.x - x).norm(), 0.05) << "the other factors move";
  // In the held factor's absence the step solves the two targets with the other two factors.
  Eigen::Vector2d linear = e + b * (step.x - x);
  if (step.fraction >= 1.0) {
    EXPECT_NEAR(linear.norm(), 0.0, 1e-12);
  }
  EXPECT_LT(linear.norm(), e.norm());
  // Inside the box nothing is held: the same as before.
  const SecantStep inside = SecantStepFrom(b, Eigen::Vector3d(0.0, 0.2, -0.3), e, 1.682);
  EXPECT_NEAR((e + b * (inside.x - Eigen::Vector3d(0.0, 0.2, -0.3))).norm(), 0.0, 1e-12);
}

// More targets than factors: the step is a least-squares compromise, and the weights (the
// campaign's 1 / tolerance) decide it. Two targets 5 % low within a 5 % band and one 30 % high
// within a 30 % band, one factor raising all three: unweighted, the wide-band target wins and
// the step goes down; weighted by the bands, the two narrow ones win and it goes up.
TEST(Secant, TheCompromiseWeighsEachDeltaInItsOwnBand) {
  Eigen::MatrixXd b(3, 1);
  b << 0.1, 0.1, 0.1;
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  const Eigen::Vector3d e(-0.05, -0.05, 0.30);
  const SecantStep plain = SecantStepFrom(b, x, e, 1.682);
  EXPECT_LT(plain.x[0], 0.0);
  const SecantStep banded = SecantStepFrom(b, x, e, 1.682, Eigen::Vector3d(1.0 / 5, 1.0 / 5, 1.0 / 30));
  // Weighted least squares: s = -sum(w^2 b e) / sum(w^2 b^2).
  const double w5 = 1.0 / 25, w30 = 1.0 / 900;
  EXPECT_NEAR(banded.x[0], -(w5 * 0.1 * -0.05 * 2 + w30 * 0.1 * 0.30) / ((2 * w5 + w30) * 0.01), 1e-12);
  EXPECT_GT(banded.x[0], 0.0);
  EXPECT_THROW(SecantStepFrom(b, x, e, 1.682, Eigen::Vector2d(1.0, 1.0)), std::invalid_argument);
}

TEST(Secant, LaterRoundsStepOnThePelletsMeansWithoutNewDesigns) {
  CampaignPlan plan = Plan();
  plan.refine = RefineMethod::kSecant;
  plan.tolerance_percent = 0.01;  // nothing verifies: every round runs
  plan.max_rounds = 4;
  const MeasuredRow target = Target(8, Cubic(2.2e9, 0.85e6, 1.12));
  FakeExecutor executor(Cubic);
  const MoistureResult m = RunCampaign(plan, {target}, {}, executor).results[0];
  ASSERT_GE(m.rounds.size(), 3u);
  EXPECT_FALSE(m.rounds[0].secant);
  EXPECT_EQ(m.rounds[0].design_runs.size(), 23u);
  for (std::size_t r = 1; r < m.rounds.size(); ++r) {
    EXPECT_TRUE(m.rounds[r].secant);
    EXPECT_TRUE(m.rounds[r].design_runs.empty());
    EXPECT_EQ(m.rounds[r].levels[0].centre, m.rounds[0].levels[0].centre);  // the first round's coding
    EXPECT_EQ(m.rounds[r].search.status, optimize::SearchStatus::kMatched) << m.rounds[r].search.message;
  }
  // The cubic term the first round's quadratic cannot follow is corrected from the means: the
  // miss shrinks round by round (a quasi-Newton iteration on exact responses) until it is
  // inside the 0.01 % band.
  const double first = m.rounds[0].decision.largest_delta_percent;
  EXPECT_GT(first, 0.5);
  for (std::size_t r = 1; r < m.rounds.size(); ++r)
    EXPECT_LT(m.rounds[r].decision.largest_delta_percent, 0.5 * m.rounds[r - 1].decision.largest_delta_percent) << r;
  EXPECT_TRUE(m.verified());
  const int rounds = static_cast<int>(m.rounds.size());
  EXPECT_EQ(executor.expected, static_cast<int>(executor.keys.size()));
  EXPECT_EQ(m.runs, static_cast<int>(executor.keys.size()));
  EXPECT_EQ(m.runs, 23 + rounds * plan.replicates + plan.replicates);  // + the confirmation

  // The first design step alone (no secant rounds) stays at the first round's miss.
  plan.max_rounds = 1;
  FakeExecutor once(Cubic);
  EXPECT_NEAR(RunCampaign(plan, {target}, {}, once).results[0].rounds[0].decision.largest_delta_percent, first, 1e-9);
}

TEST(BlockScatter, SeparatesThePackingsFromTheRest) {
  const double f[4] = {1.0, 2.0, 5.0, 3.0}, b[3] = {0.5, -1.0, 2.0};
  Eigen::MatrixXd y(4, 3);
  for (int p = 0; p < 4; ++p)
    for (int s = 0; s < 3; ++s) y(p, s) = f[p] + b[s];
  PackingBlocks r = BlockScatter(y);
  EXPECT_EQ(r.points, 4);
  EXPECT_EQ(r.packings, 3);
  EXPECT_NEAR(r.residual_sd, 0.0, 1e-12);
  EXPECT_NEAR(r.block_sd, 1.5, 1e-12);  // the sample SD of b
  y(0, 0) += 0.6;                       // an interaction: residual, and a little of it in the blocks
  r = BlockScatter(y);
  EXPECT_NEAR(r.residual_sd * r.residual_sd, (0.6 * 0.6 * (1 - 1.0 / 4) * (1 - 1.0 / 3)) / 6.0, 1e-12);
  EXPECT_TRUE(std::isnan(BlockScatter(y.leftCols(1)).block_sd));  // one packing: not estimable
  EXPECT_TRUE(std::isnan(BlockScatter(y.leftCols(1)).residual_sd));

  const CampaignPlan plan = Plan();
  const doe::Design design = MakeRoundDesign(plan, plan.default_levels);
  EXPECT_EQ(DistinctDesignPoints(design.coded).rows(), 15);
  CampaignPlan crn = plan;
  crn.common_packings = 4;
  EXPECT_EQ(DesignRunCount(plan, design), 23);
  EXPECT_EQ(DesignRunCount(crn, design), 60);
  std::string error;
  crn.common_packings = 51;
  EXPECT_FALSE(crn.IsValid(&error));
  EXPECT_EQ(error, "common_packings = 51 must be in 0..50");
  crn.common_packings = -1;
  EXPECT_FALSE(crn.IsValid(&error));
}

TEST(ParameterTrends, FitOnlyVerifiedMoistureContents) {
  CampaignResult result;
  auto add = [&](int moisture, bool verified, FactorValues values) {
    MoistureResult m;
    m.moisture_pct = moisture;
    m.status = verified ? MoistureStatus::kVerified : MoistureStatus::kNotVerified;
    RoundResult r;
    r.chosen_actual = values;
    m.rounds.push_back(r);
    m.chosen_round = 0;
    result.results.push_back(m);
  };
  add(8, true, {3e9, 1.0e6, 1.1});
  add(10, false, {9e9, 9e6, 9.0});  // not verified: must not pull the line
  add(12, true, {2e9, 0.6e6, 1.1});
  add(16, true, {1e9, 0.2e6, 1.1});
  const std::vector<ParameterTrend> trends = FitParameterTrends(result, CampaignPlan{});
  ASSERT_EQ(trends.size(), 3u);
  EXPECT_EQ(trends[0].parameter, "bond_stiffness_N_m3");
  EXPECT_EQ(trends[0].based_on_moisture_pct, (std::vector<int>{8, 12, 16}));
  EXPECT_NEAR(trends[0].line.slope, -0.25e9, 1e-3);
  EXPECT_NEAR(trends[0].line.r2, 1.0, 1e-12);
  EXPECT_NEAR(trends[1].line.At(10), 0.8e6, 1e-6);
  EXPECT_EQ(trends[2].line.slope, 0.0);
}

}  // namespace
}  // namespace pelletcal::calibration
