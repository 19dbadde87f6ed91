// DEM engine throughput on one core.
//
//   dem_bench [--no-full] [--max-scale K] [--skin F] [--yield-ratio R] [--hardening-ratio H]
//             [--max-steps S]
//
// 1. The reference pellet (sample preset, default configuration) during the first
//    compression with its bonds intact: particle-steps per second, particle, bond and
//    contact counts.
// 2. The wall time of the full reference TPA simulation (RunTpaSimulation).
// 3. The same compression measurement on cylinders with about 10x, 100x and 1000x the
//    particles (diameter and height scaled by K^(1/3)), to show the cost per particle-step
//    does not grow with N.
// Rates are given per CPU second of the process (single-threaded) and per wall second.
// --yield-ratio R > 0 makes the bonds yield at R sigma_c (docs/model.md §2.13), to compare the
// elastic-perfectly-plastic bond law with the elastic one on the same pellet and time step;
// --hardening-ratio H > 0 (with --yield-ratio) makes the yield stress grow with the bond's
// plastic displacement (docs/model.md §2.14), which adds the return mapping's work per bond;
// --max-steps S caps the measured steps (a yielding pellet does not break, so give it the
// elastic run's count to compare the same stretch of the compression).
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "pelletcal/core/simulate.h"
#include "pelletcal/core/tpa_scene.h"

namespace {

using pelletcal::core::SimulationConfig;
using pelletcal::core::TpaScene;

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Steps the first compression of `config` with every bond intact: a warm-up, then up to
// `particle_steps` / N steps but never past the first bond break, repeated `repeats` times
// from the same state; the fastest repeat is reported (the others are disturbed by
// whatever else runs on the machine).
void MeasureCompression(const char* label, const SimulationConfig& config, double particle_steps,
                        int repeats, long max_steps = 0) {
  const double gen_start = WallSeconds();
  std::string error;
  const std::unique_ptr<TpaScene> scene = TpaScene::Build(config, &error);
  if (scene == nullptr) {
    std::printf("%s: set-up failed: %s\n", label, error.c_str());
    return;
  }
  const double gen_wall = WallSeconds() - gen_start;
  const int n = scene->particles();
  const int bonds0 = scene->intact_bonds();
  const double dt = scene->time_step_s();
  auto advance = [&](TpaScene& world, long count, bool stop_at_break) {
    long s = 0;
    for (; s < count; ++s) {
      if (stop_at_break && world.intact_bonds() < bonds0) break;
      world.Step();
    }
    return s;
  };
  const long budget = std::max(1000L, static_cast<long>(particle_steps / n));
  advance(*scene, std::min(2000L, budget / 10), false);  // warm-up
  const TpaScene start = *scene;

  double best_cpu = 1e300, best_wall = 1e300;
  long steps = max_steps > 0 ? std::min(budget, max_steps) : budget;
  int builds = 0, intact = 0, contacts = 0, listed = 0;
  for (int r = 0; r < repeats; ++r) {
    TpaScene world = start;
    const int builds0 = world.neighbor_builds();
    const double cpu0 = CpuSeconds(), wall0 = WallSeconds();
    const long done = advance(world, steps, true);
    const double cpu = CpuSeconds() - cpu0, wall = WallSeconds() - wall0;
    if (r == 0) steps = done;  // later repeats run exactly the same, break-free steps
    best_cpu = std::min(best_cpu, cpu);
    best_wall = std::min(best_wall, wall);
    builds = world.neighbor_builds() - builds0;
    intact = world.intact_bonds();
    contacts = world.touching_contacts();
    listed = world.listed_contacts();
  }
  const double ps = static_cast<double>(n) * static_cast<double>(steps);
  std::printf(
      "%-6s N %7d  bonds %8d (intact %8d)  contacts %7d (listed %7d)  generation %6.2f s  steps %6ld  "
      "dt %.3g s  rebuilds %4d  %.3g particle-steps/s CPU (%.3g wall)  %.1f ns/particle-step\n",
      label, n, bonds0, intact, contacts, listed, gen_wall, steps, dt, builds, ps / best_cpu,
      ps / best_wall, 1e9 * best_cpu / ps);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  bool full = true;
  int max_scale = 1000;
  double skin = 0.0;  // 0: default
  double yield_ratio = 0.0;
  double hardening_ratio = 0.0;
  long max_steps = 0;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--no-full") == 0) {
      full = false;
    } else if (std::strcmp(argv[a], "--skin") == 0 && a + 1 < argc) {
      skin = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--max-steps") == 0 && a + 1 < argc) {
      max_steps = std::atol(argv[++a]);
    } else if (std::strcmp(argv[a], "--yield-ratio") == 0 && a + 1 < argc) {
      yield_ratio = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--hardening-ratio") == 0 && a + 1 < argc) {
      hardening_ratio = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--max-scale") == 0 && a + 1 < argc) {
      max_scale = std::atoi(argv[++a]);
    } else {
      std::fprintf(stderr, "usage: dem_bench [--no-full] [--max-scale K] [--skin F] [--yield-ratio R] [--hardening-ratio H] [--max-steps S]\n");
      return 2;
    }
  }
  if (hardening_ratio > 0.0 && !(yield_ratio > 0.0)) {
    std::fprintf(stderr, "dem_bench: --hardening-ratio %g needs --yield-ratio (a hardening bond must yield)\n", hardening_ratio);
    return 2;
  }

  SimulationConfig config;
  config.pellet = pelletcal::core::SamplePelletPreset();
  // The mould packing, as in every earlier figure of this benchmark (the README compares
  // them); the engine's cost per particle-step hardly depends on how the packing was made.
  config.pellet.packing = pelletcal::core::PackingMethod::kMould;
  if (skin > 0.0) config.numerics.skin_fraction = skin;
  config.bond.yield_ratio = yield_ratio;
  config.bond.hardening_ratio = hardening_ratio;
  std::printf("reference: sample pellet %.2f x %.2f mm, R %.2f mm, plate speed %.3g m/s, safety %.2f, bonds %s\n",
              1e3 * config.pellet.diameter_m, 1e3 * config.pellet.height_m,
              1e3 * config.pellet.particle_radius_m, config.tpa.plate_speed_m_s,
              config.numerics.safety_factor,
              hardening_ratio > 0.0 ? "yielding and hardening" : yield_ratio > 0.0 ? "yielding" : "elastic");
  MeasureCompression("x1", config, 2e7, 5, max_steps);

  if (full) {
    const double cpu0 = CpuSeconds();
    const pelletcal::core::SimulationResult r = pelletcal::core::RunTpaSimulation(config);
    const double cpu = CpuSeconds() - cpu0;
    std::printf(
        "full TPA: status %s  N %d  bonds %d -> %d  steps %lld  wall %.2f s  CPU %.2f s  "
        "%.3g particle-steps/s (wall)  hardness %.3f N\n",
        pelletcal::core::RunStatusName(r.status).c_str(), r.particles, r.bonds_initial,
        r.bonds_final, static_cast<long long>(r.steps), r.wall_s, cpu, r.particle_steps_per_s,
        r.tpa.metrics.hardness_n);
    std::fflush(stdout);
  }

  for (int scale = 10; scale <= max_scale; scale *= 10) {
    SimulationConfig big = config;
    const double f = std::cbrt(static_cast<double>(scale));
    big.pellet.diameter_m *= f;
    big.pellet.height_m *= f;
    const std::string label = "x" + std::to_string(scale);
    MeasureCompression(label.c_str(), big, 4e7, scale >= 1000 ? 1 : 3);
  }
  return 0;
}
