#include "pellet_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <sstream>
#include <initializer_list>
#include <utility>

#include "neighbor_search.h"
#include "pelletcal/base/random.h"

namespace pelletcal::core::dem {
namespace {

constexpr double kRsaSolidFraction = 0.30;   // insertion fraction (docs/model.md §4.3, step 2)
constexpr int kGrowthStages = 20;            // docs/model.md §4.3, step 3: >= 20 stages
constexpr double kStageTolerance = 1e-3;     // max overlap / R between stages
constexpr double kFinalTolerance = 1e-6;     // max overlap / R of the final packing
constexpr double kAcceptTolerance = 1e-5;    // larger residual overlap: packing rejected
constexpr long kStageIterations = 20000;
constexpr long kFinalIterations = 50000;
constexpr int kBisections = 4;            // jamming radius bracketed to (1 - f0)/20/16 ~ 0.07 %
constexpr long kStallWindow = 400;         // FIRE iterations per progress check
// The carved packing is grown to its full radius close to jamming (0.60 against ~0.62 between
// flat faces 8.5 diameters apart), where FIRE converges slowly but steadily: at 400 iterations
// per check the 0.5 mm sample pellet was declared jammed at 0.6007 and relaxes at 2000.
constexpr long kCarvedStallWindow = 2000;
constexpr int kCarvedAttempts = 4;         // random starts before a carved request is refused
constexpr double kJamBackOff = 2e-3;       // relative radius reduction below the jamming bracket

// Uniform grid over the mould for insertion tests and point sampling; head/next lists.
class MouldGrid {
 public:
  MouldGrid(double radius, double height, double cell) : cell_(cell), radius_(radius) {
    nx_ = std::max(1, static_cast<int>(std::ceil(2.0 * radius / cell)));
    nz_ = std::max(1, static_cast<int>(std::ceil(height / cell)));
    head_.assign(static_cast<std::size_t>(nx_) * nx_ * nz_, -1);
  }
  void Clear() { std::fill(head_.begin(), head_.end(), -1); next_.clear(); }
  void Insert(int k, double x, double y, double z) {
    const std::size_t c = Cell(Ix(x), Ix(y), Iz(z));
    if (next_.size() <= static_cast<std::size_t>(k)) next_.resize(static_cast<std::size_t>(k) + 1, -1);
    next_[static_cast<std::size_t>(k)] = head_[c];
    head_[c] = k;
  }
  // Calls visit(k) for every inserted sphere in the 27 cells around (x, y, z).
  template <class Visit>
  void ForEachNear(double x, double y, double z, Visit visit) const {
    const int cx = Ix(x), cy = Ix(y), cz = Iz(z);
    for (int gz = std::max(0, cz - 1); gz <= std::min(nz_ - 1, cz + 1); ++gz) {
      for (int gy = std::max(0, cy - 1); gy <= std::min(nx_ - 1, cy + 1); ++gy) {
        for (int gx = std::max(0, cx - 1); gx <= std::min(nx_ - 1, cx + 1); ++gx) {
          for (int k = head_[Cell(gx, gy, gz)]; k >= 0; k = next_[static_cast<std::size_t>(k)]) {
            if (visit(k)) return;
          }
        }
      }
    }
  }

 private:
  int Ix(double v) const {
    return std::clamp(static_cast<int>(std::floor((v + radius_) / cell_)), 0, nx_ - 1);
  }
  int Iz(double v) const { return std::clamp(static_cast<int>(std::floor(v / cell_)), 0, nz_ - 1); }
  std::size_t Cell(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(iy)) *
               static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(ix);
  }
  double cell_, radius_;
  int nx_ = 1, nz_ = 1;
  std::vector<int> head_, next_;
};

// Random sequential addition at radius scale `scale`; false if some sphere found no place.
bool RandomSequentialAddition(const std::vector<double>& radii, double scale, double mould_radius,
                              double height, base::Xoshiro256StarStar* rng, Packing* packing) {
  const std::size_t n = radii.size();
  const double r_max = scale * *std::max_element(radii.begin(), radii.end());
  MouldGrid grid(mould_radius, height, 2.0 * r_max);
  packing->x.assign(n, 0.0);
  packing->y.assign(n, 0.0);
  packing->z.assign(n, 0.0);
  constexpr int kTries = 20000;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = scale * radii[k];
    const double rho_max = mould_radius - r;
    if (rho_max < 0.0 || height < 2.0 * r) return false;
    bool placed = false;
    for (int t = 0; t < kTries && !placed; ++t) {
      // Uniform in the disc of radius rho_max by rejection from its square.
      const double px = rng->Uniform(-rho_max, rho_max);
      const double py = rng->Uniform(-rho_max, rho_max);
      const double pz = rng->Uniform(r, height - r);
      if (px * px + py * py > rho_max * rho_max) continue;
      bool free = true;
      grid.ForEachNear(px, py, pz, [&](int other) {
        const auto o = static_cast<std::size_t>(other);
        const double dx = packing->x[o] - px, dy = packing->y[o] - py, dz = packing->z[o] - pz;
        const double s = r + scale * radii[o];
        if (dx * dx + dy * dy + dz * dz < s * s) free = false;
        return !free;
      });
      if (!free) continue;
      packing->x[k] = px;
      packing->y[k] = py;
      packing->z[k] = pz;
      grid.Insert(static_cast<int>(k), px, py, pz);
      placed = true;
    }
    if (!placed) return false;
  }
  return true;
}

// Frictionless rigid mould: the cylinder mantle (radius R_m about the z axis) and the end faces
// z = 0 and z = H. Pairs are plain differences.
class MouldBoundary {
 public:
  MouldBoundary(double mould_radius, double height) : mould_radius_(mould_radius), height_(height) {}
  void FindPairs(const Packing& pk, double margin, std::vector<std::int32_t>* first,
                 std::vector<std::int32_t>* second) {
    grid_.FindPairs(pk.x.data(), pk.y.data(), pk.z.data(), pk.r.data(), static_cast<int>(pk.x.size()),
                    margin, first, second);
  }
  static void Separation(double*, double*, double*) {}
  // Adds the harmonic wall forces; returns the largest wall overlap.
  double AddWallForces(const Packing& pk, double* fx, double* fy, double* fz) const {
    double max_overlap = 0.0;
    for (std::size_t k = 0; k < pk.x.size(); ++k) {
      const double r = pk.r[k];
      const double rho = std::sqrt(pk.x[k] * pk.x[k] + pk.y[k] * pk.y[k]);
      const double mantle = rho + r - mould_radius_;
      if (mantle > 0.0 && rho > 0.0) {
        max_overlap = std::max(max_overlap, mantle);
        fx[k] -= mantle * pk.x[k] / rho;
        fy[k] -= mantle * pk.y[k] / rho;
      }
      const double bottom = r - pk.z[k];
      if (bottom > 0.0) {
        max_overlap = std::max(max_overlap, bottom);
        fz[k] += bottom;
      }
      const double top = pk.z[k] + r - height_;
      if (top > 0.0) {
        max_overlap = std::max(max_overlap, top);
        fz[k] -= top;
      }
    }
    return max_overlap;
  }

 private:
  double mould_radius_, height_;
  CellGrid grid_;
};

// A box periodic in x and y (sides lx, ly from the origin), closed in z by flat frictionless
// walls at z = 0 and z = lz: the end faces of a cut pellet are flat, its mantle is not a wall,
// so there is no wall layering around the cylinder. Separations are minimum images in x, y.
class PeriodicBoundary {
 public:
  PeriodicBoundary(double lx, double ly, double lz) : l_{lx, ly, lz} {}
  void Separation(double* dx, double* dy, double* dz) const {
    *dx = MinimumImage(*dx, l_[0]);
    *dy = MinimumImage(*dy, l_[1]);
    (void)dz;
  }
  // Adds the harmonic forces of the end walls; returns their largest overlap.
  double AddWallForces(const Packing& pk, double*, double*, double* fz) const {
    double max_overlap = 0.0;
    for (std::size_t k = 0; k < pk.z.size(); ++k) {
      const double bottom = pk.r[k] - pk.z[k], top = pk.z[k] + pk.r[k] - l_[2];
      if (bottom > 0.0) fz[k] += bottom;
      if (top > 0.0) fz[k] -= top;
      max_overlap = std::max({max_overlap, bottom, top});
    }
    return max_overlap;
  }

  // Every pair closer than r_i + r_j + margin (minimum image), each once with i < j, from a
  // cell list whose cells are at least one cut-off wide, wrapped along the periodic axes.
  void FindPairs(const Packing& pk, double margin, std::vector<std::int32_t>* first,
                 std::vector<std::int32_t>* second) const {
    first->clear();
    second->clear();
    const std::size_t n = pk.x.size();
    if (n == 0) return;
    const double cutoff = 2.0 * *std::max_element(pk.r.begin(), pk.r.end()) + margin;
    std::array<int, 3> cells{};
    for (std::size_t a = 0; a < 3; ++a) cells[a] = std::max(1, static_cast<int>(std::floor(l_[a] / cutoff)));
    auto cell_of = [&](double v, std::size_t a) {
      const int c = static_cast<int>(std::floor(v / l_[a] * cells[a]));
      return periodic_[a] ? ((c % cells[a]) + cells[a]) % cells[a] : std::clamp(c, 0, cells[a] - 1);
    };
    const std::size_t total = static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) * static_cast<std::size_t>(cells[2]);
    std::vector<int> head(total, -1), next(n, -1);
    std::vector<std::array<int, 3>> own(n);
    for (std::size_t k = 0; k < n; ++k) {
      own[k] = {cell_of(pk.x[k], 0), cell_of(pk.y[k], 1), cell_of(pk.z[k], 2)};
      const std::size_t c = Index(own[k], cells);
      next[k] = head[c];
      head[c] = static_cast<int>(k);
    }
    std::array<int, 3> c{};
    std::array<std::vector<int>, 3> near;
    for (std::size_t i = 0; i < n; ++i) {
      // Cells to visit per axis: the own cell and its two neighbours, each once (a wrapped -1
      // and +1 are the same cell when an axis has fewer than three cells).
      for (std::size_t a = 0; a < 3; ++a) {
        near[a].clear();
        for (int o = -1; o <= 1; ++o) {
          int v = own[i][a] + o;
          if (periodic_[a]) v = ((v % cells[a]) + cells[a]) % cells[a];
          else if (v < 0 || v >= cells[a]) continue;
          if (std::find(near[a].begin(), near[a].end(), v) == near[a].end()) near[a].push_back(v);
        }
      }
      for (const int cz : near[2]) for (const int cy : near[1]) for (const int cx : near[0]) {
        c = {cx, cy, cz};
        for (int j = head[Index(c, cells)]; j >= 0; j = next[static_cast<std::size_t>(j)]) {
          const auto u = static_cast<std::size_t>(j);
          if (u <= i) continue;
          double dx = pk.x[u] - pk.x[i], dy = pk.y[u] - pk.y[i], dz = pk.z[u] - pk.z[i];
          Separation(&dx, &dy, &dz);
          const double s = pk.r[i] + pk.r[u] + margin;
          if (dx * dx + dy * dy + dz * dz < s * s) {
            first->push_back(static_cast<std::int32_t>(i));
            second->push_back(static_cast<std::int32_t>(u));
          }
        }
      }
    }
  }

 private:
  static std::size_t Index(const std::array<int, 3>& c, const std::array<int, 3>& cells) {
    return (static_cast<std::size_t>(c[2]) * static_cast<std::size_t>(cells[1]) + static_cast<std::size_t>(c[1])) *
               static_cast<std::size_t>(cells[0]) +
           static_cast<std::size_t>(c[0]);
  }
  // d - l round(d / l). Within 0.49 l of zero the rounding gives 0 and the result is d + 0 (which
  // is d, with a -0 made +0 as the subtraction makes it): the same bits without the division and
  // the libm call, for nearly every pair of a box many diameters wide.
  static double MinimumImage(double d, double l) {
    if (std::abs(d) < 0.49 * l) return d + 0.0;
    return d - l * std::round(d / l);
  }
  double l_[3];
  bool periodic_[3] = {true, true, false};
};

// FIRE minimisation of the harmonic overlap energy of the pairs and the boundary's walls.
template <class Boundary>
class OverlapRelaxer {
 public:
  // `stall_window`: FIRE iterations per progress check (the jamming test below).
  OverlapRelaxer(Packing* packing, Boundary boundary, double mean_radius, long stall_window = kStallWindow)
      : pk_(packing), boundary_(std::move(boundary)), skin_(0.3 * mean_radius), stall_window_(stall_window) {
    const std::size_t n = pk_->x.size();
    for (std::vector<double>* v : {&vx_, &vy_, &vz_, &fx_, &fy_, &fz_}) v->assign(n, 0.0);
  }
  // Relaxes the spheres of radii pk_->r; returns the final max overlap.
  double Relax(double tolerance_m, long max_iterations, long* iterations) {
    constexpr double kDtStart = 0.05, kDtMax = 0.25;
    constexpr double kAlphaStart = 0.1, kFAlpha = 0.99, kFInc = 1.1, kFDec = 0.5;
    constexpr int kNMin = 5;
    const std::size_t n = pk_->x.size();
    std::fill(vx_.begin(), vx_.end(), 0.0);
    std::fill(vy_.begin(), vy_.end(), 0.0);
    std::fill(vz_.begin(), vz_.end(), 0.0);
    Rebuild();
    double dt = kDtStart, alpha = kAlphaStart;
    int positive = 0;
    double max_overlap = 0.0;
    double window_start_overlap = 0.0;
    for (long it = 0; it < max_iterations; ++it) {
      max_overlap = Forces();
      if (max_overlap < tolerance_m) {
        *iterations += it;
        return max_overlap;
      }
      // Below jamming FIRE removes overlaps exponentially fast; a packing whose largest
      // overlap has not shrunk by 30 % over a window is jammed or so close to jamming that
      // the caller should back off rather than wait.
      if (it % stall_window_ == 0) {
        if (it > 0 && max_overlap > 0.7 * window_start_overlap) {
          *iterations += it;
          return max_overlap;
        }
        window_start_overlap = max_overlap;
      }
      double power = 0.0, v2 = 0.0, f2 = 0.0, f2_max = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        power += fx_[k] * vx_[k] + fy_[k] * vy_[k] + fz_[k] * vz_[k];
        v2 += vx_[k] * vx_[k] + vy_[k] * vy_[k] + vz_[k] * vz_[k];
        const double fk2 = fx_[k] * fx_[k] + fy_[k] * fy_[k] + fz_[k] * fz_[k];
        f2 += fk2;
        f2_max = std::max(f2_max, fk2);
      }
      // Jammed: the overlaps persist while every particle is in force balance (a local
      // minimum with positive energy); further iterations cannot remove them.
      if (f2_max < 1e-6 * max_overlap * max_overlap) {
        *iterations += it;
        return max_overlap;
      }
      if (power > 0.0) {
        const double mix = f2 > 0.0 ? alpha * std::sqrt(v2 / f2) : 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          vx_[k] = (1.0 - alpha) * vx_[k] + mix * fx_[k];
          vy_[k] = (1.0 - alpha) * vy_[k] + mix * fy_[k];
          vz_[k] = (1.0 - alpha) * vz_[k] + mix * fz_[k];
        }
        if (++positive > kNMin) {
          dt = std::min(dt * kFInc, kDtMax);
          alpha *= kFAlpha;
        }
      } else {
        std::fill(vx_.begin(), vx_.end(), 0.0);
        std::fill(vy_.begin(), vy_.end(), 0.0);
        std::fill(vz_.begin(), vz_.end(), 0.0);
        dt *= kFDec;
        alpha = kAlphaStart;
        positive = 0;
      }
      double max_disp2 = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        vx_[k] += dt * fx_[k];
        vy_[k] += dt * fy_[k];
        vz_[k] += dt * fz_[k];
        pk_->x[k] += dt * vx_[k];
        pk_->y[k] += dt * vy_[k];
        pk_->z[k] += dt * vz_[k];
        const double dx = pk_->x[k] - x_ref_[k], dy = pk_->y[k] - y_ref_[k],
                     dz = pk_->z[k] - z_ref_[k];
        max_disp2 = std::max(max_disp2, dx * dx + dy * dy + dz * dz);
      }
      if (max_disp2 > 0.25 * skin_ * skin_) Rebuild();
    }
    *iterations += max_iterations;
    return Forces();
  }

 private:
  void Rebuild() {
    boundary_.FindPairs(*pk_, skin_, &first_, &second_);
    x_ref_ = pk_->x;
    y_ref_ = pk_->y;
    z_ref_ = pk_->z;
  }

  // Forces = -grad of sum(d^2)/2; returns the largest overlap.
  double Forces() {
    std::fill(fx_.begin(), fx_.end(), 0.0);
    std::fill(fy_.begin(), fy_.end(), 0.0);
    std::fill(fz_.begin(), fz_.end(), 0.0);
    double max_overlap = 0.0;
    for (std::size_t k = 0; k < first_.size(); ++k) {
      const auto i = static_cast<std::size_t>(first_[k]);
      const auto j = static_cast<std::size_t>(second_[k]);
      double dx = pk_->x[j] - pk_->x[i], dy = pk_->y[j] - pk_->y[i], dz = pk_->z[j] - pk_->z[i];
      boundary_.Separation(&dx, &dy, &dz);
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double s = pk_->r[i] + pk_->r[j];
      if (d2 >= s * s) continue;
      const double d = std::sqrt(d2);
      const double overlap = s - d;
      max_overlap = std::max(max_overlap, overlap);
      const double scale = overlap / std::max(d, 1e-300);
      fx_[j] += scale * dx;
      fy_[j] += scale * dy;
      fz_[j] += scale * dz;
      fx_[i] -= scale * dx;
      fy_[i] -= scale * dy;
      fz_[i] -= scale * dz;
    }
    return std::max(max_overlap, boundary_.AddWallForces(*pk_, fx_.data(), fy_.data(), fz_.data()));
  }

  Packing* pk_;
  Boundary boundary_;
  double skin_;
  long stall_window_;
  std::vector<std::int32_t> first_, second_;
  std::vector<double> vx_, vy_, vz_, fx_, fy_, fz_;
  std::vector<double> x_ref_, y_ref_, z_ref_;
};

// Solid fraction by point sampling on a regular lattice in the core region (at least one
// mean diameter from the mantle and the end faces); NaN if the core is empty.
double CoreSolidFraction(const Packing& pk, double mould_radius, double height, double mean_radius) {
  const double margin = 2.0 * mean_radius;
  const double core_radius = mould_radius - margin;
  if (core_radius <= 0.0 || height <= 2.0 * margin) return kNoValue;
  const double r_max = *std::max_element(pk.r.begin(), pk.r.end());
  MouldGrid grid(mould_radius, height, 2.0 * r_max);
  for (std::size_t k = 0; k < pk.x.size(); ++k) grid.Insert(static_cast<int>(k), pk.x[k], pk.y[k], pk.z[k]);
  const double step = 0.25 * mean_radius;
  long inside = 0, total = 0;
  for (double pz = margin + 0.5 * step; pz < height - margin; pz += step) {
    for (double py = -core_radius + 0.5 * step; py < core_radius; py += step) {
      for (double px = -core_radius + 0.5 * step; px < core_radius; px += step) {
        if (px * px + py * py > core_radius * core_radius) continue;
        ++total;
        bool hit = false;
        grid.ForEachNear(px, py, pz, [&](int k) {
          const auto u = static_cast<std::size_t>(k);
          const double dx = pk.x[u] - px, dy = pk.y[u] - py, dz = pk.z[u] - pz;
          hit = dx * dx + dy * dy + dz * dz < pk.r[u] * pk.r[u];
          return hit;
        });
        if (hit) ++inside;
      }
    }
  }
  return total > 0 ? static_cast<double>(inside) / static_cast<double>(total) : kNoValue;
}

// Orders the spheres along z, then y, then x in cells of one diameter, so that neighbours
// in space are neighbours in memory (cache locality of the pair and bond loops).
void SortSpatially(Packing* pk, double mean_radius) {
  const std::size_t n = pk->x.size();
  const double cell = 2.0 * mean_radius;
  std::vector<std::int64_t> key(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto ix = static_cast<std::int64_t>(std::floor(pk->x[k] / cell)) + (1 << 20);
    const auto iy = static_cast<std::int64_t>(std::floor(pk->y[k] / cell)) + (1 << 20);
    const auto iz = static_cast<std::int64_t>(std::floor(pk->z[k] / cell));
    key[k] = (iz << 42) | (iy << 21) | ix;
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return key[a] != key[b] ? key[a] < key[b] : a < b;
  });
  for (std::vector<double>* column : {&pk->x, &pk->y, &pk->z, &pk->r}) {
    std::vector<double> sorted(n);
    for (std::size_t k = 0; k < n; ++k) sorted[k] = (*column)[order[k]];
    *column = std::move(sorted);
  }
}

}  // namespace

int PelletParticleCount(const PelletOptions& o) {
  if (o.particle_count > 0) return o.particle_count;
  const double cylinder = std::numbers::pi * 0.25 * o.diameter_m * o.diameter_m * o.height_m;
  const double sphere = (4.0 / 3.0) * std::numbers::pi * o.particle_radius_m * o.particle_radius_m *
                        o.particle_radius_m * (1.0 + o.radius_spread * o.radius_spread);
  return std::max(1, static_cast<int>(std::lround(o.solid_fraction * cylinder / sphere)));
}

namespace {

// Carved packing (PackingMethod::kCarved): a random packing at the pellet's solid fraction in
// a box of the pellet's height, closed by flat walls at the end faces and periodic across
// (two largest diameters wider than the cylinder on every side), so no mantle wall layers the
// spheres; the pellet is the spheres whose centres lie nearest the axis, taken in order of
// rho until their volume is the target (or until particle_count spheres are taken). The solid
// fraction is then the target to within one sphere at every sphere size, the end faces are
// flat and the height is H, and the mantle is rough as an extruded, cut pellet's is.
// docs/model.md §4.3 gives the steps.
Packing GenerateCarvedPacking(const PelletOptions& o) {
  Packing pk;
  const double mould_radius = 0.5 * o.diameter_m;
  const double height = o.height_m;
  const double mean_radius = o.particle_radius_m;
  const double cylinder = std::numbers::pi * mould_radius * mould_radius * height;
  const double r_max = mean_radius * (1.0 + o.radius_spread);
  const double mean_volume = (4.0 / 3.0) * std::numbers::pi * mean_radius * mean_radius * mean_radius *
                             (1.0 + o.radius_spread * o.radius_spread);
  const int n_pellet = PelletParticleCount(o);
  const double phi = static_cast<double>(n_pellet) * mean_volume / cylinder;
  const double target_volume = o.particle_count > 0 ? 0.0 : o.solid_fraction * cylinder;

  const double margin = 2.0 * r_max;
  const double lx = 2.0 * mould_radius + 2.0 * margin, lz = height;
  const double box = lx * lx * lz;
  const auto n_box = static_cast<std::size_t>(std::max<long>(n_pellet, std::lround(phi * box / mean_volume)));

  base::Xoshiro256StarStar rng(o.seed);
  std::vector<double> radii(n_box);
  for (double& r : radii) r = mean_radius * (1.0 + o.radius_spread * (2.0 * rng.Uniform() - 1.0));
  pk.x.resize(n_box);
  pk.y.resize(n_box);
  pk.z.resize(n_box);

  // Growth from the insertion fraction to the full radius in stages, each relaxed. The
  // spheres start at random (overlapping) places: at phi = 0.30 the first relaxation removes
  // the overlaps as fast as random sequential addition would avoid them. Close to the
  // densest packing between the faces a random start can jam where another does not: up to
  // kCarvedAttempts starts are tried, each drawn from the same seeded stream (reproducible).
  const double phi_box = static_cast<double>(n_box) * mean_volume / box;
  const double scale = std::min(1.0, std::cbrt(kRsaSolidFraction / phi_box));
  pk.rsa_radius_scale = scale;
  OverlapRelaxer<PeriodicBoundary> relaxer(&pk, PeriodicBoundary(lx, lx, lz), mean_radius, kCarvedStallWindow);
  auto set_scale = [&](double f) {
    pk.r.resize(n_box);
    for (std::size_t k = 0; k < n_box; ++k) pk.r[k] = f * radii[k];
  };
  const double stage_tol = kStageTolerance * mean_radius;
  const int stages = scale < 1.0 ? kGrowthStages : 1;
  double jammed_at = 0.0;  // 0: grown to the full radius
  for (int attempt = 1; attempt <= kCarvedAttempts; ++attempt) {
    pk.growth_attempts = attempt;
    for (std::size_t k = 0; k < n_box; ++k) {
      pk.x[k] = rng.Uniform(0.0, lx);
      pk.y[k] = rng.Uniform(0.0, lx);
      pk.z[k] = rng.Uniform(0.0, lz);
    }
    jammed_at = 0.0;
    for (int s = 1; s <= stages && jammed_at == 0.0; ++s) {
      const double f = scale + (1.0 - scale) * static_cast<double>(s) / stages;
      set_scale(f);
      if (relaxer.Relax(stage_tol, kStageIterations, &pk.relaxation_iterations) >= stage_tol)
        jammed_at = phi_box * f * f * f;
    }
    if (jammed_at == 0.0) {
      // Stages are relaxed to 1e-3 R; the final packing must reach 1e-6 R, which a start that
      // ended just at its jamming point does not.
      pk.max_overlap_ratio =
          relaxer.Relax(kFinalTolerance * mean_radius, kFinalIterations, &pk.relaxation_iterations) / mean_radius;
      if (pk.max_overlap_ratio <= kAcceptTolerance) break;
      jammed_at = phi_box;
    }
  }
  if (jammed_at > 0.0) {
    std::ostringstream msg;
    if (o.particle_count > 0) msg << "pellet.particle_count = " << o.particle_count << " (solid fraction " << phi << ")";
    else msg << "pellet.solid_fraction = " << o.solid_fraction;
    msg << ": the carved packing jammed at a solid fraction of " << jammed_at << " in " << kCarvedAttempts
        << " random starts (flat end faces lower the densest random packing, the more the shorter the pellet:"
        << " ~0.62 at a height of 8.5 diameters, ~0.57 at 3); ask less, or pellet.packing = \"mould\"";
    pk.message = msg.str();
    return pk;
  }
  pk.growth_stages = stages;
  pk.radius_scale = 1.0;

  // Carve: centres wrapped into the box, measured from its axis.
  std::vector<double> measure(n_box);
  for (std::size_t k = 0; k < n_box; ++k) {
    pk.x[k] -= lx * std::floor(pk.x[k] / lx) + 0.5 * lx;
    pk.y[k] -= lx * std::floor(pk.y[k] / lx) + 0.5 * lx;
    measure[k] = std::hypot(pk.x[k], pk.y[k]) / mould_radius;
  }
  std::vector<std::size_t> order(n_box);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return measure[a] != measure[b] ? measure[a] < measure[b] : a < b;
  });
  std::size_t take = static_cast<std::size_t>(n_pellet);
  if (o.particle_count == 0) {
    // As many spheres as bring the volume closest to the target.
    double volume = 0.0;
    take = 0;
    while (take < n_box) {
      const double r = pk.r[order[take]];
      const double v = (4.0 / 3.0) * std::numbers::pi * r * r * r;
      if (volume + 0.5 * v > target_volume) break;
      volume += v;
      ++take;
    }
    take = std::max<std::size_t>(take, 1);
  }
  Packing carved;
  for (std::size_t k = 0; k < take; ++k) {
    const std::size_t u = order[k];
    carved.x.push_back(pk.x[u]);
    carved.y.push_back(pk.y[u]);
    carved.z.push_back(pk.z[u]);
    carved.r.push_back(pk.r[u]);
  }
  carved.carve_measure = measure[order[take - 1]];
  carved.rsa_radius_scale = pk.rsa_radius_scale;
  carved.radius_scale = pk.radius_scale;
  carved.growth_stages = pk.growth_stages;
  carved.growth_attempts = pk.growth_attempts;
  carved.relaxation_iterations = pk.relaxation_iterations;
  carved.max_overlap_ratio = pk.max_overlap_ratio;
  double solid = 0.0;
  for (const double r : carved.r) solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
  carved.solid_fraction = solid / cylinder;
  SortSpatially(&carved, mean_radius);
  carved.solid_fraction_core = CoreSolidFraction(carved, mould_radius, height, mean_radius);
  carved.ok = true;
  carved.message = "ok";
  return carved;
}

}  // namespace

Packing GeneratePacking(const PelletOptions& o) {
  if (o.packing == PackingMethod::kCarved) return GenerateCarvedPacking(o);
  return GenerateMouldPacking(o);
}

Packing GenerateMouldPacking(const PelletOptions& o) {
  Packing pk;
  const int n = PelletParticleCount(o);
  const double mould_radius = 0.5 * o.diameter_m;
  const double height = o.height_m;
  const double mean_radius = o.particle_radius_m;
  const double cylinder = std::numbers::pi * mould_radius * mould_radius * height;

  base::Xoshiro256StarStar rng(o.seed);
  std::vector<double> radii(static_cast<std::size_t>(n));
  double solid = 0.0;
  for (double& r : radii) {
    r = mean_radius * (1.0 + o.radius_spread * (2.0 * rng.Uniform() - 1.0));
    solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
  }
  const double phi = solid / cylinder;

  // Step 2: insertion at r0 = R (0.30/phi)^(1/3); if the narrow mould refuses, shrink further.
  double scale = std::min(1.0, std::cbrt(kRsaSolidFraction / phi));
  bool inserted = false;
  for (int attempt = 0; attempt < 30 && !inserted; ++attempt) {
    inserted = RandomSequentialAddition(radii, scale, mould_radius, height, &rng, &pk);
    if (!inserted) scale *= 0.95;
  }
  if (!inserted) {
    std::ostringstream msg;
    msg << "pellet: cannot insert " << n << " spheres of radius " << mean_radius
        << " m into the " << o.diameter_m << " x " << height << " m mould";
    pk.message = msg.str();
    return pk;
  }
  pk.rsa_radius_scale = scale;

  // Step 3: growth to the full radius in stages, each relaxed. A narrow mould jams below the
  // bulk random close packing (D/d = 4.4 for the sample pellet: phi_J ~ 0.55 against 0.64
  // in bulk, from wall layering at the mantle and the end faces). When a stage jams, the
  // largest relaxable radius scale is bracketed by bisection between the last relaxed stage
  // and the jammed one, and the growth stops slightly (kJamBackOff) below it; the count and
  // the mould are kept and the achieved radius and solid fraction are reported.
  OverlapRelaxer<MouldBoundary> relaxer(&pk, MouldBoundary(mould_radius, height), mean_radius);
  auto set_scale = [&](double f) {
    pk.r.resize(radii.size());
    for (std::size_t k = 0; k < radii.size(); ++k) pk.r[k] = f * radii[k];
  };
  const double stage_tol = kStageTolerance * mean_radius;
  std::vector<double> sx = pk.x, sy = pk.y, sz = pk.z;
  auto save = [&] { sx = pk.x; sy = pk.y; sz = pk.z; };
  auto restore = [&] { pk.x = sx; pk.y = sy; pk.z = sz; };
  double f_ok = scale;
  double f_jam = 0.0;  // 0: the full radius was reached
  const int stages = scale < 1.0 ? kGrowthStages : 1;
  for (int s = 1; s <= stages; ++s) {
    const double f = scale + (1.0 - scale) * static_cast<double>(s) / stages;
    set_scale(f);
    if (relaxer.Relax(stage_tol, kStageIterations, &pk.relaxation_iterations) < stage_tol) {
      f_ok = f;
      save();
    } else {
      f_jam = f;
      break;
    }
  }
  pk.growth_stages = stages;
  if (f_jam > 0.0) {
    double lo = f_ok, hi = f_jam;
    for (int b = 0; b < kBisections; ++b) {
      const double mid = 0.5 * (lo + hi);
      restore();
      set_scale(mid);
      if (relaxer.Relax(stage_tol, kStageIterations, &pk.relaxation_iterations) < stage_tol) {
        lo = mid;
        save();
      } else {
        hi = mid;
      }
    }
    restore();
    f_ok = lo * (1.0 - kJamBackOff);
  }
  set_scale(f_ok);
  pk.radius_scale = f_ok;
  pk.max_overlap_ratio =
      relaxer.Relax(kFinalTolerance * mean_radius, kFinalIterations, &pk.relaxation_iterations) /
      mean_radius;
  double solid_final = 0.0;
  for (const double r : pk.r) solid_final += (4.0 / 3.0) * std::numbers::pi * r * r * r;
  pk.solid_fraction = solid_final / cylinder;
  if (pk.max_overlap_ratio > kAcceptTolerance) {
    std::ostringstream msg;
    msg << "pellet: " << n << " spheres could not be relaxed to a force-free packing in the "
        << o.diameter_m << " x " << height << " m mould (residual overlap "
        << pk.max_overlap_ratio << " R)";
    pk.message = msg.str();
    return pk;
  }
  SortSpatially(&pk, mean_radius);
  pk.solid_fraction_core = CoreSolidFraction(pk, mould_radius, height, mean_radius);
  pk.ok = true;
  pk.message = "ok";
  return pk;
}

}  // namespace pelletcal::core::dem
