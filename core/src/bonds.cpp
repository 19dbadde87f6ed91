#include "bonds.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <initializer_list>

namespace pelletcal::core::dem {

void BondArrays::Add(int a, int b, double distance_m) {
  i.push_back(a);
  j.push_back(b);
  length0.push_back(distance_m);
  for (std::vector<double>* column : {&ftx, &fty, &ftz, &mn, &mtx, &mty, &mtz}) {
    column->push_back(0.0);
  }
}

void BondArrays::Compact(const std::vector<std::uint8_t>& broken) {
  std::size_t out = 0;
  for (std::size_t k = 0; k < i.size(); ++k) {
    if (broken[k]) continue;
    i[out] = i[k];
    j[out] = j[k];
    length0[out] = length0[k];
    ftx[out] = ftx[k];
    fty[out] = fty[k];
    ftz[out] = ftz[k];
    mn[out] = mn[k];
    mtx[out] = mtx[k];
    mty[out] = mty[k];
    mtz[out] = mtz[k];
    ++out;
  }
  for (std::vector<std::int32_t>* column : {&i, &j}) column->resize(out);
  for (std::vector<double>* column : {&length0, &ftx, &fty, &ftz, &mn, &mtx, &mty, &mtz}) {
    column->resize(out);
  }
}

void CreateBonds(const ParticleArrays& p, double creation_scale, CellGrid* grid,
                 BondArrays* bonds) {
  *bonds = BondArrays{};
  const int n = p.size();
  double r_max = 0.0;
  for (const double r : p.radius) r_max = std::max(r_max, r);
  // Candidates within r_i + r_j + margin, with margin covering (scale - 1)(r_i + r_j).
  const double margin = std::max(0.0, (creation_scale - 1.0) * 2.0 * r_max) + 1e-12;
  std::vector<std::int32_t> first, second;
  grid->FindPairs(p.x.data(), p.y.data(), p.z.data(), p.radius.data(), n, margin, &first,
                  &second);
  for (std::size_t k = 0; k < first.size(); ++k) {
    const int a = first[k], b = second[k];
    const Vec3 d = p.Position(b) - p.Position(a);
    const double distance = Norm(d);
    const double limit =
        creation_scale * (p.radius[static_cast<std::size_t>(a)] + p.radius[static_cast<std::size_t>(b)]);
    if (distance <= limit) bonds->Add(a, b, distance);
  }
}

namespace {

template <bool kDamped>
int ApplyBondForcesImpl(ParticleArrays& p, BondArrays& b, const BondLaw& law, double dt,
                        double time_s, std::vector<std::uint8_t>* broken,
                        std::vector<BreakEvent>* breaks) {
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict vx = p.vx.data();
  const double* __restrict vy = p.vy.data();
  const double* __restrict vz = p.vz.data();
  const double* __restrict wx = p.wx.data();
  const double* __restrict wy = p.wy.data();
  const double* __restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict tx = p.tx.data();
  double* __restrict ty = p.ty.data();
  double* __restrict tz = p.tz.data();
  const double half_dt = 0.5 * dt;

  int n_broken = 0;
  const std::size_t count = b.i.size();
  for (std::size_t k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(b.i[k]);
    const auto j = static_cast<std::size_t>(b.j[k]);
    const Vec3 d{x[j] - x[i], y[j] - y[i], z[j] - z[i]};
    const double distance = std::sqrt(Norm2(d));
    const Vec3 n = (1.0 / distance) * d;
    const double ri = radius[i], rj = radius[j];
    const double half_gap = 0.5 * (distance - ri - rj);
    const double arm_i = ri + half_gap, arm_j = rj + half_gap;  // bond point at mid-gap (2.4)
    const Vec3 wi{wx[i], wy[i], wz[i]}, wj{wx[j], wy[j], wz[j]};

    BondKinematics kin;
    kin.n = n;
    kin.distance = distance;
    kin.v_rel = RelativeContactVelocity({vx[i], vy[i], vz[i]}, {vx[j], vy[j], vz[j]}, wi, wj,
                                        arm_i, arm_j, n);
    kin.w_rel = wj - wi;
    kin.spin_angle = half_dt * Dot(wi + wj, n);

    const BondSection section = MakeBondSection(law.disc_scale * std::min(ri, rj));
    BondState state{{b.ftx[k], b.fty[k], b.ftz[k]}, b.mn[k], {b.mtx[k], b.mty[k], b.mtz[k]}};
    const BondLoad load = UpdateBond(kin, section, law, b.length0[k], dt, &state);
    b.ftx[k] = state.ft.x;
    b.fty[k] = state.ft.y;
    b.ftz[k] = state.ft.z;
    b.mn[k] = state.mn;
    b.mtx[k] = state.mt.x;
    b.mty[k] = state.mt.y;
    b.mtz[k] = state.mt.z;

    if (load.check != BondCheck::kIntact) [[unlikely]] {
      if (n_broken == 0) broken->assign(count, 0);
      (*broken)[k] = 1;
      ++n_broken;
      const Vec3 c = p.Position(static_cast<int>(i)) + arm_i * n;
      breaks->push_back({time_s, c.x, c.y, c.z,
                         load.check == BondCheck::kTension ? BreakMode::kTension : BreakMode::kShear,
                         b.i[k], b.j[k]});
      continue;
    }

    Vec3 force = load.fn * n + load.ft;
    Vec3 couple = load.couple;
    if constexpr (kDamped) {
      const double m_eff = 1.0 / (p.inv_mass[i] + p.inv_mass[j]);
      const double inertia_eff = 1.0 / (p.inv_inertia[i] + p.inv_inertia[j]);
      force += BondDamping(kin, section, law, m_eff, inertia_eff, &couple);
    }
    // Torques: (c - x_j) x F = -arm_j n x F on j and (c - x_i) x (-F) = -arm_i n x F on i,
    // plus the bond couple on j and its negative on i (reference 2.6).
    const Vec3 nxf = Cross(n, force);
    const Vec3 torque_j = couple - arm_j * nxf;
    const Vec3 torque_i = -arm_i * nxf - couple;
    fx[j] += force.x;
    fy[j] += force.y;
    fz[j] += force.z;
    fx[i] -= force.x;
    fy[i] -= force.y;
    fz[i] -= force.z;
    tx[j] += torque_j.x;
    ty[j] += torque_j.y;
    tz[j] += torque_j.z;
    tx[i] += torque_i.x;
    ty[i] += torque_i.y;
    tz[i] += torque_i.z;
  }
  if (n_broken > 0) b.Compact(*broken);
  return n_broken;
}

}  // namespace

int ApplyBondForces(ParticleArrays& p, BondArrays& bonds, const BondLaw& law, double dt,
                    double time_s, std::vector<std::uint8_t>* scratch,
                    std::vector<BreakEvent>* breaks) {
  // The dashpot choice is made once per step, never per bond.
  if (law.damping_ratio > 0.0) {
    return ApplyBondForcesImpl<true>(p, bonds, law, dt, time_s, scratch, breaks);
  }
  return ApplyBondForcesImpl<false>(p, bonds, law, dt, time_s, scratch, breaks);
}

}  // namespace pelletcal::core::dem
