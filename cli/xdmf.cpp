#include "xdmf.h"

#include <cstdio>
#include <sstream>

#include "common.h"

namespace pelletcal::cli {

std::string SnapshotName(std::size_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%06zu", index);
  return buffer;
}

std::string SnapshotsXdmf(const std::string& h5_reference, const std::string& group_path,
                          const core::SimulationResult& result) {
  std::string group = group_path;
  while (!group.empty() && group.back() == '/') group.pop_back();
  const std::string prefix = XmlEscape(h5_reference) + ":" + XmlEscape(group) + "/snapshots/";
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\" ?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"3.0\">\n"
    << " <Domain>\n"
    << "  <Grid Name=\"pellet\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t s = 0; s < result.snapshots.size(); ++s) {
    const core::Snapshot& snap = result.snapshots[s];
    const std::size_t n = snap.xyz_m.size() / 3, m = snap.bond_pairs.size() / 2;
    const std::string base = prefix + SnapshotName(s) + "/";
    const std::string geometry = "     <Geometry GeometryType=\"XYZ\">\n      <DataItem Dimensions=\"" +
                                 std::to_string(n) +
                                 " 3\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">" + base +
                                 "position_m</DataItem>\n     </Geometry>\n";
    x << "   <Grid Name=\"snapshot_" << SnapshotName(s) << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "    <Time Value=\"" << snap.time_s << "\"/>\n"
      << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\"/>\n"
      << geometry
      << "     <Attribute Name=\"radius_m\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "      <DataItem Dimensions=\"" << n << "\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">" << base
      << "radius_m</DataItem>\n"
      << "     </Attribute>\n"
      << "    </Grid>\n";
    if (m > 0) {  // readers reject empty topologies
      x << "    <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
        << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m << "\" NodesPerElement=\"2\">\n"
        << "      <DataItem Dimensions=\"" << m << " 2\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << base
        << "bonds</DataItem>\n"
        << "     </Topology>\n"
        << geometry << "    </Grid>\n";
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n"
    << " </Domain>\n"
    << "</Xdmf>\n";
  return x.str();
}

}  // namespace pelletcal::cli
