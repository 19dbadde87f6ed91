#include "time_step.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <vector>

namespace pelletcal::core::dem {

double TimeStepLimits::Smallest() const {
  return std::min({rayleigh_s, hertz_pair_s, hertz_plate_s, bond_s});
}

std::string_view TimeStepLimits::SmallestName() const {
  const double smallest = Smallest();
  if (bond_s == smallest) return bond_rotation_s == bond_s ? "bond_rotation" : "bond_translation";
  if (hertz_plate_s == smallest) return "hertz_plate";
  if (hertz_pair_s == smallest) return "hertz_pair";
  return "rayleigh";
}

TimeStepLimits EstimateTimeStepLimits(const ParticleArrays& p, const Material& particle,
                                      const HertzMindlinParams& pair,
                                      const HertzMindlinParams& plate, const BondArrays& bonds,
                                      const BondLaw& law, double rotational_inertia_scale) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  TimeStepLimits limits{kInf, kInf, kInf, kInf, kInf};
  const double nu = particle.poisson_ratio;
  const double shear_modulus = particle.youngs_modulus_pa / (2.0 * (1.0 + nu));
  const int n = p.size();
  // R^2 / I of a sphere, times m: 2.5 unscaled (then 2 + 2 x 2.5 = 7 and 1 + 2.5 = 3.5 exactly).
  const double spin = 2.5 / rotational_inertia_scale;
  for (int k = 0; k < n; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const double r = p.radius[u];
    const double m = p.mass[u];
    const double density = m / ((4.0 / 3.0) * std::numbers::pi * r * r * r);
    limits.rayleigh_s = std::min(
        limits.rayleigh_s,
        std::numbers::pi * r * std::sqrt(density / shear_modulus) / (0.1631 * nu + 0.8766));

    const double overlap = kReferenceOverlapRatio * r;
    {
      const double root = std::sqrt(0.5 * r * overlap);  // R* = r/2
      const double sn = 2.0 * pair.e_star_pa * root;
      const double st = 8.0 * pair.g_star_pa * root;
      limits.hertz_pair_s = std::min({limits.hertz_pair_s, std::sqrt(0.5 * m / sn),
                                      std::sqrt(m / (2.0 + 2.0 * spin) / st)});
    }
    {
      const double root = std::sqrt(r * overlap);
      const double sn = 2.0 * plate.e_star_pa * root;
      const double st = 8.0 * plate.g_star_pa * root;
      limits.hertz_plate_s =
          std::min({limits.hertz_plate_s, std::sqrt(m / sn), std::sqrt(m / (1.0 + spin) / st)});
    }
  }

  if (bonds.size() > 0) {
    std::vector<double> k_trans(static_cast<std::size_t>(n), 0.0);
    std::vector<double> k_rot(static_cast<std::size_t>(n), 0.0);
    for (int b = 0; b < bonds.size(); ++b) {
      const auto i = static_cast<std::size_t>(bonds.i[static_cast<std::size_t>(b)]);
      const auto j = static_cast<std::size_t>(bonds.j[static_cast<std::size_t>(b)]);
      const BondSection s = MakeBondSection(law.disc_scale * std::min(p.radius[i], p.radius[j]));
      const double kt = std::max(law.kn, law.kt) * s.area;
      const double kr = std::max(law.kn * s.inertia, law.kt * s.polar);
      for (const std::size_t q : {i, j}) {
        k_trans[q] += kt;
        k_rot[q] += kr + law.kt * s.area * p.radius[q] * p.radius[q];
      }
    }
    for (int k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(k);
      if (k_trans[u] <= 0.0) continue;
      const double rotation = std::sqrt(p.inertia[u] / (2.0 * k_rot[u]));
      limits.bond_s = std::min({limits.bond_s, std::sqrt(p.mass[u] / (2.0 * k_trans[u])), rotation});
      limits.bond_rotation_s = std::min(limits.bond_rotation_s, rotation);
    }
  }
  return limits;
}

}  // namespace pelletcal::core::dem
