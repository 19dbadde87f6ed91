// DEM engine cost against size and threads.
//
//   dem_scaling_bench [--sizes 1e3,1e4,1e5,1e6] [--threads 1,2] [--particle-steps 2e7] [--repeats 3]
//
// A bonded block of N spheres (R = 0.32 mm, the pellet material and bond law of
// experiments/paper/pellet.toml with unbreakable bonds) on a jittered simple cubic lattice:
// every sphere is bonded to its lattice neighbours (about 3 bonds per sphere, the bond
// density of a pellet) and compressed between the plates at 50 mm/s. Each size runs the
// same number of particle-steps from the same state on every thread count; the printout
// gives particle-steps per wall second, the cost per particle-step, the speed-up over the
// first thread count, and whether the final state equals the first one bit for bit.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dem_world.h"
#include "pelletcal/core/simulate.h"
#include "time_step.h"
#include "tpa_setup.h"

namespace {

using namespace pelletcal::core;

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<double> ParseList(const char* text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atof(item.c_str()));
  return out;
}

struct Block {
  std::unique_ptr<dem::DemWorld> world;
  dem::PlateState plates;
  double plate_speed_m_s = 0.05;
};

// A cube of about `count` spheres, lattice spacing 2.02 R, each centre moved by up to 1 % of R
// (no sphere overlaps its neighbours at the start, every neighbour is within the bond range).
Block MakeBlock(int count, std::uint64_t seed) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  config.pellet.particle_radius_m = 0.32e-3;
  config.bond.critical_normal_stress_pa = 1e12;
  config.bond.critical_shear_stress_pa = 1e12;
  const double r = config.pellet.particle_radius_m;
  const int side = std::max(2, static_cast<int>(std::lround(std::cbrt(static_cast<double>(count)))));
  const int n = side * side * side;
  dem::ParticleArrays p;
  p.Resize(n);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.01 * r, 0.01 * r);
  int k = 0;
  for (int iz = 0; iz < side; ++iz) {
    for (int iy = 0; iy < side; ++iy) {
      for (int ix = 0; ix < side; ++ix) {
        const double a = 2.02 * r;
        const dem::Vec3 x{a * ix + jitter(rng), a * iy + jitter(rng), r + a * iz + std::abs(jitter(rng))};
        p.SetSphere(k++, x, r, config.particle.density_kg_m3, config.numerics.mass_scaling,
                    config.numerics.rotational_inertia_scaling);
      }
    }
  }
  dem::WorldParams params = dem::MakeWorldParams(config, r);
  Block b;
  b.world = std::make_unique<dem::DemWorld>(std::move(p), params);
  b.world->CreateBonds(1.05);
  const dem::TimeStepLimits limits =
      dem::EstimateTimeStepLimits(b.world->particles(), config.particle, params.pair, params.plate,
                                  b.world->bonds(), params.bond, config.numerics.rotational_inertia_scaling);
  params.time_step_s = config.numerics.safety_factor * limits.Smallest();
  // Rebuild the world with its time step (the parameters are fixed at construction).
  dem::BondArrays bonds = b.world->bonds();
  b.world = std::make_unique<dem::DemWorld>(b.world->particles(), params);
  b.world->bonds() = std::move(bonds);
  double top = 0.0;
  for (int q = 0; q < n; ++q) {
    top = std::max(top, b.world->particles().z[static_cast<std::size_t>(q)] + r);
  }
  b.plates.bottom_enabled = true;
  b.plates.top_enabled = true;
  b.plates.bottom_z_m = 0.0;
  b.plates.top_z_m = top;
  b.plates.top_vz_m_s = -b.plate_speed_m_s;
  b.world->Initialize(b.plates);
  return b;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

bool SameState(const dem::DemWorld& a, const dem::DemWorld& b) {
  const dem::ParticleArrays& p = a.particles();
  const dem::ParticleArrays& q = b.particles();
  auto same = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0;
  };
  return same(p.x, q.x) && same(p.y, q.y) && same(p.z, q.z) && same(p.vx, q.vx) &&
         same(p.wz, q.wz) && same(p.fx, q.fx) && same(p.tz, q.tz) &&
         a.top_plate_force_z_n() == b.top_plate_force_z_n();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes = {1e3, 1e4, 1e5, 1e6};
  std::vector<double> threads = {1, 2};
  double particle_steps = 2e7;
  int repeats = 3;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (std::strcmp(argv[a], "--sizes") == 0) {
      sizes = ParseList(argv[a + 1]);
    } else if (std::strcmp(argv[a], "--threads") == 0) {
      threads = ParseList(argv[a + 1]);
    } else if (std::strcmp(argv[a], "--particle-steps") == 0) {
      particle_steps = std::atof(argv[a + 1]);
    } else if (std::strcmp(argv[a], "--repeats") == 0) {
      repeats = std::max(1, std::atoi(argv[a + 1]));
    } else {
      std::fprintf(stderr, "usage: dem_scaling_bench [--sizes 1e3,1e4,...] [--threads 1,2] [--particle-steps 2e7] [--repeats 3]\n");
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr, "usage: dem_scaling_bench [--sizes 1e3,1e4,...] [--threads 1,2] [--particle-steps 2e7] [--repeats 3]\n");
    return 2;
  }
  std::printf("bonded block, R 0.32 mm, bonds intact, plates at 50 mm/s; rates per wall second,\n"
              "median of %d repeats, thread counts interleaved within each repeat; speed-up: median of\n"
              "the per-repeat ratios to the first thread count\n", repeats);
  for (const double size : sizes) {
    const double t0 = WallSeconds();
    Block start = MakeBlock(static_cast<int>(size), 1);
    const double setup_s = WallSeconds() - t0;
    const int n = start.world->particles().size();
    const long steps = std::max(20L, static_cast<long>(particle_steps / n));
    std::unique_ptr<dem::DemWorld> reference;
    std::vector<std::vector<double>> rates(threads.size());
    std::vector<std::vector<double>> speedups(threads.size());
    std::vector<bool> identical(threads.size(), true);
    int rebuilds = 0;
    for (int r = 0; r < repeats; ++r) {
      for (std::size_t t = 0; t < threads.size(); ++t) {
        dem::DemWorld world = *start.world;
        world.SetThreads(static_cast<int>(threads[t]));
        dem::PlateState plates = start.plates;
        const double w0 = WallSeconds();
        for (long s = 0; s < steps; ++s) {
          plates.top_z_m -= start.plate_speed_m_s * world.params().time_step_s;
          world.Step(plates);
        }
        const double wall = WallSeconds() - w0;
        rates[t].push_back(static_cast<double>(n) * static_cast<double>(steps) / wall);
        speedups[t].push_back(rates[t].back() / rates[0].back());
        rebuilds = world.neighbor_builds() - start.world->neighbor_builds();
        if (reference == nullptr) reference = std::make_unique<dem::DemWorld>(world);
        identical[t] = identical[t] && SameState(world, *reference);
      }
    }
    for (std::size_t t = 0; t < threads.size(); ++t) {
      const double rate = Median(rates[t]);
      std::printf("N %8d  bonds %8d  contacts %8d  set-up %6.2f s  steps %6ld  rebuilds %3d  threads %d  "
                  "%.3g particle-steps/s  %.1f ns/particle-step  speed-up %.2f  identical to one thread %s\n",
                  n, start.world->bonds().size(), start.world->contacts().size(), setup_s, steps,
                  rebuilds, static_cast<int>(threads[t]), rate, 1e9 / rate, Median(speedups[t]),
                  identical[t] ? "yes" : "NO");
    }
    std::fflush(stdout);
  }
  return 0;
}
