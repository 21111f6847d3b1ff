// RUN_DIR/snapshots.xmf: parsed by Python's XML parser, and every dataset it names
// exists in the HDF5 files with the dimensions it states (checked with the HDF5 C
// API); aggregate ids from the catalogue when there is one, else from a sidecar.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <fstream>
#include <sstream>

#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "core/error.hpp"
#include "render/xdmf.hpp"
#include "render_testing.hpp"

namespace cairn::render {
namespace {

namespace fs = std::filesystem;

// Python's xml.etree: one line per DataItem "grid|time|dims|type|precision|file|dataset".
constexpr const char* kParser = R"PY(
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == 'Xdmf', root.tag
coll = root.find('Domain/Grid')
assert coll.get('CollectionType') == 'Temporal'
for grid in coll.findall('Grid'):
    time = grid.find('Time').get('Value')
    n = grid.find('Topology').get('NumberOfElements')
    for item in grid.iter('DataItem'):
        f, d = item.text.strip().split(':', 1)
        print('|'.join([grid.get('Name'), time, n, item.get('Dimensions'), item.get('NumberType'),
                        item.get('Precision'), f, d]))
)PY";

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

// Dimensions of a dataset, or empty when it does not exist.
std::vector<hsize_t> dataset_dims(const std::string& file, const std::string& path, H5T_class_t& cls, size_t& size) {
  std::vector<hsize_t> dims;
  H5E_auto2_t func;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f >= 0) {
    const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
    if (d >= 0) {
      const hid_t sp = H5Dget_space(d);
      dims.resize(H5Sget_simple_extent_ndims(sp));
      H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
      const hid_t t = H5Dget_type(d);
      cls = H5Tget_class(t);
      size = H5Tget_size(t);
      H5Tclose(t);
      H5Sclose(sp);
      H5Dclose(d);
    }
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, func, data);
  return dims;
}

TEST(Xdmf, ParsesAndNamesDatasetsThatExist) {
  const fs::path run = testing::fresh_dir("xdmf");
  const Snapshot s0 = testing::rods_snapshot(0.0, 1.0);
  Snapshot s1 = testing::rods_snapshot(250.0, 0.9);
  s1.step = 100;
  write_snapshot((run / snapshot_file_name(0)).string(), s0);
  write_snapshot((run / snapshot_file_name(100)).string(), s1);
  // The second snapshot has a catalogue (as cairn analyze writes it); the first does not.
  const CloudReference cloud{s1.cloud->mass_kg, s1.cloud->a_sun_m, Vec3::UnitZ()};
  const Catalogue c1 = analyze_snapshot(s1, cloud, AnalysisParams{});
  write_catalogue((run / "catalogue" / "snap_000100").string(), c1);

  const XdmfResult r = write_xdmf(run.string());
  EXPECT_EQ(r.path, (run / "snapshots.xmf").string());
  EXPECT_EQ(r.n_snapshots, 2u);
  EXPECT_EQ(r.n_from_catalogue, 1u);
  EXPECT_EQ(r.n_from_sidecar, 1u);

  const fs::path script = run / "parse.py";
  std::ofstream(script) << kParser;
  const testing::Output out = testing::run_program("python3 " + script.string() + " " + r.path);
  ASSERT_EQ(out.exit_code, 0) << out.text;
  const std::vector<std::string> lines = split(out.text, '\n');
  ASSERT_EQ(lines.size(), 2u * 7u) << out.text;   // geometry + 6 attributes per snapshot
  std::set<std::string> names;
  int n_aggregate_items = 0;
  for (const std::string& line : lines) {
    const std::vector<std::string> f = split(line, '|');
    ASSERT_EQ(f.size(), 8u) << line;
    const std::size_t n = s0.particles.size();
    EXPECT_EQ(f[2], std::to_string(n));
    EXPECT_EQ(std::stod(f[1]), f[0] == "snap_000000" ? 0.0 : 250.0) << line;
    H5T_class_t cls = H5T_NO_CLASS;
    std::size_t size = 0;
    const std::vector<hsize_t> dims = dataset_dims((run / f[6]).string(), f[7], cls, size);
    ASSERT_FALSE(dims.empty()) << "missing dataset " << f[6] << ":" << f[7];
    std::string stated;
    for (std::size_t k = 0; k < dims.size(); ++k) stated += (k ? " " : "") + std::to_string(dims[k]);
    EXPECT_EQ(stated, f[3]) << line;
    EXPECT_EQ(std::to_string(size), f[5]) << line;
    EXPECT_EQ(cls == H5T_FLOAT ? "Float" : cls == H5T_INTEGER ? (f[4] == "UInt" ? "UInt" : "Int") : "?", f[4]) << line;
    // Nothing copied: particle data comes from the snapshots themselves.
    if (f[7].rfind("/particles/aggregate_id", 0) != 0) EXPECT_EQ(f[6], f[0] + ".h5") << line;
    else {
      ++n_aggregate_items;
      EXPECT_EQ(f[6], f[0] == "snap_000100" ? "catalogue/snap_000100/catalogue.h5" : "xdmf/snap_000000_aggregates.h5");
    }
    names.insert(f[7]);
  }
  EXPECT_EQ(n_aggregate_items, 2);
  for (const char* d : {"/particles/position", "/particles/velocity", "/particles/spin", "/particles/radius",
                        "/particles/mass", "/particles/id", "/particles/aggregate_id"})
    EXPECT_TRUE(names.count(d)) << d;
}

TEST(Xdmf, SidecarHoldsTheLibrarysAggregates) {
  const fs::path run = testing::fresh_dir("xdmf_sidecar");
  const Snapshot s = testing::rods_snapshot();
  write_snapshot((run / snapshot_file_name(0)).string(), s);
  write_xdmf(run.string());
  const std::string side = (run / "xdmf" / "snap_000000_aggregates.h5").string();
  const hid_t f = H5Fopen(side.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, "/particles/aggregate_id", H5P_DEFAULT);
  std::vector<long long> ids(s.particles.size());
  ASSERT_GE(H5Dread(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids.data()), 0);
  H5Dclose(d);
  H5Fclose(f);
  const Aggregates agg = find_aggregates(s.particles, AggregateParams{});
  for (std::size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(ids[i], agg.aggregate_of[i]) << "particle " << i;
  // The 24-sphere rod is aggregate 0.
  EXPECT_EQ(ids[0], 0);
}

TEST(Xdmf, AFolderWithoutSnapshotsIsAnError) {
  const fs::path run = testing::fresh_dir("xdmf_empty");
  EXPECT_THROW(write_xdmf(run.string()), FileError);
  EXPECT_THROW(write_xdmf((run / "nope").string()), FileError);
}

}  // namespace
}  // namespace cairn::render
