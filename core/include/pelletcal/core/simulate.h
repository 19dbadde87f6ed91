// The embedded DEM engine: a bonded-particle pellet squeezed between two rigid plates in a
// TPA double compression. Value types in, value types out; particles, contacts, bonds and
// the neighbour grid stay private to core/src. All quantities are SI.
//
// Physics (docs/model.md §1-3): Hertz-Mindlin (no slip) contacts with Tsuji damping and
// a Coulomb limit; Potyondy-Cundall parallel bonds in EDEM form (incremental normal/shear
// force, twisting and bending moments, tensile/shear stress breakage); velocity Verlet for
// translation and rotation; plates move kinematically.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pelletcal/core/tpa_analysis.h"

namespace pelletcal::core {

inline constexpr const char* kVersion = "0.1.0";

struct Material {
  double density_kg_m3 = 860.0;          // > 0
  double youngs_modulus_pa = 3e9;        // > 0
  double poisson_ratio = 0.3;            // in (-1, 0.5)
  double restitution = 0.5;              // in (0, 1]
  double friction_sliding = 0.5;         // >= 0
  double friction_rolling = 0.0;         // >= 0
};

// Potyondy-Cundall parallel bond (EDEM "Bonding V2" parameters).
struct BondParameters {
  double normal_stiffness_n_m3 = 1e9;    // k_n, stiffness per unit area, > 0
  double shear_stiffness_n_m3 = 1e9;     // k_t, > 0
  double critical_normal_stress_pa = 40e3;  // sigma_c, > 0
  double critical_shear_stress_pa = 40e3;   // tau_c, > 0
  double disc_scale = 1.1;               // lambda_B: R_B = disc_scale * min(R_i, R_j), > 0
  double creation_scale = 1.05;          // lambda_c: bond if d <= creation_scale (R_i + R_j), >= 1
  double damping_ratio = 0.0;            // zeta of the optional bond dashpot, >= 0
};

// The three factors the calibration varies, in the units of the paper's Table 3 as
// reinterpreted in docs/model.md §2.11-2.12. This struct and ToBondParameters are the one place
// where the mapping is written.
struct CalibrationFactors {
  double bond_stiffness_n_m3 = 1e9;      // k_n = k_t
  double critical_stress_pa = 40e3;      // sigma_c = tau_c
  double bond_radius_scale = 1.1;        // lambda_B
};
BondParameters ToBondParameters(const CalibrationFactors& factors, BondParameters base = {});

enum class Loading { kAxial, kRadial };   // cylinder axis perpendicular / parallel to plates

struct PelletOptions {
  double diameter_m = 3.5e-3;            // > 0
  double height_m = 6.8e-3;              // > 0
  double particle_radius_m = 0.4e-3;     // mean radius, > 0
  double radius_spread = 0.0;            // half-width of a uniform radius distribution relative to the mean, in [0, 0.5)
  int particle_count = 0;                // 0: derived from solid_fraction
  // Target phi, in (0, 0.74). A narrow mould jams below it (the 3.5 mm sample mould at
  // phi ~ 0.55): then the count is kept and the spheres stop growing at the largest
  // overlap-free radius; SimulationResult reports the achieved phi and radius.
  double solid_fraction = 0.60;
  std::uint64_t seed = 1;                // packing seed
  Loading loading = Loading::kAxial;
};
// Presets: the measured pellet (3.5 x 6.8 mm) and the paper's model pellet (6 x 6.5 mm).
PelletOptions SamplePelletPreset();
PelletOptions PaperPelletPreset();

struct TpaProtocol {
  double strain = 0.30;                  // compression per stroke relative to specimen height, in (0, 1)
  // Speed of the moving plate, > 0. 0.025 m/s (12.5x the instrument's 2 mm/s) keeps both
  // loading directions quasi-static (inertial number < 1e-3; hardness and loading-branch
  // work within 3 % of the half speed); docs/dem.md gives the rate study.
  double plate_speed_m_s = 0.025;
  double wait_s = 0.0;                   // pause between the two compressions, >= 0
  double sampling_interval_s = 0.0;      // curve sampling; 0: 200 samples per stroke
  double trigger_force_n = 0.2;          // TPA trigger, >= 0
};

struct NumericsOptions {
  double time_step_s = 0.0;              // 0: automatic (safety_factor x the smallest limit)
  // in (0, 1]. Multiplies the smallest limit, which for the feed pellet is the
  // tangential-rotational mode of a particle-plate contact (1/omega at 1 % overlap,
  // 0.53 us); 0.4 gives 0.21 us = 0.19 x the Rayleigh time (docs/dem.md: converged).
  double safety_factor = 0.4;
  double mass_scaling = 1.0;             // density multiplier s^2 >= 1 (dynamically equivalent to faster plates)
  double gravity_m_s2 = 0.0;             // along -z, >= 0
  double skin_fraction = 0.1;            // Verlet skin relative to the mean radius, > 0
  // Cundall local damping alpha in [0, 1): F -= alpha |F| sign(v) per component (PFC;
  // Potyondy & Cundall 2004 use 0.7 for quasi-static tests). Does not act on free flight.
  double local_damping = 0.0;
  // >= 1. Accepted, but the engine steps on one thread: results must not depend on the
  // thread count, and the calibration runs its design points in parallel instead
  // (docs/dem.md, "Threads").
  int threads = 1;
  int snapshot_every_steps = 0;          // 0: no particle snapshots
};

struct SimulationConfig {
  Material particle;                     // restitution and friction: particle-particle contacts
  // Steel plates; restitution and friction here are those of particle-plate contacts.
  Material plate{7800.0, 210e9, 0.3, 0.5, 0.3, 0.0};
  BondParameters bond;
  PelletOptions pellet;
  TpaProtocol tpa;
  NumericsOptions numerics;
  // Analysis of the simulated curve (averaging window, fracturability drop, area
  // convention). Its trigger_force_n is not used: the protocol's tpa.trigger_force_n is the
  // one trigger of both the test and its analysis, as on the instrument.
  TpaAnalysisOptions analysis;
  bool IsValid(std::string* error) const;  // message names the field, its value and the rule
};

struct CurveSample {
  double time_s;
  double gap_m;                  // plate separation
  double displacement_m;         // h0 - gap (probe travel into the specimen)
  double force_moving_n;         // on the moving plate, compression positive
  double force_fixed_n;          // on the stationary plate (the measured force)
  int intact_bonds;
  double kinetic_energy_j;
  double external_work_j;        // work done by the moving plate so far
};

enum class BreakMode { kTension, kShear };
struct BreakEvent {
  double time_s;
  double x_m, y_m, z_m;          // bond point
  BreakMode mode;
  int particle_a, particle_b;
};

struct Snapshot {                // positions and radii at one instant (optional output)
  double time_s;
  std::vector<float> xyz_m;      // 3 per particle
  std::vector<int> bond_pairs;   // 2 per intact bond
  std::vector<float> radius_m;   // 1 per particle; may be left empty for a monodisperse pellet
};

// docs/model.md §3.4 checks, evaluated on the loading branch of the first compression: the
// first-downstroke samples with F_fixed >= F_max / 2 up to the peak.
struct QuasiStaticEvidence {
  double kinetic_to_work_ratio = kNoValue;   // max KE / external work around the peak
  double force_imbalance = kNoValue;         // |F_moving - F_fixed| / F_max around the peak
  double inertial_number = kNoValue;
  // Max KE / external work after the peak (rest of the first downstroke with
  // F_fixed >= F_max / 2): the energy released by brittle failure into fragment motion.
  double kinetic_to_work_after_peak = kNoValue;
};

enum class RunStatus { kNotRun, kCompleted, kInvalidConfig, kUnstable, kCancelled };

struct SimulationResult {
  RunStatus status = RunStatus::kNotRun;
  std::string message = "RunTpaSimulation was not called.";
  int particles = 0;
  int bonds_initial = 0, bonds_final = 0;
  double mean_bonds_per_particle = 0.0;
  double solid_fraction = 0.0;           // sum of sphere volumes / nominal cylinder volume
  double solid_fraction_core = 0.0;      // point-sampled >= one mean diameter from the mould walls
  double mean_particle_radius_m = 0.0;   // achieved; below particle_radius_m if the mould jammed
  double specimen_height_m = 0.0;        // between the plates, before the test
  double max_overlap_ratio = 0.0;        // largest contact overlap during the run / mean radius
  std::int64_t steps = 0;
  double time_step_s = 0.0;
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
  std::vector<CurveSample> curve;
  std::vector<BreakEvent> breaks;
  std::vector<Snapshot> snapshots;
  QuasiStaticEvidence quasi_static;
  // AnalyzeTpa of (displacement, force_fixed) with config.analysis and tpa.trigger_force_n:
  // the run's final metrics, the same numbers every front end reports.
  TpaAnalysis tpa;
};

struct RunCallbacks {
  std::function<void(double fraction_done)> on_progress;  // called at most ~100 times
  std::function<bool()> should_cancel;                    // polled periodically
};

SimulationResult RunTpaSimulation(const SimulationConfig& config, const RunCallbacks& callbacks = {});

// The options RunTpaSimulation analyses its curve with: config.analysis with the protocol's
// trigger force.
TpaAnalysisOptions AnalysisOptionsOf(const SimulationConfig& config);

std::string RunStatusName(RunStatus status);

}  // namespace pelletcal::core
