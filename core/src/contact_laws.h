// Pure force-law kernels: Hertz-Mindlin (no slip) contact with Tsuji damping and a Coulomb
// limit (reference section 1), optional rolling resistance (1.5), and the Potyondy-Cundall
// parallel bond in its EDEM form (section 2). Every caller -- particle pairs, particle-plate
// contacts, bonds and the tests -- evaluates the same expressions from here; nothing in this
// file touches the particle arrays.
//
// Conventions (reference 0.1): pair (i, j), unit normal n from i to j; every force and
// moment returned is the action on j (i receives the negative); scalar normal forces are
// positive in compression; relative velocities are those of j with respect to i, so
// v_n = v_rel . n > 0 while the pair separates. A plate is body i with infinite radius and
// mass, n pointing from the plate into the particle.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pelletcal/core/simulate.h"
#include "vec3.h"

namespace pelletcal::core::dem {

// ---------------------------------------------------------------------------------------
// Material pair constants (computed once per run)

// Tsuji et al. (1992) / EDEM: the dashpot coefficient is c = f sqrt(S m*) with
// f = -2 sqrt(5/6) beta and beta = ln e / sqrt(ln^2 e + pi^2). For the Hertz spring this
// reproduces the restitution coefficient e independently of the impact speed (checked in
// tests/core: e = 0.9, 0.5, 0.2 within 1e-4).
inline double TsujiDampingFactor(double restitution) {
  if (restitution >= 1.0) return 0.0;
  const double ln_e = std::log(restitution);
  const double beta = ln_e / std::sqrt(ln_e * ln_e + std::numbers::pi * std::numbers::pi);
  return -2.0 * std::sqrt(5.0 / 6.0) * beta;
}

// 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b                      (reference 1.1)
inline double EffectiveYoungsModulus(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa +
                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa);
}

// 1/G* = 2(2 - nu_a)(1 + nu_a)/E_a + 2(2 - nu_b)(1 + nu_b)/E_b     (reference 1.1)
inline double EffectiveShearModulus(const Material& a, const Material& b) {
  return 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus_pa +
                2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus_pa);
}

struct HertzMindlinParams {
  double e_star_pa = 0.0;
  double g_star_pa = 0.0;
  // Dashpots: c_n = normal_damping * q and c_t = tangential_damping * q with
  // q = sqrt(sqrt(R* delta) m*), i.e. f sqrt(2 E*) and f sqrt(8 G*) folded into one constant
  // so a contact needs one square root for both dashpots.
  double normal_damping = 0.0;
  double tangential_damping = 0.0;
  double friction = 0.0;           // mu_s
  double rolling_friction = 0.0;   // mu_r
};

inline HertzMindlinParams MakeHertzMindlinParams(const Material& a, const Material& b,
                                                 double restitution, double friction,
                                                 double rolling_friction) {
  HertzMindlinParams p;
  p.e_star_pa = EffectiveYoungsModulus(a, b);
  p.g_star_pa = EffectiveShearModulus(a, b);
  const double f = TsujiDampingFactor(restitution);
  p.normal_damping = f * std::sqrt(2.0 * p.e_star_pa);
  p.tangential_damping = f * std::sqrt(8.0 * p.g_star_pa);
  p.friction = friction;
  p.rolling_friction = rolling_friction;
  return p;
}

// ---------------------------------------------------------------------------------------
// Kinematics helpers

// Velocity of j relative to i at the contact point c, where c - x_i = arm_i n and
// c - x_j = -arm_j n:  v_rel = (v_j + w_j x (c - x_j)) - (v_i + w_i x (c - x_i)).
inline Vec3 RelativeContactVelocity(Vec3 v_i, Vec3 v_j, Vec3 w_i, Vec3 w_j, double arm_i,
                                    double arm_j, Vec3 n) {
  return v_j - v_i - Cross(arm_j * w_j + arm_i * w_i, n);
}

// Carries a stored tangential vector (shear displacement, bond shear force, bond bending
// moment) from the previous contact frame into the current one (reference 1.6):
//  1. rigid spin of the pair about n by spin_angle = (dt/2)(w_i + w_j) . n: u += angle n x u;
//  2. projection onto the current tangent plane. For u perpendicular to the old normal n_o
//     and n = n_o + eps t, the projection u - (u.n) n equals the first-order tilt rotation
//     u - u x (n_o x n) = u - eps (u.t) n_o up to O(eps^2), so the old normal need not be
//     stored. The magnitude changes by O(eps^2) per step (eps ~ 1e-6 here) and is not
//     rescaled (LIGGGHTS' contact history also projects only).
inline Vec3 RotateIntoPlane(Vec3 u, Vec3 n, double spin_angle) {
  u += spin_angle * Cross(n, u);
  return u - Dot(u, n) * n;
}

// ---------------------------------------------------------------------------------------
// Hertz-Mindlin (no slip)

struct ContactGeometry {
  double overlap = 0.0;       // delta_n > 0
  Vec3 n;                     // unit normal, i -> j
  Vec3 v_rel;                 // velocity of j relative to i at the contact point
  double spin_angle = 0.0;    // (dt/2)(w_i + w_j) . n
  double r_eff = 0.0;         // R*
  double m_eff = 0.0;         // m*
};

struct ContactForce {
  Vec3 force;                 // on j: fn n + F_t
  double fn = 0.0;            // normal force, compression positive (includes the dashpot)
};

// Reference 1.2-1.3:
//   S_n = 2 E* sqrt(R* d),  F_n = (2/3) S_n d - c_n v_n       (F_n^e = 4/3 E* sqrt(R*) d^1.5)
//   d_t <- rotate(d_t) + v_t dt,  S_t = 8 G* sqrt(R* d),  F_t^e = -S_t d_t,  F_t^d = -c_t v_t
//   Coulomb: if |F_t^e| > mu |F_n| then F_t = mu |F_n| F_t^e/|F_t^e| and d_t = -F_t/S_t
//   (the dashpot is dropped while sliding, as in LIGGGHTS); otherwise F_t = F_t^e + F_t^d.
// The limit is tested on the elastic part and uses |F_n| with the dashpot (LIGGGHTS). With
// mu = 0 the tangential force and history are exactly zero. No clamp F_n >= 0 is applied
// (EDEM's behaviour is undocumented; the Tsuji dashpot vanishes as d -> 0 anyway).
inline ContactForce HertzMindlin(const ContactGeometry& g, const HertzMindlinParams& p,
                                 double dt, Vec3* shear_history) {
  const double vn = Dot(g.v_rel, g.n);
  const Vec3 vt = g.v_rel - vn * g.n;
  const double root = std::sqrt(g.r_eff * g.overlap);
  const double q = std::sqrt(root * g.m_eff);
  const double sn = 2.0 * p.e_star_pa * root;
  const double fn = (2.0 / 3.0) * sn * g.overlap - p.normal_damping * q * vn;

  Vec3 h = RotateIntoPlane(*shear_history, g.n, g.spin_angle) + dt * vt;
  const double st = 8.0 * p.g_star_pa * root;
  const Vec3 ft_elastic = -st * h;
  const double limit = p.friction * std::abs(fn);
  const double ft2 = Norm2(ft_elastic);
  Vec3 ft;
  if (ft2 <= limit * limit && limit > 0.0) {
    ft = ft_elastic - (p.tangential_damping * q) * vt;
  } else if (ft2 > 0.0) {
    const double scale = limit / std::sqrt(ft2);
    ft = scale * ft_elastic;
    h = scale * h;  // d_t = -F_t/S_t
  } else {
    h = Vec3{};
  }
  *shear_history = h;
  return {fn * g.n + ft, fn};
}

// Elastic Hertz force alone, F = (4/3) E* sqrt(R*) d^1.5 (for time-step estimates and tests).
inline double HertzElasticForce(double overlap, double r_eff, double e_star_pa) {
  return (4.0 / 3.0) * e_star_pa * std::sqrt(r_eff) * overlap * std::sqrt(overlap);
}

// Rolling resistance (reference 1.5, the recommended relative form rather than EDEM's RVD):
// driven by the tangential part of w_rel = w_j - w_i, magnitude mu_r |F_n| R*, equal and
// opposite on i and j (conserves angular momentum) and capped so that it cannot reverse
// w_rel within one step. Returns the torque on j.
inline Vec3 RollingTorque(Vec3 w_rel, Vec3 n, double fn, double r_eff, double inv_inertia_sum,
                          double dt, double rolling_friction) {
  const Vec3 wt = w_rel - Dot(w_rel, n) * n;
  const double w = Norm(wt);
  if (w == 0.0) return {};
  double magnitude = rolling_friction * std::abs(fn) * r_eff;
  if (inv_inertia_sum > 0.0) magnitude = std::min(magnitude, w / (dt * inv_inertia_sum));
  return (-magnitude / w) * wt;
}

// ---------------------------------------------------------------------------------------
// Potyondy-Cundall parallel bond (EDEM form)

struct BondLaw {
  double kn = 0.0;            // normal stiffness per unit area, N/m^3
  double kt = 0.0;            // shear stiffness per unit area, N/m^3
  double sigma_c = 0.0;       // critical tensile stress, Pa
  double tau_c = 0.0;         // critical shear stress, Pa
  double disc_scale = 1.0;    // lambda_B
  double damping_ratio = 0.0; // zeta of the optional dashpot (reference 2.10)
};

// Cross-section of the bonded disc, R_B = lambda_B min(R_i, R_j) (reference 2.3).
struct BondSection {
  double radius = 0.0;        // R_B
  double area = 0.0;          // A = pi R_B^2
  double inertia = 0.0;       // I = pi R_B^4 / 4 (bending)
  double polar = 0.0;         // J = pi R_B^4 / 2 = 2 I (twisting)
};

inline BondSection MakeBondSection(double bond_radius) {
  BondSection s;
  s.radius = bond_radius;
  s.area = std::numbers::pi * bond_radius * bond_radius;
  s.inertia = 0.25 * s.area * bond_radius * bond_radius;
  s.polar = 2.0 * s.inertia;
  return s;
}

struct BondKinematics {
  Vec3 n;                     // unit normal i -> j
  double distance = 0.0;      // |x_j - x_i|
  Vec3 v_rel;                 // velocity of j relative to i at the bond point
  Vec3 w_rel;                 // w_j - w_i
  double spin_angle = 0.0;    // (dt/2)(w_i + w_j) . n
};

// Stored bond state; the normal force is recomputed from the total length change.
struct BondState {
  Vec3 ft;                    // shear force on j, perpendicular to n
  double mn = 0.0;            // twisting moment on j along n (scalar: (M_n . n_o) n)
  Vec3 mt;                    // bending moment on j, perpendicular to n
};

enum class BondCheck { kIntact, kTension, kShear };

struct BondLoad {
  double fn = 0.0;            // normal force, compression positive
  Vec3 ft;                    // shear force on j
  Vec3 couple;                // moment on j (twisting + bending), without the lever arm of ft
  BondCheck check = BondCheck::kIntact;
};

// One bond step (reference 2.5, 2.8), after the stored vectors are carried into the current
// frame:
//   F_n = -k_n A (d - L_0)           total form, equivalent to sum of dF_n = -k_n A v_n dt
//                                    with the half-step velocities, without drift
//   F_t += -k_t A v_t dt,  M_n += -k_t J w_n dt,  M_t += -k_n I w_t dt
//   sigma = -F_n/A + |M_t| R_B/I,  tau = |F_t|/A + |M_n| R_B/J   (tension positive)
// With R_B/I = 4/(A R_B) and R_B/J = 2/(A R_B) the checks read
//   -F_n + 4|M_t|/R_B >= sigma_c A   and   |F_t| + 2|M_n|/R_B >= tau_c A.
// When both criteria are met in the same step the larger stress ratio names the mode. The
// stored state is updated even when the bond fails; the caller drops the bond and applies
// no bond force in that step.
inline BondLoad UpdateBond(const BondKinematics& k, const BondSection& s, const BondLaw& law,
                           double length0, double dt, BondState* state) {
  const double wn = Dot(k.w_rel, k.n);
  const Vec3 wt = k.w_rel - wn * k.n;
  const Vec3 vt = k.v_rel - Dot(k.v_rel, k.n) * k.n;

  BondState next;
  next.ft = RotateIntoPlane(state->ft, k.n, k.spin_angle) - (law.kt * s.area * dt) * vt;
  next.mt = RotateIntoPlane(state->mt, k.n, k.spin_angle) - (law.kn * s.inertia * dt) * wt;
  next.mn = state->mn - law.kt * s.polar * dt * wn;
  *state = next;

  BondLoad load;
  load.fn = -law.kn * s.area * (k.distance - length0);
  load.ft = next.ft;
  load.couple = next.mn * k.n + next.mt;

  const double inv_rb = 1.0 / s.radius;
  const double tension = -load.fn + 4.0 * Norm(next.mt) * inv_rb;
  const double shear = Norm(next.ft) + 2.0 * std::abs(next.mn) * inv_rb;
  const double tension_ratio = tension / (law.sigma_c * s.area);
  const double shear_ratio = shear / (law.tau_c * s.area);
  if (tension_ratio >= 1.0 || shear_ratio >= 1.0) {
    load.check = tension_ratio >= shear_ratio ? BondCheck::kTension : BondCheck::kShear;
  }
  return load;
}

// Optional bond dashpot (reference 2.10, LIGGGHTS-fibers' 2 zeta sqrt(m k) form); returns the
// force on j and adds the moment on j to *couple.
inline Vec3 BondDamping(const BondKinematics& k, const BondSection& s, const BondLaw& law,
                        double m_eff, double inertia_eff, Vec3* couple) {
  const double vn = Dot(k.v_rel, k.n);
  const Vec3 vt = k.v_rel - vn * k.n;
  const double wn = Dot(k.w_rel, k.n);
  const Vec3 wt = k.w_rel - wn * k.n;
  const double z2 = 2.0 * law.damping_ratio;
  const double cn = z2 * std::sqrt(m_eff * law.kn * s.area);
  const double ct = z2 * std::sqrt(m_eff * law.kt * s.area);
  const double c_twist = z2 * std::sqrt(inertia_eff * law.kt * s.polar);
  const double c_bend = z2 * std::sqrt(inertia_eff * law.kn * s.inertia);
  *couple += (-c_twist * wn) * k.n - c_bend * wt;
  return (-cn * vn) * k.n - ct * vt;
}

}  // namespace pelletcal::core::dem
