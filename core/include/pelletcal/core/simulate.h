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
#include <string_view>
#include <vector>

#include "pelletcal/core/tpa_analysis.h"

namespace pelletcal::core {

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
  // > 0: bond only the closest pairs (relative gap d / (R_i + R_j), within creation_scale) until
  // the mean bonds per particle is this, so packings of different sphere sizes or densities
  // get the same coordination (docs/model.md §2.2); 0: every pair within creation_scale.
  double coordination = 0.0;
  double damping_ratio = 0.0;            // zeta of the optional bond dashpot, >= 0
  // sigma_y > 0: the bond is elastic-perfectly-plastic, each of its springs yields at the load
  // that gives this stress and unloads elastically from a permanent set (docs/model.md §2.13);
  // 0: elastic up to failure (the EDEM bond).
  double yield_stress_pa = 0.0;
  // > 0 (instead of yield_stress_pa): sigma_y = yield_ratio * sigma_c, so a calibration that
  // varies the critical stress varies the yield stress with it; 0: not used.
  double yield_ratio = 0.0;
  // With a yield stress: the yield stress changes with the bond's accumulated plastic
  // displacement kappa as sigma_y (1 + hardening_ratio * kappa / R_B) (docs/model.md §2.14), so
  // the pellet stiffens as it is crushed; 0: perfectly plastic; < 0: the bond softens (§2.15).
  double hardening_ratio = 0.0;
  // In [0, 1), with hardening_ratio < 0: the fraction of sigma_y a softening bond keeps, after
  // which it flows perfectly plastically (§2.15); 0: it softens to nothing and breaks.
  double residual_ratio = 0.0;
  // >= 0, with hardening_ratio != 0: a yielding bond flows perfectly plastically until its
  // plastic displacement reaches plateau_ratio * R_B, and only then hardens or softens
  // (docs/model.md §2.16), so a pellet can hold its strength through most of the stroke and
  // give way near its end; 0: the change starts with the first flow.
  double plateau_ratio = 0.0;
  // >= 0: delayed recovery (docs/model.md §2.17). The normal spring has a Kelvin element in
  // series (a spring k_n / creep_ratio in parallel with a dashpot, retardation time
  // creep_time_s), so a bond under load shortens further over time, by up to creep_ratio times
  // its elastic shortening, and gives that back over time once unloaded; 0: none.
  double creep_ratio = 0.0;
  // > 0 with creep_ratio > 0: the retardation time on the instrument's clock, s (the simulation
  // runs it faster by tpa.plate_speed_m_s / tpa.instrument_speed_m_s).
  double creep_time_s = 0.0;
  // In [0, 1], with hardening_ratio < 0: the fraction of its lost strength a softening bond's
  // springs lose in stiffness (docs/model.md §2.18), so that a crushed bond unloads softly and
  // gives back more of its deformation; 0: it unloads with its intact stiffness.
  double damage_ratio = 0.0;
  // The yield stress in Pa; 0 when the bond is elastic.
  double YieldStress() const {
    return yield_stress_pa > 0.0 ? yield_stress_pa : yield_ratio * critical_normal_stress_pa;
  }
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

// A liquid bridge between a grain and a plate (docs/model.md §1.8): moist feed sticks to the
// probe. A bridge forms when a grain touches a plate and pulls it towards the plate, with the
// capillary force of Willett et al. (2000) for a sphere against a plane, until the gap reaches
// the rupture distance V^(1/3) (Lian et al. 1993, perfect wetting); it forms again only at the
// grain's next touch. Off by default.
struct PlateLiquidBridge {
  double surface_tension_n_m = 0.0;      // gamma cos(theta), >= 0; 0: no bridges
  double volume_fraction = 0.05;         // bridge volume V / grain volume, > 0
  bool enabled() const { return surface_tension_n_m > 0.0; }
};

enum class Loading { kAxial, kRadial };   // cylinder axis perpendicular / parallel to plates
// How the pellet's packing is made (docs/model.md §4.3). kCarved: cut out of a random packing
// grown in a periodic box, so it has the requested solid fraction at any sphere size, with a
// rough surface. kMould: grown inside the rigid cylinder, with flat wall-layered faces; a
// narrow mould jams below the request (phi ~ 0.53 for 0.4 mm spheres in the 3.5 mm mould).
enum class PackingMethod { kCarved, kMould };

struct PelletOptions {
  double diameter_m = 3.5e-3;            // > 0
  double height_m = 6.8e-3;              // > 0
  double particle_radius_m = 0.4e-3;     // mean radius, > 0
  double radius_spread = 0.0;            // half-width of a uniform radius distribution relative to the mean, in [0, 0.5)
  int particle_count = 0;                // 0: derived from solid_fraction
  // Target phi, in (0, 0.74). Carved packings reach it to within one sphere; they refuse a
  // phi at which the periodic random packing jams (~0.64). A narrow mould jams below it (the
  // 3.5 mm sample mould at phi ~ 0.53): then the count is kept and the spheres stop growing at
  // the largest overlap-free radius; SimulationResult reports the achieved phi and radius.
  double solid_fraction = 0.60;
  PackingMethod packing = PackingMethod::kCarved;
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
  // Speed of the moving plate while it is clear of the specimen (no particle within a grain
  // radius, plus a liquid bridge's reach), as a multiple of plate_speed_m_s, in [1, 100]. The
  // plate still meets and leaves the specimen at plate_speed_m_s; between the strokes it
  // crosses the gap faster, which in a TPA at 30 % strain is about half the steps
  // (docs/dem.md "Plate travel between the strokes"). 1: the test speed throughout.
  double clear_speed_factor = 1.0;
  // The instrument's test speed, > 0: the clock that time-dependent laws are given on (a
  // creeping bond's bond.creep_time_s). The paper's texture analyzer ran at 2 mm/s.
  double instrument_speed_m_s = 0.002;
};

struct NumericsOptions {
  double time_step_s = 0.0;              // 0: automatic (safety_factor x the smallest limit)
  // in (0, 1]. Multiplies the smallest limit, which for the feed pellet is the
  // tangential-rotational mode of a particle-plate contact (1/omega at 1 % overlap,
  // 0.53 us); 0.4 gives 0.21 us = 0.19 x the Rayleigh time (docs/dem.md: converged).
  double safety_factor = 0.4;
  double mass_scaling = 1.0;             // density multiplier s^2 >= 1 (dynamically equivalent to faster plates)
  // Multiplier beta >= 1 of every grain's moment of inertia on top of mass_scaling (docs/dem.md,
  // "Rotational inertia scaling"). A bonded grain's fastest mode is its rotation against its
  // bonds' shear springs (lever arm R, inertia 0.4 m R^2); beta lifts that limit by sqrt(beta)
  // until a translational one binds. Statics are unchanged; it is kept honest, as mass scaling
  // is, by the quasi-static check and a paired study.
  double rotational_inertia_scaling = 1.0;
  double gravity_m_s2 = 0.0;             // along -z, >= 0
  double skin_fraction = 0.1;            // Verlet skin relative to the mean radius, > 0
  // Cundall local damping alpha in [0, 1): F -= alpha |F| sign(v) per component (PFC;
  // Potyondy & Cundall 2004 use 0.7 for quasi-static tests). Does not act on free flight.
  double local_damping = 0.0;
  // >= 1: threads inside this run. Any count gives the same bits as one thread; worth it from
  // about 1e4 spheres, while the calibration runs its small pellets side by side instead
  // (docs/dem.md, "Threads").
  int threads = 1;
  int snapshot_every_steps = 0;          // 0: no particle snapshots
  // Cost guards (docs/simulate.md "Limits"): a run whose step count or particle count x
  // step count exceeds these is refused before stepping, with the estimate in the message.
  std::int64_t max_steps = 100'000'000;            // >= 1
  double max_particle_steps = 1e12;                // > 0 (about a day at 90 ns each)
};

// Thresholds of the quasi-static check (docs/model.md §3.4, docs/dem.md "Quasi-static
// evidence"), applied to every loaded segment that is judged.
//
// The kinetic energy judged is the specimen's (particles bonded or touching another particle):
// a grain knocked loose keeps its energy, which no plate feels, for the rest of the test. It is
// judged on its mean over the segment by default. Brittle bond failure throws fragments out
// with stored elastic energy, whatever the loading rate: the largest KE / W of the rate study
// in docs/dem.md (measured with the total kinetic energy) stays at 1.3-3 % when the plate speed
// is halved twice, while the segment mean falls with the speed (0.78 -> 0.60 -> 0.38 % after
// the peak). A burst lasts a fixed physical time, so its weight in the mean is proportional to
// the loading rate: the mean tests the rate, the maximum tests the material.
//
// The second compression carries the springiness, gumminess, cohesiveness and standard
// chewiness; hardness and first-cycle work are measured before it. A calibration that matches
// none of those does not judge it (judge_second_compression = false; the evidence is still
// recorded and reported).
enum class KineticStatistic { kMean, kMax };
std::string_view KineticStatisticName(KineticStatistic statistic);  // "mean", "max"
struct QuasiStaticCriteria {
  double max_inertial_number = 1e-3;        // GDR MiDi (2004) quasi-static regime
  double max_force_imbalance = 0.02;        // |F_moving - F_fixed| / F_ref
  double max_kinetic_to_work = 0.01;        // KE / W, the statistic below over the segment
  KineticStatistic kinetic_statistic = KineticStatistic::kMean;
  bool judge_second_compression = true;
  bool IsValid(std::string* error) const;   // limits > 0 (names the key "quasi_static.*")
};

struct SimulationConfig {
  Material particle;                     // restitution and friction: particle-particle contacts
  // Steel plates; restitution and friction here are those of particle-plate contacts.
  Material plate{7800.0, 210e9, 0.3, 0.5, 0.3, 0.0};
  PlateLiquidBridge plate_bridge;        // grain-plate liquid bridges (keys plate.liquid_bridge_*)
  BondParameters bond;
  PelletOptions pellet;
  TpaProtocol tpa;
  NumericsOptions numerics;
  // Analysis of the simulated curve (averaging window, fracturability drop, area
  // convention). Its trigger_force_n is not used: the protocol's tpa.trigger_force_n is the
  // one trigger of both the test and its analysis, as on the instrument.
  TpaAnalysisOptions analysis;
  // The criteria the run's quasi-static evidence is judged by (SimulationResult::quasi_static_verdict).
  QuasiStaticCriteria quasi_static;
  bool IsValid(std::string* error) const;  // message names the field, its value and the rule
};

struct CurveSample {
  double time_s;
  // The plate profile's clock: time_s plus the profile time gained while the plate travelled
  // clear of the specimen at TpaProtocol::clear_speed_factor (>= time_s; the strokes are
  // segmented on it).
  double profile_time_s = 0.0;
  double gap_m;                  // plate separation
  double displacement_m;         // h0 - gap (probe travel into the specimen)
  double force_moving_n;         // on the moving plate, compression positive
  // On the stationary plate (the measured force), tared: less the specimen's weight (mass x
  // mass scaling x gravity, SimulationResult::specimen_weight_n), which the plate carries at rest.
  double force_fixed_n;
  int intact_bonds;
  double kinetic_energy_j;       // of every particle
  double external_work_j;        // work done by the moving plate so far
  // The same, of its compressive force only: a plate that pulls on grains stuck to it by liquid
  // bridges (docs/model.md §1.8) does negative work on the specimen, which is not the loading
  // the quasi-static check weighs the kinetic energy against (without bridges the two agree up
  // to the dashpot's small pull as a contact opens).
  double compressive_work_j = 0.0;
  // Kinetic energy of the particles that belong to the specimen: bonded, or touching another
  // particle. A grain knocked loose (no bond, no particle contact) is debris: it may roll on a
  // plate for the rest of the test without resistance, and no plate force feels it. The
  // quasi-static check compares this one with the work (docs/dem.md).
  double specimen_kinetic_energy_j = 0.0;
  // False for the extra samples of the second bite (docs/dem.md "Curve sampling"): the
  // quasi-static evidence is judged on the regular grid, with each regular sample's forces
  // averaged over the whole interval since the previous regular sample.
  bool regular = true;
};

enum class BreakMode { kTension, kShear };
struct BreakEvent {
  double time_s;
  double x_m, y_m, z_m;          // bond point
  BreakMode mode;
  int particle_a, particle_b;
};

struct Snapshot {                // particle state at one instant (optional output)
  double time_s = 0.0;
  std::vector<float> xyz_m;      // 3 per particle
  std::vector<int> bond_pairs;   // 2 per intact bond
  std::vector<float> radius_m;   // 1 per particle; may be left empty for a monodisperse pellet
  std::vector<float> velocity_m_s;  // 3 per particle (may be empty)
  std::vector<float> force_n;       // 3 per particle: contact and bond forces of the last step (may be empty)
  double bottom_plate_z_m = 0.0, top_plate_z_m = 0.0;  // the plates' planes
};

// ---- Quasi-static evidence (docs/model.md §3.4, docs/dem.md "Quasi-static evidence") ------
//
// A run is judged over the whole test, in three segments of the curve:
//   before_peak         first downstroke, from the trigger to the hardness peak (the sample
//                       with the largest F_fixed of the first downstroke, included);
//   after_peak          the rest of the first downstroke (brittle failure and crumbling,
//                       20-80 % of the first-cycle work A1);
//   second_compression  the second downstroke.
// The upstrokes and the wait carry no TPA metric of their own and are not evaluated.
//
// Which samples count, per segment:
//   * the samples AnalyzeTpa measures the stroke on: from the stroke's trigger sample (first
//     F_fixed >= tpa.trigger_force_n of the downstroke) to the end of the downstroke, and of
//     those the "contact samples", max(F_moving, F_fixed) > 0 (some particle touched a plate
//     during the sampling interval). Not F_fixed >= a fraction of the peak: the post-peak
//     crumbling runs at 10-50 % of the peak and carries most of the post-peak work, and a
//     sample where only the moving plate pushes (F_fixed ~ 0) is exactly the inertial case the
//     imbalance must see. The imbalance is normalised by the stroke's peak force, so low-force
//     samples cannot inflate it. A sample without any plate contact carries no force into the
//     metrics; its kinetic energy is that of free debris.
//   * the kinetic-energy ratio uses those samples from the first one at which F_fixed reaches
//     half the stroke's peak onwards. In the toe of a stroke the work W -> 0 while the kinetic
//     energy of moving the pellet at plate speed does not, so KE/W is meaningless there
//     whatever the speed (the old loading-branch rule, kept). After the peak of the first
//     stroke every contact sample counts. KE > 0 with W <= 0 gives +inf.
//   * W in KE/W is the external work done since the stroke began: for the first stroke the
//     total work; for the second stroke W(t) - W(start of the second downstroke). The total
//     work would include the whole first cycle (larger than the second for a pellet crushed
//     in the first stroke) and hide a dynamic second stroke, whose own work (A2, and through
//     it cohesiveness, gumminess and chewiness) is what the test measures.
struct QuasiStaticSegment {
  int samples = 0;                          // contact samples evaluated (count); 0: not loaded, all values NaN
  double peak_force_n = kNoValue;           // largest F_fixed in the segment (N)
  // Force the imbalance is normalised by (N): the stroke's peak F_fixed (the hardness peak for
  // before_peak and after_peak, the second-stroke peak for second_compression).
  double reference_force_n = kNoValue;
  double kinetic_to_work_max = kNoValue;    // max KE / W over the segment (-), W since the stroke began
  double kinetic_to_work_mean = kNoValue;   // mean of the same ratio over the same samples (-); reported only
  double force_imbalance_max = kNoValue;    // max |F_moving - F_fixed| / reference_force_n (-)
  // I = (v / h0) d sqrt(rho_scaled / P) (-): v plate speed (m/s), h0 specimen height (m), d mean
  // grain diameter (m), rho_scaled particle density x mass scaling (kg/m^3), P = peak_force_n /
  // A (Pa), A = pi D^2 / 4 (axial) or D H (radial) (m^2).
  double inertial_number = kNoValue;
};

struct QuasiStaticEvidence {
  QuasiStaticSegment before_peak;           // first downstroke up to the hardness peak
  QuasiStaticSegment after_peak;            // first downstroke after the peak
  QuasiStaticSegment second_compression;    // second downstroke
  // Largest value over the segments that carry load (-); NaN when none does.
  double kinetic_to_work_max = kNoValue;
  double force_imbalance_max = kNoValue;
  double inertial_number_max = kNoValue;
};

// The segments in time order: name (file keys: "before_peak", ...), description for messages
// ("first compression before the peak", ...), member. The one list the writers use.
struct QuasiStaticSegmentInfo {
  std::string_view name;
  std::string_view description;
  QuasiStaticSegment QuasiStaticEvidence::*field;
};
const std::vector<QuasiStaticSegmentInfo>& QuasiStaticSegmentTable();

// What EvaluateQuasiStatic needs besides the curve; QuasiStaticInputsOf fills it from a run.
struct QuasiStaticInputs {
  double plate_speed_m_s = 0.0;             // v (m/s)
  double specimen_height_m = 0.0;           // h0 (m)
  double stroke_time_s = 0.0;               // duration of one downstroke (s)
  double wait_s = 0.0;                      // pause between the strokes (s)
  double trigger_force_n = 0.0;             // a stroke is measured from its first F_fixed >= this (N)
  double grain_diameter_m = 0.0;            // d, mean grain diameter (m)
  double density_kg_m3 = 0.0;               // rho_scaled, particle density x mass scaling (kg/m^3)
  double loaded_area_m2 = 0.0;              // A (m^2)
};
QuasiStaticInputs QuasiStaticInputsOf(const SimulationConfig& config, double specimen_height_m,
                                      double mean_particle_radius_m);

// The evidence of a curve sampled as RunTpaSimulation samples it (first downstroke
// t in [0, T], second downstroke t in (2T + wait, 3T + wait], T = stroke_time_s). Pure.
QuasiStaticEvidence EvaluateQuasiStatic(const std::vector<CurveSample>& curve, const QuasiStaticInputs& inputs);

struct QuasiStaticVerdict {
  bool pass = false;
  // One line. On failure: the first failing quantity in time order (segments before_peak,
  // after_peak, second_compression; in each: inertial number, force imbalance, kinetic
  // energy / work), its segment, value and limit, e.g. "kinetic energy / work 0.031 > 0.01 in
  // the first compression after the peak". On success: the largest values against the limits.
  std::string reason;
};

// Pure. A segment without samples is skipped (nothing is measured there: an empty after_peak
// means the peak is the last sample of the stroke, an empty second_compression that the force
// never reached the trigger again), except before_peak: a run without it has no evidence and
// fails. A value above its limit fails, and so does a NaN or +inf value of a loaded segment.
QuasiStaticVerdict CheckQuasiStatic(const QuasiStaticEvidence& evidence, const QuasiStaticCriteria& criteria = {});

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
  double specimen_weight_n = 0.0;        // tared off the fixed plate's force (mass-scaled; 0 without gravity)
  double max_overlap_ratio = 0.0;        // largest contact overlap during the run / mean radius
  std::int64_t steps = 0;
  double time_step_s = 0.0;
  // What set the automatic time step ("bond_rotation", "bond_translation", "hertz_plate",
  // "hertz_pair", "rayleigh"), or "given" (numerics.time_step_s > 0). A step set by
  // "bond_rotation" can be lifted with numerics.rotational_inertia_scaling (docs/dem.md).
  std::string time_step_limit;
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
  std::vector<CurveSample> curve;
  std::vector<BreakEvent> breaks;
  std::vector<Snapshot> snapshots;
  QuasiStaticEvidence quasi_static;
  QuasiStaticVerdict quasi_static_verdict;  // CheckQuasiStatic(quasi_static, config.quasi_static)
  // AnalyzeTpa of (displacement, force_fixed) with config.analysis and tpa.trigger_force_n:
  // the run's final metrics, the same numbers every front end reports.
  TpaAnalysis tpa;
};

struct RunCallbacks {
  std::function<void(double fraction_done)> on_progress;  // called at most ~100 times
  std::function<bool()> should_cancel;                    // polled periodically
};

SimulationResult RunTpaSimulation(const SimulationConfig& config, const RunCallbacks& callbacks = {});

// What a run will cost, estimated from the configuration alone (no pellet is built): the
// sphere count, the time step (the given one, or the automatic one for spheres of the smallest
// nominal radius with six bonds each; the jammed packing may end with smaller spheres), the
// steps of the whole protocol, particle-steps, curve samples and the peak memory.
struct RunCostEstimate {
  double particles = 0.0;
  double time_step_s = 0.0;
  double steps = 0.0;
  double particle_steps = 0.0;
  double curve_samples = 0.0;
  double snapshots = 0.0;
  double memory_bytes = 0.0;
  double wall_s = 0.0;  // at ~1e-7 s per particle-step on one core
};
RunCostEstimate EstimateRunCost(const SimulationConfig& config);
// The first cost limit (numerics.max_steps, numerics.max_particle_steps) `estimate` exceeds,
// as one line naming the key, its value and the estimate; empty when within both.
std::string CheckRunCost(const SimulationConfig& config, const RunCostEstimate& estimate);

// The options RunTpaSimulation analyses its curve with: config.analysis with the protocol's
// trigger force.
TpaAnalysisOptions AnalysisOptionsOf(const SimulationConfig& config);

std::string RunStatusName(RunStatus status);

}  // namespace pelletcal::core
