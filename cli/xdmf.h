// XDMF 3 description of the particle snapshots stored in an HDF5 run group, so ParaView (and
// VisIt) open them as a time series: particles as a poly-vertex cloud with their radius,
// intact bonds as two-node poly-lines on the same points.
#pragma once

#include <string>

#include "pelletcal/core/simulate.h"

namespace pelletcal::cli {

// `h5_reference` is how the XDMF file names the HDF5 file (normally its file name, as both
// sit in one folder); `group_path` is the run group inside it ("" or "/" for the root).
std::string SnapshotsXdmf(const std::string& h5_reference, const std::string& group_path,
                          const core::SimulationResult& result);

// Name of snapshot `index` inside <group>/snapshots: zero-padded to six digits.
std::string SnapshotName(std::size_t index);

}  // namespace pelletcal::cli
