// Hertz-Mindlin contact law against closed-form results: static Hertz force, head-on
// contact duration, restitution, Coulomb limit and Mindlin stiffness, energy conservation
// without damping, a particle at rest on a plate, and the multi-lane kernels against the
// scalar ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "contact_laws.h"
#include "dem_test_support.h"
#include "dem_world.h"
#include "pelletcal/base/random.h"
#include "simd.h"

namespace pelletcal::core::testing {
namespace {

constexpr double kRadius = 0.4e-3;

TEST(HertzContact, StaticPairForceIsFourThirdsEStarSqrtRStarDelta15) {
  const Material feed = Feed(/*restitution=*/0.5);
  const double e_star = 1.0 / (2.0 * (1.0 - 0.09) / 3e9);
  const double r_star = 0.5 * kRadius;
  for (const double ratio : {1e-4, 1e-3, 1e-2, 5e-2}) {
    const double overlap = ratio * kRadius;
    const double d = 2.0 * kRadius - overlap;
    // Along a skew direction, so all three components are exercised.
    const Vec3 n{0.48, -0.6, 0.64};
    dem::DemWorld world(Spheres({{0, 0, 0}, d * n}, kRadius), Params(feed, Steel(), 1e-8));
    world.Initialize(NoPlates());
    const double expected = (4.0 / 3.0) * e_star * std::sqrt(r_star) * std::pow(overlap, 1.5);
    const Vec3 f_j = world.particles().Force(1);
    const Vec3 f_i = world.particles().Force(0);
    EXPECT_NEAR(dem::Dot(f_j, n), expected, 1e-12 * expected) << "overlap ratio " << ratio;
    EXPECT_NEAR(dem::Norm(f_j - dem::Dot(f_j, n) * n), 0.0, 1e-12 * expected);
    EXPECT_NEAR(dem::Norm(f_i + f_j), 0.0, 1e-14 * expected);
  }
}

TEST(HertzContact, StaticPlateForceUsesParticleRadiusAndBothMaterials) {
  const Material feed = Feed(0.5);
  const Material steel = Steel(0.5);
  const double e_star = 1.0 / ((1.0 - 0.09) / 3e9 + (1.0 - 0.09) / 210e9);
  for (const double ratio : {1e-3, 1e-2}) {
    const double overlap = ratio * kRadius;
    dem::DemWorld world(Spheres({{0, 0, kRadius - overlap}}, kRadius), Params(feed, steel, 1e-8));
    world.Initialize(BottomPlate());
    const double expected = (4.0 / 3.0) * e_star * std::sqrt(kRadius) * std::pow(overlap, 1.5);
    EXPECT_NEAR(world.particles().fz[0], expected, 1e-12 * expected);
    EXPECT_NEAR(world.bottom_plate_force_z_n(), -expected, 1e-12 * expected);
  }
}

struct Collision {
  double contact_time_s = 0.0;
  double rebound_ratio = 0.0;   // |separation speed| / |approach speed|
};

// Two equal spheres approaching head-on (pair) or one sphere onto the bottom plate, from
// just outside contact until they separate. The start and end of contact are located by
// linear interpolation of the overlap between steps.
Collision Collide(bool plate, double v_rel, const Material& particle, const Material& wall,
                  double dt) {
  const double gap = 5.0 * v_rel * dt;
  dem::ParticleArrays p =
      plate ? Spheres({{0, 0, kRadius + gap}}, kRadius)
            : Spheres({{-kRadius - 0.5 * gap, 0, 0}, {kRadius + 0.5 * gap, 0, 0}}, kRadius);
  if (plate) {
    p.SetVelocity(0, {0, 0, -v_rel});
  } else {
    p.SetVelocity(0, {0.5 * v_rel, 0, 0});
    p.SetVelocity(1, {-0.5 * v_rel, 0, 0});
  }
  dem::DemWorld world(std::move(p), Params(particle, wall, dt));
  const dem::PlateState plates = plate ? BottomPlate() : NoPlates();
  world.Initialize(plates);
  auto overlap = [&] {
    const dem::ParticleArrays& q = world.particles();
    return plate ? kRadius - q.z[0] : 2.0 * kRadius - (q.x[1] - q.x[0]);
  };
  double t_start = -1.0, t_end = -1.0;
  double previous = overlap();
  for (int step = 0; step < 10000000 && t_end < 0.0; ++step) {
    world.Step(plates);
    const double now = overlap();
    const double t = world.time_s();
    if (t_start < 0.0 && now > 0.0) t_start = t - dt * now / (now - previous);
    if (t_start >= 0.0 && now <= 0.0 && previous > 0.0) t_end = t - dt * now / (now - previous);
    previous = now;
  }
  const dem::ParticleArrays& q = world.particles();
  Collision c;
  c.contact_time_s = t_end - t_start;
  c.rebound_ratio = plate ? q.vz[0] / v_rel : (q.vx[1] - q.vx[0]) / v_rel;
  return c;
}

double HertzDuration(double m_eff, double r_eff, double e_star, double v) {
  // t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5) (Johnson, Contact Mechanics, 11.2)
  return 2.87 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2);
}

TEST(HertzContact, HeadOnContactDurationMatchesHertzTheory) {
  const double e_star = 1.0 / (2.0 * (1.0 - 0.09) / 3e9);
  const double m = SphereMass(kRadius, 860.0);
  for (const double v : {0.01, 0.1, 1.0}) {
    const double t_c = HertzDuration(0.5 * m, 0.5 * kRadius, e_star, v);
    const Collision c = Collide(false, v, Feed(1.0), Steel(), t_c / 2000.0);
    EXPECT_NEAR(c.contact_time_s, t_c, 0.01 * t_c) << "v = " << v;
    EXPECT_NEAR(c.rebound_ratio, 1.0, 1e-4) << "v = " << v;
  }
}

TEST(HertzContact, PlateContactDurationMatchesHertzTheory) {
  const double e_star = 1.0 / ((1.0 - 0.09) / 3e9 + (1.0 - 0.09) / 210e9);
  const double m = SphereMass(kRadius, 860.0);
  const double v = 0.1;
  const double t_c = HertzDuration(m, kRadius, e_star, v);
  const Collision c = Collide(true, v, Feed(1.0), Steel(1.0), t_c / 2000.0);
  EXPECT_NEAR(c.contact_time_s, t_c, 0.01 * t_c);
  EXPECT_NEAR(c.rebound_ratio, 1.0, 1e-4);
}

class Restitution : public ::testing::TestWithParam<double> {};

TEST_P(Restitution, PairReboundRatioIsTheConfiguredRestitution) {
  const double e = GetParam();
  const double e_star = 1.0 / (2.0 * (1.0 - 0.09) / 3e9);
  const double m = SphereMass(kRadius, 860.0);
  for (const double v : {0.05, 0.5}) {
    const double t_c = HertzDuration(0.5 * m, 0.5 * kRadius, e_star, v);
    const Collision c = Collide(false, v, Feed(e), Steel(), t_c / 2000.0);
    EXPECT_NEAR(c.rebound_ratio, e, 0.01 * e) << "v = " << v;
  }
}

TEST_P(Restitution, PlateReboundRatioIsThePlateRestitution) {
  const double e = GetParam();
  const double e_star = 1.0 / ((1.0 - 0.09) / 3e9 + (1.0 - 0.09) / 210e9);
  const double m = SphereMass(kRadius, 860.0);
  const double v = 0.2;
  const double t_c = HertzDuration(m, kRadius, e_star, v);
  // The particle's own restitution must not matter for the plate contact.
  const Collision c = Collide(true, v, Feed(0.99), Steel(e), t_c / 2000.0);
  EXPECT_NEAR(c.rebound_ratio, e, 0.01 * e);
}

INSTANTIATE_TEST_SUITE_P(HertzContact, Restitution, ::testing::Values(0.9, 0.5, 0.2));

// A kinematic sphere pressed into the plate and dragged along it: the tangential force
// rises with the Mindlin stiffness S_t = 8 G* sqrt(R d) and saturates at mu F_n.
TEST(MindlinContact, TangentialStiffnessThenCoulombLimit) {
  const double mu = 0.3;
  const double overlap = 1e-2 * kRadius;
  const double v = 1e-3, dt = 1e-8;
  dem::ParticleArrays p = Spheres({{0, 0, kRadius - overlap}}, kRadius);
  p.MakeKinematic(0);
  p.SetVelocity(0, {v, 0, 0});
  dem::DemWorld world(std::move(p), Params(Feed(1.0), Steel(1.0, mu), dt));
  world.Initialize(BottomPlate());

  const double e_star = 1.0 / ((1.0 - 0.09) / 3e9 + (1.0 - 0.09) / 210e9);
  const double g_star = 1.0 / (2.0 * (2.0 - 0.3) * 1.3 / 3e9 + 2.0 * (2.0 - 0.3) * 1.3 / 210e9);
  const double fn = (4.0 / 3.0) * e_star * std::sqrt(kRadius) * std::pow(overlap, 1.5);
  const double st = 8.0 * g_star * std::sqrt(kRadius * overlap);
  const double slip_displacement = mu * fn / st;
  const int steps = static_cast<int>(3.0 * slip_displacement / (v * dt));
  for (int s = 1; s <= steps; ++s) {
    world.Step(BottomPlate());
    const double ft = world.particles().fx[0];  // opposes the motion
    const double displacement = s * v * dt;
    if (displacement < 0.9 * slip_displacement) {
      ASSERT_NEAR(ft, -st * displacement, 1e-9 * fn) << "step " << s;
    } else if (displacement > 1.1 * slip_displacement) {
      ASSERT_NEAR(ft, -mu * fn, 1e-9 * fn) << "step " << s;
    }
    ASSERT_NEAR(world.particles().fz[0], fn, 1e-9 * fn);
  }
}

TEST(MindlinContact, FrictionlessContactHasNoTangentialForce) {
  dem::ParticleArrays p = Spheres({{0, 0, kRadius - 4e-6}}, kRadius);
  p.MakeKinematic(0);
  p.SetVelocity(0, {1e-2, 0, 0});
  dem::DemWorld world(std::move(p), Params(Feed(1.0), Steel(0.5, 0.0), 1e-8));
  world.Initialize(BottomPlate());
  for (int s = 0; s < 1000; ++s) {
    world.Step(BottomPlate());
    ASSERT_EQ(world.particles().fx[0], 0.0);
    ASSERT_EQ(world.particles().fy[0], 0.0);
  }
}

// Without damping or friction, kinetic plus Hertz elastic energy is conserved by velocity
// Verlet up to a bounded oscillation: a 3 x 3 x 3 cluster of fast spheres colliding between
// two plates.
TEST(Integration, UndampedFrictionlessEnergyIsConserved) {
  std::vector<Vec3> centres;
  const double spacing = 2.2 * kRadius;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) centres.push_back({i * spacing, j * spacing, (k + 1) * spacing});
  dem::ParticleArrays p = Spheres(centres, kRadius);
  base::Xoshiro256StarStar rng(7);
  for (int k = 0; k < p.size(); ++k) {
    p.SetVelocity(k, {rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3)});
  }
  dem::PlateState plates = BottomPlate(0.0);
  plates.top_enabled = true;
  plates.top_z_m = 4.0 * spacing;
  dem::DemWorld world(std::move(p), Params(Feed(1.0), Steel(1.0), 2e-8));
  world.Initialize(plates);
  const double e0 = world.KineticEnergy() + world.HertzElasticEnergy();
  double max_drift = 0.0;
  int collisions = 0;
  for (int s = 0; s < 40000; ++s) {
    world.Step(plates);
    const double e = world.KineticEnergy() + world.HertzElasticEnergy();
    max_drift = std::max(max_drift, std::abs(e - e0) / e0);
    if (world.HertzElasticEnergy() > 0.0) ++collisions;
  }
  EXPECT_GT(collisions, 1000);  // the test must actually exercise contacts
  EXPECT_LT(max_drift, 1e-3);
}

// The quasi-static check weighs the specimen's kinetic energy: particles bonded or touching
// another particle. A lone grain (debris knocked loose at a fracture) does not count.
TEST(Integration, DebrisIsNotPartOfTheSpecimensKineticEnergy) {
  const double z = 10.0 * kRadius;
  auto kinetic = [](const dem::ParticleArrays& p, int k) { return 0.5 * p.mass[static_cast<std::size_t>(k)] * Norm2(p.Velocity(k)); };
  auto moving = [&](std::vector<Vec3> centres) {
    dem::ParticleArrays p = Spheres(centres, kRadius);
    for (int k = 0; k < p.size(); ++k) p.SetVelocity(k, {0.0, 0.1 * (k + 1), 0.0});
    return p;
  };
  // A touching pair and a lone grain.
  dem::DemWorld touching(moving({{0, 0, z}, {2.0 * kRadius - 2e-6, 0, z}, {0, 30 * kRadius, z}}),
                         Params(Feed(1.0), Steel(0.5), 1e-8));
  touching.Initialize(BottomPlate());
  const dem::ParticleArrays& a = touching.particles();
  EXPECT_GT(kinetic(a, 2), 0.0);
  EXPECT_DOUBLE_EQ(touching.KineticEnergy(), kinetic(a, 0) + kinetic(a, 1) + kinetic(a, 2));
  EXPECT_DOUBLE_EQ(touching.SpecimenKineticEnergy(), kinetic(a, 0) + kinetic(a, 1));
  // A pair 2 % apart is debris until it is bonded.
  const std::vector<Vec3> apart = {{0, 0, z}, {2.04 * kRadius, 0, z}};
  dem::DemWorld loose(moving(apart), Params(Feed(1.0), Steel(0.5), 1e-8));
  loose.Initialize(BottomPlate());
  EXPECT_GT(loose.KineticEnergy(), 0.0);
  EXPECT_EQ(loose.SpecimenKineticEnergy(), 0.0);
  dem::WorldParams strong = Params(Feed(1.0), Steel(0.5), 1e-8);
  strong.bond = Bond();  // the pair is at its rest length: no load, no break
  dem::DemWorld bonded(moving(apart), strong);
  bonded.CreateBonds(1.05);
  bonded.Initialize(BottomPlate());
  ASSERT_EQ(bonded.bonds().size(), 1);
  EXPECT_DOUBLE_EQ(bonded.SpecimenKineticEnergy(), bonded.KineticEnergy());
}

TEST(Integration, ParticleRestingOnPlateCarriesItsWeight) {
  const double g = 9.81;
  dem::ParticleArrays p = Spheres({{0, 0, kRadius}}, kRadius);
  dem::WorldParams params = Params(Feed(0.5, 0.5), Steel(0.5, 0.3), 5e-8);
  params.gravity_m_s2 = g;
  dem::DemWorld world(std::move(p), params);
  world.Initialize(BottomPlate());
  for (int s = 0; s < 60000; ++s) world.Step(BottomPlate());  // 3 ms: ~60 periods, damped
  const double weight = SphereMass(kRadius, 860.0) * g;
  EXPECT_NEAR(-world.bottom_plate_force_z_n(), weight, 1e-6 * weight);
  EXPECT_LT(std::abs(world.particles().vz[0]), 1e-9);
}

// The multi-lane instantiations (P = Pack, four lanes, or WidePack, eight) compute exactly
// what the scalar ones compute (bitwise).
template <class P>
void ExpectLanesMatchScalarBitForBit() {
  constexpr int kWidth = dem::Lanes<P>::kWidth;
  base::Xoshiro256StarStar rng(11);
  const dem::HertzMindlinParams hm =
      dem::MakeHertzMindlinParams(Feed(), Feed(), 0.5, 0.5, 0.0);
  const dem::BondLaw law = Bond(1.3e9, 0.9e9, 35e3, 45e3, 1.05);
  int hardened_lanes = 0;  // lanes whose kappa grew: the hardening branch was exercised
  int exhausted_lanes = 0;  // softening lanes with no strength left
  int floored_lanes = 0;    // softening lanes on their residual strength
  int softening_lanes = 0;  // softening lanes that flowed on the gradual branch
  int creeping_lanes = 0;   // lanes whose Kelvin element moved (docs/model.md §2.17)
  int damaged_lanes = 0;    // damaged lanes (§2.18) whose load was scaled by a stiffness lost in the step
  int before_plateau_end = 0, past_plateau_end = 0;  // lanes of plateau trials
  for (int trial = 0; trial < 200; ++trial) {
    dem::ContactGeometryT<P> g;
    dem::HertzRootsT<P> roots;
    dem::Vec3T<P> h;
    dem::ContactGeometry gs[kWidth];
    dem::HertzRoots rs[kWidth];
    dem::Vec3 hs[kWidth];
    for (int l = 0; l < kWidth; ++l) {
      Vec3 n{rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)};
      n = (1.0 / dem::Norm(n)) * n;
      gs[l].overlap = rng.Uniform(0, 1e-5);
      gs[l].n = n;
      gs[l].v_rel = {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)};
      gs[l].spin_angle = rng.Uniform(-1e-4, 1e-4);
      gs[l].r_eff = 2e-4;
      gs[l].m_eff = 1e-7;
      rs[l] = dem::MakeHertzRoots(gs[l].overlap, gs[l].r_eff, gs[l].m_eff);
      // Mix sticking, sliding and zero histories.
      const double scale = (l == 0) ? 0.0 : rng.Uniform(0, 1e-5);
      hs[l] = {scale * rng.Uniform(-1, 1), scale * rng.Uniform(-1, 1), scale * rng.Uniform(-1, 1)};
      g.overlap[l] = gs[l].overlap;
      g.n.x[l] = n.x, g.n.y[l] = n.y, g.n.z[l] = n.z;
      g.v_rel.x[l] = gs[l].v_rel.x, g.v_rel.y[l] = gs[l].v_rel.y, g.v_rel.z[l] = gs[l].v_rel.z;
      g.spin_angle[l] = gs[l].spin_angle;
      g.r_eff[l] = gs[l].r_eff;
      g.m_eff[l] = gs[l].m_eff;
      roots.root[l] = rs[l].root;
      roots.q[l] = rs[l].q;
      h.x[l] = hs[l].x, h.y[l] = hs[l].y, h.z[l] = hs[l].z;
    }
    const auto packed = dem::HertzMindlin(g, roots, hm, 1e-7, &h);
    for (int l = 0; l < kWidth; ++l) {
      const dem::ContactForce single = dem::HertzMindlin(gs[l], rs[l], hm, 1e-7, &hs[l]);
      const double a[6] = {single.force.x, single.force.y, single.force.z, hs[l].x, hs[l].y, hs[l].z};
      const double b[6] = {packed.force.x[l], packed.force.y[l], packed.force.z[l], h.x[l], h.y[l], h.z[l]};
      ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "contact lane " << l << " trial " << trial;
    }

    dem::BondKinematicsT<P> k;
    dem::BondStateT<P> st;
    P radius, length0;
    dem::BondKinematics ks[kWidth];
    dem::BondState sts[kWidth];
    for (int l = 0; l < kWidth; ++l) {
      ks[l].n = gs[l].n;
      ks[l].distance = rng.Uniform(7.9e-4, 8.1e-4);
      ks[l].v_rel = gs[l].v_rel;
      ks[l].w_rel = {rng.Uniform(-10, 10), rng.Uniform(-10, 10), rng.Uniform(-10, 10)};
      ks[l].spin_angle = gs[l].spin_angle;
      sts[l].ft = {rng.Uniform(-1e-2, 1e-2), rng.Uniform(-1e-2, 1e-2), rng.Uniform(-1e-2, 1e-2)};
      sts[l].mn = rng.Uniform(-1e-6, 1e-6);
      sts[l].mt = {rng.Uniform(-1e-6, 1e-6), rng.Uniform(-1e-6, 1e-6), rng.Uniform(-1e-6, 1e-6)};
      sts[l].kappa = trial % 4 == 3 ? rng.Uniform(0.0, 2e-6) : 0.0;
      radius[l] = rng.Uniform(3.5e-4, 4.5e-4);
      length0[l] = 8e-4;
      k.n.x[l] = ks[l].n.x, k.n.y[l] = ks[l].n.y, k.n.z[l] = ks[l].n.z;
      k.distance[l] = ks[l].distance;
      k.v_rel.x[l] = ks[l].v_rel.x, k.v_rel.y[l] = ks[l].v_rel.y, k.v_rel.z[l] = ks[l].v_rel.z;
      k.w_rel.x[l] = ks[l].w_rel.x, k.w_rel.y[l] = ks[l].w_rel.y, k.w_rel.z[l] = ks[l].w_rel.z;
      k.spin_angle[l] = ks[l].spin_angle;
      st.ft.x[l] = sts[l].ft.x, st.ft.y[l] = sts[l].ft.y, st.ft.z[l] = sts[l].ft.z;
      st.mn[l] = sts[l].mn;
      st.mt.x[l] = sts[l].mt.x, st.mt.y[l] = sts[l].mt.y, st.mt.z[l] = sts[l].mt.z;
      st.kappa[l] = sts[l].kappa;
      // Creeping trials (docs/model.md §2.17) start from a Kelvin element shortened or
      // stretched by up to half the lanes' spread of lengths.
      sts[l].creep = trial % 8 == 4 || trial % 8 == 5 || trial % 16 == 15 ? rng.Uniform(-5e-6, 5e-6) : 0.0;
      st.creep[l] = sts[l].creep;
    }
    // Odd trials with a yield stress (docs/model.md §2.13) that some lanes' normal force
    // (up to 13 kPa), shear force and moments exceed; every other of them hardening (§2.14)
    // from an accumulated plastic displacement.
    dem::BondLaw lane_law = law;
    if (trial % 2 == 1) lane_law.sigma_y = 6e3;
    if (trial % 4 == 3) lane_law.hardening = 30.0;
    // Every other hardening trial softens instead (§2.15): alternately steeply enough that the
    // lanes that yield snap back, and gradually, with a residual strength, from plastic
    // displacements up to ten times larger, so that some lanes start on or reach the floor.
    if (trial % 16 == 7) lane_law.hardening = -150.0;
    if (trial % 16 == 15) {
      lane_law.hardening = -20.0;
      lane_law.residual = 0.3;
      for (int l = 0; l < kWidth; ++l) {
        sts[l].kappa *= 10.0;
        st.kappa[l] = sts[l].kappa;
      }
    }
    // Some hardening and softening trials hold a plateau (§2.16) that ends among the lanes'
    // plastic displacements: lanes before its end flow perfectly plastically, lanes past it
    // harden or soften from its end.
    if (trial % 16 == 11 || trial % 32 == 7) lane_law.plateau = 2.4e-3;   // s R_B ~ 1e-6 m, kappa in [0, 2e-6]
    if (trial % 32 == 31) lane_law.plateau = 2.4e-2;   // s R_B ~ 1e-5 m, kappa in [0, 2e-5]
    // Some softening trials lose stiffness with their strength (§2.18), fully or in part.
    if (trial % 32 == 15) lane_law.damage = 1.0;
    if (trial % 64 == 39) lane_law.damage = 0.6;
    // Creeping trials: elastic bonds (trial % 8 == 4), yielding ones (trial % 8 == 5) and
    // softening ones with a residual (trial % 16 == 15), so that lanes relax both coupled and
    // on their caps. The retardation time is a hundred steps: the element moves by ~1 % of its
    // gap per step.
    if ((trial % 8 == 4 || trial % 8 == 5 || trial % 16 == 15) && lane_law.damage == 0.0) {
      lane_law.creep_ratio = trial % 16 == 15 ? 0.5 : 3.0;
      lane_law.creep_time_s = 1e-5;
    }
    const dem::CreepStep creep = dem::MakeCreepStep(lane_law, 1e-7);
    if (lane_law.plateau > 0.0) {
      for (int l = 0; l < kWidth; ++l) {
        const double onset = lane_law.plateau * lane_law.disc_scale * radius[l];
        (sts[l].kappa < onset ? before_plateau_end : past_plateau_end) += 1;
      }
    }
    const auto section = dem::MakeBondSection(lane_law.disc_scale * radius);
    const P kappa_before = st.kappa;
    const P creep_before = st.creep;
    const auto load = dem::UpdateBond(k, section, lane_law, &length0, 1e-7, &st, creep);
    for (int l = 0; l < kWidth; ++l) creeping_lanes += st.creep[l] != creep_before[l];
    for (int l = 0; l < kWidth; ++l) hardened_lanes += st.kappa[l] > kappa_before[l];
    if (lane_law.Damaging())
      for (int l = 0; l < kWidth; ++l)
        damaged_lanes += st.kappa[l] > kappa_before[l] &&
                         lane_law.YieldStress(st.kappa[l], lane_law.disc_scale * radius[l]) <
                             lane_law.YieldStress(kappa_before[l], lane_law.disc_scale * radius[l]);
    if (lane_law.Softening() && lane_law.residual == 0.0)
      for (int l = 0; l < kWidth; ++l) exhausted_lanes += load.tension_excess[l] >= 0.0;
    if (lane_law.Softening() && lane_law.residual > 0.0) {
      for (int l = 0; l < kWidth; ++l) {
        const auto s1 = dem::MakeBondSection(lane_law.disc_scale * radius[l]);
        const double floor_kappa = (lane_law.plateau + (1.0 - lane_law.residual) / -lane_law.hardening) * s1.radius;
        if (st.kappa[l] >= floor_kappa) ++floored_lanes;
        else if (st.kappa[l] > kappa_before[l]) ++softening_lanes;
      }
    }
    for (int l = 0; l < kWidth; ++l) {
      const auto s1 = dem::MakeBondSection(lane_law.disc_scale * radius[l]);
      double rest = 8e-4;
      const dem::BondLoad single = dem::UpdateBond(ks[l], s1, lane_law, &rest, 1e-7, &sts[l], creep);
      const double a[12] = {single.fn, single.ft.x, single.couple.y, single.tension_excess,
                            single.shear_excess, sts[l].mn, sts[l].mt.x, sts[l].mt.z, sts[l].ft.y, rest,
                            sts[l].kappa, sts[l].creep};
      const double b[12] = {load.fn[l], load.ft.x[l], load.couple.y[l], load.tension_excess[l],
                            load.shear_excess[l], st.mn[l], st.mt.x[l], st.mt.z[l], st.ft.y[l], length0[l],
                            st.kappa[l], st.creep[l]};
      ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "bond lane " << l << " trial " << trial;
    }
  }
  EXPECT_GT(hardened_lanes, 5 * kWidth);
  EXPECT_GT(exhausted_lanes, 0);
  EXPECT_GT(floored_lanes, 0) << "lanes on the residual floor";
  EXPECT_GT(before_plateau_end, kWidth) << "plateau lanes still on the plateau";
  EXPECT_GT(past_plateau_end, kWidth) << "plateau lanes past its end";
  EXPECT_GT(softening_lanes, 0) << "lanes on the gradual softening branch";
  EXPECT_GT(creeping_lanes, 4 * kWidth) << "lanes whose Kelvin element moved";
  EXPECT_GT(damaged_lanes, 0) << "damaged lanes that lost stiffness in the step";
}

TEST(Kernels, PackLanesMatchScalarBitForBit) { ExpectLanesMatchScalarBitForBit<dem::Pack>(); }
TEST(Kernels, WidePackLanesMatchScalarBitForBit) { ExpectLanesMatchScalarBitForBit<dem::WidePack>(); }

// A hardening bond whose every spring is inside its grown cap keeps its plastic displacement
// and rest length bit for bit (the kernel skips the flow rule's divisions in that case, which
// must be the same as adding the rule's 0 / 1).
TEST(Kernels, HardeningBondBelowItsCapKeepsItsStateExactly) {
  dem::BondLaw law = Bond(1.3e9, 0.9e9, 35e3, 45e3, 1.05);
  law.sigma_y = 6e3;
  law.hardening = 30.0;
  dem::BondKinematics k;
  k.n = {0.0, 0.0, 1.0};
  k.distance = 8e-4 - 1e-9;  // a 1 nm squeeze: |F_n| = k_n A 1e-9, far below sigma_y A
  k.v_rel = {1e-6, 0.0, 0.0};
  k.w_rel = {0.0, 1e-3, 0.0};
  dem::BondState state;
  state.kappa = 1.5e-6;
  const auto section = dem::MakeBondSection(law.disc_scale * 4e-4);
  double rest = 8e-4;
  const dem::BondLoad load = dem::UpdateBond(k, section, law, &rest, 1e-7, &state);
  EXPECT_EQ(state.kappa, 1.5e-6);
  EXPECT_EQ(rest, 8e-4);
  EXPECT_EQ(load.fn, -law.kn * section.area * (k.distance - 8e-4));
}

}  // namespace
}  // namespace pelletcal::core::testing
