// Set-up of a TPA run shared by RunTpaSimulation, the tests and the benchmark: packing,
// orientation, bonds, material pairs, time step and the plate motion.
#pragma once

#include <memory>
#include <string>

#include "dem_world.h"
#include "pellet_generator.h"
#include "pelletcal/core/simulate.h"
#include "time_step.h"

namespace pelletcal::core::dem {

// Piecewise-linear position of the moving plate (docs/model.md §5.1: down1, up1, wait, down2,
// up2) and its velocity on the segment containing t.
struct PlateProfile {
  double start_z_m = 0.0, stroke_m = 0.0, speed_m_s = 0.0, wait_s = 0.0;

  double stroke_time_s() const { return stroke_m / speed_m_s; }
  double total_time_s() const { return 4.0 * stroke_time_s() + wait_s; }
  void At(double t, double* z, double* vz) const;
};

struct TpaSetup {
  std::unique_ptr<DemWorld> world;   // bonded pellet resting on the bottom plate at z = 0
  Packing packing;                   // statistics of the generated packing
  TimeStepLimits limits;
  PlateProfile profile;
  PlateState plates;                 // state at t = 0 (top plate touching the specimen top)
  double h0_m = 0.0;                 // specimen height
  double mean_radius_m = 0.0;
  double min_radius_m = 0.0;
};

// Builds the world for a valid configuration. On failure (the pellet cannot be generated)
// returns false with the reason in *error.
bool BuildTpaSetup(const SimulationConfig& config, TpaSetup* setup, std::string* error);

// The engine's parameter set for a configuration (material pairs, bond law, gravity, skin
// relative to the given mean radius); the time step is left at 0.
WorldParams MakeWorldParams(const SimulationConfig& config, double mean_radius_m);

}  // namespace pelletcal::core::dem
