// Snapshot I/O: exact round trips, files written by other tools (the HDF5 C API
// in h5py's layout), and one clear error for every malformed case.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <hdf5.h>

#include "core/error.hpp"
#include "core/snapshot.hpp"
#include "testing/errors.hpp"
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;

namespace {


Snapshot random_snapshot(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2.0 - 1.0; };
  Snapshot s;
  s.time_s = 12345.678901234567;
  s.step = 4242;
  for (std::size_t i = 0; i < n; ++i)
    s.particles.push_back(1000 + 7 * i, 4.19e13 * (1.0 + 0.1 * u()), 2150.0 * (1.0 + 0.01 * u()),
                          Vec3(u(), u(), u()) * 1e7, Vec3(u(), u(), u()), Vec3(u(), u(), u()) * 1e-4);
  ContactHistory c;
  for (std::size_t k = 0; k + 1 < n && k < 5; ++k) {
    c.id_a.push_back(s.particles.id[k]);
    c.id_b.push_back(s.particles.id[k + 1]);
    c.shear_m.push_back(Vec3(u(), u(), u()));
    c.normal_prev.push_back(Vec3(u(), u(), u()).normalized());
    c.roll_rad.push_back(Vec3(u(), u(), u()) * 1e-3);
    c.twist_rad.push_back(u());
  }
  s.contacts = c;
  IntegratorState is;
  is.acceleration_m_s2.assign(n, Vec3(1e-6, -2e-6, 3.5e-7));
  is.angular_acceleration_rad_s2.assign(n, Vec3(u(), u(), u()));
  s.integrator = is;
  s.cloud = CloudInfo{4.19e18, 1.2e7, 1.495978707e11, 0.6, Vec3::UnitZ()};
  s.frame = FrameInfo{1.99e-7};
  s.scene = SceneRecord{"[run]\nt_end_s = 1.0\n", 77, "cairn test", ""};
  return s;
}

std::string error_of(const std::function<void()>& f) { return ::cairn::testing::error_of<FileError>(f); }

// A minimal writer with the raw HDF5 C API, mimicking what h5py does for a user
// following docs/snapshot.md: fixed-length string attributes, int32 version, int64 ids.
struct ForeignWriter {
  hid_t file;
  explicit ForeignWriter(const fs::path& p) {
    file = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  }
  ~ForeignWriter() { H5Fclose(file); }
  void str_attr(hid_t obj, const char* name, const char* value) {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, std::strlen(value));
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, value);
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
  }
  template <class T>
  void num_attr(hid_t obj, const char* name, hid_t type, T value) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, &value);
    H5Aclose(a);
    H5Sclose(sp);
  }
  void dataset(hid_t g, const char* name, hid_t mem_type, hid_t file_type, std::vector<hsize_t> dims,
               const void* data, const char* units) {
    hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t d = H5Dcreate2(g, name, file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    str_attr(d, "units", units);
    H5Dclose(d);
    H5Sclose(sp);
  }
};

// Writes a valid foreign snapshot with 3 particles; `mutate` may break one thing.
struct ForeignSpec {
  std::vector<std::int64_t> id = {5, 6, 7};
  std::vector<double> mass = {1.0, 2.0, 3.0};
  std::vector<double> radius = {0.5, 0.5, 0.5};
  std::vector<double> pos = {0, 0, 0, 2, 0, 0, 0, 3, 0};
  std::vector<double> vel = {0, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> spin = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  std::string format = "cairn-snapshot";
  int version = 1;
  bool write_radius = true;
  bool radius_as_matrix = false;
};

void write_foreign(const fs::path& p, const ForeignSpec& s) {
  ForeignWriter w(p);
  w.str_attr(w.file, "format", s.format.c_str());
  w.num_attr(w.file, "format_version", H5T_NATIVE_INT32, s.version);
  w.num_attr(w.file, "time_s", H5T_NATIVE_DOUBLE, 86400.0);
  w.num_attr(w.file, "step", H5T_NATIVE_INT64, static_cast<std::int64_t>(10));
  w.num_attr(w.file, "G", H5T_NATIVE_DOUBLE, 6.67430e-11);
  hid_t g = H5Gcreate2(w.file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t n = s.id.size();
  w.dataset(g, "id", H5T_NATIVE_INT64, H5T_STD_I64LE, {n}, s.id.data(), "1");
  w.dataset(g, "mass", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s.mass.size()}, s.mass.data(), "kg");
  if (s.write_radius) {
    if (s.radius_as_matrix)
      w.dataset(g, "radius", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {1, 3}, s.radius.data(), "m");
    else
      w.dataset(g, "radius", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s.radius.size()}, s.radius.data(), "m");
  }
  w.dataset(g, "position", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s.pos.size() / 3, 3}, s.pos.data(), "m");
  w.dataset(g, "velocity", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s.vel.size() / 3, 3}, s.vel.data(), "m/s");
  w.dataset(g, "spin", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s.spin.size() / 3, 3}, s.spin.data(), "rad/s");
  H5Gclose(g);
}

}  // namespace

TEST(Snapshot, RoundTripIsBitIdentical) {
  const ::cairn::testing::TempDir tmp("test_snapshot");
  const fs::path d = tmp.path();
  const Snapshot a = random_snapshot(257, 3);
  write_snapshot((d / "a.h5").string(), a);
  const Snapshot b = read_snapshot((d / "a.h5").string());
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.G, b.G);
  ::cairn::testing::expect_same_particles(a.particles, b.particles);
  ASSERT_TRUE(b.contacts && b.integrator && b.cloud && b.frame && b.scene);
  ::cairn::testing::expect_same_contacts(*a.contacts, *b.contacts);
  ::cairn::testing::expect_same_integrator(*a.integrator, *b.integrator);
  ::cairn::testing::expect_same_members(*a.cloud, *b.cloud, "mass_kg a_sun_m angular_momentum_direction",
                                       &CloudInfo::mass_kg, &CloudInfo::a_sun_m,
                                       &CloudInfo::angular_momentum_direction);
  EXPECT_EQ(a.frame->orbital_frequency_rad_s, b.frame->orbital_frequency_rad_s);
  ::cairn::testing::expect_same_members(*a.scene, *b.scene, "toml seed", &SceneRecord::toml, &SceneRecord::seed);
  // Writing what was read gives the same bytes' worth of data again.
  write_snapshot((d / "b.h5").string(), b);
  const Snapshot c = read_snapshot((d / "b.h5").string());
  EXPECT_EQ(b.particles.position_m, c.particles.position_m);
}

TEST(Snapshot, EmptyAndOptionalGroupsAbsent) {
  const ::cairn::testing::TempDir tmp("test_snapshot");
  const fs::path d = tmp.path();
  Snapshot s;
  write_snapshot((d / "e.h5").string(), s);
  // N = 0 is written but refused at read (issue 20): no command may run on nothing.
  EXPECT_THROW(read_snapshot((d / "e.h5").string()), FileError);
  s.particles.push_back(1, 1.0, 1.0, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  write_snapshot((d / "one.h5").string(), s);
  const Snapshot r = read_snapshot((d / "one.h5").string());
  EXPECT_EQ(r.particles.size(), 1u);
  EXPECT_FALSE(r.contacts || r.integrator || r.cloud || r.frame || r.scene);
}

TEST(Snapshot, ReadsFileWrittenByAnotherToolInTheDesignLayout) {
  const ::cairn::testing::TempDir tmp("test_snapshot");
  const fs::path d = tmp.path();
  write_foreign(d / "h5py.h5", ForeignSpec{});
  EXPECT_TRUE(is_cairn_snapshot((d / "h5py.h5").string()));
  const Snapshot s = read_snapshot((d / "h5py.h5").string());
  ASSERT_EQ(s.particles.size(), 3u);
  EXPECT_EQ(s.particles.id[2], 7u);
  EXPECT_EQ(s.particles.mass_kg[1], 2.0);
  EXPECT_EQ(s.particles.position_m[2], Vec3(0, 3, 0));
  EXPECT_EQ(s.particles.velocity_m_s[1], Vec3(0, 1, 0));
  EXPECT_EQ(s.time_s, 86400.0);
  EXPECT_EQ(s.step, 10u);
}

TEST(Snapshot, MalformedFilesFailWithOneLineNamingFileDatasetAndIndex) {
  const ::cairn::testing::TempDir tmp("test_snapshot");
  const fs::path d = tmp.path();
  const std::string missing = (d / "nope.h5").string();
  EXPECT_NE(error_of([&] { read_snapshot(missing); }).find(missing + ": no such file"), std::string::npos);

  const fs::path text = d / "text.h5";
  std::ofstream(text) << "hello, not hdf5\n";
  EXPECT_NE(error_of([&] { read_snapshot(text.string()); }).find("not an HDF5 file"), std::string::npos);

  auto case_error = [&](const std::string& name, const std::function<void(ForeignSpec&)>& mutate) {
    ForeignSpec s;
    mutate(s);
    const fs::path p = d / (name + ".h5");
    write_foreign(p, s);
    const std::string e = error_of([&] { read_snapshot(p.string()); });
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(e.rfind(p.string(), 0), 0u) << "message must start with the file name: " << e;
    return e;
  };
  EXPECT_NE(case_error("other", [](ForeignSpec& s) { s.format = "swift"; }).find("format is \"swift\""),
            std::string::npos);
  EXPECT_NE(case_error("newer", [](ForeignSpec& s) { s.version = 2; }).find("format_version 2 is newer"),
            std::string::npos);
  EXPECT_NE(case_error("noradius", [](ForeignSpec& s) { s.write_radius = false; })
                .find("/particles/radius: missing dataset"),
            std::string::npos);
  EXPECT_NE(case_error("shape", [](ForeignSpec& s) { s.radius_as_matrix = true; })
                .find("/particles/radius: has shape [1,3], expected [N]"),
            std::string::npos);
  EXPECT_NE(case_error("count", [](ForeignSpec& s) { s.mass = {1.0, 2.0}; })
                .find("/particles/mass: has 2 entries but N = 3"),
            std::string::npos);
  EXPECT_NE(case_error("nan", [](ForeignSpec& s) { s.pos[4] = std::numeric_limits<double>::quiet_NaN(); })
                .find("/particles/position: particle index 1 has a non-finite position"),
            std::string::npos);
  EXPECT_NE(case_error("inf", [](ForeignSpec& s) { s.vel[8] = std::numeric_limits<double>::infinity(); })
                .find("/particles/velocity: particle index 2"),
            std::string::npos);
  EXPECT_NE(case_error("mass", [](ForeignSpec& s) { s.mass[2] = 0.0; })
                .find("/particles/mass: particle index 2 has non-positive mass"),
            std::string::npos);
  EXPECT_NE(case_error("radius", [](ForeignSpec& s) { s.radius[1] = -1.0; })
                .find("/particles/radius: particle index 1 has non-positive radius"),
            std::string::npos);
  EXPECT_NE(case_error("dup", [](ForeignSpec& s) { s.id = {5, 6, 5}; })
                .find("/particles/id: particle index 2 repeats id 5"),
            std::string::npos);
}

TEST(Snapshot, FailedWriteLeavesNoFileUnderTheFinalNameAndNoTemporary) {
  const ::cairn::testing::TempDir tmp("test_snapshot");
  const fs::path d = tmp.path();
  Snapshot bad = random_snapshot(10, 1);
  bad.particles.mass_kg.pop_back();  // inconsistent arrays: writer must refuse
  const std::string target = (d / "snap_000001.h5").string();
  EXPECT_THROW(write_snapshot(target, bad), FileError);
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(d)) << "a temporary file was left behind";
  // An existing good file is not damaged by a failed overwrite.
  const Snapshot good = random_snapshot(10, 2);
  write_snapshot(target, good);
  EXPECT_THROW(write_snapshot(target, bad), FileError);
  EXPECT_EQ(read_snapshot(target).particles.position_m, good.particles.position_m);
  EXPECT_THROW(write_snapshot((d / "no_such_dir" / "x.h5").string(), good), FileError);
}

TEST(Snapshot, FileNamesAreZeroPaddedStepNumbers) {
  EXPECT_EQ(snapshot_file_name(0), "snap_000000.h5");
  EXPECT_EQ(snapshot_file_name(123), "snap_000123.h5");
  EXPECT_EQ(snapshot_file_name(12345678), "snap_12345678.h5");
}
