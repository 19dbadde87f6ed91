// Potyondy-Cundall bond against hand-worked cases: axial stiffness k_n A and tensile
// strength sigma_c A, shear strength tau_c A, bending M = k_n I theta and twisting
// M = k_t J theta with their failure angles, a cantilever against beam theory, and the
// conservation of momentum in a random bonded cluster with contacts.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "contact_laws.h"
#include "dem_test_support.h"
#include "dem_world.h"
#include "pellet_generator.h"
#include "pelletcal/base/random.h"
#include "time_step.h"

namespace pelletcal::core::testing {
namespace {

constexpr double kRadius = 0.4e-3;
constexpr double kGap = 20e-6;                 // bonded but not touching (lambda_c = 1.05)
constexpr double kLength = 2.0 * kRadius + kGap;

struct BondedPair {
  dem::DemWorld world;
  double area, inertia, polar, bond_radius;
};

// Two kinematic spheres on the x axis, bonded; velocities and spins set by the test.
BondedPair MakePair(const dem::BondLaw& law, double dt) {
  dem::ParticleArrays p = Spheres({{0, 0, 0}, {kLength, 0, 0}}, kRadius);
  p.MakeKinematic(0);
  p.MakeKinematic(1);
  dem::WorldParams params = Params(Feed(), Steel(), dt);
  params.bond = law;
  BondedPair pair{dem::DemWorld(std::move(p), params), 0, 0, 0, 0};
  pair.world.CreateBonds(1.05);
  pair.bond_radius = law.disc_scale * kRadius;
  pair.area = std::numbers::pi * pair.bond_radius * pair.bond_radius;
  pair.inertia = std::numbers::pi * std::pow(pair.bond_radius, 4) / 4.0;
  pair.polar = 2.0 * pair.inertia;
  return pair;
}

TEST(Bond, CreatedOnlyWithinTheCreationDistance) {
  dem::ParticleArrays p = Spheres({{0, 0, 0}, {kLength, 0, 0}, {2 * kLength + 0.2 * kRadius, 0, 0}},
                                  kRadius);
  dem::DemWorld world(std::move(p), Params(Feed(), Steel(), 1e-7));
  world.CreateBonds(1.05);  // 0-1: gap 0.05 R -> bonded; 1-2: gap 0.25 R -> not
  ASSERT_EQ(world.bonds().size(), 1);
  EXPECT_EQ(world.bonds().i[0], 0);
  EXPECT_EQ(world.bonds().j[0], 1);
}

TEST(Bond, CoordinationTargetBondsTheClosestPairsInPairOrder) {
  // A chain with gaps 0.20, 0.02, 0.10, 0.05 R (relative gaps /2R: 0.10, 0.01, 0.05, 0.025).
  const double gaps[] = {0.20, 0.02, 0.10, 0.05};
  std::vector<Vec3> centres{{0, 0, 0}};
  for (double g : gaps) centres.push_back({centres.back().x + 2 * kRadius + g * kRadius, 0, 0});
  auto bonded = [&](double scale, double coordination) {
    dem::DemWorld world(Spheres(centres, kRadius), Params(Feed(), Steel(), 1e-7));
    world.CreateBonds(scale, coordination);
    std::vector<int> firsts;
    for (int k = 0; k < world.bonds().size(); ++k) {
      const auto u = static_cast<std::size_t>(k);
      firsts.push_back(std::min(world.bonds().i[u], world.bonds().j[u]));
    }
    std::sort(firsts.begin(), firsts.end());
    return firsts;
  };
  EXPECT_EQ(bonded(1.2, 0.0), (std::vector<int>{0, 1, 2, 3})) << "every pair within the creation distance";
  EXPECT_EQ(bonded(1.2, 1.2), (std::vector<int>{1, 2, 3})) << "Z = 1.2 on 5 spheres: the 3 closest pairs";
  EXPECT_EQ(bonded(1.2, 0.8), (std::vector<int>{1, 3}));
  EXPECT_EQ(bonded(1.2, 0.4), (std::vector<int>{1}));
  // More wanted than within the creation distance: all of those, nothing beyond.
  EXPECT_EQ(bonded(1.03, 4.0), (std::vector<int>{1, 3}));
}

TEST(Bond, AxialStiffnessIsKnAAndTensionBreaksAtSigmaCA) {
  const dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  const double v = 0.01, dt = 1e-7;  // 1 nm per step; failure at sigma_c/k_n = 40 um
  BondedPair pair = MakePair(law, dt);
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  double last_tension = 0.0;
  int steps = 0;
  while (pair.world.breaks().empty() && steps < 100000) {
    pair.world.Step(NoPlates());
    ++steps;
    if (!pair.world.breaks().empty()) break;
    const double stretch = pair.world.particles().x[1] - kLength;
    const double tension = -pair.world.particles().fx[1];  // pulls j back towards i
    ASSERT_NEAR(tension, 1e9 * pair.area * stretch, 1e-9 * 1e9 * pair.area * stretch + 1e-15);
    last_tension = tension;
  }
  ASSERT_EQ(pair.world.breaks().size(), 1u);
  const BreakEvent& b = pair.world.breaks()[0];
  EXPECT_EQ(b.mode, BreakMode::kTension);
  EXPECT_EQ(b.particle_a, 0);
  EXPECT_EQ(b.particle_b, 1);
  EXPECT_NEAR(last_tension, law.sigma_c * pair.area, 0.01 * law.sigma_c * pair.area);
  // The bond point is the middle of the gap.
  EXPECT_NEAR(b.x_m, 0.5 * pair.world.particles().x[1], 1e-9);
  EXPECT_EQ(pair.world.bonds().size(), 0);
  EXPECT_EQ(pair.world.particles().fx[1], 0.0);  // no force once broken (no contact either)
}

TEST(Bond, CompressionDoesNotCountAsTension) {
  // Sign-aware criterion (docs/model.md §2.8): pushing the pair together by more than the
  // tensile failure stretch does not break the bond.
  const dem::BondLaw law = Bond(1e9, 1e9, 10e3, 40e3, 1.1);  // fails at 10 um stretch
  BondedPair pair = MakePair(law, 1e-7);
  pair.world.particles().SetVelocity(1, {-0.01, 0, 0});
  pair.world.Initialize(NoPlates());
  for (int s = 0; s < 19000; ++s) pair.world.Step(NoPlates());  // 19 um, gap is 20 um
  EXPECT_TRUE(pair.world.breaks().empty());
  EXPECT_NEAR(pair.world.particles().fx[1], 1e9 * pair.area * 19e-6, 1e-3 * 1e9 * pair.area * 19e-6);
}

// Without a yield stress the bond is elastic in compression: the rest length never moves.
TEST(Bond, NoYieldStressKeepsTheRestLength) {
  const dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  ASSERT_FALSE(law.Plastic());
  BondedPair pair = MakePair(law, 1e-7);
  pair.world.particles().SetVelocity(1, {-0.01, 0, 0});
  pair.world.Initialize(NoPlates());
  for (int s = 0; s < 15000; ++s) pair.world.Step(NoPlates());
  EXPECT_EQ(pair.world.bonds().length0[0], kLength);
  pair.world.particles().SetVelocity(1, {0.01, 0, 0});
  for (int s = 0; s < 15000; ++s) pair.world.Step(NoPlates());
  EXPECT_NEAR(pair.world.particles().fx[1], 0.0, 1e-3 * 1e9 * pair.area * 1e-6);
}

TEST(Bond, ShearBreaksAtTauCA) {
  const dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  const double v = 0.01, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  pair.world.particles().SetVelocity(1, {0, v, 0});
  pair.world.Initialize(NoPlates());
  double last_shear = 0.0;
  int steps = 0;
  while (pair.world.breaks().empty() && steps < 100000) {
    pair.world.Step(NoPlates());
    ++steps;
    if (!pair.world.breaks().empty()) break;
    const dem::BondArrays& b = pair.world.bonds();
    last_shear = std::sqrt(b.ftx[0] * b.ftx[0] + b.fty[0] * b.fty[0] + b.ftz[0] * b.ftz[0]);
    // Shear stiffness k_t A against the tangential displacement of the bond point.
    const double displacement = steps * v * dt;
    ASSERT_NEAR(last_shear, law.kt * pair.area * displacement, 2e-3 * law.kt * pair.area * displacement);
  }
  ASSERT_EQ(pair.world.breaks().size(), 1u);
  EXPECT_EQ(pair.world.breaks()[0].mode, BreakMode::kShear);
  EXPECT_NEAR(last_shear, law.tau_c * pair.area, 0.01 * law.tau_c * pair.area);
}

// Counter-rotating the two spheres about an axis through their centres bends (or twists)
// the bond without shearing it: the bond point does not move.
void CounterRotate(BondedPair& pair, Vec3 axis, double omega) {
  pair.world.particles().SetSpin(0, -0.5 * omega * axis);
  pair.world.particles().SetSpin(1, 0.5 * omega * axis);
}

// Elastic-perfectly-plastic normal spring (docs/model.md §2.13), a whole cycle against its
// closed form: loading with slope k_n A to sigma_y A, a plateau, elastic unloading with the
// same slope from the permanent set delta_max - sigma_y/k_n, tensile yield at -sigma_y A and
// a tensile plateau (sigma_y < sigma_c: the bond does not break). The work done on the bond
// from the start to the unloaded state is sigma_y A (delta_max - sigma_y/k_n).
TEST(Bond, YieldingNormalSpringFollowsTheElasticPerfectlyPlasticLoop) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;                      // yields at 5 um
  const double v = 0.01, dt = 1e-7;       // 1 nm per step
  const double delta_max = 15e-6, stretch_end = 20e-6;
  BondedPair pair = MakePair(law, dt);
  const double kA = law.kn * pair.area, yield_force = law.sigma_y * pair.area;
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  pair.world.Initialize(NoPlates());
  double work = 0.0, previous_x = pair.world.particles().x[1], previous_f = 0.0;
  auto step = [&] {
    pair.world.Step(NoPlates());
    const double x = pair.world.particles().x[1];
    const double f = pair.world.particles().fx[1];  // on j: compression positive
    work += -0.5 * (f + previous_f) * (x - previous_x);  // work done on the bond
    previous_x = x;
    previous_f = f;
    return std::pair{x, f};
  };
  const int load_steps = static_cast<int>(std::lround(delta_max / (v * dt)));
  for (int s = 0; s < load_steps; ++s) {
    const auto [x, f] = step();
    ASSERT_NEAR(f, std::min(kA * (kLength - x), yield_force), 1e-6 * yield_force) << "loading, step " << s;
  }
  const double rest = pair.world.particles().x[1] + law.sigma_y / law.kn;  // rest length after loading
  EXPECT_NEAR(pair.world.bonds().length0[0], rest, 1e-12);
  EXPECT_NEAR(kLength - rest, delta_max - law.sigma_y / law.kn, 1e-9) << "permanent set";
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  double work_at_rest = 0.0;
  bool passed_rest = false;
  while (previous_x < rest + stretch_end) {
    const auto [x, f] = step();
    ASSERT_NEAR(f, std::max(kA * (rest - x), -yield_force), 1e-6 * yield_force) << "unloading, x = " << x;
    if (!passed_rest && x >= rest) {
      passed_rest = true;
      work_at_rest = work;
    }
  }
  EXPECT_NEAR(work_at_rest, yield_force * (delta_max - law.sigma_y / law.kn), 2e-3 * yield_force * delta_max);
  EXPECT_TRUE(pair.world.breaks().empty()) << "sigma_y < sigma_c: a yielding bond does not break in tension";
  EXPECT_NEAR(pair.world.bonds().length0[0], previous_x - law.sigma_y / law.kn, 1e-12);
}

// The bending spring of a yielding bond: M = k_n I theta up to sigma_y I / R_B, a plateau,
// then elastic unloading with the same slope; turning back by theta_y leaves the bond unloaded
// at a permanent rotation theta_max - theta_y. The shear spring caps at sigma_y A likewise.
TEST(Bond, YieldingBendingAndShearSpringsCapAndUnloadElastically) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;
  const double omega = 2.0, dt = 1e-7;  // 2e-7 rad per step, theta_y = 1.1e-5 rad
  {
    BondedPair pair = MakePair(law, dt);
    const double cap = law.sigma_y * pair.inertia / pair.bond_radius;
    const double theta_y = law.sigma_y / (law.kn * pair.bond_radius);
    const int steps_y = static_cast<int>(std::lround(theta_y / (omega * dt)));
    CounterRotate(pair, {0, 0, 1}, omega);
    pair.world.Initialize(NoPlates());
    for (int s = 1; s <= 3 * steps_y; ++s) {
      pair.world.Step(NoPlates());
      const double theta = s * omega * dt;
      ASSERT_NEAR(-pair.world.bonds().mtz[0], std::min(law.kn * pair.inertia * theta, cap), 1e-6 * cap);
    }
    CounterRotate(pair, {0, 0, 1}, -omega);
    for (int s = 1; s <= steps_y; ++s) {
      pair.world.Step(NoPlates());
      ASSERT_NEAR(-pair.world.bonds().mtz[0], cap - law.kn * pair.inertia * s * omega * dt, 1e-6 * cap);
    }
    // Unloaded (within the rounding of theta_y to whole steps) at a permanent rotation of 2 theta_y.
    EXPECT_LE(std::abs(pair.world.bonds().mtz[0]), law.kn * pair.inertia * omega * dt);
    EXPECT_TRUE(pair.world.breaks().empty());
  }
  {
    BondedPair pair = MakePair(law, dt);
    const double cap = law.sigma_y * pair.area;
    pair.world.particles().SetVelocity(1, {0, 0.01, 0});
    pair.world.Initialize(NoPlates());
    double shear = 0.0;
    for (int s = 0; s < 15000; ++s) {  // 15 um of shear, three times the yield displacement
      pair.world.Step(NoPlates());
      const dem::BondArrays& b = pair.world.bonds();
      shear = std::sqrt(b.ftx[0] * b.ftx[0] + b.fty[0] * b.fty[0] + b.ftz[0] * b.ftz[0]);
      ASSERT_LE(shear, cap * (1.0 + 1e-12));
    }
    EXPECT_NEAR(shear, cap, 1e-9 * cap);
    EXPECT_TRUE(pair.world.breaks().empty());
  }
}

// A hardening bond (docs/model.md §2.14) with ratio h, hardening modulus H = h sigma_y / R_B:
// the normal spring is bilinear, slope k_n A to the yield force, then k_n A H / (k_n + H), with
// the accumulated plastic displacement kappa = (delta - delta_y) k_n / (k_n + H); it unloads
// elastically from the peak and yields again in tension at the grown yield stress
// sigma_y + H kappa (isotropic hardening), where the tensile flow hardens it further with the
// same slope.
TEST(Bond, HardeningNormalSpringFollowsTheBilinearLoop) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;                      // yields at delta_y = 5 um
  law.hardening = 40.0;                   // H = 4.5e8 Pa/m: a post-yield slope of 0.31 k_n A
  const double v = 0.01, dt = 1e-7;       // 1 nm per step
  const double delta_max = 15e-6;
  BondedPair pair = MakePair(law, dt);
  const double kA = law.kn * pair.area, yield_force = law.sigma_y * pair.area;
  const double modulus = law.sigma_y * law.hardening / pair.bond_radius;
  EXPECT_DOUBLE_EQ(law.HardeningModulus(pair.bond_radius), modulus);
  const double delta_y = law.sigma_y / law.kn, slope = kA * modulus / (law.kn + modulus);
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  pair.world.Initialize(NoPlates());
  const int load_steps = static_cast<int>(std::lround(delta_max / (v * dt)));
  double peak = 0.0;
  for (int s = 0; s < load_steps; ++s) {
    pair.world.Step(NoPlates());
    const double delta = kLength - pair.world.particles().x[1];
    const double expected = delta <= delta_y ? kA * delta : yield_force + slope * (delta - delta_y);
    peak = pair.world.particles().fx[1];
    ASSERT_NEAR(peak, expected, 1e-6 * yield_force) << "loading, step " << s;
  }
  const double kappa = (delta_max - delta_y) * law.kn / (law.kn + modulus);
  EXPECT_NEAR(pair.world.bonds().kappa[0], kappa, 1e-12);
  EXPECT_NEAR(peak, law.YieldStress(kappa, pair.bond_radius) * pair.area, 1e-6 * yield_force)
      << "the cap is the grown yield stress";
  EXPECT_GT(peak, 1.3 * yield_force);
  // Unloading: slope k_n A from the peak down to the tensile cap -peak, then tensile flow.
  const double x_peak = pair.world.particles().x[1];
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  const double x_tensile = x_peak + 2.0 * peak / kA;  // where the elastic branch meets -peak
  while (pair.world.particles().x[1] < x_tensile + 5e-6) {
    pair.world.Step(NoPlates());
    const double x = pair.world.particles().x[1];
    const double expected = x <= x_tensile ? peak - kA * (x - x_peak) : -peak - slope * (x - x_tensile);
    ASSERT_NEAR(pair.world.particles().fx[1], expected, 1e-6 * yield_force) << "unloading, x = " << x;
  }
  EXPECT_TRUE(pair.world.breaks().empty()) << "sigma_y + H kappa stays below sigma_c: no break";
}

// The bending spring hardens with the same modulus: M = k_n I theta up to sigma_y I / R_B, then
// slope k_n I H / (k_n + H); its plastic rotation counts in kappa as the displacement at the
// disc's edge, (theta - theta_y) R_B k_n / (k_n + H). A ratio of 0 keeps the plateau.
TEST(Bond, HardeningBendingSpringIsBilinearAndZeroRatioKeepsThePlateau) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;
  law.hardening = 10.0;                 // H = 1.1e8 Pa/m
  const double omega = 2.0, dt = 1e-7;  // 2e-7 rad per step
  BondedPair pair = MakePair(law, dt);
  const double kI = law.kn * pair.inertia, cap = law.sigma_y * pair.inertia / pair.bond_radius;
  const double theta_y = law.sigma_y / (law.kn * pair.bond_radius);
  const double modulus = law.HardeningModulus(pair.bond_radius);
  const double slope = kI * modulus / (law.kn + modulus);
  CounterRotate(pair, {0, 0, 1}, omega);
  pair.world.Initialize(NoPlates());
  const int steps = 3 * static_cast<int>(std::lround(theta_y / (omega * dt)));
  for (int s = 1; s <= steps; ++s) {
    pair.world.Step(NoPlates());
    const double theta = s * omega * dt;
    const double expected = theta <= theta_y ? kI * theta : cap + slope * (theta - theta_y);
    ASSERT_NEAR(-pair.world.bonds().mtz[0], expected, 1e-6 * cap) << "step " << s;
  }
  EXPECT_NEAR(pair.world.bonds().kappa[0], (steps * omega * dt - theta_y) * pair.bond_radius * law.kn / (law.kn + modulus),
              1e-9 * pair.bond_radius * theta_y);

  // Without hardening the plateau stays at the first cap and kappa is never accumulated.
  law.hardening = 0.0;
  BondedPair perfect = MakePair(law, dt);
  CounterRotate(perfect, {0, 0, 1}, omega);
  perfect.world.Initialize(NoPlates());
  for (int s = 0; s < steps; ++s) perfect.world.Step(NoPlates());
  EXPECT_NEAR(-perfect.world.bonds().mtz[0], cap, 1e-9 * cap);
  EXPECT_EQ(perfect.world.bonds().kappa[0], 0.0);
}

// A softening bond (docs/model.md §2.15, h < 0, modulus H = h sigma_y / R_B < 0): the normal
// spring rises with k_n A to the yield force, then falls with the tangent k_n A H / (k_n + H)
// < 0, sigma = (sigma_y + H u) / (1 + H / k_n) at the elongation u, down to zero at
// u_f = sigma_y / |H|, where its plastic displacement is kappa_f = R_B / |h|. Unloading from the
// softening branch is elastic (slope k_n A) to a permanent set, and the reload yields at the
// softened stress. At u_f the bond has no strength left and breaks, although sigma_c was never
// reached.
TEST(Bond, SofteningNormalSpringFallsToZeroAndThenBreaks) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;                      // yields at u_y = 5 um
  law.hardening = -40.0;                  // H = -4.5e8 Pa/m: a softening slope of -0.82 k_n A
  const double v = 0.01, dt = 1e-7;       // 1 nm per step
  BondedPair pair = MakePair(law, dt);
  const double kA = law.kn * pair.area, yield_force = law.sigma_y * pair.area;
  const double modulus = law.HardeningModulus(pair.bond_radius);
  ASSERT_LT(modulus, 0.0);
  ASSERT_GT(law.kn + modulus, 0.0) << "the test needs a branch that does not snap back";
  const double u_y = law.sigma_y / law.kn, u_f = law.sigma_y / -modulus;
  auto softening_force = [&](double u) { return pair.area * (law.sigma_y + modulus * u) / (1.0 + modulus / law.kn); };
  // Tension: particle 1 moves away from particle 0 (+x); the force on 1 is -F_tension.
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  const double u_turn = 0.5 * (u_y + u_f);
  while (pair.world.particles().x[1] - kLength < u_turn) {
    pair.world.Step(NoPlates());
    const double u = pair.world.particles().x[1] - kLength;
    const double expected = u <= u_y ? kA * u : softening_force(u);
    ASSERT_NEAR(-pair.world.particles().fx[1], expected, 1e-6 * yield_force) << "loading, u = " << u;
  }
  ASSERT_TRUE(pair.world.breaks().empty());
  const double u1 = pair.world.particles().x[1] - kLength;
  const double f1 = -pair.world.particles().fx[1];
  EXPECT_LT(f1, 0.9 * yield_force) << "the bond has softened";
  EXPECT_NEAR(pair.world.bonds().kappa[0], u1 - f1 / kA, 1e-12) << "kappa is the plastic elongation";
  EXPECT_NEAR(f1, law.YieldStress(pair.world.bonds().kappa[0], pair.bond_radius) * pair.area, 1e-6 * yield_force);
  // Unload elastically by half the softened force, then reload: elastic up to f1, then the
  // softening branch again, and the break at u_f.
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  const double u_back = u1 - 0.5 * f1 / kA;
  while (pair.world.particles().x[1] - kLength > u_back) {
    pair.world.Step(NoPlates());
    const double u = pair.world.particles().x[1] - kLength;
    ASSERT_NEAR(-pair.world.particles().fx[1], f1 - kA * (u1 - u), 1e-6 * yield_force) << "unloading, u = " << u;
  }
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  double u = pair.world.particles().x[1] - kLength;
  while (pair.world.breaks().empty() && u < 2.0 * u_f) {
    pair.world.Step(NoPlates());
    if (!pair.world.breaks().empty()) break;
    u = pair.world.particles().x[1] - kLength;
    const double expected = u <= u1 ? f1 - kA * (u1 - u) : softening_force(u);
    ASSERT_NEAR(-pair.world.particles().fx[1], expected, 1e-6 * yield_force) << "reloading, u = " << u;
  }
  ASSERT_EQ(pair.world.breaks().size(), 1U) << "a bond softened to nothing breaks";
  EXPECT_NEAR(u, u_f, 3.0 * v * dt) << "at the elongation where the softening branch reaches zero";
  EXPECT_EQ(pair.world.bonds().size(), 0);
  // sigma_c (40 kPa) was never reached: without softening the same stretch leaves the bond whole.
  law.hardening = 0.0;
  BondedPair perfect = MakePair(law, dt);
  perfect.world.particles().SetVelocity(1, {v, 0, 0});
  perfect.world.Initialize(NoPlates());
  while (perfect.world.particles().x[1] - kLength < 2.0 * u_f) perfect.world.Step(NoPlates());
  EXPECT_TRUE(perfect.world.breaks().empty());
}

// With a residual ratio r the softening branch ends at r sigma_y A instead of zero, where the
// bond flows on perfectly plastically and does not break; unloading from there is elastic.
TEST(Bond, SofteningToAResidualStrengthFlowsOnWithoutBreaking) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;
  law.hardening = -40.0;
  law.residual = 0.3;
  const double v = 0.01, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  const double kA = law.kn * pair.area, yield_force = law.sigma_y * pair.area;
  const double modulus = law.HardeningModulus(pair.bond_radius);
  const double u_y = law.sigma_y / law.kn;
  auto softening_force = [&](double u) { return pair.area * (law.sigma_y + modulus * u) / (1.0 + modulus / law.kn); };
  // Where the softening branch reaches the residual force.
  const double residual_force = law.residual * yield_force;
  const double u_r = (residual_force / pair.area * (1.0 + modulus / law.kn) - law.sigma_y) / modulus;
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  while (pair.world.particles().x[1] - kLength < 2.0 * u_r) {
    pair.world.Step(NoPlates());
    const double u = pair.world.particles().x[1] - kLength;
    const double expected = u <= u_y ? kA * u : std::max(softening_force(u), residual_force);
    // The step that crosses onto the plateau may end between the branch and the plateau.
    if (std::abs(u - u_r) < 2.0 * v * dt) continue;
    ASSERT_NEAR(-pair.world.particles().fx[1], expected, 1e-6 * yield_force) << "loading, u = " << u;
  }
  EXPECT_TRUE(pair.world.breaks().empty()) << "a bond with a residual strength does not come apart";
  EXPECT_NEAR(-pair.world.particles().fx[1], residual_force, 1e-9 * yield_force);
  EXPECT_NEAR(law.YieldStress(pair.world.bonds().kappa[0], pair.bond_radius), law.residual * law.sigma_y, 1e-9);
  const double u1 = pair.world.particles().x[1] - kLength;
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  for (int s = 0; s < 200; ++s) {
    pair.world.Step(NoPlates());
    const double u = pair.world.particles().x[1] - kLength;
    ASSERT_NEAR(-pair.world.particles().fx[1], residual_force - kA * (u1 - u), 1e-6 * yield_force);
  }
}

// A damaged softening bond (§2.18) loses the fraction beta of its lost strength in stiffness,
// phi = 1 - beta (1 - sigma / sigma_y). Pulled at a constant rate its normal spring softens along
//   u = kappa + sigma / (k_n phi(sigma)),   kappa = (sigma - sigma_y) / H,
// unloads and reloads with k_n phi A about the set u - sigma / (k_n phi), and on its residual floor
// r sigma_y keeps the stiffness fraction 1 - beta (1 - r). beta = 1: the elastic displacement stays
// sigma_y / k_n, so the spring softens with slope H A and recovers sigma_y / k_n however far it flowed.
class DamagedBond : public ::testing::TestWithParam<double> {
 protected:
  // The softening bond of both tests (sigma_y 5 kPa, h -40, r 0.3) with damage ratio GetParam().
  static dem::BondLaw Law() {
    dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
    law.sigma_y = 5e3;
    law.hardening = -40.0;
    law.residual = 0.3;
    law.damage = GetParam();
    return law;
  }
};

// The closed-form branch of one spring at the disc's edge (displacement u, stress sigma).
struct DamagedBranch {
  dem::BondLaw law;
  double modulus;  // H, Pa/m
  double Phi(double sigma) const { return 1.0 - law.damage * (1.0 - sigma / law.sigma_y); }
  double U(double sigma) const { return (sigma - law.sigma_y) / modulus + sigma / (law.kn * Phi(sigma)); }
  double ResidualStress() const { return law.residual * law.sigma_y; }
  // u(sigma) falls monotonically on the branch (its return's denominator is positive): bisect.
  double Stress(double u) const {
    double lo = ResidualStress(), hi = law.sigma_y;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (U(mid) > u ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
};

TEST_P(DamagedBond, SofteningSpringUnloadsWithTheStiffnessItLost) {
  const dem::BondLaw law = Law();
  const double v = 0.01, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  const double A = pair.area, k = law.kn, sy = law.sigma_y, r_stress = law.residual * sy;
  const DamagedBranch branch{law, law.HardeningModulus(pair.bond_radius)};
  auto phi = [&](double sigma) { return branch.Phi(sigma); };
  auto branch_u = [&](double sigma) { return branch.U(sigma); };
  auto branch_stress = [&](double u) { return branch.Stress(u); };
  const double u_y = sy / k, u_r = branch_u(r_stress);
  ASSERT_GT(u_r, u_y);
  auto u_now = [&] { return pair.world.particles().x[1] - kLength; };
  auto force_now = [&] { return -pair.world.particles().fx[1]; };
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  // The step's return is the exact root for a straight or curved branch (0 < beta < 1 curves it):
  // the force stays on it to rounding.
  const double branch_tolerance = 1e-9 * sy * A;
  const double u1 = u_y + 0.5 * (u_r - u_y);
  while (u_now() < u1) {
    pair.world.Step(NoPlates());
    const double u = u_now();
    if (std::abs(u - u_y) < 2.0 * v * dt) continue;  // the step that crosses the yield point
    const double expected = u <= u_y ? k * A * u : A * branch_stress(u);
    ASSERT_NEAR(force_now(), expected, branch_tolerance) << "loading, u = " << u;
  }
  const double f1 = force_now(), at1 = u_now(), phi1 = phi(f1 / A);
  ASSERT_LT(phi1, 1.0 - 0.2 * law.damage) << "the bond has lost stiffness";
  // Unload into compression (the cap is symmetric: |F| <= f1 stays elastic) and reload to u1.
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  const double set = at1 - f1 / (k * phi1 * A);
  int steps = 0;
  while (u_now() > set - 0.5 * (at1 - set)) {
    pair.world.Step(NoPlates());
    ++steps;
    ASSERT_NEAR(force_now(), f1 - k * phi1 * A * (at1 - u_now()), 1e-6 * sy * A) << "unloading, u = " << u_now();
  }
  ASSERT_GT(steps, 100);
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  while (u_now() < at1 - 2.0 * v * dt) {
    pair.world.Step(NoPlates());
    ASSERT_NEAR(force_now(), f1 - k * phi1 * A * (at1 - u_now()), 1e-6 * sy * A) << "reloading, u = " << u_now();
  }
  // On past the reload: the branch again, and then the residual floor with its stiffness fraction.
  while (u_now() < 2.0 * u_r) {
    pair.world.Step(NoPlates());
    const double u = u_now();
    if (u < at1 + 2.0 * v * dt || std::abs(u - u_r) < 2.0 * v * dt) continue;
    const double expected = u < u_r ? A * branch_stress(u) : r_stress * A;
    ASSERT_NEAR(force_now(), expected, branch_tolerance) << "past the reload, u = " << u;
  }
  EXPECT_TRUE(pair.world.breaks().empty());
  const double f2 = force_now(), at2 = u_now(), phi_floor = 1.0 - law.damage * (1.0 - law.residual);
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  for (int s = 0; s < 200; ++s) {
    pair.world.Step(NoPlates());
    ASSERT_NEAR(force_now(), f2 - k * phi_floor * A * (at2 - u_now()), 1e-6 * sy * A) << "unloading the floor";
  }
}

// The bending spring (an incremental one, unlike the total-form normal spring) follows the same
// branch at the disc's edge, u = theta R_B with M = sigma I / R_B on its cap, and unloads with
// k_n phi I: its increments and its stored moment carry the lost stiffness.
TEST_P(DamagedBond, BendingSpringSoftensAndUnloadsWithTheStiffnessItLost) {
  const dem::BondLaw law = Law();
  const double omega = 2.0, dt = 1e-7;  // 2e-7 rad per step
  BondedPair pair = MakePair(law, dt);
  const double k = law.kn, sy = law.sigma_y, R = pair.bond_radius, I = pair.inertia;
  const DamagedBranch branch{law, law.HardeningModulus(R)};
  auto phi = [&](double sigma) { return branch.Phi(sigma); };
  auto branch_u = [&](double sigma) { return branch.U(sigma); };
  auto branch_stress = [&](double u) { return branch.Stress(u); };
  const double r_stress = branch.ResidualStress();
  const double theta_y = sy / (k * R), theta_1 = 0.5 * (theta_y + branch_u(r_stress) / R);
  auto moment = [&] { return -pair.world.bonds().mtz[0]; };
  CounterRotate(pair, {0, 0, 1}, omega);
  pair.world.Initialize(NoPlates());
  int step = 0;
  while (step * omega * dt < theta_1) {
    pair.world.Step(NoPlates());
    const double theta = ++step * omega * dt;
    if (std::abs(theta - theta_y) < 2.0 * omega * dt) continue;  // the step that crosses the yield point
    const double expected = theta <= theta_y ? k * I * theta : branch_stress(theta * R) * I / R;
    ASSERT_NEAR(moment(), expected, 1e-9 * sy * I / R) << "loading, theta = " << theta;
  }
  const double m1 = moment(), phi1 = phi(m1 * R / I);
  ASSERT_LT(phi1, 1.0 - 0.2 * law.damage);
  CounterRotate(pair, {0, 0, 1}, -omega);
  for (int s = 1; s <= 200; ++s) {
    pair.world.Step(NoPlates());
    ASSERT_NEAR(moment(), m1 - k * phi1 * I * s * omega * dt, 1e-9 * sy * I / R) << "unloading, step " << s;
  }
  EXPECT_TRUE(pair.world.breaks().empty());
}

INSTANTIATE_TEST_SUITE_P(Bond, DamagedBond, ::testing::Values(0.5, 1.0));

// A plateau (§2.16): the bond flows at sigma_y until its plastic displacement reaches s R_B,
// then softens along sigma = (sigma_y + H (u - s R_B)) / (1 + H / k) to its residual; an
// unload on the plateau is elastic and the reload flows on where it left off.
TEST(Bond, PlateauHoldsTheYieldStressThenSoftens) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;
  law.hardening = -10.0;
  law.residual = 0.3;
  const double v = 0.01, dt = 1e-7;
  const double u_y = law.sigma_y / law.kn;
  law.plateau = 3.1234567 * u_y / (law.disc_scale * kRadius);  // flows ~3 u_y before it softens, ending between two steps
  BondedPair pair = MakePair(law, dt);
  ASSERT_DOUBLE_EQ(pair.bond_radius, law.disc_scale * kRadius);
  const double kA = law.kn * pair.area, yield_force = law.sigma_y * pair.area;
  const double modulus = law.HardeningModulus(pair.bond_radius);
  const double onset = law.plateau * pair.bond_radius;
  const double u_s = u_y + onset;  // where the softening starts
  const double residual_force = law.residual * yield_force;
  auto softening_force = [&](double u) {
    return pair.area * (law.sigma_y + modulus * (u - onset)) / (1.0 + modulus / law.kn);
  };
  const double u_r = (residual_force / pair.area * (1.0 + modulus / law.kn) - law.sigma_y) / modulus + onset;
  ASSERT_GT(u_r, u_s + 2.0 * u_y) << "the branch is long enough to be checked";
  auto expected = [&](double u) {
    if (u <= u_y) return kA * u;
    if (u <= u_s) return yield_force;
    return std::max(softening_force(u), residual_force);
  };
  auto near_a_corner = [&](double u) {
    return std::abs(u - u_y) < 2.0 * v * dt || std::abs(u - u_s) < 3.0 * v * dt || std::abs(u - u_r) < 2.0 * v * dt;
  };
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  // Halfway along the plateau: unload by u_y / 20 and reload, which is elastic both ways.
  const double u_turn = u_y + 0.5 * onset;
  double u = 0.0;
  while (u < u_turn) {
    pair.world.Step(NoPlates());
    u = pair.world.particles().x[1] - kLength;
    if (near_a_corner(u)) continue;
    ASSERT_NEAR(-pair.world.particles().fx[1], expected(u), 1e-6 * yield_force) << "loading, u = " << u;
  }
  EXPECT_NEAR(law.YieldStress(pair.world.bonds().kappa[0], pair.bond_radius), law.sigma_y, 1e-9 * law.sigma_y)
      << "on the plateau the yield stress has not changed";
  const double u1 = u;
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  for (int s = 0; s < 250; ++s) {
    pair.world.Step(NoPlates());
    u = pair.world.particles().x[1] - kLength;
    ASSERT_NEAR(-pair.world.particles().fx[1], yield_force - kA * (u1 - u), 1e-6 * yield_force) << "unloading";
  }
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  while (u < u1) {  // elastic reload to where it turned
    pair.world.Step(NoPlates());
    u = pair.world.particles().x[1] - kLength;
    if (u < u1 - 2.0 * v * dt) {
      ASSERT_NEAR(-pair.world.particles().fx[1], yield_force - kA * (u1 - u), 1e-6 * yield_force) << "reloading";
    }
  }
  // From u1 the plateau goes on (its plastic displacement is kept), then the softening branch.
  while (u < 2.0 * u_r) {
    pair.world.Step(NoPlates());
    u = pair.world.particles().x[1] - kLength;
    if (near_a_corner(u) || std::abs(u - u1) < 2.0 * v * dt) continue;
    ASSERT_NEAR(-pair.world.particles().fx[1], expected(u), 1e-6 * yield_force) << "after the reload, u = " << u;
  }
  EXPECT_TRUE(pair.world.breaks().empty()) << "a bond with a residual strength does not come apart";
  EXPECT_NEAR(-pair.world.particles().fx[1], residual_force, 1e-9 * yield_force);
}

// A softening branch steeper than the elastic one (|H| > k_n) has no displacement-controlled
// state past the yield point: the bond comes apart in the step it yields.
TEST(Bond, SofteningSteeperThanTheSpringSnapsBack) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.sigma_y = 5e3;
  law.hardening = -200.0;  // |H| = 2.3e9 Pa/m > k_n
  const double v = 0.01, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  ASSERT_LT(law.kn + law.HardeningModulus(pair.bond_radius), 0.0);
  pair.world.particles().SetVelocity(1, {v, 0, 0});
  pair.world.Initialize(NoPlates());
  const double u_y = law.sigma_y / law.kn;
  double u = 0.0;
  while (pair.world.breaks().empty() && u < 2.0 * u_y) {
    pair.world.Step(NoPlates());
    u = pair.world.particles().x[1] - kLength;
  }
  ASSERT_EQ(pair.world.breaks().size(), 1U);
  EXPECT_NEAR(u, u_y, 2.0 * v * dt) << "it breaks where it yields";

  // With a residual strength it drops to it where it yields and stays there: its plastic
  // displacement counts from where the branch meets the floor, so its strength does not regrow.
  law.residual = 0.3;
  BondedPair kept = MakePair(law, dt);
  const double residual_force = law.residual * law.sigma_y * kept.area;
  const double kappa_floor = (1.0 - law.residual) * kept.bond_radius / -law.hardening;
  kept.world.particles().SetVelocity(1, {v, 0, 0});
  kept.world.Initialize(NoPlates());
  while (kept.world.particles().x[1] - kLength < 3.0 * u_y) {
    kept.world.Step(NoPlates());
    const double stretch = kept.world.particles().x[1] - kLength;
    if (stretch < u_y + 2.0 * v * dt) continue;
    ASSERT_NEAR(-kept.world.particles().fx[1], residual_force, 1e-9 * residual_force) << "u = " << stretch;
    ASSERT_GE(kept.world.bonds().kappa[0], kappa_floor) << "u = " << stretch;
  }
  EXPECT_TRUE(kept.world.breaks().empty());

  // With a plateau (§2.16) the same bond holds its yield force along the plateau (no snap-back
  // there: the modulus does not act yet), snaps back to its residual where the plateau ends
  // and stays there, its kappa on the floor moved by the plateau, s R_B + (1 - r) R_B / |h|.
  // The plateau ends between two steps.
  const double onset = 3.1234567 * u_y;
  law.plateau = onset / kept.bond_radius;
  BondedPair held = MakePair(law, dt);
  const double yield_force = law.sigma_y * held.area;
  held.world.particles().SetVelocity(1, {v, 0, 0});
  held.world.Initialize(NoPlates());
  while (held.world.particles().x[1] - kLength < 3.0 * (u_y + onset)) {
    held.world.Step(NoPlates());
    const double stretch = held.world.particles().x[1] - kLength;
    if (stretch < u_y + 2.0 * v * dt || std::abs(stretch - (u_y + onset)) < 2.0 * v * dt) continue;
    if (stretch < u_y + onset) {
      ASSERT_NEAR(-held.world.particles().fx[1], yield_force, 1e-9 * yield_force) << "on the plateau, u = " << stretch;
    } else {
      ASSERT_NEAR(-held.world.particles().fx[1], residual_force, 1e-9 * residual_force) << "past it, u = " << stretch;
      ASSERT_GE(held.world.bonds().kappa[0], onset + kappa_floor) << "u = " << stretch;
    }
  }
  EXPECT_TRUE(held.world.breaks().empty());
}

// Creep (§2.17): a Kelvin element (spring k_n / q, retardation time tau) in series with the
// normal spring makes the bond a standard linear solid. Squeezed at a constant rate it stiffens
// less than k_n A: with tau_c = tau / (1 + q) its element shortens as
// u(t) = q v / (1 + q) (t - tau_c (1 - e^(-t / tau_c))). Held at a length it relaxes from
// k_n A (delta - u_0) to k_n A delta / (1 + q); a step at a fixed length is exact there, so the
// hold follows the closed form to rounding.
TEST(Bond, CreepingBondIsAStandardLinearSolid) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.creep_ratio = 2.0;
  law.creep_time_s = 3e-5;  // tau_c = 10 us = 100 steps
  const double q = law.creep_ratio, tau_c = law.creep_time_s / (1.0 + q);
  const double v = 0.01, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  const double kA = law.kn * pair.area;
  pair.world.particles().SetVelocity(1, {-v, 0, 0});
  pair.world.Initialize(NoPlates());
  for (int s = 1; s <= 500; ++s) {  // 5 um in 50 us
    pair.world.Step(NoPlates());
    // The force of step s is the spring's before its element moves on; the element's step
    // closes on the target of the step's end length, half a step ahead of the continuous
    // solution: u at (s - 1/2) dt.
    const double t = (s - 0.5) * dt, delta = kLength - pair.world.particles().x[1];
    const double u = q * v / (1.0 + q) * (t - tau_c * -std::expm1(-t / tau_c));
    ASSERT_NEAR(pair.world.particles().fx[1], kA * (delta - u), 2e-3 * kA * delta + 1e-15) << "ramp, step " << s;
  }
  ASSERT_GT(pair.world.bonds().creep[0], 0.5 * q / (1.0 + q) * (kLength - pair.world.particles().x[1]))
      << "the element took up over half of its share on the way";
  pair.world.particles().SetVelocity(1, {0.0, 0.0, 0.0});
  const double delta = kLength - pair.world.particles().x[1];
  const double u0 = pair.world.bonds().creep[0], u_inf = q * delta / (1.0 + q);
  for (int s = 1; s <= 2000; ++s) {
    pair.world.Step(NoPlates());
    const double u = u_inf + (u0 - u_inf) * std::exp(-(s - 1) * dt / tau_c);
    ASSERT_NEAR(pair.world.particles().fx[1], kA * (delta - u), 1e-9 * kA * delta) << "hold, step " << s;
  }
  EXPECT_NEAR(pair.world.particles().fx[1], kA * delta / (1.0 + q), 1e-6 * kA * delta) << "relaxed";
  EXPECT_EQ(pair.world.bonds().length0[0], kLength) << "an elastic bond keeps its rest length";
}

// Creep under a held load and its delayed recovery (§2.17), the bond's length driven so that its
// force is F_0, then 0: it shortens by F_0 / (k_n A) at once and by q F_0 / (k_n A) (1 - e^(-t / tau))
// over time, and once unloaded gives the delayed part back as e^(-t / tau). A bond on its yield
// cap keeps that force while its element creeps: then the step is exact, to rounding.
TEST(Bond, CreepingBondCreepsUnderALoadAndRecoversOverTimeOnceUnloaded) {
  dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  law.creep_ratio = 2.0;
  law.creep_time_s = 1e-4;
  const double q = law.creep_ratio, tau = law.creep_time_s, dt = 1e-7;
  const dem::CreepStep step = dem::MakeCreepStep(law, dt);
  const double length0 = kLength;
  const auto section = dem::MakeBondSection(law.disc_scale * kRadius);
  const double kA = law.kn * section.area, f0 = 0.5 * law.sigma_c * section.area;
  dem::BondState state;
  double rest = length0;
  auto step_at_force = [&](double force) {
    dem::BondKinematics k;
    k.n = {1.0, 0.0, 0.0};
    k.distance = rest - state.creep - force / kA;  // the spring carries `force` at the step's start
    const dem::BondLoad load = dem::UpdateBond(k, section, law, &rest, dt, &state, step);
    EXPECT_NEAR(load.fn, force, 1e-9 * f0);
    return k.distance;
  };
  const int n_load = 3000;  // 3 tau
  for (int s = 1; s <= n_load; ++s) {
    const double d = step_at_force(f0);
    const double u = q * f0 / kA * -std::expm1(-(s - 1) * dt / tau);
    ASSERT_NEAR(length0 - d, f0 / kA + u, 2e-3 * q * f0 / kA) << "creep, step " << s;
  }
  const double u1 = state.creep;
  EXPECT_NEAR(u1, q * f0 / kA * -std::expm1(-n_load * dt / tau), 2e-3 * q * f0 / kA);
  for (int s = 1; s <= 5000; ++s) {
    const double d = step_at_force(0.0);
    ASSERT_NEAR(length0 - d, u1 * std::exp(-(s - 1) * dt / tau), 2e-3 * u1) << "recovery, step " << s;
  }
  EXPECT_LT(state.creep, 0.01 * u1) << "recovered after 5 tau";
  EXPECT_EQ(rest, length0);

  // On the cap: a perfectly plastic bond pushed (or drawn) past its yield load every step keeps
  // +-F_y, and its element closes on +-q F_y / (k_n A) as 1 - e^(-t / tau), exactly.
  law.sigma_y = 0.25 * law.sigma_c;  // drawn at sigma_y < sigma_c: it yields and does not break
  const double f_y = law.sigma_y * section.area;
  for (const double sign : {1.0, -1.0}) {
    state = {};
    rest = length0;
    double d = length0;
    for (int s = 1; s <= 1000; ++s) {
      dem::BondKinematics k;
      k.n = {1.0, 0.0, 0.0};
      d -= sign * 2.0 * f_y / kA;  // twice the yield strain per step: always past the cap
      k.distance = d;
      const double u_before = state.creep;
      const dem::BondLoad load = dem::UpdateBond(k, section, law, &rest, dt, &state, step);
      ASSERT_EQ(load.fn, sign * f_y);
      ASSERT_LT(load.tension_excess, 0.0) << "yielding in tension below sigma_c does not break it";
      ASSERT_NEAR(rest, d + u_before + sign * f_y / kA, 1e-15) << "the spring rests at the set, shortened by u";
      ASSERT_NEAR(state.creep, sign * q * f_y / kA * -std::expm1(-s * dt / tau), 1e-12 * q * f_y / kA)
          << "sign " << sign << ", step " << s;
    }
  }
}

TEST(Bond, BendingMomentIsKnITheta) {
  const dem::BondLaw law = Bond(1e9, 1e9, 40e3, 40e3, 1.1);
  const double omega = 20.0, dt = 1e-7;  // 2e-6 rad per step
  BondedPair pair = MakePair(law, dt);
  CounterRotate(pair, {0, 0, 1}, omega);
  pair.world.Initialize(NoPlates());
  double last_moment = 0.0;
  int steps = 0;
  while (pair.world.breaks().empty() && steps < 200000) {
    pair.world.Step(NoPlates());
    ++steps;
    if (!pair.world.breaks().empty()) break;
    const double theta = steps * omega * dt;
    const dem::BondArrays& b = pair.world.bonds();
    last_moment = -b.mtz[0];  // restoring moment on j
    ASSERT_NEAR(last_moment, law.kn * pair.inertia * theta, 1e-9 * law.kn * pair.inertia * theta);
    ASSERT_NEAR(b.fty[0], 0.0, 1e-18);  // no shear
  }
  // sigma = |M| R_B / I reaches sigma_c at theta = sigma_c / (k_n R_B).
  ASSERT_EQ(pair.world.breaks().size(), 1u);
  EXPECT_EQ(pair.world.breaks()[0].mode, BreakMode::kTension);
  const double theta_break = law.sigma_c / (law.kn * pair.bond_radius);
  EXPECT_NEAR(steps * omega * dt, theta_break, 0.01 * theta_break);
  EXPECT_NEAR(last_moment, law.sigma_c * pair.inertia / pair.bond_radius, 0.01 * law.sigma_c * pair.inertia / pair.bond_radius);
}

TEST(Bond, TwistingMomentIsKtJThetaAndBreaksInShear) {
  const dem::BondLaw law = Bond(1e9, 0.7e9, 40e3, 30e3, 1.1);
  const double omega = 20.0, dt = 1e-7;
  BondedPair pair = MakePair(law, dt);
  CounterRotate(pair, {1, 0, 0}, omega);
  pair.world.Initialize(NoPlates());
  int steps = 0;
  while (pair.world.breaks().empty() && steps < 200000) {
    pair.world.Step(NoPlates());
    ++steps;
    if (!pair.world.breaks().empty()) break;
    const double theta = steps * omega * dt;
    ASSERT_NEAR(-pair.world.bonds().mn[0], law.kt * pair.polar * theta, 1e-9 * law.kt * pair.polar * theta);
  }
  // tau = |M_n| R_B / J reaches tau_c at theta = tau_c / (k_t R_B).
  ASSERT_EQ(pair.world.breaks().size(), 1u);
  EXPECT_EQ(pair.world.breaks()[0].mode, BreakMode::kShear);
  const double theta_break = law.tau_c / (law.kt * pair.bond_radius);
  EXPECT_NEAR(steps * omega * dt, theta_break, 0.01 * theta_break);
}

// numerics.rotational_inertia_scaling beta multiplies each sphere's moment of inertia only. A
// free pair spun in opposite senses about its bond twists in the mode I phi'' = -2 k_t J phi
// (phi the relative twist, each sphere feeling k_t J phi): its spin first reverses after a quarter
// period, pi / 2 x sqrt(I / (2 k_t J)), which grows as sqrt(beta); the masses are untouched.
TEST(Bond, ScaledRotationalInertiaSlowsTheTwistingModeBySqrtBeta) {
  const dem::BondLaw law = Bond(1e9, 1e9, 1e9, 1e9, 1.0);
  auto quarter_period = [&](double beta, double* expected_s, double* mass) {
    dem::ParticleArrays p = Spheres({{0, 0, 0}, {kLength, 0, 0}}, kRadius);
    for (int k = 0; k < 2; ++k)
      p.SetSphere(k, {k * kLength, 0, 0}, kRadius, 860.0, 1.0, beta);
    *mass = p.mass[0];
    const double inertia = p.inertia[0];
    const double polar = std::numbers::pi * std::pow(kRadius, 4) / 2.0;
    *expected_s = 0.5 * std::numbers::pi * std::sqrt(inertia / (2.0 * law.kt * polar));
    p.SetSpin(0, {-10.0, 0, 0});
    p.SetSpin(1, {10.0, 0, 0});
    dem::WorldParams params = Params(Feed(), Steel(), 1.0);
    params.bond = law;
    dem::DemWorld probe(p, params);
    probe.CreateBonds(1.05);
    const dem::TimeStepLimits limits = dem::EstimateTimeStepLimits(probe.particles(), Feed(), params.pair, params.plate,
                                                                   probe.bonds(), law, beta);
    params.time_step_s = 0.01 * limits.bond_s;
    dem::DemWorld world(std::move(p), params);
    world.CreateBonds(1.05);
    world.Initialize(NoPlates());
    int steps = 0;
    while (world.particles().wx[1] > 0.0 && steps < 1000000) {
      world.Step(NoPlates());
      ++steps;
    }
    return steps * params.time_step_s;
  };
  double expected_1 = 0, expected_4 = 0, mass_1 = 0, mass_4 = 0;
  const double t1 = quarter_period(1.0, &expected_1, &mass_1);
  const double t4 = quarter_period(4.0, &expected_4, &mass_4);
  EXPECT_NEAR(t1, expected_1, 0.01 * expected_1);
  EXPECT_NEAR(t4, expected_4, 0.01 * expected_4);
  EXPECT_NEAR(t4 / t1, 2.0, 0.01);
  EXPECT_EQ(mass_4, mass_1);
}

// The automatic step follows the scaled inertia: the bond's rotational limit sqrt(I / (2 K_r))
// grows with sqrt(beta) until the translational one binds, and the Hertz tangential-rotational
// modes use 1/m_t = (2 + 5/beta)/m (pair) and (1 + 2.5/beta)/m (plate); beta = 1 keeps 7 and 3.5.
TEST(Bond, TimeStepLimitsFollowTheScaledRotationalInertia) {
  const dem::BondLaw law = Bond(1e9, 1e9, 1e9, 1e9, 1.0);
  dem::WorldParams params = Params(Feed(), Steel(), 1e-7);
  params.bond = law;
  auto limits = [&](double beta) {
    dem::ParticleArrays p = Spheres({{0, 0, 0}, {kLength, 0, 0}}, kRadius);
    for (int k = 0; k < 2; ++k) p.SetSphere(k, {k * kLength, 0, 0}, kRadius, 860.0, 1.0, beta);
    dem::DemWorld world(std::move(p), params);
    world.CreateBonds(1.05);
    return dem::EstimateTimeStepLimits(world.particles(), Feed(), params.pair, params.plate, world.bonds(), law, beta);
  };
  const double m = Spheres({{0, 0, 0}}, kRadius).mass[0];
  const double area = std::numbers::pi * kRadius * kRadius;
  const double translational = std::sqrt(m / (2.0 * law.kn * area));
  const double k_rot = law.kt * std::numbers::pi * std::pow(kRadius, 4) / 2.0 + law.kt * area * kRadius * kRadius;
  const double rotational_1 = std::sqrt(0.4 * m * kRadius * kRadius / (2.0 * k_rot));
  const dem::TimeStepLimits one = limits(1.0), four = limits(4.0), many = limits(1e6);
  EXPECT_NEAR(one.bond_s, std::min(translational, rotational_1), 1e-12 * rotational_1);
  EXPECT_NEAR(four.bond_s, std::min(translational, 2.0 * rotational_1), 1e-12 * translational);
  EXPECT_GT(four.bond_s, 1.9 * one.bond_s);
  EXPECT_NEAR(one.bond_rotation_s, rotational_1, 1e-12 * rotational_1);
  EXPECT_NEAR(four.bond_rotation_s, 2.0 * rotational_1, 1e-12 * rotational_1);
  const double root = std::sqrt(0.5 * kRadius * dem::kReferenceOverlapRatio * kRadius);
  const double st = 8.0 * params.pair.g_star_pa * root, sn = 2.0 * params.pair.e_star_pa * root;
  EXPECT_DOUBLE_EQ(one.hertz_pair_s, std::min(std::sqrt(0.5 * m / sn), std::sqrt(m / 7.0 / st)));
  EXPECT_DOUBLE_EQ(four.hertz_pair_s, std::min(std::sqrt(0.5 * m / sn), std::sqrt(m / 3.25 / st)));
  // Heavy rotation leaves the contact point's tangential mass at m* = m / 2.
  EXPECT_NEAR(many.hertz_pair_s, std::min(std::sqrt(0.5 * m / sn), std::sqrt(m / 2.0 / st)), 1e-5 * many.hertz_pair_s);
  const double plate_root = std::sqrt(kRadius * dem::kReferenceOverlapRatio * kRadius);
  const double plate_st = 8.0 * params.plate.g_star_pa * plate_root, plate_sn = 2.0 * params.plate.e_star_pa * plate_root;
  EXPECT_DOUBLE_EQ(one.hertz_plate_s, std::min(std::sqrt(m / plate_sn), std::sqrt(m / 3.5 / plate_st)));
  EXPECT_DOUBLE_EQ(four.hertz_plate_s, std::min(std::sqrt(m / plate_sn), std::sqrt(m / 1.625 / plate_st)));
}

// A straight chain of N = 5 bonded spheres, the first clamped, a small transverse force F at
// the tip, damped to rest. Beam theory for a chain of rigid segments joined by the bond
// springs: across bond k (bond point c_k = (k + 1/2) L) the rotation jumps by
// M_k / (k_n I) with M_k = F (x_tip - c_k), and the deflection by
// F / (k_t A) + (theta_k + theta_(k+1)) L / 2.
TEST(Bond, CantileverMatchesBeamTheory) {
  const int n = 5;
  const double force = 1e-5;
  std::vector<Vec3> centres;
  for (int k = 0; k < n; ++k) centres.push_back({k * kLength, 0, 0});
  dem::ParticleArrays p = Spheres(centres, kRadius);
  p.MakeKinematic(0);
  const dem::BondLaw law = Bond(1e9, 0.8e9, 1e9, 1e9, 1.0, /*damping=*/1.0);
  dem::WorldParams params = Params(Feed(), Steel(), 1.0);
  params.bond = law;
  dem::DemWorld world(std::move(p), params);
  world.CreateBonds(1.05);
  ASSERT_EQ(world.bonds().size(), n - 1);
  const dem::TimeStepLimits limits = dem::EstimateTimeStepLimits(
      world.particles(), Feed(), params.pair, params.plate, world.bonds(), law, 1.0);
  params.time_step_s = 0.2 * limits.bond_s;  // no contacts: only the bond springs matter
  dem::DemWorld chain(world.particles(), params);
  chain.CreateBonds(1.05);
  chain.SetExternalForce(n - 1, {0, 0, force});
  chain.Initialize(NoPlates());
  const int steps = static_cast<int>(0.3 / params.time_step_s);
  for (int s = 0; s < steps; ++s) chain.Step(NoPlates());

  const double rb = kRadius;
  const double area = std::numbers::pi * rb * rb;
  const double inertia = std::numbers::pi * std::pow(rb, 4) / 4.0;
  double theta = 0.0, w = 0.0;
  const double x_tip = (n - 1) * kLength;
  for (int k = 0; k < n - 1; ++k) {
    const double moment = force * (x_tip - (k + 0.5) * kLength);
    const double theta_next = theta + moment / (law.kn * inertia);
    w += force / (law.kt * area) + 0.5 * (theta + theta_next) * kLength;
    theta = theta_next;
  }
  const double simulated = chain.particles().z[static_cast<std::size_t>(n - 1)];
  EXPECT_NEAR(simulated, w, 0.01 * w);
  EXPECT_LT(std::abs(chain.particles().vz[static_cast<std::size_t>(n - 1)]) * 0.3, 1e-3 * w);
  // Continuum Euler-Bernoulli limit with EI = k_n I L (bending only): same order.
  const double euler_bernoulli = force * std::pow(x_tip, 3) / (3.0 * law.kn * inertia * kLength);
  EXPECT_NEAR(simulated, euler_bernoulli, 0.15 * euler_bernoulli);
}

// Internal forces come in action-reaction pairs: in a random bonded cluster with frictional,
// damped contacts, rolling resistance and (optionally) bond dashpots, the total force and the total
// torque about the origin vanish at every step, so momentum is conserved.
class BondedCluster : public ::testing::TestWithParam<double> {};

TEST_P(BondedCluster, ConservesMomentum) {
  PelletOptions o;
  o.diameter_m = 2.4e-3;
  o.height_m = 2.4e-3;
  o.particle_radius_m = 0.3e-3;
  o.radius_spread = 0.2;
  o.solid_fraction = 0.45;
  o.seed = 5;
  const dem::Packing pk = dem::GeneratePacking(o);
  ASSERT_TRUE(pk.ok) << pk.message;
  dem::ParticleArrays p;
  p.Resize(static_cast<int>(pk.x.size()));
  base::Xoshiro256StarStar rng(3);
  for (int k = 0; k < p.size(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    p.SetSphere(k, {pk.x[u], pk.y[u], pk.z[u]}, pk.r[u], 860.0);
    p.SetVelocity(k, {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)});
    p.SetSpin(k, {rng.Uniform(-500, 500), rng.Uniform(-500, 500), rng.Uniform(-500, 500)});
  }
  Material feed = Feed(0.5, 0.5);
  feed.friction_rolling = 0.05;
  dem::WorldParams params = Params(feed, Steel(), 5e-8);
  params.bond = Bond(1e9, 1e9, 5e3, 5e3, 1.1, GetParam());  // weak: some bonds break
  dem::DemWorld world(std::move(p), params);
  world.CreateBonds(1.05);
  ASSERT_GT(world.bonds().size(), world.particles().size());
  world.Initialize(NoPlates());

  auto momentum = [&] {
    const dem::ParticleArrays& q = world.particles();
    Vec3 linear, angular;
    for (int k = 0; k < q.size(); ++k) {
      const auto u = static_cast<std::size_t>(k);
      linear += q.mass[u] * q.Velocity(k);
      angular += q.mass[u] * dem::Cross(q.Position(k), q.Velocity(k)) + q.inertia[u] * q.Spin(k);
    }
    return std::pair{linear, angular};
  };
  const auto [p0, l0] = momentum();
  double force_scale = 0.0;
  for (int s = 0; s < 4000; ++s) {
    world.Step(NoPlates());
    const dem::ParticleArrays& q = world.particles();
    Vec3 total_force, total_torque;
    double magnitude = 0.0;
    for (int k = 0; k < q.size(); ++k) {
      total_force += q.Force(k);
      total_torque += dem::Cross(q.Position(k), q.Force(k)) + q.Torque(k);
      magnitude += dem::Norm(q.Force(k));
    }
    force_scale = std::max(force_scale, magnitude);
    ASSERT_LT(dem::Norm(total_force), 1e-12 * magnitude + 1e-18) << "step " << s;
    ASSERT_LT(dem::Norm(total_torque), 1e-12 * magnitude * 3e-3 + 1e-21) << "step " << s;
  }
  EXPECT_GT(force_scale, 1e-3);                     // contacts and bonds were loaded
  EXPECT_FALSE(world.breaks().empty());             // some bonds broke on the way
  const auto [p1, l1] = momentum();
  const double p_scale = 1e-6;                      // ~ total mass x velocity
  EXPECT_LT(dem::Norm(p1 - p0), 1e-12 * p_scale);
  EXPECT_LT(dem::Norm(l1 - l0), 1e-12 * p_scale * 3e-3);
}

// Undamped bonds run the multi-lane bond loop, damped ones the dashpot variant.
INSTANTIATE_TEST_SUITE_P(Bond, BondedCluster, ::testing::Values(0.0, 0.2));

}  // namespace
}  // namespace pelletcal::core::testing
