// Pellet generator: particle count and solid fraction, containment in the mould, absence of
// overlaps, determinism by seed, radius spread, orientation of the loading directions; the
// carved packing's solid fraction at every sphere size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "pellet_generator.h"
#include "pelletcal/core/simulate.h"
#include "tpa_setup.h"

namespace pelletcal::core::testing {
namespace {

double SphereVolume(double r) { return (4.0 / 3.0) * std::numbers::pi * r * r * r; }

void ExpectInsideMouldWithoutOverlap(const dem::Packing& pk, const PelletOptions& o) {
  const double tol = 1e-5 * o.particle_radius_m;
  for (std::size_t k = 0; k < pk.x.size(); ++k) {
    const double rho = std::hypot(pk.x[k], pk.y[k]);
    ASSERT_LE(rho + pk.r[k], 0.5 * o.diameter_m + tol) << k;
    ASSERT_GE(pk.z[k] - pk.r[k], -tol) << k;
    ASSERT_LE(pk.z[k] + pk.r[k], o.height_m + tol) << k;
    for (std::size_t m = k + 1; m < pk.x.size(); ++m) {
      const double d = std::hypot(pk.x[m] - pk.x[k], pk.y[m] - pk.y[k], pk.z[m] - pk.z[k]);
      ASSERT_GE(d, pk.r[k] + pk.r[m] - tol) << k << " " << m;
    }
  }
}

PelletOptions Mould(PelletOptions o) {
  o.packing = PackingMethod::kMould;
  return o;
}

TEST(PelletGenerator, SamplePresetHasTheTargetCount) {
  const PelletOptions o = Mould(SamplePelletPreset());
  // N = phi V / (4/3 pi R^3) = 0.6 x 65.42 mm^3 / 0.2681 mm^3 = 146.4
  const double cylinder = std::numbers::pi * 0.25 * 3.5e-3 * 3.5e-3 * 6.8e-3;
  EXPECT_EQ(dem::PelletParticleCount(o), static_cast<int>(std::lround(0.6 * cylinder / SphereVolume(0.4e-3))));
  EXPECT_EQ(dem::PelletParticleCount(o), 146);
  const dem::Packing pk = dem::GeneratePacking(o);
  ASSERT_TRUE(pk.ok) << pk.message;
  EXPECT_EQ(pk.x.size(), 146u);
  ExpectInsideMouldWithoutOverlap(pk, o);
  // The 3.5 mm mould (D/d = 4.4) jams below phi = 0.6: growth stops at the largest
  // overlap-free radius, and the reported fraction is the one achieved.
  double solid = 0.0;
  for (const double r : pk.r) solid += SphereVolume(r);
  EXPECT_NEAR(pk.solid_fraction, solid / cylinder, 1e-12);
  EXPECT_GT(pk.radius_scale, 0.94);
  EXPECT_LE(pk.radius_scale, 1.0);
  EXPECT_NEAR(pk.r[0], pk.radius_scale * 0.4e-3, 1e-15);
  EXPECT_GT(pk.solid_fraction, 0.50);
  // In the core, away from the wall layering, the packing is close to the target.
  EXPECT_GT(pk.solid_fraction_core, 0.56);
  EXPECT_LT(pk.solid_fraction_core, 0.66);
}

TEST(PelletGenerator, HitsTheTargetFractionBelowJamming) {
  PelletOptions o = Mould(PaperPelletPreset());
  o.solid_fraction = 0.50;
  const dem::Packing pk = dem::GeneratePacking(o);
  ASSERT_TRUE(pk.ok) << pk.message;
  EXPECT_EQ(pk.radius_scale, 1.0);
  const double cylinder = std::numbers::pi * 0.25 * o.diameter_m * o.diameter_m * o.height_m;
  const int n = dem::PelletParticleCount(o);
  EXPECT_EQ(static_cast<int>(pk.x.size()), n);
  // Within the rounding of N to an integer.
  EXPECT_NEAR(pk.solid_fraction, 0.50, 0.5 * SphereVolume(0.4e-3) / cylinder);
  ExpectInsideMouldWithoutOverlap(pk, o);
  EXPECT_LT(pk.max_overlap_ratio, 1e-5);
}

TEST(PelletGenerator, ExplicitCountIsKept) {
  PelletOptions o = Mould(SamplePelletPreset());
  o.particle_count = 100;
  const dem::Packing pk = dem::GeneratePacking(o);
  ASSERT_TRUE(pk.ok) << pk.message;
  EXPECT_EQ(pk.x.size(), 100u);
  EXPECT_EQ(pk.radius_scale, 1.0);
}

TEST(PelletGenerator, SameSeedSamePackingOtherSeedOtherPacking) {
  PelletOptions o = SamplePelletPreset();
  ASSERT_EQ(o.packing, PackingMethod::kCarved);
  o.seed = 42;
  const dem::Packing a = dem::GeneratePacking(o);
  const dem::Packing b = dem::GeneratePacking(o);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.r, b.r);
  o.seed = 43;
  const dem::Packing c = dem::GeneratePacking(o);
  ASSERT_TRUE(c.ok);
  EXPECT_NE(a.x, c.x);
}

TEST(PelletGenerator, RadiusSpreadIsUniformWithinBounds) {
  PelletOptions o = Mould(PaperPelletPreset());
  o.solid_fraction = 0.45;
  o.radius_spread = 0.25;
  const dem::Packing pk = dem::GeneratePacking(o);
  ASSERT_TRUE(pk.ok) << pk.message;
  const auto [lo, hi] = std::minmax_element(pk.r.begin(), pk.r.end());
  EXPECT_GE(*lo, 0.75 * 0.4e-3 * pk.radius_scale * (1 - 1e-12));
  EXPECT_LE(*hi, 1.25 * 0.4e-3 * pk.radius_scale * (1 + 1e-12));
  EXPECT_LT(*lo, 0.80 * 0.4e-3);
  EXPECT_GT(*hi, 1.20 * 0.4e-3 * pk.radius_scale);
  double mean = 0.0;
  for (const double r : pk.r) mean += r;
  mean /= static_cast<double>(pk.r.size());
  EXPECT_NEAR(mean, 0.4e-3 * pk.radius_scale, 0.03 * 0.4e-3);
  ExpectInsideMouldWithoutOverlap(pk, o);
}

// Carved packings: flat end faces at z = 0 and H, centres near the axis, no overlaps.
void ExpectCarvedWithoutOverlap(const dem::Packing& pk, const PelletOptions& o) {
  const double tol = 1e-5 * o.particle_radius_m;
  for (std::size_t k = 0; k < pk.x.size(); ++k) {
    ASSERT_LE(std::hypot(pk.x[k], pk.y[k]), 0.5 * o.diameter_m * pk.carve_measure * (1 + 1e-12)) << k;
    ASSERT_GE(pk.z[k] - pk.r[k], -tol) << k;
    ASSERT_LE(pk.z[k] + pk.r[k], o.height_m + tol) << k;
    for (std::size_t m = k + 1; m < pk.x.size(); ++m) {
      const double d = std::hypot(pk.x[m] - pk.x[k], pk.y[m] - pk.y[k], pk.z[m] - pk.z[k]);
      ASSERT_GE(d, pk.r[k] + pk.r[m] - tol) << k << " " << m;
    }
  }
}

TEST(PelletGenerator, CarvedPackingHasTheRequestedFractionAtEverySphereSize) {
  // The mould jams at ~0.53 for 0.4 mm spheres and lower for coarser ones; the carved packing
  // reaches the request to within one sphere's volume at every size (and so within +-0.005).
  for (const double radius : {0.4e-3, 0.3e-3, 0.25e-3}) {
    for (const double phi : {0.50, 0.60}) {
      for (const std::uint64_t seed : {1u, 2u}) {
        PelletOptions o = SamplePelletPreset();
        o.particle_radius_m = radius;
        o.solid_fraction = phi;
        o.seed = seed;
        ASSERT_EQ(o.packing, PackingMethod::kCarved) << "the default";
        const dem::Packing pk = dem::GeneratePacking(o);
        ASSERT_TRUE(pk.ok) << pk.message;
        const double cylinder = std::numbers::pi * 0.25 * o.diameter_m * o.diameter_m * o.height_m;
        double solid = 0.0;
        for (const double r : pk.r) solid += SphereVolume(r);
        EXPECT_NEAR(pk.solid_fraction, solid / cylinder, 1e-12);
        EXPECT_NEAR(pk.solid_fraction, phi, 0.5 * SphereVolume(radius) / cylinder + 1e-12) << radius << " " << phi;
        EXPECT_LE(std::abs(pk.solid_fraction - phi), 0.005);
        EXPECT_EQ(pk.radius_scale, 1.0);
        EXPECT_EQ(pk.r[0], radius) << "full radius, never shrunk";
        // The pellet's own measure: the last centre taken lies near the mantle.
        EXPECT_GT(pk.carve_measure, 0.9);
        EXPECT_LT(pk.carve_measure, 1.1);
        // Away from the faces, the packing has the bulk fraction.
        EXPECT_NEAR(pk.solid_fraction_core, phi, 0.05) << radius << " " << phi;
        ExpectCarvedWithoutOverlap(pk, o);
        EXPECT_LT(pk.max_overlap_ratio, 1e-5);
      }
    }
  }
}

// Determinism by seed is SameSeedSamePackingOtherSeedOtherPacking's (carved is the default).
TEST(PelletGenerator, CarvedPackingIsFlatAtTheEnds) {
  PelletOptions o = SamplePelletPreset();
  o.seed = 7;
  const dem::Packing a = dem::GeneratePacking(o);
  ASSERT_TRUE(a.ok) << a.message;
  double z_min = 1.0, z_max = -1.0;
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    z_min = std::min(z_min, a.z[k] - a.r[k]);
    z_max = std::max(z_max, a.z[k] + a.r[k]);
  }
  // Spheres rest on both end faces.
  EXPECT_NEAR(z_min, 0.0, 1e-5 * o.particle_radius_m);
  EXPECT_NEAR(z_max, o.height_m, 1e-5 * o.particle_radius_m);
}

TEST(PelletGenerator, CarvedPackingKeepsAnExplicitCountAndASpread) {
  PelletOptions o = PaperPelletPreset();
  o.particle_count = 300;
  const dem::Packing counted = dem::GeneratePacking(o);
  ASSERT_TRUE(counted.ok) << counted.message;
  EXPECT_EQ(counted.x.size(), 300u);
  o.particle_count = 0;
  o.solid_fraction = 0.55;
  o.radius_spread = 0.3;
  const dem::Packing spread = dem::GeneratePacking(o);
  ASSERT_TRUE(spread.ok) << spread.message;
  // Taken by volume, so a spread still hits the fraction to within one large sphere.
  const double cylinder = std::numbers::pi * 0.25 * o.diameter_m * o.diameter_m * o.height_m;
  EXPECT_NEAR(spread.solid_fraction, 0.55, 0.5 * SphereVolume(1.3 * 0.4e-3) / cylinder);
  const auto [lo, hi] = std::minmax_element(spread.r.begin(), spread.r.end());
  EXPECT_GE(*lo, 0.7 * 0.4e-3 * (1 - 1e-12));
  EXPECT_LE(*hi, 1.3 * 0.4e-3 * (1 + 1e-12));
  ExpectCarvedWithoutOverlap(spread, o);
}

TEST(PelletGenerator, CarvedPackingRetriesAStartThatJams) {
  // 0.5 mm spheres in the sample pellet (the demo's) sit close to the densest packing between
  // the faces (H = 6.8 d): some random starts jam at the full radius. Seeds 4 and 40 did on
  // their first start (residual overlap 5e-4 and 7e-4 R after the final relaxation).
  PelletOptions o = SamplePelletPreset();
  o.particle_radius_m = 0.5e-3;
  int retried = 0;
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 40u}) {
    o.seed = seed;
    const dem::Packing pk = dem::GeneratePacking(o);
    ASSERT_TRUE(pk.ok) << seed << ": " << pk.message;
    EXPECT_LE(pk.max_overlap_ratio, 1e-5);
    EXPECT_LE(std::abs(pk.solid_fraction - 0.60), 0.005);
    retried += pk.growth_attempts > 1;
    if (seed == 4 || seed == 40) {
      EXPECT_GT(pk.growth_attempts, 1) << seed;
    }
  }
  EXPECT_GE(retried, 2);
}

TEST(PelletGenerator, CarvedPackingRefusesAJammedFraction) {
  PelletOptions o = SamplePelletPreset();
  o.solid_fraction = 0.66;  // above random close packing
  const dem::Packing pk = dem::GeneratePacking(o);
  EXPECT_FALSE(pk.ok);
  EXPECT_NE(pk.message.find("pellet.solid_fraction = 0.66"), std::string::npos) << pk.message;
  EXPECT_NE(pk.message.find("jammed"), std::string::npos) << pk.message;
  EXPECT_EQ(pk.growth_attempts, 4) << "every start was tried";
}

TEST(PelletGenerator, NoParticleIsLeftWithoutABond) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  dem::TpaSetup setup;
  std::string error;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &setup, &error)) << error;
  const dem::BondArrays& b = setup.world->bonds();
  std::vector<int> bonds_of(static_cast<std::size_t>(setup.world->particles().size()), 0);
  for (int k = 0; k < b.size(); ++k) {
    ++bonds_of[static_cast<std::size_t>(b.i[static_cast<std::size_t>(k)])];
    ++bonds_of[static_cast<std::size_t>(b.j[static_cast<std::size_t>(k)])];
  }
  for (std::size_t q = 0; q < bonds_of.size(); ++q) EXPECT_GT(bonds_of[q], 0) << q;
  const double per_particle = 2.0 * b.size() / setup.world->particles().size();
  EXPECT_GT(per_particle, 4.0);
  EXPECT_LT(per_particle, 8.0);
}

TEST(PelletGenerator, AxialAndRadialOrientation) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  std::string error;
  dem::TpaSetup axial;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &axial, &error)) << error;
  config.pellet.loading = Loading::kRadial;
  dem::TpaSetup radial;
  ASSERT_TRUE(dem::BuildTpaSetup(config, &radial, &error)) << error;
  // Axial: the specimen stands on its end face (height ~ H); radial: it lies on its side
  // (height ~ D), the axis along x.
  EXPECT_NEAR(axial.h0_m, 6.8e-3, 1e-8) << "carved: flat end faces";
  // The carved mantle is rough: centres lie within ~D/2 of the axis, so the extreme spheres
  // stand out by up to one radius on each side.
  EXPECT_GT(radial.h0_m, 3.5e-3);
  EXPECT_LT(radial.h0_m, 3.5e-3 + 2.0 * 0.4e-3 * 1.1);
  double x_min = 1, x_max = -1;
  const dem::ParticleArrays& p = radial.world->particles();
  for (int k = 0; k < p.size(); ++k) {
    x_min = std::min(x_min, p.x[static_cast<std::size_t>(k)] - p.radius[static_cast<std::size_t>(k)]);
    x_max = std::max(x_max, p.x[static_cast<std::size_t>(k)] + p.radius[static_cast<std::size_t>(k)]);
  }
  EXPECT_NEAR(x_max - x_min, 6.8e-3, 1e-8);
  // Both rest on the bottom plate at z = 0 with the top plate at the specimen top.
  EXPECT_EQ(axial.plates.bottom_z_m, 0.0);
  EXPECT_EQ(axial.plates.top_z_m, axial.h0_m);
}

}  // namespace
}  // namespace pelletcal::core::testing
