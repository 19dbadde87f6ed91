// HDF5 archive of simulation runs (layout in docs/simulate.md). One run is written into one
// group by WriteSimulationGroup, so a single-run file (the root group) and a campaign archive
// (one group per run) share the layout. HDF5 stays in the CLI: core has no I/O.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

#include "pelletcal/core/simulate.h"
#include "sim_config.h"

namespace pelletcal::cli {

// Writes into `group` (an open file or group; must not already hold these names):
//   attributes  program_version, config_toml, config_json, and one per resolved setting
//               ("pellet.diameter_m", ...)
//   summary/    attributes: status, message, particles, bonds, steps, time step, timing
//   quasi_static/  attributes pass (0/1), reason, the criteria (max_inertial_number, ...),
//               the whole-test maxima (QuasiStaticTotalsTable); one subgroup per segment
//               (before_peak, after_peak, second_compression) with attributes description,
//               samples and QuasiStaticSegmentValueTable
//   curve/      time_s, gap_m, displacement_m, force_moving_N, force_fixed_N, intact_bonds,
//               kinetic_energy_J, specimen_kinetic_energy_J, external_work_J (one value per sample)
//   tpa/        attributes: ok, message, analysis options, metrics in SI (hardness_N, area1_J, ...)
//   bonds/      attributes bonds_initial, bonds_final, broken_tension, broken_shear;
//               history (samples x 2: time_s, intact_bonds)
//   breaks/     time_s, position_m (n x 3), mode (enum tension|shear), particle_a, particle_b
//   snapshots/NNNNNN/  position_m (n x 3 float), radius_m (n float), bonds (m x 2 int), attribute time_s
// Throws std::runtime_error naming the object that could not be written.
void WriteSimulationGroup(hid_t group, const SimulateInputs& inputs, const core::SimulationResult& result);

// Writes a single-run file: `path` holds one run in its root group. The file is written under
// a temporary name and renamed only once complete (no partial file on failure), and when the
// result has snapshots an XDMF file (`path` with extension .xmf) is written beside it the
// same way so ParaView can open them. `interrupted` is polled before each rename: when it
// returns true nothing is left behind and the function returns false.
bool WriteSimulationFile(const std::string& path, const SimulateInputs& inputs, const core::SimulationResult& result,
                         bool (*interrupted)() = nullptr);

// Names of the quasi-static evidence values in the run file (attributes of /quasi_static and its
// segment subgroups); the JSON report and the campaign's metrics use the same names.
struct QuasiStaticSegmentValueInfo {
  const char* name;                                  // "peak_force_N", "inertial_number", ...
  double core::QuasiStaticSegment::*field;
};
const std::vector<QuasiStaticSegmentValueInfo>& QuasiStaticSegmentValueTable();
struct QuasiStaticValueInfo {
  const char* name;                                  // "inertial_number_max", ...
  double core::QuasiStaticEvidence::*field;
};
const std::vector<QuasiStaticValueInfo>& QuasiStaticTotalsTable();

// Path of the XDMF companion of an HDF5 file: run.h5 -> run.xmf.
std::string XdmfPathFor(const std::string& h5_path);

}  // namespace pelletcal::cli
