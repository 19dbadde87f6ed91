// Pure force-law kernels: Hertz-Mindlin (no slip) contact with Tsuji damping and a Coulomb
// limit (docs/model.md §1), optional rolling resistance (§1.5), and the Potyondy-Cundall
// parallel bond in its EDEM form (§2). Every caller -- particle pairs, particle-plate
// contacts, bonds and the tests -- evaluates the same expressions from here; nothing in this
// file touches the particle arrays.
//
// Conventions (docs/model.md §0.1): pair (i, j), unit normal n from i to j; every force and
// moment returned is the action on j (i receives the negative); scalar normal forces are
// positive in compression; relative velocities are those of j with respect to i, so
// v_n = v_rel . n > 0 while the pair separates. A plate is body i with infinite radius and
// mass, n pointing from the plate into the particle.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

#include "pelletcal/core/simulate.h"
#include "simd.h"
#include "vec3.h"

// The kernels are small and called from the innermost loops; at -O2 GCC would otherwise
// keep the larger ones out of line (half the bond-loop time went to the call).
#define PELLETCAL_KERNEL inline __attribute__((always_inline))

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

// 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b                      (model.md §1.1)
inline double EffectiveYoungsModulus(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa +
                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa);
}

// 1/G* = 2(2 - nu_a)(1 + nu_a)/E_a + 2(2 - nu_b)(1 + nu_b)/E_b     (model.md §1.1)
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
// Grain-plate liquid bridge (docs/model.md §1.8)

// The bridge of a sphere of radius r: its volume V (m^3), its pull at contact F_0 = 4 pi r gamma
// cos(theta) (N; Derjaguin: a sphere against a plane pulls as two spheres of radius 2r) and its
// rupture distance s_c = V^(1/3) (m; Lian et al. 1993 with theta = 0).
struct LiquidBridge {
  double volume_m3 = 0.0;
  double pull_at_contact_n = 0.0;
  double rupture_distance_m = 0.0;
};
inline LiquidBridge MakeLiquidBridge(double r, const PlateLiquidBridge& law) {
  LiquidBridge b;
  b.volume_m3 = law.volume_fraction * (4.0 / 3.0) * std::numbers::pi * r * r * r;
  b.pull_at_contact_n = 4.0 * std::numbers::pi * r * law.surface_tension_n_m;
  b.rupture_distance_m = std::cbrt(b.volume_m3);
  return b;
}

// Magnitude (N) of the bridge's pull at the gap s >= 0 (s = 0 while the grain overlaps the
// plate): Willett et al. (2000)'s closed form for two equal spheres of radius R_e = 2r,
//   F = F_0 / (1 + 1.05 s_hat + 2.5 s_hat^2),   s_hat = s sqrt(R_e / V),
// valid up to the rupture distance; the caller drops the bridge beyond it.
inline double LiquidBridgePull(double gap_m, double r, const LiquidBridge& b) {
  const double s_hat = std::max(gap_m, 0.0) * std::sqrt(2.0 * r / b.volume_m3);
  return b.pull_at_contact_n / (1.0 + s_hat * (1.05 + 2.5 * s_hat));
}

// ---------------------------------------------------------------------------------------
// Kinematics helpers

// Velocity of j relative to i at the contact point c, where c - x_i = arm_i n and
// c - x_j = -arm_j n:  v_rel = (v_j + w_j x (c - x_j)) - (v_i + w_i x (c - x_i)).
template <class T>
PELLETCAL_KERNEL Vec3T<T> RelativeContactVelocity(Vec3T<T> v_i, Vec3T<T> v_j, Vec3T<T> w_i,
                                                  Vec3T<T> w_j, T arm_i, T arm_j, Vec3T<T> n) {
  return v_j - v_i - Cross(arm_j * w_j + arm_i * w_i, n);
}

// Carries a stored tangential vector (shear displacement, bond shear force, bond bending
// moment) from the previous contact frame into the current one (docs/model.md §1.6):
//  1. rigid spin of the pair about n by spin_angle = (dt/2)(w_i + w_j) . n: u += angle n x u;
//  2. projection onto the current tangent plane. For u perpendicular to the old normal n_o
//     and n = n_o + eps t, the projection u - (u.n) n equals the first-order tilt rotation
//     u - u x (n_o x n) = u - eps (u.t) n_o up to O(eps^2), so the old normal need not be
//     stored. The magnitude changes by O(eps^2) per step (eps ~ 1e-6 here) and is not
//     rescaled (LIGGGHTS' contact history also projects only).
template <class T>
PELLETCAL_KERNEL Vec3T<T> RotateIntoPlane(Vec3T<T> u, Vec3T<T> n, T spin_angle) {
  u += spin_angle * Cross(n, u);
  return u - Dot(u, n) * n;
}

// ---------------------------------------------------------------------------------------
// Hertz-Mindlin (no slip)

template <class T>
struct ContactGeometryT {
  T overlap{};                // delta_n > 0
  Vec3T<T> n;                 // unit normal, i -> j
  Vec3T<T> v_rel;             // velocity of j relative to i at the contact point
  T spin_angle{};             // (dt/2)(w_i + w_j) . n
  T r_eff{};                  // R*
  T m_eff{};                  // m*
};
using ContactGeometry = ContactGeometryT<double>;

template <class T>
struct ContactForceT {
  Vec3T<T> force;             // on j: fn n + F_t
  T fn{};                     // normal force, compression positive (includes the dashpot)
};
using ContactForce = ContactForceT<double>;

// The two overlap-dependent square roots of a contact: root = sqrt(R* d) (both stiffnesses
// are proportional to it) and q = sqrt(root m*) (both dashpots are proportional to it).
// Kept separate so the pair loop can evaluate them for all contacts in a short loop of
// independent iterations before the law itself.
template <class T>
struct HertzRootsT {
  T root{};
  T q{};
};
using HertzRoots = HertzRootsT<double>;

template <class T>
PELLETCAL_KERNEL HertzRootsT<T> MakeHertzRoots(T overlap, T r_eff, T m_eff) {
  const T root = Sqrt(r_eff * overlap);
  return {root, Sqrt(root * m_eff)};
}

// docs/model.md §1.2-1.3:
//   S_n = 2 E* sqrt(R* d),  F_n = (2/3) S_n d - c_n v_n       (F_n^e = 4/3 E* sqrt(R*) d^1.5)
//   d_t <- rotate(d_t) + v_t dt,  S_t = 8 G* sqrt(R* d),  F_t^e = -S_t d_t,  F_t^d = -c_t v_t
//   Coulomb: if |F_t^e| > mu |F_n| then F_t = mu |F_n| F_t^e/|F_t^e| and d_t = -F_t/S_t
//   (the dashpot is dropped while sliding, as in LIGGGHTS); otherwise F_t = F_t^e + F_t^d.
// The limit is tested on the elastic part and uses |F_n| with the dashpot (LIGGGHTS). With
// mu = 0 the tangential force and history are exactly zero. No clamp F_n >= 0 is applied
// (EDEM's behaviour is undocumented; the Tsuji dashpot vanishes as d -> 0 anyway).
// T = double branches; T = Pack evaluates both cases and selects per lane with the same
// operations, so a lane equals the scalar result bit for bit.
template <class T>
PELLETCAL_KERNEL ContactForceT<T> HertzMindlin(const ContactGeometryT<T>& g, HertzRootsT<T> roots,
                                               const HertzMindlinParams& p, double dt,
                                               Vec3T<T>* shear_history) {
  const T vn = Dot(g.v_rel, g.n);
  const Vec3T<T> vt = g.v_rel - vn * g.n;
  const T sn = (2.0 * p.e_star_pa) * roots.root;
  const T fn = (2.0 / 3.0) * sn * g.overlap - p.normal_damping * roots.q * vn;

  Vec3T<T> h = RotateIntoPlane(*shear_history, g.n, g.spin_angle) + dt * vt;
  const T st = (8.0 * p.g_star_pa) * roots.root;
  const Vec3T<T> ft_elastic = -st * h;
  const T limit = p.friction * Abs(fn);
  const T ft2 = Norm2(ft_elastic);
  Vec3T<T> ft;
  if constexpr (std::is_same_v<T, double>) {
    if (ft2 <= limit * limit && limit > 0.0) {
      ft = ft_elastic - (p.tangential_damping * roots.q) * vt;
    } else if (ft2 > 0.0) {
      const double scale = limit / Sqrt(ft2);
      ft = scale * ft_elastic;
      h = scale * h;  // d_t = -F_t/S_t
    } else {
      h = Vec3{};
    }
  } else {
    const auto stick = (ft2 <= limit * limit) & (limit > 0.0);
    const auto slide = ~stick & (ft2 > 0.0);
    const T scale = limit / Sqrt(ft2);  // only used in sliding lanes
    const Vec3T<T> ft_stick = ft_elastic - (p.tangential_damping * roots.q) * vt;
    const T zero{};
    ft = {stick ? ft_stick.x : (slide ? scale * ft_elastic.x : zero),
          stick ? ft_stick.y : (slide ? scale * ft_elastic.y : zero),
          stick ? ft_stick.z : (slide ? scale * ft_elastic.z : zero)};
    h = {stick ? h.x : (slide ? scale * h.x : zero), stick ? h.y : (slide ? scale * h.y : zero),
         stick ? h.z : (slide ? scale * h.z : zero)};
  }
  *shear_history = h;
  return {fn * g.n + ft, fn};
}

PELLETCAL_KERNEL ContactForce HertzMindlin(const ContactGeometry& g, const HertzMindlinParams& p,
                                           double dt, Vec3* shear_history) {
  return HertzMindlin(g, MakeHertzRoots(g.overlap, g.r_eff, g.m_eff), p, dt, shear_history);
}

// Elastic Hertz force alone, F = (4/3) E* sqrt(R*) d^1.5 (for time-step estimates and tests).
inline double HertzElasticForce(double overlap, double r_eff, double e_star_pa) {
  return (4.0 / 3.0) * e_star_pa * std::sqrt(r_eff) * overlap * std::sqrt(overlap);
}

// Rolling resistance (docs/model.md §1.5, the relative form rather than EDEM's RVD):
// driven by the tangential part of w_rel = w_j - w_i, magnitude mu_r |F_n| R*, equal and
// opposite on i and j (conserves angular momentum) and capped so that it cannot reverse
// w_rel within one step. Returns the torque on j.
PELLETCAL_KERNEL Vec3 RollingTorque(Vec3 w_rel, Vec3 n, double fn, double r_eff, double inv_inertia_sum,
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
  double damping_ratio = 0.0; // zeta of the optional dashpot (docs/model.md §2.10)
  // Yield stress sigma_y of the elastic-perfectly-plastic bond (docs/model.md §2.13): every
  // spring is capped at the load that gives the stress sigma_y; infinity: elastic.
  double sigma_y = std::numeric_limits<double>::infinity();
  // Hardening ratio h of a yielding bond (docs/model.md §2.14): the yield stress grows with the
  // bond's accumulated plastic displacement kappa as sigma_y (1 + h kappa / R_B), in proportion
  // to sigma_y so that the critical stress scales a hardening pellet's curve without changing
  // its shape; 0: perfectly plastic. h < 0 softens (§2.15): the yield stress falls with kappa,
  // and a bond whose yield stress reaches zero has come apart and breaks.
  double hardening = 0.0;
  // Residual ratio r of a softening bond (§2.15): its yield stress falls no lower than
  // r sigma_y, and it then flows on perfectly plastically; 0: it softens to nothing and breaks.
  double residual = 0.0;
  // Plateau ratio s (§2.16): the yield stress stays sigma_y until kappa reaches s R_B, and the
  // hardening or softening acts on kappa - s R_B from there; 0: from the first flow.
  double plateau = 0.0;
  // Delayed (viscoelastic) normal compliance, docs/model.md §2.17: a Kelvin element (spring
  // k_n / q in parallel with a dashpot of retardation time tau) in series with the normal spring,
  // so that a loaded bond creeps by up to q times its elastic shortening and recovers it over
  // tau once unloaded. creep_ratio q = 0: none. creep_time_s is tau on the simulation's clock
  // (the instrument's tau scaled by the plate's speed-up, MakeWorldParams).
  double creep_ratio = 0.0;
  double creep_time_s = 0.0;
  // Damage ratio beta of a softening bond (docs/model.md §2.18): its springs lose the fraction
  // beta of the strength it has lost, k -> k phi with phi = 1 - beta (1 - sigma_y(kappa) / sigma_y),
  // so that it unloads more softly and from a smaller permanent set; 0: plastic unloading with
  // the intact stiffness (the law of §2.15 to the bit), 1: the stiffness falls with the strength
  // and every flow is permanent while the elastic displacement stays sigma_y / k.
  double damage = 0.0;
  bool Creeping() const { return creep_ratio > 0.0; }
  bool Plastic() const { return sigma_y < std::numeric_limits<double>::infinity(); }
  // Whether kappa is tracked: hardening or softening.
  bool Hardening() const { return Plastic() && hardening != 0.0; }
  bool Softening() const { return Plastic() && hardening < 0.0; }
  bool Damaging() const { return Softening() && damage > 0.0; }
  // Hardening modulus d sigma_y / d kappa of a bond of radius R_B, Pa/m (UpdateBond spells the
  // same expressions out for its lanes).
  double HardeningModulus(double bond_radius) const { return (sigma_y * hardening) / bond_radius; }
  // The current yield stress of a bond of radius R_B with accumulated plastic displacement kappa
  // (m); a softening bond's is never below its residual r sigma_y (with r = 0 it breaks there).
  double YieldStress(double kappa, double bond_radius) const {
    const double past_plateau = std::max(kappa - plateau * bond_radius, 0.0);
    return std::max(Softening() ? residual * sigma_y : 0.0, sigma_y + HardeningModulus(bond_radius) * past_plateau);
  }
};

// Cross-section of the bonded disc, R_B = lambda_B min(R_i, R_j) (docs/model.md §2.3).
template <class T>
struct BondSectionT {
  T radius{};                 // R_B
  T area{};                   // A = pi R_B^2
  T inertia{};                // I = pi R_B^4 / 4 (bending)
  T polar{};                  // J = pi R_B^4 / 2 = 2 I (twisting)
};
using BondSection = BondSectionT<double>;

template <class T>
PELLETCAL_KERNEL BondSectionT<T> MakeBondSection(T bond_radius) {
  BondSectionT<T> s;
  s.radius = bond_radius;
  s.area = std::numbers::pi * bond_radius * bond_radius;
  s.inertia = 0.25 * s.area * bond_radius * bond_radius;
  s.polar = 2.0 * s.inertia;
  return s;
}

template <class T>
struct BondKinematicsT {
  Vec3T<T> n;                 // unit normal i -> j
  T distance{};               // |x_j - x_i|
  Vec3T<T> v_rel;             // velocity of j relative to i at the bond point
  Vec3T<T> w_rel;             // w_j - w_i
  T spin_angle{};             // (dt/2)(w_i + w_j) . n
};
using BondKinematics = BondKinematicsT<double>;

// Stored bond state; the normal force is recomputed from the total length change.
template <class T>
struct BondStateT {
  Vec3T<T> ft;                // shear force on j, perpendicular to n
  T mn{};                     // twisting moment on j along n (scalar: (M_n . n_o) n)
  Vec3T<T> mt;                // bending moment on j, perpendicular to n
  T kappa{};                  // accumulated plastic displacement of a hardening bond, m (§2.14)
  T creep{};                  // shortening of the bond's Kelvin element, m (§2.17; compression positive)
};
using BondState = BondStateT<double>;

// The fractions by which a creeping bond's Kelvin element closes on its target over one step of
// the protocol clock, h = clock step / tau (docs/model.md §2.17): `held` = 1 - e^-h for a bond
// whose normal force is held at its yield cap (the element relaxes alone toward q F / (k_n A)),
// `coupled` = 1 - e^-(1+q)h for an elastic one (element and normal spring relax together at
// fixed length). Both 0: no clock advance, or no creep (the element then keeps its value exactly).
struct CreepStep {
  double held = 0.0;
  double coupled = 0.0;
};
inline CreepStep MakeCreepStep(const BondLaw& law, double clock_step_s) {
  if (!law.Creeping()) return {};
  const double h = clock_step_s / law.creep_time_s;  // ~1e-5: expm1 keeps its digits
  return {-std::expm1(-h), -std::expm1(-(1.0 + law.creep_ratio) * h)};
}

enum class BondCheck { kIntact, kTension, kShear };

template <class T>
struct BondLoadT {
  T fn{};                     // normal force, compression positive
  Vec3T<T> ft;                // shear force on j
  Vec3T<T> couple;            // moment on j (twisting + bending), without the lever arm of ft
  // The failure criteria as margins that are >= 0 exactly when the criterion is met (see
  // UpdateBond); branch-free so that several bonds can be checked side by side.
  T tension_excess{};
  T shear_excess{};
};
using BondLoad = BondLoadT<double>;

// Scales v back to magnitude cap if it is longer.
template <class T>
PELLETCAL_KERNEL Vec3T<T> CapMagnitude(Vec3T<T> v, T cap) {
  const T length2 = Norm2(v);
  const auto longer = length2 > cap * cap;
  // 1 x v is v exactly: with no lane over its cap the square root and division are skipped.
  if (!Any(longer)) return v;
  const T one = T{} + 1.0;
  return Select(longer, cap / Sqrt(length2), one) * v;
}

// The yield stress at the start of a step of bonds with accumulated plastic displacement kappa,
// lane by lane (BondLaw::YieldStress): sigma_y + H (kappa - s R_B)+, a softening bond's floored at
// its residual r sigma_y.
template <class T>
PELLETCAL_KERNEL T CurrentYieldStress(const BondLaw& law, T kappa, T edge) {
  const T zero{};
  const T modulus = (law.sigma_y * law.hardening) / edge;  // BondLaw::HardeningModulus
  const T onset = law.plateau * edge;
  const T past = law.plateau > 0.0 ? Select(kappa > onset, kappa - onset, zero) : kappa;
  T stress = law.sigma_y + modulus * past;
  if (law.Softening()) {
    const T residual = zero + law.residual * law.sigma_y;
    stress = Select(stress < residual, residual, stress);
  }
  return stress;
}

// The fraction phi of its intact stiffness a damaged bond keeps at the yield stress sigma, lane by
// lane (§2.18): 1 - beta (1 - sigma / sigma_y).
template <class T>
PELLETCAL_KERNEL T StiffnessFraction(const BondLaw& law, T yield_stress) {
  return (1.0 - law.damage) + law.damage * (yield_stress / law.sigma_y);
}

// One bond step (docs/model.md §2.5, §2.8), after the stored vectors are carried into the current
// frame:
//   F_n = -k_n A (d - L_r)           total form from the rest length L_r (= L_0 unless the
//                                    bond yields), equivalent to the sum of dF_n = -k_n A v_n dt
//                                    with the half-step velocities, without drift
//   F_t += -k_t A v_t dt,  M_n += -k_t J w_n dt,  M_t += -k_n I w_t dt
//   sigma = -F_n/A + |M_t| R_B/I,  tau = |F_t|/A + |M_n| R_B/J   (tension positive)
// With R_B/I = 4/(A R_B) and R_B/J = 2/(A R_B), sigma >= sigma_c and tau >= tau_c become
//   4 |M_t| >= a := (sigma_c A + F_n) R_B   and   |F_t| R_B >= b := tau_c A R_B - 2 |M_n|,
// i.e. 16 |M_t|^2 - a |a| >= 0 and |F_t|^2 R_B^2 - b |b| >= 0 (a <= 0 or b <= 0: met
// regardless of the moment): no division and no square root for an intact elastic bond.
// Yield (docs/model.md §2.13), when law.sigma_y is finite: each spring is elastic-perfectly-
// plastic, |F_n| <= sigma_y A, |F_t| <= sigma_y A, |M_t| <= sigma_y I / R_B and
// |M_n| <= sigma_y J / R_B. The incremental springs are scaled back to their cap (as a sliding
// contact's history is); the total-form normal spring moves its rest length instead,
// L_r = d -+ sigma_y / k_n, so that it unloads elastically from a permanent set. Failure is
// judged on the capped loads.
// Hardening (docs/model.md §2.14), when law.hardening = h != 0 (h < 0 softens, §2.15): the caps use the current yield
// stress sigma_y + H kappa, H = h sigma_y / R_B. Each spring's excess over the caps of the step's
// start, as a displacement at the disc's edge (normal (|F_n| - cap)/(k_n A), shear
// (|F_t| - cap)/(k_t A), bending (|M_t| - cap) R_B/(k_n I), twisting (|M_n| - cap) R_B/(k_t J)),
// is its trial plastic displacement e_i; kappa grows by sum e_i / (1 + H sum 1/k_i) over the
// springs with e_i > 0, so that their plastic displacements e_i - H dkappa / k_i add up to
// dkappa: the exact return of a bilinear spring (tangent k H / (k + H)) when one spring yields.
// In the step where a second spring starts to yield with e_i < H dkappa / k_i it ends below
// the grown cap and kappa is that step's flow undercounted; later steps are exact again.
// Damage (docs/model.md §2.18), when law.damage = beta > 0 (softening bonds only): every spring's
// stiffness is phi k with phi = 1 - beta (1 - sigma_y(kappa) / sigma_y), phi0 at the step's start
// and phi1 after its flow. The increments and the trial excesses e_i use phi0 k; kappa grows by
// the positive root of a dk^2 + B dk - sum e_i = 0, a = beta H / (sigma_y phi0),
// B = 1 + H (1 - beta) sum 1 / (k_i phi0^2) - a sum e_i: every yielding spring then ends on the
// cap sigma_y(kappa) with the stiffness phi(kappa) k, as on the exact branch (the stiffness falls
// with the cap); the loads are then scaled by phi1 / phi0 (a spring keeps its
// elastic displacement and loses force with its stiffness) before the caps, and the normal
// spring's set is sigma_y / (k_n phi1).
// The stored state is updated even when the bond fails; the caller drops the bond and
// applies no bond force in that step.
template <class T>
PELLETCAL_KERNEL BondLoadT<T> UpdateBond(const BondKinematicsT<T>& k, const BondSectionT<T>& s,
                                         const BondLaw& law, T* rest_length, double dt,
                                         BondStateT<T>* state, CreepStep creep = {}) {
  const T wn = Dot(k.w_rel, k.n);
  const Vec3T<T> wt = k.w_rel - wn * k.n;
  const Vec3T<T> vt = k.v_rel - Dot(k.v_rel, k.n) * k.n;

  // A damaged bond's springs start the step at phi0 of their intact stiffness (§2.18).
  const bool damaging = law.Damaging();  // a uniform branch: beta = 0 is the law without it, to the bit
  T phi0 = T{} + 1.0;
  T shear_step = law.kt * dt * s.area, bending_step = law.kn * dt * s.inertia, twisting_step = law.kt * dt * s.polar;
  T normal_stiffness = law.kn * s.area;
  if (damaging) {
    phi0 = StiffnessFraction(law, CurrentYieldStress(law, state->kappa, s.radius));
    shear_step = phi0 * shear_step;
    bending_step = phi0 * bending_step;
    twisting_step = phi0 * twisting_step;
    normal_stiffness = phi0 * normal_stiffness;
  }
  BondStateT<T> next;
  next.ft = RotateIntoPlane(state->ft, k.n, k.spin_angle) - shear_step * vt;
  next.mt = RotateIntoPlane(state->mt, k.n, k.spin_angle) - bending_step * wt;
  next.mn = state->mn - twisting_step * wn;

  BondLoadT<T> load;
  // A creeping bond's normal spring rests at L_r - u, shortened by its Kelvin element (§2.17).
  const bool creeping = law.Creeping();  // a uniform branch: q = 0 is the bit-exact law without it
  const T spring_rest = creeping ? *rest_length - state->creep : *rest_length;
  load.fn = -normal_stiffness * (k.distance - spring_rest);
  next.kappa = state->kappa;
  next.creep = state->creep;
  const auto no_lane = load.fn < load.fn;  // an all-false mask of T's lanes (false for NaN too)
  auto held = no_lane;  // lanes whose normal force sits on its yield cap (a creeping bond's regime)
  // Lanes whose softening bond has no strength left (§2.15); stays false otherwise.
  auto exhausted = no_lane;
  if (law.Plastic()) {  // a uniform branch: one law for every bond of the run
    T sigma_y = T{} + law.sigma_y;
    if (law.Hardening()) {
      const T zero{};
      const T one = zero + 1.0;
      const T edge = s.radius;
      const T modulus = (law.sigma_y * law.hardening) / edge;  // BondLaw::HardeningModulus
      // A softening bond keeps at least the residual stress r sigma_y (§2.15); r = 0: none.
      const T residual = zero + law.residual * law.sigma_y;
      // A plateau (§2.16) shifts the change to kappa - s R_B and holds sigma_y before it.
      const bool plateau = law.plateau > 0.0;  // a uniform branch: s = 0 is the bit-exact law of §2.14-2.15
      const T onset = law.plateau * edge;
      const T force_cap = CurrentYieldStress(law, state->kappa, edge) * s.area;
      // Excess loads first, divided only where positive: a spring that does not yield adds
      // exactly 0 (no 0/0 for a zero stiffness, which configuration validation rejects anyway).
      const T x_normal = Abs(load.fn) - force_cap;
      const T x_shear = Sqrt(Norm2(next.ft)) - force_cap;
      const T x_bend = Sqrt(Norm2(next.mt)) - 0.25 * force_cap * edge;
      const T x_twist = Abs(next.mn) - 0.5 * force_cap * edge;
      // With no spring of any lane past its cap kappa grows by 0 / 1 = 0: the divisions are
      // skipped, which is most blocks of most steps.
      if (Any((x_normal > zero) | (x_shear > zero) | (x_bend > zero) | (x_twist > zero))) {
        T kn = zero + law.kn, kt = zero + law.kt;  // phi0 k for a damaged bond
        T normal_compliance = zero + 1.0 / law.kn, shear_compliance = zero + 1.0 / law.kt;
        if (damaging) {
          kn = phi0 * kn;
          kt = phi0 * kt;
          const T weight = (1.0 - law.damage) / (phi0 * phi0);  // the return of §2.18
          normal_compliance = weight * normal_compliance;
          shear_compliance = weight * shear_compliance;
        }
        const T e_normal = Select(x_normal > zero, x_normal / (kn * s.area), zero);
        const T e_shear = Select(x_shear > zero, x_shear / (kt * s.area), zero);
        const T e_bend = Select(x_bend > zero, x_bend * edge / (kn * s.inertia), zero);
        const T e_twist = Select(x_twist > zero, x_twist * edge / (kt * s.polar), zero);
        const T compliance = Select(x_normal > zero, normal_compliance, zero) +
                             Select(x_shear > zero, shear_compliance, zero) +
                             Select(x_bend > zero, normal_compliance, zero) +
                             Select(x_twist > zero, shear_compliance, zero);
        const T flow = e_normal + e_shear + e_bend + e_twist;  // kappa's growth at a constant cap
        T denominator = one + modulus * compliance;
        if (damaging) {
          // The stiffness falls with kappa at d phi / d kappa = beta H / sigma_y, so the return is
          // the root of a dkappa^2 + B dkappa - flow = 0 (§2.18), written as flow / denominator.
          // A negative discriminant has no state on the branch: a snap-back (denominator < 0).
          // A lane that starts on a plateau (phi0 = 1 there) changes only with the flow past its end.
          const T past_onset = flow - (onset - state->kappa);
          const T changing_flow =
              plateau ? Select(onset > state->kappa, Select(past_onset > zero, past_onset, zero), flow) : flow;
          const T a = (law.damage / law.sigma_y) * modulus / phi0;
          const T b = denominator - a * changing_flow;
          const T discriminant = b * b + 4.0 * a * changing_flow;
          const auto real = discriminant >= zero;
          denominator = Select(real, 0.5 * (b + Sqrt(Select(real, discriminant, zero))), zero - 1.0);
        }
        // Lanes whose step reaches past the plateau, where the modulus acts (all without one).
        auto changing = denominator == denominator;  // all true (a finite denominator, never NaN)
        if (!plateau) {
          next.kappa = state->kappa + flow / denominator;
        } else {
          // On the plateau kappa flows at the constant cap up to the onset; only the rest of the
          // step's flow is returned with the modulus: the exact return of the corner.
          const T to_onset = onset - state->kappa;  // > 0: the lane starts on the plateau
          const auto starts_on = to_onset > zero;
          changing = (to_onset <= zero) | (flow > to_onset);
          const T crossing = to_onset + (flow - to_onset) / denominator;
          next.kappa = state->kappa + Select(starts_on, Select(flow > to_onset, crossing, flow), flow / denominator);
        }
        if (law.Softening()) {
          // A softening branch steeper than the elastic one (denominator <= 0) snaps back:
          // no displacement-controlled state holds the load, so the bond drops at once to its
          // residual strength, or comes apart if it has none.
          exhausted = changing & (denominator <= zero);
        }
      }
      const T past = plateau ? Select(next.kappa > onset, next.kappa - onset, zero) : next.kappa;
      sigma_y = law.sigma_y + modulus * past;  // BondLaw::YieldStress
      if (law.Softening()) {
        auto floored = exhausted | (sigma_y <= residual);
        // A damaged bond's return can end exactly on the floor (with beta = 1 and no residual, the
        // root where its strength reaches zero): within rounding of it counts as on it (§2.18).
        if (damaging) floored = floored | (sigma_y <= residual + 1e-12 * law.sigma_y);
        // On the floor kappa is at least where the branch meets it, (s + (1 - r) / |h|) R_B: a
        // snap-back's return (denominator <= 0) would move it backwards and regrow the strength.
        // (With no plateau onset is +0 and adds nothing: the quotient is positive.)
        const T kappa_floor = onset + (residual - law.sigma_y) / modulus;
        next.kappa = Select(floored & (next.kappa < kappa_floor), kappa_floor, next.kappa);
        sigma_y = Select(floored, residual, sigma_y);
        // Only a bond softened to nothing comes apart; with a residual stress it flows on.
        exhausted = law.residual > 0.0 ? no_lane : floored;
      }
    }
    T phi1 = phi0;
    if (damaging) {
      // The step's flow took stiffness with it: each spring keeps its elastic displacement and
      // carries phi1 / phi0 of its load (exactly 1 where kappa did not move).
      phi1 = StiffnessFraction(law, sigma_y);
      const T kept = phi1 / phi0;
      load.fn = kept * load.fn;
      next.ft = kept * next.ft;
      next.mt = kept * next.mt;
      next.mn = kept * next.mn;
    }
    const T yield_force = sigma_y * s.area;
    const auto crushed = load.fn > yield_force;
    const auto drawn = load.fn < -yield_force;
    if (Any(crushed | drawn)) {
      const T set = damaging ? sigma_y / (law.kn * phi1) : sigma_y / law.kn;
      // The plastic set moves the rest length L_r; the spring then rests at L_r - u = d -+ set.
      const T flowed_rest = creeping ? k.distance + state->creep : k.distance;
      *rest_length = Select(crushed, flowed_rest + set, Select(drawn, flowed_rest - set, *rest_length));
      load.fn = Select(crushed, yield_force, Select(drawn, -yield_force, load.fn));
      held = crushed | drawn;
    }
    const T bending_cap = 0.25 * yield_force * s.radius;  // sigma_y I / R_B
    const T twisting_cap = 0.5 * yield_force * s.radius;  // sigma_y J / R_B
    next.ft = CapMagnitude(next.ft, yield_force);
    next.mt = CapMagnitude(next.mt, bending_cap);
    next.mn = Select(next.mn > twisting_cap, twisting_cap,
                     Select(next.mn < -twisting_cap, -twisting_cap, next.mn));
  }
  if (creeping) {
    // Exact over the step at the bond's current length (§2.17): an elastic bond's element and
    // spring relax together toward u = q (L_r - d) / (1 + q) at the rate (1 + q) / tau; a bond on
    // its cap keeps the force, and its element relaxes alone toward q F / (k_n A) at 1 / tau.
    const T q = T{} + law.creep_ratio;
    const T coupled_target = (q / (1.0 + law.creep_ratio)) * (*rest_length - k.distance);
    const T coupled = state->creep + (coupled_target - state->creep) * creep.coupled;
    const T held_target = q * load.fn / (law.kn * s.area);
    const T on_cap = state->creep + (held_target - state->creep) * creep.held;
    next.creep = Select(held, on_cap, coupled);
  }
  *state = next;

  load.ft = next.ft;
  load.couple = next.mn * k.n + next.mt;
  const T a = (law.sigma_c * s.area + load.fn) * s.radius;
  const T b = law.tau_c * s.area * s.radius - 2.0 * Abs(next.mn);
  load.tension_excess = 16.0 * Norm2(next.mt) - a * Abs(a);
  load.shear_excess = Norm2(next.ft) * (s.radius * s.radius) - b * Abs(b);
  if (law.Softening()) {
    // A bond softened to nothing fails; it is counted by ClassifyBond's stress ratios.
    load.tension_excess = Select(exhausted, Abs(load.tension_excess), load.tension_excess);
  }
  return load;
}

// Failure decision for one bond from UpdateBond's margins. When both criteria are met in
// the same step the larger stress ratio names the mode.
inline BondCheck ClassifyBond(const BondLoad& load, const BondState& state, const BondSection& s,
                              const BondLaw& law) {
  if (load.tension_excess < 0.0 && load.shear_excess < 0.0) return BondCheck::kIntact;
  const double sigma = (-load.fn + 4.0 * Norm(state.mt) / s.radius) / s.area;
  const double tau = (Norm(state.ft) + 2.0 * std::abs(state.mn) / s.radius) / s.area;
  return sigma / law.sigma_c >= tau / law.tau_c ? BondCheck::kTension : BondCheck::kShear;
}

// Optional bond dashpot (docs/model.md §2.10, LIGGGHTS-fibers' 2 zeta sqrt(m k) form):
//   F^d = -c_n v_n n - c_t v_t,  M^d = -c_twist w_n n - c_bend w_t   (on j)
// with c_n = 2 zeta sqrt(m* k_n A), c_t = 2 zeta sqrt(m* k_t A), c_twist = 2 zeta sqrt(I* k_t J),
// c_bend = 2 zeta sqrt(I* k_n I), 1/I* = 1/I_i + 1/I_j. The coefficients depend only on the
// pair and are computed once per bond.
template <class T>
struct BondDashpotT {
  T normal{}, shear{}, twist{}, bend{};
};
using BondDashpot = BondDashpotT<double>;

inline BondDashpot MakeBondDashpot(const BondSection& s, const BondLaw& law, double m_eff,
                                   double inertia_eff) {
  const double z2 = 2.0 * law.damping_ratio;
  return {z2 * std::sqrt(m_eff * law.kn * s.area), z2 * std::sqrt(m_eff * law.kt * s.area),
          z2 * std::sqrt(inertia_eff * law.kt * s.polar), z2 * std::sqrt(inertia_eff * law.kn * s.inertia)};
}

// Returns the dashpot force on j and adds the dashpot moment on j to *couple.
template <class T>
PELLETCAL_KERNEL Vec3T<T> BondDamping(const BondKinematicsT<T>& k, const BondDashpotT<T>& c,
                                      Vec3T<T>* couple) {
  const T vn = Dot(k.v_rel, k.n);
  const Vec3T<T> vt = k.v_rel - vn * k.n;
  const T wn = Dot(k.w_rel, k.n);
  const Vec3T<T> wt = k.w_rel - wn * k.n;
  *couple += (-c.twist * wn) * k.n - c.bend * wt;
  return (-c.normal * vn) * k.n - c.shear * vt;
}

}  // namespace pelletcal::core::dem
