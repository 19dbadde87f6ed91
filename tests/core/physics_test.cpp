// Whole-pellet runs (seconds each): a pellet under gravity with and without bonds, the TPA
// driver's determinism, sampling, cancellation, progress and instability reporting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "dem_test_support.h"
#include "pelletcal/core/simulate.h"
#include "simd.h"
#include "tpa_setup.h"

namespace pelletcal::core::testing {
namespace {

double SpecimenTop(const dem::ParticleArrays& p) {
  double top = 0.0;
  for (int k = 0; k < p.size(); ++k) {
    top = std::max(top, p.z[static_cast<std::size_t>(k)] + p.radius[static_cast<std::size_t>(k)]);
  }
  return top;
}

// The sample pellet standing on the bottom plate under 10 g, no top plate, frictionless
// spheres: without bonds the column collapses; with bonds it stands.
double HeightAfterSettling(bool bonded, int* bonds_left) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.particle.friction_sliding = 0.0;
  config.numerics.gravity_m_s2 = 98.1;
  dem::TpaSetup setup;
  std::string error;
  EXPECT_TRUE(dem::BuildTpaSetup(config, &setup, &error)) << error;
  dem::DemWorld& world = *setup.world;
  if (!bonded) world.bonds() = dem::BondArrays{};
  dem::PlateState plates = setup.plates;
  plates.top_enabled = false;
  world.Initialize(plates);
  const double dt = world.params().time_step_s;
  const auto steps = static_cast<long>(0.015 / dt);  // free fall of the height: 12 ms
  for (long s = 0; s < steps; ++s) world.Step(plates);
  *bonds_left = world.bonds().size();
  return SpecimenTop(world.particles()) / setup.h0_m;
}

TEST(PelletUnderGravity, UnbondedCollapsesBondedStands) {
  int bonds = 0;
  const double unbonded = HeightAfterSettling(false, &bonds);
  EXPECT_LT(unbonded, 0.6);
  const double bonded = HeightAfterSettling(true, &bonds);
  EXPECT_GT(bonded, 0.995);
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  dem::TpaSetup setup;
  std::string error;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &setup, &error));
  EXPECT_EQ(bonds, setup.world->bonds().size());  // no bond broke
}

SimulationConfig QuickTpa() {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.tpa.strain = 0.10;
  config.tpa.plate_speed_m_s = 0.2;
  return config;
}

void ExpectSameSample(const CurveSample& a, const CurveSample& b, std::size_t k) {
  EXPECT_EQ(a.time_s, b.time_s) << k;
  EXPECT_EQ(a.gap_m, b.gap_m) << k;
  EXPECT_EQ(a.displacement_m, b.displacement_m) << k;
  EXPECT_EQ(a.force_moving_n, b.force_moving_n) << k;
  EXPECT_EQ(a.force_fixed_n, b.force_fixed_n) << k;
  EXPECT_EQ(a.intact_bonds, b.intact_bonds) << k;
  EXPECT_EQ(a.kinetic_energy_j, b.kinetic_energy_j) << k;
  EXPECT_EQ(a.specimen_kinetic_energy_j, b.specimen_kinetic_energy_j) << k;
  EXPECT_EQ(a.external_work_j, b.external_work_j) << k;
}

TEST(TpaSimulation, SameSeedGivesABitIdenticalCurve) {
  const SimulationConfig config = QuickTpa();
  const SimulationResult a = RunTpaSimulation(config);
  const SimulationResult b = RunTpaSimulation(config);
  ASSERT_EQ(a.status, RunStatus::kCompleted) << a.message;
  ASSERT_EQ(b.status, RunStatus::kCompleted) << b.message;
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t k = 0; k < a.curve.size(); ++k) ExpectSameSample(a.curve[k], b.curve[k], k);
  ASSERT_EQ(a.breaks.size(), b.breaks.size());
  for (std::size_t k = 0; k < a.breaks.size(); ++k) {
    EXPECT_EQ(a.breaks[k].time_s, b.breaks[k].time_s);
    EXPECT_EQ(a.breaks[k].particle_a, b.breaks[k].particle_a);
    EXPECT_EQ(a.breaks[k].particle_b, b.breaks[k].particle_b);
    EXPECT_EQ(a.breaks[k].x_m, b.breaks[k].x_m);
  }
  EXPECT_EQ(a.tpa.metrics.hardness_n, b.tpa.metrics.hardness_n);

  // A different packing seed gives a different curve.
  SimulationConfig other = config;
  other.pellet.seed = config.pellet.seed + 1;
  const SimulationResult c = RunTpaSimulation(other);
  ASSERT_EQ(c.status, RunStatus::kCompleted);
  EXPECT_NE(c.tpa.metrics.hardness_n, a.tpa.metrics.hardness_n);
}

// Threads split the particles into parts (core/src/partition.h); every force sum must still be
// accumulated in the one-thread order, so any thread count gives the same bits. The run
// exercises every law variant: rolling resistance, bond dashpot, local damping, gravity, and
// enough strain for bonds to fail in tension and shear (break events compared too).
// yield_ratio > 0: bonds that yield (their rest length is state the parts must also keep in
// order) and, at 0.6 > 1/2, still break; hardening_ratio > 0: their accumulated plastic
// displacement is state too; hardening_ratio < 0 with plateau_ratio > 0: bonds that flow along a
// plateau, then soften to nothing and break.
void ExpectTheSameBitsAtEveryThreadCount(double yield_ratio, std::initializer_list<int> thread_counts,
                                         double hardening_ratio = 0.0, double bridge_tension_n_m = 0.0,
                                         double plateau_ratio = 0.0, double creep_ratio = 0.0,
                                         double plate_rolling = 0.05) {
  SimulationConfig config = QuickTpa();
  // Creeping bonds' Kelvin elements are per-bond state, advanced on the protocol clock, which a
  // faster travel between the strokes makes differ from the step count (docs/model.md §2.17).
  config.bond.creep_ratio = creep_ratio;
  config.bond.creep_time_s = creep_ratio > 0.0 ? 0.1 : 0.0;
  if (creep_ratio > 0.0) config.tpa.clear_speed_factor = 4.0;
  config.plate_bridge.surface_tension_n_m = bridge_tension_n_m;  // grain-plate bridges are per-particle state
  config.bond.yield_ratio = yield_ratio;
  config.bond.hardening_ratio = hardening_ratio;
  config.bond.plateau_ratio = plateau_ratio;
  config.tpa.strain = 0.25;
  config.tpa.plate_speed_m_s = 0.4;
  config.particle.friction_rolling = 0.05;
  config.plate.friction_rolling = plate_rolling;
  config.bond.damping_ratio = 0.05;
  config.numerics.local_damping = 0.1;
  config.numerics.gravity_m_s2 = 9.81;
  const SimulationResult one = RunTpaSimulation(config);
  ASSERT_EQ(one.status, RunStatus::kCompleted) << one.message;
  ASSERT_GT(one.breaks.size(), 10u) << "the comparison needs bonds that fail";
  if (bridge_tension_n_m > 0.0) {
    double least = 0.0;
    for (const CurveSample& c : one.curve) least = std::min(least, c.force_moving_n);
    ASSERT_LT(least, 0.0) << "the comparison needs bridges that pull on the withdrawing plate";
  }
  for (const int threads : thread_counts) {
    SimulationConfig threaded = config;
    threaded.numerics.threads = threads;
    const SimulationResult r = RunTpaSimulation(threaded);
    ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
    ASSERT_EQ(r.curve.size(), one.curve.size()) << threads << " threads";
    for (std::size_t k = 0; k < r.curve.size(); ++k) ExpectSameSample(one.curve[k], r.curve[k], k);
    ASSERT_EQ(r.breaks.size(), one.breaks.size()) << threads << " threads";
    for (std::size_t k = 0; k < r.breaks.size(); ++k) {
      EXPECT_EQ(r.breaks[k].time_s, one.breaks[k].time_s) << k;
      EXPECT_EQ(r.breaks[k].particle_a, one.breaks[k].particle_a) << k;
      EXPECT_EQ(r.breaks[k].particle_b, one.breaks[k].particle_b) << k;
      EXPECT_EQ(r.breaks[k].x_m, one.breaks[k].x_m) << k;
      EXPECT_EQ(r.breaks[k].mode, one.breaks[k].mode) << k;
    }
    EXPECT_EQ(r.tpa.metrics.hardness_n, one.tpa.metrics.hardness_n);
    EXPECT_EQ(r.bonds_final, one.bonds_final);
  }
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABit) { ExpectTheSameBitsAtEveryThreadCount(0.0, {2, 3, 5}); }

// Without rolling resistance at the plates the serial step runs the plate law in lanes
// (DemWorld::PlateContactsInLanes) and the threaded step the one-pass loop: the same curves.
TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithThePlateLawInLanes) {
  ExpectTheSameBitsAtEveryThreadCount(0.0, {3}, 0.0, 0.0, 0.0, 0.0, /*plate_rolling=*/0.0);
}

// The plate law in lanes against the one-pass loop, step by step, where a run rarely goes: loose
// spheres with random velocities and spins in a gap of 1.95 radii (some touch both plates), plate
// friction, each plate switched off and on again, the top plate moving down and up. One thread
// runs the lanes, three threads the one-pass loop; every particle's state, both plate forces
// and the largest overlap must agree to the bit after every step.
TEST(PlateContacts, LanesGiveTheOnePassLoopsBitsStepByStep) {
  const double r = 1e-4;
  const int n = 63;
  std::mt19937_64 bits(20261225);
  auto uniform = [&bits](double lo, double hi) { return lo + (hi - lo) * static_cast<double>(bits() >> 11) * 0x1.0p-53; };
  std::vector<Vec3> centres;
  for (int k = 0; k < n; ++k) {  // an 8 x 8 grid 2.2 radii apart (no pair touches at first)
    centres.push_back({2.2 * r * (k % 8), 2.2 * r * (k / 8), uniform(0.97 * r, 1.02 * r)});
  }
  dem::ParticleArrays p = Spheres(centres, r);
  for (int k = 0; k < n; ++k) {
    p.SetVelocity(k, {uniform(-0.01, 0.01), uniform(-0.01, 0.01), uniform(-0.01, 0.01)});
    p.SetSpin(k, {uniform(-50.0, 50.0), uniform(-50.0, 50.0), uniform(-50.0, 50.0)});
  }
  dem::WorldParams params = Params(Feed(0.5, 0.5), Steel(0.5, 0.4), 1e-8);
  dem::DemWorld lanes(p, params), loop(p, params);
  loop.SetThreads(3);
  dem::PlateState plates;
  plates.bottom_enabled = plates.top_enabled = true;
  plates.top_z_m = 1.95 * r;
  lanes.Initialize(plates);
  loop.Initialize(plates);
  int touching_both = 0;
  for (int step = 0; step < 3000; ++step) {
    plates.top_vz_m_s = (step / 500) % 2 == 0 ? -1e-3 : 1e-3;
    plates.top_z_m += plates.top_vz_m_s * params.time_step_s;
    plates.bottom_enabled = (step / 700) % 2 == 0;
    plates.top_enabled = (step / 300) % 3 != 2;
    lanes.Step(plates);
    loop.Step(plates);
    ASSERT_EQ(lanes.bottom_plate_force_z_n(), loop.bottom_plate_force_z_n()) << step;
    ASSERT_EQ(lanes.top_plate_force_z_n(), loop.top_plate_force_z_n()) << step;
    ASSERT_EQ(lanes.max_overlap_m(), loop.max_overlap_m()) << step;
    const dem::ParticleArrays& a = lanes.particles();
    const dem::ParticleArrays& b = loop.particles();
    for (int k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(k);
      ASSERT_EQ(a.z[u], b.z[u]) << step << " " << k;
      ASSERT_EQ(a.vx[u], b.vx[u]) << step << " " << k;
      ASSERT_EQ(a.vz[u], b.vz[u]) << step << " " << k;
      ASSERT_EQ(a.wy[u], b.wy[u]) << step << " " << k;
      ASSERT_EQ(a.tx[u], b.tx[u]) << step << " " << k;
      if (step == 0 && a.z[u] - a.radius[u] < 0.0 && a.z[u] + a.radius[u] > plates.top_z_m) ++touching_both;
    }
  }
  EXPECT_GT(touching_both, 0) << "the comparison needs spheres that touch both plates";
  EXPECT_TRUE(std::isfinite(lanes.particles().vz[0]));
  EXPECT_EQ(loop.parts(), 3) << "the one-pass loop runs in the threaded step";
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithYieldingBonds) {
  ExpectTheSameBitsAtEveryThreadCount(0.6, {3});  // three parts, so bonds cross between them
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithYieldingHardeningBonds) {
  ExpectTheSameBitsAtEveryThreadCount(0.6, {3}, 2.0);  // three parts, so bonds cross between them
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithSofteningBondsAfterAPlateau) {
  ExpectTheSameBitsAtEveryThreadCount(0.3, {3}, -3.0, 0.0, 0.5);
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithCreepingSofteningBonds) {
  ExpectTheSameBitsAtEveryThreadCount(0.3, {3}, -3.0, 0.0, 0.5, 3.0);
}

TEST(TpaSimulation, ThreadCountDoesNotChangeABitWithPlateLiquidBridges) {
  ExpectTheSameBitsAtEveryThreadCount(0.6, {3}, 0.0, 10.0);
}

// The bond law and the pairs' touch test run eight lanes on a processor with AVX-512 and four or
// one elsewhere (simd.h); both must give the one-lane bits, so a run is the same on every
// machine. Yielding, hardening bonds that break (the kernel skips the flow rule in blocks where no
// lane yields) and three threads (the interior bond blocks mask the lanes that cross to another
// part).
TEST(TpaSimulation, LaneWidthDoesNotChangeABit) {
  if (!dem::UseWideLanes()) GTEST_SKIP() << "this processor has no AVX-512: the kernels run four lanes only";
  SimulationConfig config = QuickTpa();
  config.bond.yield_ratio = 0.6;
  config.bond.hardening_ratio = 2.0;
  config.tpa.strain = 0.25;
  config.tpa.plate_speed_m_s = 0.4;
  config.numerics.gravity_m_s2 = 9.81;
  struct FourLanes {  // restores eight lanes however the block is left
    FourLanes() { dem::SetWideLanes(false); }
    ~FourLanes() { dem::SetWideLanes(true); }
  };
  for (const int threads : {1, 3}) {
    config.numerics.threads = threads;
    const SimulationResult wide = RunTpaSimulation(config);
    SimulationResult narrow;
    {
      const FourLanes four;
      ASSERT_FALSE(dem::UseWideLanes());
      narrow = RunTpaSimulation(config);
    }
    ASSERT_EQ(wide.status, RunStatus::kCompleted) << wide.message;
    ASSERT_EQ(narrow.status, RunStatus::kCompleted) << narrow.message;
    ASSERT_GT(wide.breaks.size(), 10u) << "the comparison needs bonds that fail";
    ASSERT_EQ(wide.curve.size(), narrow.curve.size());
    for (std::size_t k = 0; k < wide.curve.size(); ++k) ExpectSameSample(wide.curve[k], narrow.curve[k], k);
    ASSERT_EQ(wide.breaks.size(), narrow.breaks.size());
    for (std::size_t k = 0; k < wide.breaks.size(); ++k) {
      EXPECT_EQ(wide.breaks[k].time_s, narrow.breaks[k].time_s) << k;
      EXPECT_EQ(wide.breaks[k].particle_a, narrow.breaks[k].particle_a) << k;
      EXPECT_EQ(wide.breaks[k].particle_b, narrow.breaks[k].particle_b) << k;
      EXPECT_EQ(wide.breaks[k].x_m, narrow.breaks[k].x_m) << k;
    }
    EXPECT_EQ(wide.tpa.metrics.hardness_n, narrow.tpa.metrics.hardness_n);
  }
  EXPECT_TRUE(dem::UseWideLanes());
}

// Switching the thread count between steps (one-thread stretches rebuild the contact list and
// break bonds behind the partition's back) still gives the one-thread bits.
TEST(TpaSimulation, ChangingThreadsMidRunKeepsEveryBit) {
  SimulationConfig config = QuickTpa();
  config.tpa.strain = 0.25;
  config.tpa.plate_speed_m_s = 0.4;
  dem::TpaSetup serial, mixed;
  std::string error;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &serial, &error)) << error;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &mixed, &error)) << error;
  const double dt = serial.world->params().time_step_s;
  const int bonds0 = serial.world->bonds().size();
  for (int segment = 0; segment < 6; ++segment) {
    mixed.world->SetThreads(segment % 2 == 0 ? 1 : 3);
    for (int k = 0; k < 2500; ++k) {
      double z = 0.0, vz = 0.0;
      serial.profile.At(serial.world->time_s() + dt, &z, &vz);
      for (dem::TpaSetup* s : {&serial, &mixed}) {
        s->plates.top_z_m = z;
        s->plates.top_vz_m_s = vz;
        s->world->Step(s->plates);
      }
    }
  }
  EXPECT_GT(serial.world->neighbor_builds(), 3);
  EXPECT_LT(serial.world->bonds().size(), bonds0) << "the comparison needs bonds that fail";
  const dem::ParticleArrays& a = serial.world->particles();
  const dem::ParticleArrays& b = mixed.world->particles();
  for (int k = 0; k < a.size(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    ASSERT_EQ(a.x[u], b.x[u]) << k;
    ASSERT_EQ(a.vz[u], b.vz[u]) << k;
    ASSERT_EQ(a.wx[u], b.wx[u]) << k;
  }
  EXPECT_EQ(serial.world->bonds().size(), mixed.world->bonds().size());
  EXPECT_EQ(serial.world->top_plate_force_z_n(), mixed.world->top_plate_force_z_n());
}

// The step works on the particle rows and leaves its damping and second half kick pending
// (dem_world.h); the columns are refreshed when read and copied back when the mutable accessor
// may have changed them. Reading them (const), touching them (mutable) and the thread count
// must all leave the run's bits alone, with local damping, gravity, rolling resistance and
// bonds that fail.
TEST(TpaSimulation, ReadingOrTouchingTheParticlesBetweenStepsKeepsEveryBit) {
  SimulationConfig config = QuickTpa();
  config.tpa.strain = 0.25;
  config.tpa.plate_speed_m_s = 0.4;
  config.numerics.local_damping = 0.2;
  config.numerics.gravity_m_s2 = 9.81;
  config.particle.friction_rolling = 0.05;
  for (const int threads : {1, 3}) {
    config.numerics.threads = threads;
    dem::TpaSetup quiet, busy;
    std::string error;
    ASSERT_TRUE(dem::BuildTpaSetup(config, &quiet, &error)) << error;
    ASSERT_TRUE(dem::BuildTpaSetup(config, &busy, &error)) << error;
    const double dt = quiet.world->params().time_step_s;
    const int bonds0 = quiet.world->bonds().size();
    double energy_seen = 0.0;
    for (int k = 1; k <= 9000; ++k) {
      double z = 0.0, vz = 0.0;
      quiet.profile.At(quiet.world->time_s() + dt, &z, &vz);
      for (dem::TpaSetup* s : {&quiet, &busy}) {
        s->plates.top_z_m = z;
        s->plates.top_vz_m_s = vz;
        s->world->Step(s->plates);
      }
      if (k % 7 == 0) energy_seen += std::as_const(*busy.world).KineticEnergy();
      if (k % 13 == 0) {
        dem::ParticleArrays& p = busy.world->particles();  // mutable: copied back before the next step
        p.SetVelocity(0, p.Velocity(0));
      }
    }
    EXPECT_GT(energy_seen, 0.0);
    EXPECT_LT(quiet.world->bonds().size(), bonds0) << "the comparison needs bonds that fail";
    EXPECT_GT(busy.world->neighbor_builds(), 2) << "the comparison needs rebuilds (they read the position columns)";
    const dem::ParticleArrays& a = std::as_const(*quiet.world).particles();
    const dem::ParticleArrays& b = std::as_const(*busy.world).particles();
    for (int k = 0; k < a.size(); ++k) {
      const auto u = static_cast<std::size_t>(k);
      ASSERT_EQ(a.x[u], b.x[u]) << k;
      ASSERT_EQ(a.z[u], b.z[u]) << k;
      ASSERT_EQ(a.vx[u], b.vx[u]) << k;
      ASSERT_EQ(a.vz[u], b.vz[u]) << k;
      ASSERT_EQ(a.wy[u], b.wy[u]) << k;
      ASSERT_EQ(a.fz[u], b.fz[u]) << k;
      ASSERT_EQ(a.tx[u], b.tx[u]) << k;
    }
    EXPECT_EQ(quiet.world->KineticEnergy(), busy.world->KineticEnergy());
    EXPECT_EQ(quiet.world->top_plate_force_z_n(), busy.world->top_plate_force_z_n());
  }
}

// A velocity set between steps is the one the next step starts from: the kick that was pending
// is finished first (on the columns the mutable accessor returns), and the new velocity is not
// overwritten by it. On one thread and on three.
TEST(TpaSimulation, AVelocitySetBetweenStepsIsUsed) {
  SimulationConfig config = QuickTpa();
  config.numerics.local_damping = 0.2;
  config.tpa.plate_speed_m_s = 0.4;
  for (const int threads : {1, 3}) {
    config.numerics.threads = threads;
    dem::TpaSetup setup;
    std::string error;
    ASSERT_TRUE(dem::BuildTpaSetup(config, &setup, &error)) << error;
    const double dt = setup.world->params().time_step_s;
    // Push the plate into the pellet so the particle has a force to be kicked with.
    for (int k = 0; k < 4000; ++k) {
      setup.plates.top_z_m -= 0.4 * dt;
      setup.plates.top_vz_m_s = -0.4;
      setup.world->Step(setup.plates);
    }
    dem::ParticleArrays& p = setup.world->particles();
    int q = 0;  // the particle with the largest force along x
    for (int k = 1; k < p.size(); ++k)
      if (std::abs(p.fx[static_cast<std::size_t>(k)]) > std::abs(p.fx[static_cast<std::size_t>(q)])) q = k;
    const auto u = static_cast<std::size_t>(q);
    const double x0 = p.x[u], fx = p.fx[u];
    ASSERT_NE(fx, 0.0) << "the comparison needs a force";
    const double a = 0.5 * dt * p.inv_mass[u];
    p.SetVelocity(q, {2.0, 0.0, 0.0});
    setup.world->Step(setup.plates);
    EXPECT_EQ(std::as_const(*setup.world).particles().x[u], x0 + dt * (2.0 + a * fx)) << threads << " threads";
  }
}

// The threaded step really splits the pellet (the test above would pass trivially if the
// thread count were ignored), and parts cross: pairs are shared between parts.
TEST(TpaSimulation, ThreadedStepSplitsTheParticles) {
  SimulationConfig config = QuickTpa();
  config.numerics.threads = 3;
  dem::TpaSetup setup;
  std::string error;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &setup, &error)) << error;
  EXPECT_EQ(setup.world->parts(), 1);
  for (int k = 0; k < 10; ++k) setup.world->Step(setup.plates);
  EXPECT_EQ(setup.world->parts(), 3);
}

TEST(TpaSimulation, CurveFollowsTheDoubleCompressionProtocol) {
  SimulationConfig config = QuickTpa();
  config.tpa.wait_s = 1e-3;
  const SimulationResult r = RunTpaSimulation(config);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const double h0 = r.specimen_height_m;
  const double stroke = config.tpa.strain * h0;
  const double ts = stroke / config.tpa.plate_speed_m_s;
  ASSERT_GT(r.curve.size(), 800u);  // 200 samples per stroke by default
  EXPECT_EQ(r.curve.front().time_s, 0.0);
  EXPECT_EQ(r.curve.front().displacement_m, 0.0);
  EXPECT_NEAR(r.curve.back().time_s, 4 * ts + config.tpa.wait_s, 2 * r.time_step_s);
  EXPECT_NEAR(r.curve.back().displacement_m, 0.0, 1e-12);
  double max_disp = 0.0;
  for (const CurveSample& s : r.curve) {
    EXPECT_NEAR(s.gap_m + s.displacement_m, h0, 1e-12);
    max_disp = std::max(max_disp, s.displacement_m);
    // Displacement follows the prescribed plate motion.
    double expected;
    const double t = s.time_s;
    if (t <= ts) expected = config.tpa.plate_speed_m_s * t;
    else if (t <= 2 * ts) expected = stroke - config.tpa.plate_speed_m_s * (t - ts);
    else if (t <= 2 * ts + config.tpa.wait_s) expected = 0.0;
    else if (t <= 3 * ts + config.tpa.wait_s) expected = config.tpa.plate_speed_m_s * (t - 2 * ts - config.tpa.wait_s);
    else expected = stroke - config.tpa.plate_speed_m_s * (t - 3 * ts - config.tpa.wait_s);
    EXPECT_NEAR(s.displacement_m, expected, config.tpa.plate_speed_m_s * 2 * r.time_step_s) << t;
  }
  EXPECT_NEAR(max_disp, stroke, config.tpa.plate_speed_m_s * 2 * r.time_step_s);
  // The pellet carries load in the first compression, bonds break, work is done.
  EXPECT_GT(r.tpa.metrics.hardness_n, config.tpa.trigger_force_n);
  EXPECT_LT(r.bonds_final, r.bonds_initial);
  EXPECT_EQ(r.bonds_initial - r.bonds_final, static_cast<int>(r.breaks.size()));
  EXPECT_GT(r.curve.back().external_work_j, 0.0);
  EXPECT_TRUE(r.tpa.ok) << r.tpa.message;
  EXPECT_GT(r.particle_steps_per_s, 0.0);
  EXPECT_EQ(r.particles, 146);
  // Every break event names an existing pair and a time inside the run.
  for (const BreakEvent& b : r.breaks) {
    EXPECT_LT(b.particle_a, b.particle_b);
    EXPECT_GE(b.time_s, 0.0);
    EXPECT_LE(b.time_s, r.curve.back().time_s);
  }
}

// With a factor of 1 the driver is the profile at step x dt, bit for bit, for exactly the
// steps the fixed-count loop took (ceil(T / dt)).
TEST(PlateDriver, AtFactorOneItIsTheProfileAtStepTimesDt) {
  const dem::PlateProfile profile{1e-3, 3e-4, 0.1, 1e-3};
  const double dt = 1.1e-6;
  dem::PlateDriver driver(profile, dt, 1.0, 1e-5);
  EXPECT_FALSE(driver.needs_specimen_top());
  dem::PlateState plates;
  std::int64_t steps = 0;
  while (!driver.finished()) {
    driver.Advance(0.0, &plates);  // the specimen top is never read at factor 1
    ++steps;
    double z = 0.0, vz = 0.0;
    profile.At(static_cast<double>(steps) * dt, &z, &vz);
    ASSERT_EQ(plates.top_z_m, z) << steps;
    ASSERT_EQ(plates.top_vz_m_s, vz) << steps;
  }
  EXPECT_EQ(steps, static_cast<std::int64_t>(std::ceil(profile.total_time_s() / dt - 1e-9)));
  EXPECT_EQ(driver.fast_steps(), 0);
}

// Faster only where clear: with the specimen's top half a stroke below the start, the plate
// moves at the test speed wherever it is within the clearance of that top, 8 times faster
// above it, and waits its whole wait; the saved steps are those of the clear travel.
TEST(PlateDriver, TravelsFasterOnlyWhereClearAndKeepsTheWait) {
  const dem::PlateProfile profile{1e-3, 4e-4, 0.1, 1e-3};
  const double dt = 1e-6, factor = 8.0, clearance = 5e-5;
  const double top = profile.start_z_m - 0.5 * profile.stroke_m;
  dem::PlateDriver driver(profile, dt, factor, clearance);
  ASSERT_TRUE(driver.needs_specimen_top());
  dem::PlateState plates;
  plates.top_z_m = profile.start_z_m;
  std::int64_t steps = 0, waiting = 0, fast = 0;
  while (!driver.finished()) {
    const double z_before = plates.top_z_m;
    driver.Advance(top, &plates);
    ++steps;
    const double speed = std::abs(plates.top_vz_m_s);
    if (speed == 0.0) ++waiting;
    if (speed > profile.speed_m_s) {
      ++fast;
      EXPECT_DOUBLE_EQ(speed, factor * profile.speed_m_s);
      EXPECT_GT(std::min(z_before, plates.top_z_m) - top, clearance) << steps;
    } else if (speed > 0.0) {
      EXPECT_DOUBLE_EQ(speed, profile.speed_m_s);
    }
    ASSERT_LT(steps, 10'000'000);
  }
  EXPECT_EQ(fast, driver.fast_steps());
  EXPECT_NEAR(static_cast<double>(waiting), profile.wait_s / dt, 2.0);
  EXPECT_GE(driver.profile_time_s(), profile.total_time_s() - dt);
  // Clear travel: above top + clearance, i.e. the upper (0.5 stroke - clearance) of each of the
  // four strokes.
  const double clear_time = 4.0 * (0.5 * profile.stroke_m - clearance) / profile.speed_m_s;
  const double expected = (profile.total_time_s() - clear_time) / dt + clear_time / (factor * dt);
  EXPECT_NEAR(static_cast<double>(steps), expected, 4.0 * factor);
}

// The automatic time step is converged: halving the safety factor leaves the hardness of
// the reference pellet unchanged (short stroke: the peak comes at ~1.6 % strain).
TEST(TpaSimulation, HardnessIsConvergedInTheTimeStep) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.tpa.strain = 0.03;
  // Forces averaged over the same window as in a full 30 % stroke (200 samples per stroke).
  config.tpa.sampling_interval_s = 0.30 * 6.8e-3 / 200.0 / config.tpa.plate_speed_m_s;
  const SimulationResult coarse = RunTpaSimulation(config);
  config.numerics.safety_factor *= 0.5;
  const SimulationResult fine = RunTpaSimulation(config);
  ASSERT_EQ(coarse.status, RunStatus::kCompleted) << coarse.message;
  ASSERT_EQ(fine.status, RunStatus::kCompleted) << fine.message;
  EXPECT_NEAR(fine.time_step_s, 0.5 * coarse.time_step_s, 1e-12 * coarse.time_step_s);
  EXPECT_NEAR(coarse.tpa.metrics.hardness_n, fine.tpa.metrics.hardness_n,
              0.01 * fine.tpa.metrics.hardness_n);
}

TEST(TpaSimulation, CancellationStopsTheRun) {
  int polls = 0;
  RunCallbacks callbacks;
  callbacks.should_cancel = [&] { return ++polls >= 3; };
  const SimulationResult r = RunTpaSimulation(QuickTpa(), callbacks);
  EXPECT_EQ(r.status, RunStatus::kCancelled);
  EXPECT_EQ(polls, 3);
  EXPECT_LT(r.steps, 5000);
}

TEST(TpaSimulation, ProgressIsMonotonicAndBounded) {
  std::vector<double> progress;
  RunCallbacks callbacks;
  callbacks.on_progress = [&](double f) { progress.push_back(f); };
  SimulationConfig config = QuickTpa();
  config.tpa.strain = 0.03;
  const SimulationResult r = RunTpaSimulation(config, callbacks);
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  ASSERT_FALSE(progress.empty());
  EXPECT_LE(progress.size(), 101u);
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);
}

TEST(TpaSimulation, ExcessiveTimeStepIsReportedUnstable) {
  SimulationConfig config = QuickTpa();
  config.numerics.time_step_s = 5e-6;  // ~10x the contact limit
  const SimulationResult r = RunTpaSimulation(config);
  EXPECT_EQ(r.status, RunStatus::kUnstable) << r.message;
  EXPECT_NE(r.message.find("unstable"), std::string::npos);
}

// Quasi-static evidence of real runs (docs/model.md §3.4). A 1 % stroke stays below the
// failure strain (~1.6 %), so there is no brittle fragment release: at the default 0.025 m/s the
// run passes in every segment (the peak is the end of the stroke, so after_peak may be empty),
// at 1 m/s it fails, and the reason names the quantity.
SimulationConfig ElasticTpa(double plate_speed_m_s) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  // A packing whose bonds all survive the 1 % stroke (checked below): on some carved packings
  // a weakly held mantle sphere at an end face breaks off, and its release is a burst that no
  // plate speed removes (seed 1: imbalance 2.8 % at 25 mm/s, 2.0 % at 12.5 mm/s).
  config.pellet.seed = 2;
  config.tpa.strain = 0.01;
  config.tpa.plate_speed_m_s = plate_speed_m_s;
  return config;
}

TEST(QuasiStaticRun, SlowPlateIsQuasiStaticInEverySegment) {
  const SimulationResult r = RunTpaSimulation(ElasticTpa(0.025));
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  ASSERT_EQ(r.bonds_final, r.bonds_initial) << "the premise: an elastic stroke";
  const QuasiStaticEvidence& q = r.quasi_static;
  EXPECT_GT(q.before_peak.samples, 50);
  EXPECT_GT(q.second_compression.samples, 50) << "the second stroke is evaluated";
  // The peak of the downstroke (a 1 % stroke may carry its largest force into the upstroke).
  EXPECT_NEAR(q.before_peak.peak_force_n, r.tpa.metrics.hardness_raw_n, 0.01 * r.tpa.metrics.hardness_raw_n);
  const QuasiStaticVerdict v = CheckQuasiStatic(q);
  EXPECT_TRUE(v.pass) << v.reason;
}

TEST(QuasiStaticRun, FastPlateFailsAndTheReasonSaysWhy) {
  const SimulationResult r = RunTpaSimulation(ElasticTpa(1.0));
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const QuasiStaticVerdict v = CheckQuasiStatic(r.quasi_static);
  EXPECT_FALSE(v.pass);
  // 40x the slow plate: the inertial number of the loading branch alone is over the limit.
  EXPECT_GT(r.quasi_static.before_peak.inertial_number, 1e-3);
  EXPECT_EQ(v.reason.rfind("inertial number ", 0), 0u) << v.reason;
  EXPECT_NE(v.reason.find("> 0.001 in the first compression before the peak"), std::string::npos) << v.reason;
}

// Through failure: the evidence of a run is EvaluateQuasiStatic of its curve, the post-peak
// segment and the second stroke carry load, and the whole-test maxima cover every segment.
// A pellet at the paper campaign's calibration strength (peak ~15 N) keeps
// enough of itself to meet the plate again; 0.5 m/s keeps the run short.
TEST(QuasiStaticRun, EvidenceCoversFailureAndTheSecondCompression) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.bond = ToBondParameters({1.9e9, 0.72e6, 1.09}, config.bond);
  config.tpa.strain = 0.15;
  config.tpa.plate_speed_m_s = 0.5;
  const SimulationResult r = RunTpaSimulation(config);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const QuasiStaticEvidence& q = r.quasi_static;
  const QuasiStaticEvidence again =
      EvaluateQuasiStatic(r.curve, QuasiStaticInputsOf(config, r.specimen_height_m, r.mean_particle_radius_m));
  for (const QuasiStaticSegmentInfo& info : QuasiStaticSegmentTable()) {
    EXPECT_EQ((q.*info.field).samples, (again.*info.field).samples) << info.name;
    EXPECT_EQ((q.*info.field).kinetic_to_work_max, (again.*info.field).kinetic_to_work_max) << info.name;
  }
  ASSERT_GT(q.before_peak.samples, 0);
  ASSERT_GT(q.after_peak.samples, 0) << "the pellet fails within the stroke";
  ASSERT_GT(q.second_compression.samples, 0);
  EXPECT_GT(r.tpa.metrics.area2_j, 0.0) << "the same second contact as the TPA analysis";
  EXPECT_EQ(q.after_peak.reference_force_n, q.before_peak.peak_force_n);
  EXPECT_LE(q.after_peak.peak_force_n, q.before_peak.peak_force_n);
  EXPECT_LT(q.second_compression.peak_force_n, q.before_peak.peak_force_n) << "the crushed pellet is weaker";
  EXPECT_GE(q.after_peak.inertial_number, q.before_peak.inertial_number);
  for (const QuasiStaticSegmentInfo& info : QuasiStaticSegmentTable()) {
    const QuasiStaticSegment& s = q.*info.field;
    EXPECT_LE(s.kinetic_to_work_max, q.kinetic_to_work_max) << info.name;
    EXPECT_LE(s.force_imbalance_max, q.force_imbalance_max) << info.name;
    EXPECT_LE(s.inertial_number, q.inertial_number_max) << info.name;
    EXPECT_LE(s.kinetic_to_work_mean, s.kinetic_to_work_max) << info.name;
  }
  RecordProperty("quasi_static_verdict", CheckQuasiStatic(q).reason);
}

// Elastic bonds give a crushed pellet its height back; yielding bonds keep it crushed
// (docs/model.md §2.13). One packing, 30 % strain, gravity holding the pellet on the plate
// during the wait: the elastic 8 % calibration of the paper campaign recovers most of its
// 2 mm compression (D2 about 1.9 mm), the same pellet with bonds 100 times stiffer that yield
// at 170 kPa recovers about 0.1 mm, at a hardness of the same size.
// The sample pellet crushed by 30 %, with gravity holding it on the plate during the wait.
SimulationConfig CrushingTpa(const CalibrationFactors& bond) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.tpa.strain = 0.30;
  config.tpa.plate_speed_m_s = 0.05;
  config.numerics.mass_scaling = 100.0;
  config.numerics.gravity_m_s2 = 9.81;
  config.bond = ToBondParameters(bond, config.bond);
  return config;
}

// A whole run: the first downstroke is the same to the last bit (the plate is in contact
// throughout it), first-cycle work within 1e-3 (its upstroke is sampled differently once the
// plate is clear, and there the pellet may rock on the stationary plate), the curve's profile clock ends where the profile does, the second bite is
// found and segmented, and the run takes fewer steps. Yielding bonds keep the crushed pellet low, so the
// plate travels clear of it for most of the two middle strokes.
TEST(TpaSimulation, FasterClearTravelKeepsTheFirstBiteAndSavesSteps) {
  SimulationConfig config = CrushingTpa({1.74e11, 0.85e6, 1.07});
  config.bond.yield_ratio = 0.2;
  const SimulationResult nominal = RunTpaSimulation(config);
  config.tpa.clear_speed_factor = 8.0;
  const SimulationResult fast = RunTpaSimulation(config);
  ASSERT_EQ(nominal.status, RunStatus::kCompleted) << nominal.message;
  ASSERT_EQ(fast.status, RunStatus::kCompleted) << fast.message;
  EXPECT_EQ(fast.tpa.metrics.hardness_n, nominal.tpa.metrics.hardness_n);
  EXPECT_EQ(fast.tpa.metrics.d1_m, nominal.tpa.metrics.d1_m);
  EXPECT_EQ(fast.tpa.metrics.work_first_compression_j, nominal.tpa.metrics.work_first_compression_j);
  EXPECT_NEAR(fast.tpa.metrics.area1_j, nominal.tpa.metrics.area1_j, 1e-3 * nominal.tpa.metrics.area1_j);
  EXPECT_LT(static_cast<double>(fast.steps), 0.6 * static_cast<double>(nominal.steps));
  for (const SimulationResult* r : {&nominal, &fast}) {
    const double total = 4.0 * config.tpa.strain * r->specimen_height_m / config.tpa.plate_speed_m_s;
    EXPECT_NEAR(r->curve.back().profile_time_s, total, 8.0 * r->time_step_s);
    EXPECT_NEAR(r->curve.back().displacement_m, 0.0, 8.0 * config.tpa.plate_speed_m_s * r->time_step_s);
    EXPECT_GT(r->quasi_static.second_compression.samples, 0);
    EXPECT_GT(r->tpa.metrics.springiness_m, 0.0);
    EXPECT_TRUE(r->tpa.ok) << r->tpa.message;
    for (std::size_t k = 1; k < r->curve.size(); ++k) {
      ASSERT_GT(r->curve[k].profile_time_s, r->curve[k - 1].profile_time_s) << k;
      ASSERT_GE(r->curve[k].profile_time_s, r->curve[k].time_s) << k;
    }
  }
  EXPECT_LT(fast.curve.back().time_s, 0.6 * nominal.curve.back().time_s);
  EXPECT_EQ(nominal.curve.back().time_s, nominal.curve.back().profile_time_s);
}

// A creeping pellet (docs/model.md §2.17) recovers between the bites for as long as the
// instrument's protocol takes, whatever the simulation's shortcuts: the Kelvin elements follow
// the profile clock, so crossing the gap between the strokes 8 times faster leaves springiness
// where it is, while the delayed recovery itself adds about 30 % to it. Soft, softening grains (the
// wet pellets' model, experiments/paper/probe14.toml) make the runs short.
// The wet pellets' model on packing 8001: soft, high-friction grains and softening bonds with a
// residual strength (experiments/paper/campaign_fast.toml), at the campaign's loading rate.
SimulationConfig SoftGrainPellet(double youngs_modulus_pa, double stiffness_n_m3, double stress_pa, double radius_scale,
                                 double hardening_ratio, double residual_ratio) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.pellet.seed = 8001;
  config.particle.youngs_modulus_pa = youngs_modulus_pa;
  config.particle.friction_sliding = 0.8;
  config.bond = ToBondParameters({stiffness_n_m3, stress_pa, radius_scale}, config.bond);
  config.bond.yield_ratio = 0.3;
  config.bond.hardening_ratio = hardening_ratio;
  config.bond.residual_ratio = residual_ratio;
  config.tpa.plate_speed_m_s = 6.25e-3;
  config.numerics.mass_scaling = 100.0;
  config.numerics.gravity_m_s2 = 9.81;
  config.analysis.averaging_window_s = 6.4e-3;
  config.tpa.clear_speed_factor = 8.0;
  return config;
}

TEST(TpaSimulation, CreepingBondsRecoverOnTheProtocolClock) {
  SimulationConfig config = SoftGrainPellet(0.3e9, 7.5e9, 0.50e6, 0.882, -0.276, 0.07);
  const SimulationResult plain = RunTpaSimulation(config);
  config.bond.creep_ratio = 10.0;
  config.bond.creep_time_s = 1.0;  // instrument seconds, its stroke's length: the recovery is
                                   // still under way when the second bite begins
  const SimulationResult fast = RunTpaSimulation(config);
  config.tpa.clear_speed_factor = 1.0;
  const SimulationResult nominal = RunTpaSimulation(config);
  for (const SimulationResult* r : {&plain, &fast, &nominal}) {
    ASSERT_EQ(r->status, RunStatus::kCompleted) << r->message;
    ASSERT_TRUE(r->tpa.ok) << r->tpa.message;
  }
  const double s_plain = plain.tpa.metrics.springiness_m, s_fast = fast.tpa.metrics.springiness_m,
               s_nominal = nominal.tpa.metrics.springiness_m;
  EXPECT_GT(s_nominal, 1.2 * s_plain) << "the delayed recovery shows in the second bite";
  EXPECT_NEAR(s_fast, s_nominal, 0.01 * s_nominal) << "the faster travel between the strokes keeps the recovery time";
  EXPECT_LT(static_cast<double>(fast.steps), 0.7 * static_cast<double>(nominal.steps));
  // The first bite is in contact throughout: the same bits whatever the travel between strokes.
  EXPECT_EQ(fast.tpa.metrics.hardness_n, nominal.tpa.metrics.hardness_n);
}

// Scaling the grains' rotational inertia (numerics.rotational_inertia_scaling) changes only how
// fast they would spin, not what holds them in equilibrium: on a soft-grain pellet whose step is
// set by a grain's rotation against its bonds, beta = 4 keeps the quasi-static first bite (its
// hardness to 0.5 %, its work to 2 %) in about 0.55 x the steps (docs/dem.md).
TEST(TpaSimulation, ScaledRotationalInertiaKeepsTheQuasiStaticFirstBiteInFewerSteps) {
  SimulationConfig config = SoftGrainPellet(0.85e9, 2.1e10, 1.18e6, 0.883, -0.344, 0.034);
  const SimulationResult plain = RunTpaSimulation(config);
  config.numerics.rotational_inertia_scaling = 4.0;
  const SimulationResult heavy = RunTpaSimulation(config);
  for (const SimulationResult* r : {&plain, &heavy}) {
    ASSERT_EQ(r->status, RunStatus::kCompleted) << r->message;
    ASSERT_TRUE(r->tpa.ok) << r->tpa.message;
    EXPECT_TRUE(r->quasi_static_verdict.pass) << r->quasi_static_verdict.reason;
  }
  EXPECT_NEAR(heavy.tpa.metrics.hardness_n, plain.tpa.metrics.hardness_n, 0.005 * plain.tpa.metrics.hardness_n);
  EXPECT_NEAR(heavy.tpa.metrics.work_first_compression_j, plain.tpa.metrics.work_first_compression_j,
              0.02 * plain.tpa.metrics.work_first_compression_j);
  EXPECT_LT(static_cast<double>(heavy.steps), 0.6 * static_cast<double>(plain.steps));
  EXPECT_GT(heavy.time_step_s, 1.7 * plain.time_step_s);
  EXPECT_EQ(plain.time_step_limit, "bond_rotation");  // a grain turning against its bonds' shear springs
  EXPECT_EQ(heavy.time_step_limit, "bond_translation");
}

// The retardation time is given on the instrument's clock and replayed faster by the plate's
// speed-up (docs/model.md §2.17); one so short that the Kelvin element would close more than a
// tenth of its gap in a step is refused, naming the field, before any step is taken.
TEST(TpaSetup, CreepTimeIsOnTheInstrumentsClockAndTooShortAOneIsRefused) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.bond.creep_ratio = 2.0;
  config.bond.creep_time_s = 0.5;
  config.tpa.plate_speed_m_s = 0.025;
  config.tpa.instrument_speed_m_s = 0.002;
  const dem::WorldParams params = dem::MakeWorldParams(config, 4e-4);
  EXPECT_DOUBLE_EQ(params.bond.creep_time_s, 0.5 * 0.002 / 0.025);
  EXPECT_EQ(params.bond.creep_ratio, 2.0);
  config.bond.creep_time_s = 1e-6;  // 80 ns on the simulation's clock, under one time step
  const SimulationResult r = RunTpaSimulation(config);
  EXPECT_EQ(r.status, RunStatus::kInvalidConfig);
  EXPECT_NE(r.message.find("bond.creep_time_s = 1e-06 is too short"), std::string::npos) << r.message;
  EXPECT_EQ(r.steps, 0);
}

// The fixed plate's force is tared with the pellet resting on it, as an instrument zeroes its
// load cell: the weight tared off is the pellet's mass-scaled weight, and once the moving plate
// has left the crushed pellet the fixed plate reads zero (not the 0.03 N weight, which is a
// tenth of a soft pellet's second bite and read as a force imbalance between the plates).
TEST(TpaSimulation, TheFixedPlateIsTaredWithThePelletOnIt) {
  SimulationConfig config = CrushingTpa({1.74e11, 0.85e6, 1.07});
  config.bond.yield_ratio = 0.2;
  config.tpa.wait_s = 0.03;  // the pellet, which this fast plate sets hopping, settles in the wait
  const SimulationResult r = RunTpaSimulation(config);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const double radius = r.mean_particle_radius_m;
  const double sphere_mass = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius *
                             config.particle.density_kg_m3 * config.numerics.mass_scaling;
  EXPECT_NEAR(r.specimen_weight_n, r.particles * sphere_mass * 9.81, 1e-9 * r.specimen_weight_n)
      << "the sample pellet is monodisperse";
  ASSERT_GT(r.specimen_weight_n, 0.02);
  const double stroke_time = config.tpa.strain * r.specimen_height_m / config.tpa.plate_speed_m_s;
  // The second half of the wait: the plate is clear and the pellet rests on the fixed plate,
  // still rocking a little. Its mean reading is zero, not the weight.
  double sum = 0.0;
  int clear = 0;
  for (const CurveSample& c : r.curve) {
    if (!c.regular || c.profile_time_s < 2.0 * stroke_time + 0.015 || c.profile_time_s > 2.0 * stroke_time + 0.03)
      continue;
    ASSERT_EQ(c.force_moving_n, 0.0) << "t = " << c.time_s;
    sum += c.force_fixed_n;
    ++clear;
  }
  ASSERT_GT(clear, 50);
  EXPECT_LT(std::abs(sum / clear), 0.05 * r.specimen_weight_n);
}

// The second bite of a crushed pellet spans a few regular samples; it is sampled twenty times
// more densely while the moving plate touches the specimen, so its length and area no longer
// depend on the sampling: springiness and gumminess at the default sampling agree with a curve
// sampled five times more finely everywhere. The regular grid is kept as it was.
TEST(TpaSimulation, TheSecondBiteIsResolvedWhateverTheSampling) {
  SimulationConfig config = CrushingTpa({1.74e11, 0.85e6, 1.07});
  config.bond.yield_ratio = 0.2;
  const SimulationResult coarse = RunTpaSimulation(config);
  const double stroke_time = config.tpa.strain * coarse.specimen_height_m / config.tpa.plate_speed_m_s;
  config.tpa.sampling_interval_s = stroke_time / 1000.0;
  const SimulationResult fine = RunTpaSimulation(config);
  ASSERT_EQ(coarse.status, RunStatus::kCompleted) << coarse.message;
  ASSERT_EQ(fine.status, RunStatus::kCompleted) << fine.message;
  const TpaMetrics& a = coarse.tpa.metrics;
  const TpaMetrics& b = fine.tpa.metrics;
  ASSERT_GT(a.springiness_m, 0.0);
  EXPECT_NEAR(a.springiness_m, b.springiness_m, 0.03 * b.springiness_m);
  EXPECT_NEAR(a.gumminess_n, b.gumminess_n, 0.03 * b.gumminess_n);
  EXPECT_NEAR(a.area1_j, b.area1_j, 0.005 * b.area1_j);
  // Where the extra samples are: only in the second cycle, with the moving plate touching.
  int dense = 0, regular = 0;
  for (const CurveSample& c : coarse.curve) {
    if (c.regular) {
      ++regular;
      continue;
    }
    ++dense;
    EXPECT_GT(c.profile_time_s, 2.0 * stroke_time + config.tpa.wait_s);
    EXPECT_NE(c.force_moving_n, 0.0);
  }
  EXPECT_GT(dense, 20);
  EXPECT_NEAR(regular, 801, 1) << "200 regular samples per stroke, the start and the last step";
}

TEST(TpaSimulation, YieldingBondsKeepTheCrushedPelletCrushed) {
  const SimulationConfig elastic = CrushingTpa({1.74e9, 0.91e6, 1.07});
  SimulationConfig plastic = elastic;
  plastic.bond = ToBondParameters({1.74e11, 0.85e6, 1.07}, plastic.bond);
  plastic.bond.yield_ratio = 0.2;
  const SimulationResult e = RunTpaSimulation(elastic);
  const SimulationResult p = RunTpaSimulation(plastic);
  ASSERT_EQ(e.status, RunStatus::kCompleted) << e.message;
  ASSERT_EQ(p.status, RunStatus::kCompleted) << p.message;
  EXPECT_GT(e.tpa.metrics.springiness_m, 1.0e-3) << "elastic bonds spring back";
  EXPECT_LT(p.tpa.metrics.springiness_m, 0.3e-3) << "yielding bonds keep the set";
  EXPECT_LT(p.tpa.metrics.springiness_m, 0.15 * e.tpa.metrics.springiness_m);
  EXPECT_GT(p.tpa.metrics.hardness_n, 0.5 * e.tpa.metrics.hardness_n);
  EXPECT_EQ(p.bonds_final, p.bonds_initial) << "sigma_y = 0.2 sigma_c: bonds yield, none breaks";
}

// Hardening bonds (docs/model.md §2.14) make the crushed pellet's force keep rising: on the same
// packing the first bite ends at a higher force for the work done (hardness / first-cycle work,
// the curve's shape), and the pellet still keeps its set. A perfectly plastic pellet's force
// levels off once its bonds yield (0.65-0.68 1/mm on fresh packings against the measured 0.73).
TEST(TpaSimulation, HardeningBondsMakeTheFirstBiteRiseLater) {
  SimulationConfig plastic = CrushingTpa({1.74e11, 0.85e6, 1.07});
  plastic.bond.yield_ratio = 0.2;
  SimulationConfig hardening = plastic;
  hardening.bond.hardening_ratio = 0.3;
  const SimulationResult p = RunTpaSimulation(plastic);
  const SimulationResult h = RunTpaSimulation(hardening);
  ASSERT_EQ(p.status, RunStatus::kCompleted) << p.message;
  ASSERT_EQ(h.status, RunStatus::kCompleted) << h.message;
  const auto shape = [](const SimulationResult& r) { return r.tpa.metrics.hardness_n / r.tpa.metrics.area1_j; };
  EXPECT_GT(shape(h), shape(p) + 0.03e3) << "H/W in 1/m: " << shape(p) << " -> " << shape(h);
  EXPECT_GT(h.tpa.metrics.hardness_n, 1.1 * p.tpa.metrics.hardness_n) << "the caps grow as the bonds flow";
  EXPECT_LT(h.tpa.metrics.springiness_m, 0.3e-3) << "a hardening bond still keeps its set";
}

}  // namespace
}  // namespace pelletcal::core::testing
