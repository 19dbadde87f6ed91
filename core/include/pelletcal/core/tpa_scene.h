// A TPA run stepped by hand: the bonded pellet, the plates and the plate motion exactly as
// RunTpaSimulation sets them up, without its recording, snapshots and analysis. For
// throughput measurements (experiments/bench/dem_bench). Copies are independent states, so a
// warmed-up scene can be replayed several times from the same point.
#pragma once

#include <memory>
#include <string>

#include "pelletcal/core/simulate.h"

namespace pelletcal::core {

class TpaScene {
 public:
  // The scene of a valid configuration at t = 0 (top plate touching the specimen top), or
  // nullptr with the reason in *error when the pellet cannot be generated.
  static std::unique_ptr<TpaScene> Build(const SimulationConfig& config, std::string* error);

  TpaScene(const TpaScene& other);
  TpaScene& operator=(const TpaScene& other);
  ~TpaScene();

  // One time step; the top plate follows the TPA profile (down, up, wait, down, up).
  void Step();

  double time_s() const;
  double time_step_s() const;
  int particles() const;
  int intact_bonds() const;
  int listed_contacts() const;    // pairs in the Verlet contact list
  int touching_contacts() const;  // listed pairs whose spheres overlap
  int neighbor_builds() const;    // contact-list rebuilds since the start

 private:
  struct State;
  explicit TpaScene(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace pelletcal::core
