// Set-up of a TPA run shared by RunTpaSimulation, the tests and the benchmark: packing,
// orientation, bonds, material pairs, time step and the plate motion.
#pragma once

#include <cstdint>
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

// The moving plate's commanded motion, stepped with the world. The profile has its own clock,
// which runs with the simulation's except while the plate travels clear of the specimen: when
// every particle stays more than `clearance_m` below the plate over a whole step of a moving
// segment, that step advances the profile by `clear_speed_factor` steps (the plate crosses the
// gap between the strokes faster; it meets and leaves the specimen at the test speed, and waits
// keep their length). The profile clock is counted in whole nominal and fast steps, so with a
// factor of 1 it is step x dt, exactly the simulation's clock.
class PlateDriver {
 public:
  PlateDriver(const PlateProfile& profile, double time_step_s, double clear_speed_factor, double clearance_m);

  // The plate state for the next step, given the highest particle top now (m); advances the
  // profile clock by one step.
  void Advance(double highest_particle_top_m, PlateState* plates);
  double profile_time_s() const { return Steps(nominal_steps_, fast_steps_) * dt_; }
  // The profile clock in nominal steps (the step count at factor 1).
  double profile_steps() const { return Steps(nominal_steps_, fast_steps_); }
  // Whether the profile's end has been reached (the run is over).
  bool finished() const;
  // Whether Advance needs the highest particle top (false: any value will do, and the caller
  // may skip computing it).
  bool needs_specimen_top() const { return factor_ > 1.0; }
  std::int64_t fast_steps() const { return fast_steps_; }

 private:
  // Nominal plus factor x fast steps: exact whole numbers at factor 1.
  double Steps(std::int64_t nominal, std::int64_t fast) const {
    return static_cast<double>(nominal) + factor_ * static_cast<double>(fast);
  }
  PlateProfile profile_;
  double dt_ = 0.0, factor_ = 1.0, clearance_m_ = 0.0;
  std::int64_t nominal_steps_ = 0, fast_steps_ = 0;
  double end_steps_ = 0.0;  // the profile's length in nominal steps
};

struct TpaSetup {
  std::unique_ptr<DemWorld> world;   // bonded pellet resting on the bottom plate at z = 0
  Packing packing;                   // statistics of the generated packing
  TimeStepLimits limits;
  PlateProfile profile;
  PlateState plates;                 // state at t = 0 (top plate touching the specimen top)
  double clearance_m = 0.0;          // PlateDriver's: a grain radius, plus a bridge's reach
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
