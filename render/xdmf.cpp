#include "render/xdmf.hpp"

#include <filesystem>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/hdf5_util.hpp"
#include "core/snapshot.hpp"
#include "core/text.hpp"
#include "core/version.hpp"

namespace cairn::render {

namespace fs = std::filesystem;

namespace {

// Particle ids in a catalogue.h5, or empty when it has none readable.
std::vector<std::uint64_t> catalogue_ids(const std::string& path) {
  try {
    h5::QuietErrors quiet;
    h5::Handle f = h5::open_file_readonly(path);
    auto g = h5::open_group_if_exists(f.get(), "particles");
    if (!g || !h5::exists(g->get(), "aggregate_id")) return {};
    return h5::read_uint64s(g->get(), "id", path, "/particles/id", -1);
  } catch (const Error&) {
    return {};
  }
}

std::string item(const std::string& dims, const std::string& type, int precision, const std::string& ref) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
         std::to_string(precision) + "\" Format=\"HDF\">" + ref + "</DataItem>";
}

}  // namespace

XdmfResult write_xdmf(const std::string& run_dir, const AggregateParams& params, const std::string& command_line) {
  validate(params);
  if (!fs::is_directory(run_dir)) throw FileError(run_dir, "", "is not a run folder");
  std::vector<std::string> files;
  for (const std::string& f : list_snapshot_series(run_dir))
    if (is_cairn_snapshot(f)) files.push_back(f);
  if (files.empty())
    throw FileError(run_dir, "", "no Cairn HDF5 snapshots (snap_NNNNNN.h5) to point at; convert other formats first");
  const fs::path dir(run_dir);
  XdmfResult result;
  result.path = (dir / "snapshots.xmf").string();
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!-- Written by cairn render (xdmf option): points into the run's HDF5 snapshots (nothing copied). -->\n"
       "<Xdmf Version=\"3.0\">\n <Domain>\n";
  x << "  <Information Name=\"written_by\" Value=\"" << escape_markup(version_line()) << "\"/>\n";
  if (!command_line.empty())
    x << "  <Information Name=\"command_line\" Value=\"" << escape_markup(command_line) << "\"/>\n";
  x << "  <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const std::string& file : files) {
    const Snapshot snap = read_snapshot(file);
    const std::size_t n = snap.particles.size();
    const std::string name = fs::path(file).filename().string();
    const std::string stem = fs::path(file).stem().string();
    const std::string N = std::to_string(n), N3 = N + " 3";
    // Aggregate ids: the run's catalogue of this snapshot when its particle ids match.
    std::string agg_ref;
    const fs::path cat = dir / "catalogue" / stem / "catalogue.h5";
    if (fs::exists(cat) && catalogue_ids(cat.string()) == snap.particles.id) {
      agg_ref = fs::relative(cat, dir).string() + ":/particles/aggregate_id";
      ++result.n_from_catalogue;
    } else {
      const Aggregates agg = find_aggregates(snap.particles, params);
      const fs::path side = dir / "xdmf" / (stem + "_aggregates.h5");
      fs::create_directories(side.parent_path());
      std::vector<std::int64_t> ids(agg.aggregate_of.begin(), agg.aggregate_of.end());
      write_file_atomically(side.string(), [&](const std::string& tmp) {
        h5::Handle f = h5::create_file(tmp);
        h5::write_attr(f.get(), "source", std::string(name));
        h5::write_attr(f.get(), "contact_tolerance", params.contact_tolerance);
        h5::Handle g = h5::create_group(f.get(), "particles", side.string());
        h5::write_dataset(g.get(), "id", snap.particles.id, "1", side.string());
        h5::write_dataset(g.get(), "aggregate_id", ids, "1", side.string());
      });
      agg_ref = fs::relative(side, dir).string() + ":/particles/aggregate_id";
      ++result.n_from_sidecar;
    }
    const std::string ref = escape_markup(name) + ":/particles/";
    x << "   <Grid Name=\"" << escape_markup(stem) << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << snap.time_s << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\"/>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n     " << item(N3, "Float", 8, ref + "position") << "\n    </Geometry>\n";
    auto attribute = [&](const std::string& label, const char* kind, const std::string& data) {
      x << "    <Attribute Name=\"" << label << "\" AttributeType=\"" << kind << "\" Center=\"Node\">\n     " << data
        << "\n    </Attribute>\n";
    };
    attribute("velocity_m_s", "Vector", item(N3, "Float", 8, ref + "velocity"));
    attribute("spin_rad_s", "Vector", item(N3, "Float", 8, ref + "spin"));
    attribute("radius_m", "Scalar", item(N, "Float", 8, ref + "radius"));
    attribute("mass_kg", "Scalar", item(N, "Float", 8, ref + "mass"));
    attribute("id", "Scalar", item(N, "UInt", 8, ref + "id"));
    attribute("aggregate_id", "Scalar", item(N, "Int", 8, escape_markup(agg_ref)));
    x << "   </Grid>\n";
    ++result.n_snapshots;
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  write_text_file_atomically(result.path, x.str());
  return result;
}

}  // namespace cairn::render
