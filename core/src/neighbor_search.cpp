#include "neighbor_search.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace pelletcal::core::dem {
namespace {

int CellCount(double extent, double cell) {
  return std::max(1, static_cast<int>(std::floor(extent / cell)) + 1);
}

}  // namespace

void CellGrid::FindPairs(const double* x, const double* y, const double* z, const double* r,
                         int n, double margin_m, std::vector<std::int32_t>* first,
                         std::vector<std::int32_t>* second) {
  first->clear();
  second->clear();
  if (n < 2) return;

  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
                  std::numeric_limits<double>::lowest()};
  double r_max = 0.0;
  for (int k = 0; k < n; ++k) {
    lo[0] = std::min(lo[0], x[k]);
    lo[1] = std::min(lo[1], y[k]);
    lo[2] = std::min(lo[2], z[k]);
    hi[0] = std::max(hi[0], x[k]);
    hi[1] = std::max(hi[1], y[k]);
    hi[2] = std::max(hi[2], z[k]);
    r_max = std::max(r_max, r[k]);
  }

  // A diverged state (NaN or infinite coordinates) has no meaningful neighbours; the caller
  // detects the instability from the particle state.
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a])) return;
  }

  // Cells at least as large as the largest cutoff. The cell count is capped at about 2N so
  // that one particle far from the rest (a fragment thrown out) cannot blow up memory; the
  // cells then grow, which stays correct and only costs distance checks.
  double cell = 2.0 * r_max + margin_m;
  const double max_cells = std::max(64.0, 2.0 * n);
  for (;;) {
    const double cells = (std::floor((hi[0] - lo[0]) / cell) + 1.0) *
                         (std::floor((hi[1] - lo[1]) / cell) + 1.0) *
                         (std::floor((hi[2] - lo[2]) / cell) + 1.0);
    if (cells <= max_cells) break;
    cell *= std::max(1.25, 0.5 * std::cbrt(cells / max_cells));
  }
  const int nx = CellCount(hi[0] - lo[0], cell);
  const int ny = CellCount(hi[1] - lo[1], cell);
  const int nz = CellCount(hi[2] - lo[2], cell);
  const double inv_cell = 1.0 / cell;

  const auto count = static_cast<std::size_t>(n);
  cell_x_.resize(count);
  cell_y_.resize(count);
  cell_z_.resize(count);
  sorted_.resize(count);
  cell_start_.assign(static_cast<std::size_t>(nx) * ny * nz + 1, 0);
  for (int k = 0; k < n; ++k) {
    const int cx = std::min(nx - 1, static_cast<int>((x[k] - lo[0]) * inv_cell));
    const int cy = std::min(ny - 1, static_cast<int>((y[k] - lo[1]) * inv_cell));
    const int cz = std::min(nz - 1, static_cast<int>((z[k] - lo[2]) * inv_cell));
    cell_x_[static_cast<std::size_t>(k)] = cx;
    cell_y_[static_cast<std::size_t>(k)] = cy;
    cell_z_[static_cast<std::size_t>(k)] = cz;
    ++cell_start_[static_cast<std::size_t>((cz * ny + cy) * nx + cx) + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  {
    std::vector<int>& fill = buffer_;
    fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (int k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(k);
      const auto c = static_cast<std::size_t>((cell_z_[u] * ny + cell_y_[u]) * nx + cell_x_[u]);
      sorted_[static_cast<std::size_t>(fill[c]++)] = k;
    }
  }

  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    buffer_.clear();
    const int cx = cell_x_[ui], cy = cell_y_[ui], cz = cell_z_[ui];
    for (int gz = std::max(0, cz - 1); gz <= std::min(nz - 1, cz + 1); ++gz) {
      for (int gy = std::max(0, cy - 1); gy <= std::min(ny - 1, cy + 1); ++gy) {
        for (int gx = std::max(0, cx - 1); gx <= std::min(nx - 1, cx + 1); ++gx) {
          const auto c = static_cast<std::size_t>((gz * ny + gy) * nx + gx);
          for (int s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
            const int j = sorted_[static_cast<std::size_t>(s)];
            if (j <= i) continue;
            const auto uj = static_cast<std::size_t>(j);
            const double dx = x[uj] - x[ui], dy = y[uj] - y[ui], dz = z[uj] - z[ui];
            const double cut = r[ui] + r[uj] + margin_m;
            if (dx * dx + dy * dy + dz * dz < cut * cut) buffer_.push_back(j);
          }
        }
      }
    }
    std::sort(buffer_.begin(), buffer_.end());
    for (const int j : buffer_) {
      first->push_back(i);
      second->push_back(j);
    }
  }
}

void NeighborList::Rebuild(const ParticleArrays& p, ContactList* contacts) {
  const int n = p.size();
  grid_.FindPairs(p.x.data(), p.y.data(), p.z.data(), p.radius.data(), n, skin_m_, &next_.i,
                  &next_.j);
  const std::size_t pairs = next_.i.size();
  next_.hx.assign(pairs, 0.0);
  next_.hy.assign(pairs, 0.0);
  next_.hz.assign(pairs, 0.0);
  next_.r_eff.resize(pairs);
  next_.m_eff.resize(pairs);
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto a = static_cast<std::size_t>(next_.i[k]);
    const auto b = static_cast<std::size_t>(next_.j[k]);
    next_.r_eff[k] = p.radius[a] * p.radius[b] / (p.radius[a] + p.radius[b]);
    next_.m_eff[k] = p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]);
  }

  // Both lists are sorted by (i, j): a single merge pass carries the history over.
  const std::size_t old_pairs = contacts->i.size();
  std::size_t a = 0;
  for (std::size_t k = 0; k < pairs && a < old_pairs; ++k) {
    const std::int64_t key = (static_cast<std::int64_t>(next_.i[k]) << 32) | next_.j[k];
    while (a < old_pairs &&
           ((static_cast<std::int64_t>(contacts->i[a]) << 32) | contacts->j[a]) < key) {
      ++a;
    }
    if (a < old_pairs && ((static_cast<std::int64_t>(contacts->i[a]) << 32) | contacts->j[a]) == key) {
      next_.hx[k] = contacts->hx[a];
      next_.hy[k] = contacts->hy[a];
      next_.hz[k] = contacts->hz[a];
    }
  }
  std::swap(*contacts, next_);

  x_ref_.assign(p.x.begin(), p.x.end());
  y_ref_.assign(p.y.begin(), p.y.end());
  z_ref_.assign(p.z.begin(), p.z.end());
  ++builds_;
}

}  // namespace pelletcal::core::dem
