// Reliability of the snapshot reader (issue 20): every malformed file is refused at
// read, naming the file and the dataset, never accepted silently or blamed on the
// wrong place; truncation is reported as truncation; `units` attributes are read and
// checked (converted where the unit is known, refused otherwise); a declared shape
// larger than the file is refused before allocating.
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include "core/error.hpp"
#include "core/hdf5_util.hpp"
#include "core/formats.hpp"
#include "core/snapshot.hpp"
#include "testing/errors.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

Snapshot small_snapshot(std::size_t n = 6) {
  Snapshot s;
  s.time_s = 100.0;
  s.step = 10;
  for (std::size_t i = 0; i < n; ++i)
    s.particles.push_back(10 + i, 1e12, 100.0, Vec3(1000.0 * static_cast<double>(i), 2.0, 3.0), Vec3(1, 2, 3),
                          Vec3(0, 0, 1e-4));
  ContactHistory c;
  c.id_a = {10, 11};
  c.id_b = {11, 12};
  c.shear_m = {Vec3(1e-3, 0, 0), Vec3(0, 1e-3, 0)};
  c.normal_prev = {Vec3::UnitX(), Vec3::UnitX()};
  c.roll_rad = {Vec3::Zero(), Vec3::Zero()};
  c.twist_rad = {0.0, 0.1};
  s.contacts = c;
  IntegratorState is;
  is.acceleration_m_s2.assign(n, Vec3(1e-6, 0, 0));
  is.angular_acceleration_rad_s2.assign(n, Vec3::Zero());
  s.integrator = is;
  s.cloud = CloudInfo{6e12, 1e4, 1.5e11, 0.5, Vec3::UnitZ()};
  s.scene = SceneRecord{"[run]\nt_end_s = 1.0\n", 7, "cairn test", ""};
  return s;
}

// Opens `path` read-write and hands the root to `edit` (the HDF5 C API, as another tool would).
void edit_file(const std::string& path, const std::function<void(hid_t)>& edit) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  edit(f);
  H5Fclose(f);
}

void set_double_attr(hid_t obj, const char* name, double v) {
  H5Adelete(obj, name);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(sp);
}

void set_units(hid_t root, const char* dataset, const std::string& units) {
  const hid_t ds = H5Dopen2(root, dataset, H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  H5Adelete(ds, "units");
  h5::write_attr(ds, "units", units);
  H5Dclose(ds);
}

// Replaces dataset `name` of group `group` by a float64 [rows, cols] (cols 0: [rows]) of `value`.
void replace_dataset(hid_t root, const char* group, const char* name, hsize_t rows, hsize_t cols, double value,
                     bool write = true) {
  const hid_t g = H5Gopen2(root, group, H5P_DEFAULT);
  H5Ldelete(g, name, H5P_DEFAULT);
  const hsize_t dims[2] = {rows, cols};
  const hid_t sp = H5Screate_simple(cols ? 2 : 1, dims, nullptr);
  const hid_t ds = H5Dcreate2(g, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (write) {
    std::vector<double> v(rows * (cols ? cols : 1), value);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  H5Dclose(ds);
  H5Sclose(sp);
  H5Gclose(g);
}

class SnapshotReadReliability : public ::testing::Test {
 protected:
  cairn::testing::TempDir tmp{"reliability_read"};
  std::string path = tmp.file("snap.h5");
  void SetUp() override { write_snapshot(path, small_snapshot()); }
  std::string read_error() { return cairn::testing::error_of([&] { read_snapshot(path); }); }
};

TEST_F(SnapshotReadReliability, TruncationIsReportedAsTruncationNamingTheFile) {
  for (const std::uintmax_t cut : {std::uintmax_t{1}, std::uintmax_t{1000}}) {
    write_snapshot(path, small_snapshot());
    fs::resize_file(path, fs::file_size(path) - cut);
    const std::string e = read_error();
    EXPECT_THAT(e, HasSubstr(path)) << cut;
    EXPECT_THAT(e, HasSubstr("truncated: the file has")) << cut;
    EXPECT_THAT(e, Not(HasSubstr("not a Cairn snapshot"))) << cut;
  }
}

// The same through the reader `inspect`, `analyze` and `convert` use (any format): a
// truncated Cairn file is reported as truncated, not as "not a Cairn snapshot".
TEST_F(SnapshotReadReliability, TruncationIsReportedAsTruncationByTheAnyFormatReader) {
  for (const std::uintmax_t cut : {std::uintmax_t{1}, std::uintmax_t{1000}}) {
    write_snapshot(path, small_snapshot());
    fs::resize_file(path, fs::file_size(path) - cut);
    const std::string e = cairn::testing::error_of([&] { cairn::load_snapshot_any(path); });
    EXPECT_THAT(e, HasSubstr(path)) << cut;
    EXPECT_THAT(e, HasSubstr("truncated: the file has")) << cut;
    EXPECT_THAT(e, Not(HasSubstr("not a Cairn snapshot"))) << cut;
  }
}

TEST_F(SnapshotReadReliability, NonFiniteTimeAndBadGAreRefused) {
  edit_file(path, [](hid_t root) { set_double_attr(root, "time_s", std::nan("")); });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /time_s: is not finite"));
  for (const double G : {0.0, std::nan(""), -6.7e-11}) {
    write_snapshot(path, small_snapshot());
    edit_file(path, [&](hid_t root) { set_double_attr(root, "G", G); });
    EXPECT_THAT(read_error(), HasSubstr(path + ": /G: must be a positive finite number")) << G;
  }
}

TEST_F(SnapshotReadReliability, EmptyParticleSetIsRefused) {
  Snapshot s;
  s.time_s = 0.0;
  write_snapshot(path, s);
  EXPECT_THAT(read_error(), HasSubstr(path + ": /particles/id: holds no particles (N = 0)"));
}

TEST_F(SnapshotReadReliability, CorruptSceneGroupIsRefused) {
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "scene", H5P_DEFAULT);
    set_double_attr(g, "toml", 3.0);  // not a string
    H5Gclose(g);
  });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /scene: missing or non-string attribute `toml`"));
}

TEST_F(SnapshotReadReliability, NonFiniteAccelerationIsRefusedAtReadNamingTheDataset) {
  edit_file(path, [](hid_t root) { replace_dataset(root, "integrator", "acceleration", 6, 3, std::nan("")); });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /integrator/acceleration: entry 0 is not finite"));
}

// The spread multi-rate scheme's opening gravity (/integrator/slow_acceleration, optional):
// read back as written, and refused naming the dataset when not finite or not N rows.
TEST_F(SnapshotReadReliability, SlowAccelerationRoundTripsAndIsCheckedAtRead) {
  Snapshot s = small_snapshot();
  s.integrator->slow_acceleration_m_s2.assign(6, Vec3(3e-7, -1e-7, 2e-8));
  s.integrator->slow_acceleration_m_s2[4] = Vec3(1.0 / 3.0, 0, -5e-9);
  write_snapshot(path, s);
  EXPECT_EQ(read_snapshot(path).integrator->slow_acceleration_m_s2, s.integrator->slow_acceleration_m_s2);
  write_snapshot(path, small_snapshot());
  EXPECT_TRUE(read_snapshot(path).integrator->slow_acceleration_m_s2.empty()) << "absent: empty";
  edit_file(path, [](hid_t root) { replace_dataset(root, "integrator", "slow_acceleration", 6, 3, std::nan("")); });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /integrator/slow_acceleration: entry 0 is not finite"));
  edit_file(path, [](hid_t root) { replace_dataset(root, "integrator", "slow_acceleration", 4, 3, 0.0); });
  EXPECT_THAT(read_error(), HasSubstr("/integrator/slow_acceleration"));
}

TEST_F(SnapshotReadReliability, ContactIdsMustNameParticlesInOrder) {
  Snapshot s = small_snapshot();
  s.contacts->id_b[1] = 999;  // no such particle
  write_snapshot(path, s);
  EXPECT_THAT(read_error(), HasSubstr(path + ": /contacts/id_b: entry 1 names particle id 999"));
  s = small_snapshot();
  std::swap(s.contacts->id_a[0], s.contacts->id_b[0]);  // id_a > id_b
  write_snapshot(path, s);
  EXPECT_THAT(read_error(), HasSubstr("/contacts/id_b: entry 0: id_a = 11 must be less than id_b = 10"));
}

TEST_F(SnapshotReadReliability, ContactLengthMismatchIsBlamedOnTheContactArrays) {
  edit_file(path, [](hid_t root) { replace_dataset(root, "contacts", "twist", 3, 0, 0.0); });
  const std::string e = read_error();
  EXPECT_THAT(e, HasSubstr("/contacts/twist: has 3 entries but N = 2 (from /contacts/id_a)"));
  EXPECT_THAT(e, Not(HasSubstr("/particles/id")));
}

TEST_F(SnapshotReadReliability, NegativeCloudMassIsARangeError) {
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "cloud", H5P_DEFAULT);
    set_double_attr(g, "mass_kg", -5.0);
    H5Gclose(g);
  });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /cloud/mass_kg: is out of range"));
}

TEST_F(SnapshotReadReliability, KnownUnitsAreConvertedToSI) {
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "particles", H5P_DEFAULT);
    set_units(g, "position", "km");
    set_units(g, "velocity", "km/s");
    set_units(g, "mass", "g");
    H5Gclose(g);
  });
  const Snapshot s = read_snapshot(path);
  const Snapshot ref = small_snapshot();
  for (std::size_t i = 0; i < ref.particles.size(); ++i) {
    EXPECT_DOUBLE_EQ(s.particles.position_m[i].x(), 1000.0 * ref.particles.position_m[i].x());
    EXPECT_DOUBLE_EQ(s.particles.velocity_m_s[i].y(), 1000.0 * ref.particles.velocity_m_s[i].y());
    EXPECT_DOUBLE_EQ(s.particles.mass_kg[i], 1e-3 * ref.particles.mass_kg[i]);
  }
}

TEST_F(SnapshotReadReliability, UnknownUnitsAreRefusedNamingDatasetAndUnit) {
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "particles", H5P_DEFAULT);
    set_units(g, "radius", "furlong");
    H5Gclose(g);
  });
  EXPECT_THAT(read_error(), HasSubstr(path + ": /particles/radius: has units \"furlong\""));
  write_snapshot(path, small_snapshot());
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "particles", H5P_DEFAULT);
    set_units(g, "spin", "m/s");  // a known unit of the wrong dimension
    H5Gclose(g);
  });
  EXPECT_THAT(read_error(), HasSubstr("/particles/spin: has units \"m/s\", which cannot be converted to the schema's \"rad/s\""));
}

TEST_F(SnapshotReadReliability, HugeDeclaredShapeIsRefusedBeforeAllocating) {
  // 1e12 ids declared, none stored (HDF5 allocates late): 8 TB that cannot be in the file.
  edit_file(path, [](hid_t root) {
    const hid_t g = H5Gopen2(root, "particles", H5P_DEFAULT);
    H5Ldelete(g, "id", H5P_DEFAULT);
    const hsize_t dims[1] = {1000000000000ULL};
    const hid_t sp = H5Screate_simple(1, dims, nullptr);
    const hid_t ds = H5Dcreate2(g, "id", H5T_STD_U64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Gclose(g);
  });
  const std::string e = read_error();
  EXPECT_THAT(e, HasSubstr(path + ": /particles/id: declares [1000000000000] entries"));
  EXPECT_THAT(e, Not(HasSubstr("bad_alloc")));
}

TEST_F(SnapshotReadReliability, ValidFileStillReadsBack) {
  const Snapshot s = read_snapshot(path);
  EXPECT_EQ(s.particles.size(), 6u);
  ASSERT_TRUE(s.contacts);
  EXPECT_EQ(s.contacts->size(), 2u);
  EXPECT_EQ(s.scene->seed, 7u);
}

}  // namespace
