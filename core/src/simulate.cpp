// The TPA double compression (docs/model.md §3 and §5): a generated, bonded pellet between two
// plates; the top plate moves down by strain x h0 at constant speed, returns, waits,
// compresses again and returns. The bottom plate is the stationary, measuring plate.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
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

// Quasi-static checks of docs/model.md §3.4 on the first compression: the loading branch up to
// the peak (samples with F_fixed >= half the peak), and separately the rest of the
// downstroke above half the peak. After the peak the kinetic energy is that of fragments
// thrown out by the failure, which is set by the stored elastic energy rather than by the
// loading rate, so it is reported but not used as evidence of quasi-static loading.
QuasiStaticEvidence EvaluateQuasiStatic(const std::vector<CurveSample>& curve,
                                        const SimulationConfig& config, double stroke_time_s,
                                        double h0, double mean_radius) {
  QuasiStaticEvidence q;
  double peak = 0.0;
  std::size_t peak_index = 0;
  for (std::size_t k = 0; k < curve.size(); ++k) {
    if (curve[k].time_s <= stroke_time_s && curve[k].force_fixed_n > peak) {
      peak = curve[k].force_fixed_n;
      peak_index = k;
    }
  }
  if (!(peak > 0.0)) return q;
  double ke_ratio = 0.0, ke_after = 0.0, imbalance = 0.0;
  for (std::size_t k = 0; k < curve.size(); ++k) {
    const CurveSample& s = curve[k];
    if (s.time_s > stroke_time_s || s.force_fixed_n < 0.5 * peak) continue;
    const double ratio = s.external_work_j > 0.0 ? s.kinetic_energy_j / s.external_work_j : 0.0;
    if (k <= peak_index) {
      ke_ratio = std::max(ke_ratio, ratio);
      imbalance = std::max(imbalance, std::abs(s.force_moving_n - s.force_fixed_n) / peak);
    } else {
      ke_after = std::max(ke_after, ratio);
    }
  }
  q.kinetic_to_work_ratio = ke_ratio;
  q.force_imbalance = imbalance;
  q.kinetic_to_work_after_peak = ke_after;
  // I = gamma_dot d sqrt(rho / P), gamma_dot = v / h0, d = mean diameter, rho the simulated
  // (mass-scaled) particle density, P = peak force over the loaded cross-section.
  const PelletOptions& o = config.pellet;
  const double area = o.loading == Loading::kAxial ? 0.25 * std::numbers::pi * o.diameter_m * o.diameter_m
                                                   : o.diameter_m * o.height_m;
  const double pressure = peak / area;
  const double density = config.particle.density_kg_m3 * config.numerics.mass_scaling;
  q.inertial_number = config.tpa.plate_speed_m_s / h0 * 2.0 * mean_radius * std::sqrt(density / pressure);
  return q;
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
  dem::PlateState plates = setup.plates;
  const int n = world.particles().size();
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

  const double total_time = profile.total_time_s();
  const auto total_steps = static_cast<std::int64_t>(std::ceil(total_time / dt - 1e-9));
  const double sample_interval = config.tpa.sampling_interval_s > 0.0
                                     ? config.tpa.sampling_interval_s
                                     : profile.stroke_time_s() / 200.0;

  auto moving_force = [&] { return world.top_plate_force_z_n(); };
  auto fixed_force = [&] { return -world.bottom_plate_force_z_n(); };
  double work = 0.0;
  double sum_fixed = 0.0, sum_moving = 0.0;
  int sum_count = 0;
  auto record = [&](double t, double f_moving, double f_fixed) {
    CurveSample s;
    s.time_s = t;
    s.gap_m = plates.top_z_m - plates.bottom_z_m;
    s.displacement_m = h0 - s.gap_m;
    s.force_moving_n = f_moving;
    s.force_fixed_n = f_fixed;
    s.intact_bonds = world.bonds().size();
    s.kinetic_energy_j = world.KineticEnergy();
    s.external_work_j = work;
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

  double next_sample = sample_interval;
  int progress_reported = 0;
  double previous_moving = moving_force();
  for (std::int64_t step = 1; step <= total_steps; ++step) {
    const double t = static_cast<double>(step) * dt;
    double z = 0.0, vz = 0.0;
    profile.At(t, &z, &vz);
    plates.top_z_m = z;
    plates.top_vz_m_s = vz;
    world.Step(plates);

    const double f_moving = moving_force();
    const double f_fixed = fixed_force();
    // Work of the plate on the particles, -F_moving v_z dt (trapezoidal in the force).
    work -= 0.5 * (previous_moving + f_moving) * vz * dt;
    previous_moving = f_moving;
    sum_fixed += f_fixed;
    sum_moving += f_moving;
    ++sum_count;

    const bool last = step == total_steps;
    if (t >= next_sample - 0.5 * dt || last) {
      // Forces are averaged over the sampling interval (an instrument integrates over its
      // sampling period; instantaneous DEM forces would alias contact vibrations).
      record(t, sum_moving / sum_count, sum_fixed / sum_count);
      sum_fixed = sum_moving = 0.0;
      sum_count = 0;
      next_sample += sample_interval;
      if (!std::isfinite(result.curve.back().kinetic_energy_j) || !AllFinite(world.particles())) {
        std::ostringstream msg;
        msg << "unstable: non-finite particle state at t = " << t << " s (time step " << dt << " s)";
        finish(RunStatus::kUnstable, msg.str());
        return result;
      }
    }
    if (config.numerics.snapshot_every_steps > 0 && step % config.numerics.snapshot_every_steps == 0) {
      Snapshot snap;
      snap.time_s = t;
      const dem::ParticleArrays& p = world.particles();
      snap.xyz_m.reserve(3 * static_cast<std::size_t>(n));
      for (int k = 0; k < n; ++k) {
        const auto u = static_cast<std::size_t>(k);
        snap.xyz_m.push_back(static_cast<float>(p.x[u]));
        snap.xyz_m.push_back(static_cast<float>(p.y[u]));
        snap.xyz_m.push_back(static_cast<float>(p.z[u]));
      }
      const dem::BondArrays& b = world.bonds();
      for (int k = 0; k < b.size(); ++k) {
        snap.bond_pairs.push_back(b.i[static_cast<std::size_t>(k)]);
        snap.bond_pairs.push_back(b.j[static_cast<std::size_t>(k)]);
      }
      result.snapshots.push_back(std::move(snap));
    }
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
      const int percent = static_cast<int>((100 * step) / total_steps);
      if (percent > progress_reported) {
        progress_reported = percent;
        callbacks.on_progress(static_cast<double>(step) / static_cast<double>(total_steps));
      }
    }
  }

  finish(RunStatus::kCompleted, "completed");
  result.quasi_static =
      EvaluateQuasiStatic(result.curve, config, profile.stroke_time_s(), h0, mean_radius);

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
