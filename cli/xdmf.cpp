#include "xdmf.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "common.h"

namespace pelletcal::cli {

std::string SnapshotName(std::size_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%06zu", index);
  return buffer;
}

SnapshotLayout SnapshotLayoutOf(const core::SimulationResult& result) {
  SnapshotLayout layout;
  if (result.snapshots.empty()) return layout;
  const core::Snapshot& first = result.snapshots.front();
  layout.particles = first.xyz_m.size() / 3;
  layout.bond_pairs = first.bond_pairs;
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  double r_max = 0.0;
  for (std::size_t i = 0; i < layout.particles; ++i) {
    for (int c = 0; c < 2; ++c) {
      lo[c] = std::min(lo[c], static_cast<double>(first.xyz_m[3 * i + static_cast<std::size_t>(c)]));
      hi[c] = std::max(hi[c], static_cast<double>(first.xyz_m[3 * i + static_cast<std::size_t>(c)]));
    }
    if (i < first.radius_m.size()) r_max = std::max(r_max, static_cast<double>(first.radius_m[i]));
  }
  if (layout.particles == 0) return layout;
  layout.centre_x_m = 0.5 * (lo[0] + hi[0]);
  layout.centre_y_m = 0.5 * (lo[1] + hi[1]);
  layout.plate_half_width_m = 0.6 * std::max(hi[0] - lo[0], hi[1] - lo[1]) + r_max;
  return layout;
}

namespace {

std::string Item(const std::string& dims, const char* type, int precision, const std::string& path) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
         std::to_string(precision) + "\" Format=\"HDF\">" + path + "</DataItem>";
}

std::string Attribute(const std::string& name, const char* kind, const char* centre, const std::string& item) {
  return "     <Attribute Name=\"" + name + "\" AttributeType=\"" + kind + "\" Center=\"" + centre + "\">" + item +
         "</Attribute>\n";
}

}  // namespace

std::string SnapshotsXdmf(const std::string& h5_reference, const std::string& group_path,
                          const core::SimulationResult& result) {
  std::string group = group_path;
  while (!group.empty() && group.back() == '/') group.pop_back();
  const std::string shared = XmlEscape(h5_reference) + ":" + XmlEscape(group) + "/snapshots/";
  const SnapshotLayout layout = SnapshotLayoutOf(result);
  const std::string n = std::to_string(layout.particles);
  const std::size_t m = layout.bond_pairs.size() / 2;
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\" ?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"3.0\">\n"
    << " <Domain>\n";
  auto collection = [&](const std::string& name, bool present, const auto& step) {
    if (!present) return;
    x << "  <Grid Name=\"" << name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t s = 0; s < result.snapshots.size(); ++s) {
      const std::string base = shared + SnapshotName(s) + "/";
      x << "   <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << result.snapshots[s].time_s << "\"/>\n";
      step(base);
      x << "   </Grid>\n";
    }
    x << "  </Grid>\n";
  };
  const std::string particle_geometry = "    <Geometry GeometryType=\"XYZ\">";
  // Bonds: readers reject empty topologies, so a pellet without bonds has no bonds grid.
  collection("bonds", m > 0, [&](const std::string& base) {
    x << "    <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m << "\" NodesPerElement=\"2\">"
      << Item(std::to_string(m) + " 2", "Int", 4, shared + "bond_pairs") << "</Topology>\n"
      << particle_geometry << Item(n + " 3", "Float", 4, base + "position_m") << "</Geometry>\n"
      << Attribute("radius_m", "Scalar", "Node", Item(n, "Float", 4, base + "radius_m"))
      << Attribute("bond_state", "Scalar", "Cell", Item(std::to_string(m), "Int", 4, base + "bond_state"));
  });
  collection("plates", layout.particles > 0, [&](const std::string& base) {
    x << "    <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"2\" NodesPerElement=\"4\">"
      << Item("2 4", "Int", 4, shared + "plate_quads") << "</Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">" << Item("8 3", "Float", 4, base + "plate_corners_m") << "</Geometry>\n"
      << Attribute("radius_m", "Scalar", "Node", Item("8", "Float", 4, shared + "plate_radius_m"));
  });
  collection("particles", layout.particles > 0, [&](const std::string& base) {
    x << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">"
      << Item(n + " 1", "Int", 4, shared + "particle_id") << "</Topology>\n"
      << particle_geometry << Item(n + " 3", "Float", 4, base + "position_m") << "</Geometry>\n"
      << Attribute("radius_m", "Scalar", "Node", Item(n, "Float", 4, base + "radius_m"))
      << Attribute("id", "Scalar", "Node", Item(n, "Int", 4, shared + "particle_id"))
      << Attribute("velocity_m_s", "Vector", "Node", Item(n + " 3", "Float", 4, base + "velocity_m_s"))
      << Attribute("force_N", "Vector", "Node", Item(n + " 3", "Float", 4, base + "force_N"))
      << Attribute("intact_bonds", "Scalar", "Node", Item(n, "Int", 4, base + "intact_bonds"));
  });
  x << " </Domain>\n"
    << "</Xdmf>\n";
  return x.str();
}

}  // namespace pelletcal::cli
