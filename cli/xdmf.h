// XDMF 3 description of the particle snapshots stored in an HDF5 run group, so ParaView (and
// VisIt, meshio) open them as a time series (docs/simulate.md "Snapshots and ParaView"). The
// domain holds three temporal collections whose step grids keep one name at every step:
//   bonds      every bond of the first snapshot as a two-node poly-line on the particle
//              points, with bond_state (0 intact, 1 broken in tension, 2 in shear) per step
//   plates     the two plates as quadrilaterals
//   particles  a poly-vertex cell per particle, with radius_m, id, velocity_m_s, force_N and
//              intact_bonds (last, so meshio's TimeSeriesReader takes it)
// Every grid carries radius_m (0 on the plate corners), so one Glyph filter scaled by it
// draws the spheres at their real size.
#pragma once

#include <string>
#include <vector>

#include "pelletcal/core/simulate.h"

namespace pelletcal::cli {

// What the snapshots share: the particle count, the bonds of the first snapshot and the
// plates' square outline (centred on the first snapshot's particles, 20 % wider than they are).
struct SnapshotLayout {
  std::size_t particles = 0;
  std::vector<int> bond_pairs;
  double centre_x_m = 0.0, centre_y_m = 0.0, plate_half_width_m = 0.0;
};
SnapshotLayout SnapshotLayoutOf(const core::SimulationResult& result);

// `h5_reference` is how the XDMF file names the HDF5 file (normally its file name, as both
// sit in one folder); `group_path` is the run group inside it ("" or "/" for the root).
std::string SnapshotsXdmf(const std::string& h5_reference, const std::string& group_path,
                          const core::SimulationResult& result);

// Name of snapshot `index` inside <group>/snapshots: zero-padded to six digits.
std::string SnapshotName(std::size_t index);

}  // namespace pelletcal::cli
