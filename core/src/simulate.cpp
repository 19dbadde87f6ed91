// The TPA double compression (docs/model.md §3 and §5): a generated, bonded pellet between two
// plates; the top plate moves down by strain x h0 at constant speed, returns, waits,
// compresses again and returns. The bottom plate is the stationary, measuring plate.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <utility>

#include "pelletcal/core/simulate.h"
#include "tpa_setup.h"

namespace pelletcal::core {
namespace {

// An overlap beyond this fraction of the smallest radius means the integration has lost
// the contact physics (Hertz is a small-strain law); the run is reported unstable.
constexpr double kUnstableOverlapRatio = 0.25;
constexpr std::int64_t kPollEverySteps = 1024;

bool AllFinite(const dem::ParticleArrays& p) {
  for (int k = 0; k < p.size(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    if (!std::isfinite(p.x[u]) || !std::isfinite(p.y[u]) || !std::isfinite(p.z[u]) ||
        !std::isfinite(p.vx[u]) || !std::isfinite(p.vy[u]) || !std::isfinite(p.vz[u])) {
      return false;
    }
  }
  return true;
}

}  // namespace

SimulationResult RunTpaSimulation(const SimulationConfig& config, const RunCallbacks& callbacks) {
  SimulationResult result;
  std::string error;
  if (!config.IsValid(&error)) {
    result.status = RunStatus::kInvalidConfig;
    result.message = error;
    return result;
  }
  // Cost guard before the pellet is built (a huge pellet would take long to generate), then
  // again below with the exact time step.
  error = CheckRunCost(config, EstimateRunCost(config));
  if (!error.empty()) {
    result.status = RunStatus::kInvalidConfig;
    result.message = error;
    return result;
  }
  const auto wall_start = std::chrono::steady_clock::now();

  // Pellet, bonds, plates and time step (docs/model.md §3.2, §4.3).
  dem::TpaSetup setup;
  if (!dem::BuildTpaSetup(config, &setup, &error)) {
    result.status = RunStatus::kInvalidConfig;
    result.message = error;
    return result;
  }
  dem::DemWorld& world = *setup.world;
  const dem::PlateProfile& profile = setup.profile;
  dem::PlateDriver driver(profile, world.params().time_step_s, config.tpa.clear_speed_factor, setup.clearance_m);
  dem::PlateState plates = setup.plates;
  const int n = std::as_const(world).particles().size();
  const double h0 = setup.h0_m;
  const double mean_radius = setup.mean_radius_m;
  const double r_min = setup.min_radius_m;
  const double dt = world.params().time_step_s;

  result.particles = n;
  result.bonds_initial = world.bonds().size();
  result.mean_bonds_per_particle = n > 0 ? 2.0 * world.bonds().size() / n : 0.0;
  result.solid_fraction = setup.packing.solid_fraction;
  result.solid_fraction_core = setup.packing.solid_fraction_core;
  result.mean_particle_radius_m = mean_radius;
  result.specimen_height_m = h0;
  result.time_step_s = dt;
  result.time_step_limit = config.numerics.time_step_s > 0.0 ? "given" : std::string(setup.limits.SmallestName());

  const double total_time = profile.total_time_s();
  // The step count in double first: converting a count beyond int64 (a time step of 1e-151 s)
  // would be undefined behaviour; such a run is refused by the limits instead.
  {
    RunCostEstimate exact = EstimateRunCost(config);
    exact.particles = n;
    exact.time_step_s = dt;
    exact.steps = std::ceil(total_time / dt - 1e-9);
    exact.particle_steps = exact.particles * exact.steps;
    exact.wall_s = exact.particle_steps * 1e-7;
    if (!(dt > 0.0) || !std::isfinite(exact.steps)) {
      result.status = RunStatus::kInvalidConfig;
      result.message = "time step " + std::to_string(dt) + " s gives no finite step count";
      return result;
    }
    error = CheckRunCost(config, exact);
    if (!error.empty()) {
      result.status = RunStatus::kInvalidConfig;
      result.message = error;
      return result;
    }
  }
  const auto total_steps = static_cast<std::int64_t>(std::ceil(total_time / dt - 1e-9));
  const double sample_interval = config.tpa.sampling_interval_s > 0.0
                                     ? config.tpa.sampling_interval_s
                                     : profile.stroke_time_s() / 200.0;

  // The fixed plate's reading is tared with the specimen resting on it, as an instrument
  // zeroes its load cell: without it the stationary plate reads the (mass-scaled) weight of the
  // pellet on top of the test force, an offset that the moving plate does not see (0.033 N for
  // the 146-sphere pellet at mass scaling 100, 2-7 % of a wet pellet's second bite).
  double weight = 0.0;
  for (const double m : std::as_const(world).particles().mass) weight += m;
  weight *= world.params().gravity_m_s2;  // the gravity the integrator applies
  result.specimen_weight_n = weight;
  auto moving_force = [&] { return world.top_plate_force_z_n(); };
  auto fixed_force = [&] { return -world.bottom_plate_force_z_n() - weight; };
  double work = 0.0, compressive_work = 0.0;
  double sum_fixed = 0.0, sum_moving = 0.0;
  int sum_count = 0;
  auto record = [&](double t, double f_moving, double f_fixed, bool regular = true) {
    CurveSample s;
    s.regular = regular;
    s.time_s = t;
    s.profile_time_s = driver.profile_time_s();
    s.gap_m = plates.top_z_m - plates.bottom_z_m;
    s.displacement_m = h0 - s.gap_m;
    s.force_moving_n = f_moving;
    s.force_fixed_n = f_fixed;
    s.intact_bonds = world.bonds().size();
    s.kinetic_energy_j = world.KineticEnergy();
    s.specimen_kinetic_energy_j = world.SpecimenKineticEnergy();
    s.external_work_j = work;
    s.compressive_work_j = compressive_work;
    result.curve.push_back(s);
  };
  record(0.0, moving_force(), fixed_force());

  auto finish = [&](RunStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.steps = world.steps();
    result.bonds_final = world.bonds().size();
    result.breaks = world.breaks();
    result.max_overlap_ratio = world.max_overlap_m() / mean_radius;
    result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    result.particle_steps_per_s =
        result.wall_s > 0.0 ? static_cast<double>(n) * static_cast<double>(result.steps) / result.wall_s : 0.0;
  };

  // Particle snapshots (numerics.snapshot_every_steps): state for viewing, from t = 0 on.
  auto take_snapshot = [&](double t) {
    Snapshot snap;
    snap.time_s = t;
    const dem::ParticleArrays& p = std::as_const(world).particles();
    const auto count = static_cast<std::size_t>(n);
    snap.xyz_m.reserve(3 * count);
    snap.velocity_m_s.reserve(3 * count);
    snap.force_n.reserve(3 * count);
    snap.radius_m.reserve(count);
    for (std::size_t u = 0; u < count; ++u) {
      for (const auto* column : {&p.x, &p.y, &p.z}) snap.xyz_m.push_back(static_cast<float>((*column)[u]));
      for (const auto* column : {&p.vx, &p.vy, &p.vz}) snap.velocity_m_s.push_back(static_cast<float>((*column)[u]));
      for (const auto* column : {&p.fx, &p.fy, &p.fz}) snap.force_n.push_back(static_cast<float>((*column)[u]));
      snap.radius_m.push_back(static_cast<float>(p.radius[u]));
    }
    const dem::BondArrays& b = world.bonds();
    for (int k = 0; k < b.size(); ++k) {
      snap.bond_pairs.push_back(b.i[static_cast<std::size_t>(k)]);
      snap.bond_pairs.push_back(b.j[static_cast<std::size_t>(k)]);
    }
    snap.bottom_plate_z_m = plates.bottom_z_m;
    snap.top_plate_z_m = plates.top_z_m;
    result.snapshots.push_back(std::move(snap));
  };
  if (config.numerics.snapshot_every_steps > 0) take_snapshot(0.0);

  // The second bite of a crushed pellet is short: at 8 % moisture it lasts about 0.04 mm of a
  // 2 mm stroke, four samples at 200 per stroke, so its length (springiness) and its area (the
  // second-cycle work, and with it gumminess) would be resolved by a few samples and would
  // depend on where the sampling grid falls on it. While the moving plate touches the specimen
  // in the second cycle the curve is therefore sampled kSecondBiteSampling times more often;
  // everywhere else the regular grid stands (the first cycle's curve is unchanged by it).
  constexpr double kSecondBiteSampling = 20.0;
  const double second_cycle_start_s = 2.0 * profile.stroke_time_s() + profile.wait_s;
  const double dense_interval = sample_interval / kSecondBiteSampling;
  double next_sample = sample_interval;
  double last_sample = 0.0;
  int progress_reported = 0;
  double previous_moving = moving_force();
  // total_steps is the step count at the test speed throughout: the last step when the plate
  // never travels faster (clear_speed_factor 1), otherwise an upper bound.
  for (std::int64_t step = 1; !driver.finished(); ++step) {
    const double t = static_cast<double>(step) * dt;
    driver.Advance(driver.needs_specimen_top() ? world.HighestParticleTop() : 0.0, &plates);
    const double vz = plates.top_vz_m_s;
    world.Step(plates);

    const double f_moving = moving_force();
    const double f_fixed = fixed_force();
    // Work of the plate on the particles, -F_moving v_z dt (trapezoidal in the force).
    work -= 0.5 * (previous_moving + f_moving) * vz * dt;
    compressive_work -= 0.5 * (std::max(previous_moving, 0.0) + std::max(f_moving, 0.0)) * vz * dt;
    previous_moving = f_moving;
    sum_fixed += f_fixed;
    sum_moving += f_moving;
    ++sum_count;

    const bool last = driver.finished();
    const bool regular_due = t >= next_sample - 0.5 * dt;
    const bool dense_due = f_moving != 0.0 && driver.profile_time_s() > second_cycle_start_s &&
                           t >= last_sample + dense_interval - 0.5 * dt;
    if (regular_due || dense_due || last) {
      // Forces are averaged over the sampling interval (an instrument integrates over its
      // sampling period; instantaneous DEM forces would alias contact vibrations).
      record(t, sum_moving / sum_count, sum_fixed / sum_count, regular_due || last);
      sum_fixed = sum_moving = 0.0;
      sum_count = 0;
      if (regular_due) next_sample += sample_interval;
      last_sample = t;
      if (!std::isfinite(result.curve.back().kinetic_energy_j) || !AllFinite(std::as_const(world).particles())) {
        std::ostringstream msg;
        msg << "unstable: non-finite particle state at t = " << t << " s (time step " << dt << " s)";
        finish(RunStatus::kUnstable, msg.str());
        return result;
      }
    }
    if (config.numerics.snapshot_every_steps > 0 && step % config.numerics.snapshot_every_steps == 0) take_snapshot(t);
    if (step % kPollEverySteps == 0 || last) {
      if (world.max_overlap_m() > kUnstableOverlapRatio * r_min) {
        std::ostringstream msg;
        msg << "unstable: overlap " << world.max_overlap_m() / r_min << " R_min at t = " << t
            << " s (time step " << dt << " s)";
        finish(RunStatus::kUnstable, msg.str());
        return result;
      }
      if (callbacks.should_cancel && callbacks.should_cancel()) {
        finish(RunStatus::kCancelled, "cancelled at t = " + std::to_string(t) + " s");
        return result;
      }
    }
    if (callbacks.on_progress) {
      const double done = last ? 1.0 : std::min(1.0, driver.profile_steps() / static_cast<double>(total_steps));
      const int percent = static_cast<int>(std::min(100.0, (100.0 * driver.profile_steps()) / static_cast<double>(total_steps)));
      if (percent > progress_reported) {
        progress_reported = percent;
        callbacks.on_progress(done);
      }
    }
  }

  finish(RunStatus::kCompleted, "completed");
  // docs/model.md §3.4 over the whole test (quasi_static.cpp).
  result.quasi_static = EvaluateQuasiStatic(result.curve, QuasiStaticInputsOf(config, h0, mean_radius));
  result.quasi_static_verdict = CheckQuasiStatic(result.quasi_static, config.quasi_static);

  TpaCurve curve;
  for (const CurveSample& s : result.curve) {
    curve.time_s.push_back(s.time_s);
    curve.displacement_m.push_back(s.displacement_m);
    curve.force_n.push_back(s.force_fixed_n);
  }
  result.tpa = AnalyzeTpa(curve, AnalysisOptionsOf(config));
  return result;
}

}  // namespace pelletcal::core
