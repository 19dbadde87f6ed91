// Automatic time step (docs/model.md §3.2): the smallest of the Rayleigh time, the Hertz contact
// limits and the bond-spring limits, times a safety factor.
#pragma once

#include <string_view>

#include "bonds.h"
#include "contact_laws.h"
#include "particles.h"
#include "pelletcal/core/simulate.h"

namespace pelletcal::core::dem {

// Overlap at which the (overlap-dependent) Hertz stiffness is evaluated, relative to the
// particle radius. The TPA runs peak at about this overlap; S ~ sqrt(d), so the limit
// changes only with d^(-1/4).
inline constexpr double kReferenceOverlapRatio = 0.01;

struct TimeStepLimits {
  // T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), with the mass-scaled density.
  double rayleigh_s = 0.0;
  // 1/omega of one particle-particle contact at the reference overlap: the larger of the
  // normal mode sqrt(m*/S_n) and the tangential-rotational mode sqrt(m_t/S_t), where
  // 1/m_t = sum over both spheres of (1/m + R^2/I) = (2 + 5/beta)/m for equal spheres whose
  // moment of inertia is beta x 0.4 m R^2 (7/m unscaled).
  double hertz_pair_s = 0.0;
  double hertz_plate_s = 0.0;   // the same against a plate (R* = R, m* = m, 1/m_t = (1 + 2.5/beta)/m)
  // Bond springs: sqrt(m / (2 K)) with K = sum over a particle's bonds of max(k_n, k_t) A,
  // and sqrt(I_p / (2 K_r)) with K_r = sum of max(k_n I, k_t J) + k_t A R^2 (the shear
  // spring acts on the rotation through the lever arm R). The factor 2 bounds the
  // highest eigenfrequency of a particle coupled to moving neighbours (Gershgorin).
  double bond_s = 0.0;          // infinity when there are no bonds
  // The rotational part of bond_s alone (bond_s is the smaller of it and the translational one):
  // the limit numerics.rotational_inertia_scaling lifts by sqrt(beta).
  double bond_rotation_s = 0.0;

  double Smallest() const;
  // Which limit Smallest() is: "rayleigh", "hertz_pair", "hertz_plate", "bond_translation" or
  // "bond_rotation".
  std::string_view SmallestName() const;
};

// rotational_inertia_scale: the beta the particles' moments of inertia were built with
// (numerics.rotational_inertia_scaling); no default, so that no caller can leave it out.
TimeStepLimits EstimateTimeStepLimits(const ParticleArrays& p, const Material& particle,
                                      const HertzMindlinParams& pair,
                                      const HertzMindlinParams& plate, const BondArrays& bonds,
                                      const BondLaw& law, double rotational_inertia_scale);

}  // namespace pelletcal::core::dem
