#pragma once
// RUN_DIR/snapshots.xmf: an XDMF 3 temporal collection that points into the run's
// HDF5 snapshots (nothing copied), so ParaView or VisIt show the time series; apply
// a Glyph (sphere) filter scaled by radius_m to see the particles as spheres.
#include <string>

#include "analysis/aggregates.hpp"

namespace cairn::render {

struct XdmfResult {
  std::string path;                 // the .xmf written
  std::size_t n_snapshots = 0;
  std::size_t n_from_catalogue = 0; // aggregate ids read from RUN_DIR/catalogue/<stem>/catalogue.h5
  std::size_t n_from_sidecar = 0;   // ... or computed and written to RUN_DIR/xdmf/<stem>_aggregates.h5
};

// Attributes per snapshot: velocity_m_s, spin_rad_s (vectors), radius_m, mass_kg, id,
// aggregate_id (scalars). Aggregate ids come from the run's catalogue when `cairn
// analyze` wrote one for that snapshot with the same particle ids; otherwise they are
// computed with `params` (analysis/aggregates.hpp) into a small sidecar file.
// The file records what wrote it: <Information Name="written_by"> (cairn version and
// commit) and <Information Name="command_line"> (`command_line`, when not empty).
// Throws FileError for a folder without Cairn HDF5 snapshots.
XdmfResult write_xdmf(const std::string& run_dir, const AggregateParams& params = {},
                      const std::string& command_line = "");

}  // namespace cairn::render
