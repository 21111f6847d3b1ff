// Catalogue: edge-case snapshots give valid files with the contract columns; a rigid
// ellipsoidal aggregate's row matches closed forms; categories; errors; HDF5 map.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <gtest/gtest.h>

#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "analysis/testing_clumps.hpp"
#include "core/error.hpp"
#include "core/hdf5_util.hpp"
#include "core/units.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;

const char* kAggregatesHeader =
    "aggregate_id,n_particles,mass_kg,diameter_km,period_h,rotation_mode,a_km,b_km,c_km,beta,gamma,"
    "Omega,phi_min_deg,shape_class";
const char* kSystemsHeader = "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction";
const char* kBinariesHeader =
    "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,periapsis_km,bouncing,"
    "category";

using Table = std::vector<std::vector<std::string>>;

std::vector<std::string> split(const std::string& line) { return testing::split_csv_line(line); }

using testing::read_text;

// Header line and rows; every row has as many cells as the header.
Table read_csv(const fs::path& p, std::string& header) {
  std::stringstream ss(read_text(p));
  std::getline(ss, header);
  const std::size_t n = split(header).size();
  Table t;
  std::string line;
  while (std::getline(ss, line)) {
    t.push_back(split(line));
    EXPECT_EQ(t.back().size(), n) << p << ": " << line;
  }
  return t;
}

std::string cell(const Table& t, const std::string& header, std::size_t row, const std::string& col) {
  const std::vector<std::string> h = split(header);
  for (std::size_t k = 0; k < h.size(); ++k)
    if (h[k] == col) return t.at(row).at(k);
  ADD_FAILURE() << "no column " << col;
  return "";
}

class CatalogueFiles : public ::testing::Test {
 protected:
  testing::TempDir tmp{"test_catalogue"};
  const fs::path dir = tmp.path() / "catalogue";  // not there yet: write_catalogue creates it

  // Writes the catalogue and checks every file exists with the contract header prefix.
  void write_and_check(const Catalogue& c) {
    write_catalogue(dir.string(), c);
    for (auto [file, prefix] : {std::pair{"aggregates.csv", kAggregatesHeader},
                                std::pair{"systems.csv", kSystemsHeader},
                                std::pair{"binaries.csv", kBinariesHeader}}) {
      const std::string text = read_text(dir / file);
      EXPECT_EQ(text.rfind(prefix, 0), 0u) << file << " header: " << text.substr(0, 200);
    }
    EXPECT_TRUE(fs::exists(dir / "orbits.csv"));
    EXPECT_TRUE(fs::exists(dir / "summary.csv"));
    ASSERT_TRUE(fs::exists(dir / "catalogue.h5"));
    // No temporary files left behind.
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_NE(e.path().filename().string().rfind(".", 0), 0u) << e.path();
    // HDF5: format attribute and a particle -> aggregate map matching the catalogue.
    h5::Handle f = h5::open_file_readonly((dir / "catalogue.h5").string());
    EXPECT_EQ(h5::read_attr_string(f.get(), "format").value_or(""), "cairn-catalogue");
    const auto g = h5::open_group_if_exists(f.get(), "particles");
    ASSERT_TRUE(g.has_value());
    const auto ids = h5::read_uint64s(g->get(), "id", "catalogue.h5", "/particles/id",
                                      static_cast<long long>(c.n_particles));
    EXPECT_EQ(ids, c.particle_id);
  }
};

CloudReference cloud_for(const Particles& p) {
  return CloudReference{total_mass_kg(p), units::AU_m, Vec3::UnitZ()};
}

TEST_F(CatalogueFiles, SnapshotWithNoContacts) {
  Snapshot s;
  for (int i = 0; i < 50; ++i) s.particles.push_back(100 + i, 1.0, 1.0, Vec3(10.0 * i, 0, 0), Vec3::Zero());
  const Catalogue c = analyze_snapshot(s, cloud_for(s.particles), {});
  EXPECT_EQ(c.aggregate_mass_kg.size(), 50u);
  EXPECT_TRUE(c.planetesimals.empty());
  EXPECT_TRUE(c.systems.empty());
  EXPECT_TRUE(c.binaries.empty());
  write_and_check(c);
  std::string header;
  EXPECT_TRUE(read_csv(dir / "aggregates.csv", header).empty());
  const Table summary = read_csv(dir / "summary.csv", header);
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(cell(summary, header, 0, "n_aggregates"), "50");
  EXPECT_EQ(cell(summary, header, 0, "n_planetesimals"), "0");
  EXPECT_EQ(std::stod(cell(summary, header, 0, "largest_mass_fraction")), 1.0 / 50.0);
}

TEST_F(CatalogueFiles, SnapshotWithOneParticle) {
  Snapshot s;
  s.particles.push_back(7, 2.0, 1.0, Vec3(1, 2, 3), Vec3(0, 0, 1));
  AnalysisParams params;
  params.aggregates.min_particles = 1;  // a lone particle as a planetesimal: still valid
  const Catalogue c = analyze_snapshot(s, cloud_for(s.particles), params);
  ASSERT_EQ(c.planetesimals.size(), 1u);
  ASSERT_EQ(c.systems.size(), 1u);
  EXPECT_EQ(c.systems[0].multiplicity, 1);
  EXPECT_EQ(c.planetesimals[0].spin.state, SpinState::isotropic);
  write_and_check(c);
  std::string header;
  const Table a = read_csv(dir / "aggregates.csv", header);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(cell(a, header, 0, "period_h"), "");  // no spin: undefined period is an empty cell
  EXPECT_EQ(std::stod(cell(a, header, 0, "diameter_km")), 2e-3);
}

TEST_F(CatalogueFiles, AllParticlesInOneRigidAggregate) {
  // Touching spheres on a cubic lattice inside an 9:6:4 ellipsoid, spinning at 8 h about z.
  Snapshot s;
  std::uint64_t id = 0;
  const double r = 1000.0, w = 2.0 * units::pi / (8.0 * 3600.0);
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j)
      for (int k = -5; k <= 5; ++k) {
        const Vec3 x(2 * r * i, 2 * r * j, 2 * r * k);
        if (std::pow(x.x() / 9e3, 2) + std::pow(x.y() / 6e3, 2) + std::pow(x.z() / 4e3, 2) <= 1.0)
          s.particles.push_back(id++, testing::sphere_mass(r), r, x, Vec3(0, 0, w).cross(x), Vec3(0, 0, w));
      }
  const std::size_t n = s.particles.size();
  const Catalogue c = analyze_snapshot(s, cloud_for(s.particles), {});
  ASSERT_EQ(c.aggregate_mass_kg.size(), 1u);
  ASSERT_EQ(c.planetesimals.size(), 1u);
  ASSERT_EQ(c.systems.size(), 1u);
  EXPECT_EQ(c.systems[0].primary_mass_fraction, 1.0);
  write_and_check(c);
  std::string header;
  const Table a = read_csv(dir / "aggregates.csv", header);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(std::stoul(cell(a, header, 0, "n_particles")), n);
  EXPECT_NEAR(std::stod(cell(a, header, 0, "period_h")), 8.0, 1e-9);
  EXPECT_EQ(cell(a, header, 0, "rotation_mode"), "SAM");
  EXPECT_EQ(cell(a, header, 0, "spin_state"), "PA");
  // Solid-equivalent diameter: 2 r n^(1/3).
  EXPECT_NEAR(std::stod(cell(a, header, 0, "diameter_km")), 2.0 * std::cbrt(double(n)), 1e-9);
  // The shape ellipsoid has the volume M / 660 kg m^-3 and a >= b >= c.
  const double A = std::stod(cell(a, header, 0, "a_km")) * 1e3, B = std::stod(cell(a, header, 0, "b_km")) * 1e3,
               C = std::stod(cell(a, header, 0, "c_km")) * 1e3;
  EXPECT_GE(A, B);
  EXPECT_GE(B, C);
  EXPECT_NEAR(4.0 / 3.0 * units::pi * A * B * C / (total_mass_kg(s.particles) / 660.0), 1.0, 1e-9);
  EXPECT_NEAR(std::stod(cell(a, header, 0, "beta")), 1.0 - B / A, 1e-12);
  EXPECT_NEAR(std::stod(cell(a, header, 0, "gamma")), 1.0 - C / A, 1e-12);
  // Omega = w / sqrt(4 pi G rho / 3) with rho = 660 kg/m^3.
  EXPECT_NEAR(std::stod(cell(a, header, 0, "Omega")) /
                  (w / std::sqrt(4.0 * units::pi * units::G_SI * 660.0 / 3.0)), 1.0, 1e-9);
  EXPECT_FALSE(cell(a, header, 0, "shape_class").empty());
  const Table sys = read_csv(dir / "systems.csv", header);
  ASSERT_EQ(sys.size(), 1u);
  EXPECT_EQ(cell(sys, header, 0, "member_ids"), "0");
}

TEST_F(CatalogueFiles, BinaryRowsAndSemicolonMemberLists) {
  // A 13-clump binary (a = 30 km, e = 0.3) through the writer and back.
  Particles p;
  std::uint64_t id = 0;
  const double m = testing::clump_mass(1000.0);
  const RelativeState rel = state_from_elements(units::G_SI * 2 * m, 21e3, 0.3, 0.5, 0, 0, 1.0, Vec3::UnitZ());
  testing::add_clump(p, -0.5 * rel.r_m, -0.5 * rel.v_m_s, 1000.0, id);
  testing::add_clump(p, 0.5 * rel.r_m, 0.5 * rel.v_m_s, 1000.0, id);
  Snapshot s;
  s.particles = p;
  const Catalogue c = analyze_snapshot(s, CloudReference{10 * m, units::AU_m, Vec3::UnitZ()}, {});
  write_and_check(c);
  std::string header;
  const Table b = read_csv(dir / "binaries.csv", header);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(std::stod(cell(b, header, 0, "a_km")), 30.0, 1e-8);
  EXPECT_NEAR(std::stod(cell(b, header, 0, "e")), 0.3, 1e-9);
  EXPECT_NEAR(std::stod(cell(b, header, 0, "i_deg")), 0.5 * 180.0 / units::pi, 1e-8);
  EXPECT_EQ(cell(b, header, 0, "bouncing"), "0");
  EXPECT_EQ(cell(b, header, 0, "category"), "observable");  // (m1+m2)/M_cloud = 0.2, q = 1
  const Table sys = read_csv(dir / "systems.csv", header);
  ASSERT_EQ(sys.size(), 1u);
  EXPECT_EQ(cell(sys, header, 0, "member_ids"), "0;1");
  EXPECT_EQ(cell(sys, header, 0, "multiplicity"), "2");
  EXPECT_NEAR(std::stod(cell(sys, header, 0, "primary_mass_fraction")), 0.1, 1e-12);
}

TEST(Catalogue, GrowthCsvHasExactlyTheContractColumns) {
  GrowthRow g{3.5, 12, 2.0, 0.25, 4, 9};
  EXPECT_EQ(growth_csv({g}),
            "time_s,step,largest_mass_kg,largest_mass_fraction,n_planetesimals,n_aggregates\n"
            "3.5,12,2,0.25,4,9\n");
}

TEST(Catalogue, BinaryCategoryThresholds) {
  const BinaryCategoryParams p;
  const double M = 1.0;
  // Observable: both thresholds inclusive.
  EXPECT_EQ(binary_category(0.075 / 1.075, 0.075 * 0.075 / 1.075, M, p), "observable");
  EXPECT_EQ(binary_category(0.5, 0.5 * 0.074, M, p), "other");         // q below 0.075
  EXPECT_EQ(binary_category(0.05, 0.05, M, p), "observable");          // fraction 0.1, q = 1
  EXPECT_EQ(binary_category(0.03, 0.03, M, p), "other");               // fraction 0.06 < 0.075
  // Satellite: 1e-3 < q < 1e-2, exclusive.
  EXPECT_EQ(binary_category(0.5, 0.5 * 5e-3, M, p), "satellite");
  EXPECT_EQ(binary_category(0.5, 0.5 * 1e-2, M, p), "other");
  // Atomistic: (m1 + m2)/M < 10^-2.5.
  EXPECT_EQ(binary_category(1e-3, 1e-3, M, p), "atomistic");
  EXPECT_EQ(binary_category(2e-3, 2e-3, M, p), "other");
}

TEST(Catalogue, MissingCloudMassOrDistanceIsAnErrorNamingTheFlag) {
  Snapshot s;
  s.particles.push_back(1, 1.0, 1.0, Vec3::Zero(), Vec3::Zero());
  try {
    analyze_snapshot(s, CloudReference{0.0, units::AU_m, Vec3::UnitZ()}, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--cloud-mass-kg"), std::string::npos) << e.what();
  }
  try {
    analyze_snapshot(s, CloudReference{1.0, 0.0, Vec3::UnitZ()}, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--a-sun-au"), std::string::npos) << e.what();
  }
  EXPECT_THROW(analyze_snapshot(s, CloudReference{1.0, 1.0, Vec3::Zero()}, {}), Error);
}

TEST(Catalogue, SidecarContactsOverrideGeometry) {
  // Two far-apart particle groups declared in contact by a sidecar list: one aggregate.
  Snapshot s;
  for (int i = 0; i < 12; ++i) s.particles.push_back(i, 1.0, 1.0, Vec3(100.0 * i, 0, 0), Vec3::Zero());
  std::vector<IndexPair> pairs;
  for (std::uint32_t i = 0; i + 1 < 12; ++i) pairs.emplace_back(i, i + 1);
  const Catalogue c = analyze_snapshot(s, cloud_for(s.particles), {}, std::span<const IndexPair>(pairs));
  EXPECT_EQ(c.contacts_source, "sidecar");
  EXPECT_EQ(c.aggregate_mass_kg.size(), 1u);
  EXPECT_EQ(c.planetesimals.size(), 1u);
}


TEST(Catalogue, ResultIsIndependentOfTheThreadCount) {
  // Twelve clumps of three sizes, spinning and moving: the written tables must be identical.
  Particles p;
  std::uint64_t id = 0;
  for (int k = 0; k < 12; ++k)
    testing::add_clump(p, Vec3(1e5 * k, 3e4 * (k % 3), 0.0), Vec3(0.1 * k, -0.05 * k, 0.02),
                       600.0 + 100.0 * (k % 3), id, Vec3(1e-4, 2e-5 * k, 3e-4));
  Snapshot s;
  s.particles = p;
  auto tables = [&](int threads) {
#ifdef _OPENMP
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    const Catalogue c = analyze_snapshot(s, cloud_for(p), {});
    return aggregates_csv(c) + systems_csv(c) + binaries_csv(c) + orbits_csv(c);
  };
  const std::string one = tables(1), two = tables(2);
  EXPECT_EQ(one, two);
  EXPECT_GT(std::count(one.begin(), one.end(), '\n'), 12);  // twelve planetesimal rows at least
}

}  // namespace
}  // namespace cairn

namespace cairn {
namespace {

// Eight touching spheres on the corners of a cube of edge a = 2r: the hull is the cube
// inflated by r, Steiner: V = a^3 + 6 a^2 r + 3 pi a r^2 + (4/3) pi r^3 = (32 + 22 pi / 3) r^3
// (12 edges of exterior angle pi/2 give the r^2 term), and the packing fraction is the
// solid volume 8 (4/3) pi r^3 over it.
TEST_F(CatalogueFiles, HullVolumeAndPackingFractionOfACubeOfSpheres) {
  Snapshot s;
  const double r = 1000.0;
  std::uint64_t id = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        s.particles.push_back(id++, testing::sphere_mass(r), r, Vec3(2 * r * i, 2 * r * j, 2 * r * k), Vec3::Zero());
  AnalysisParams params;
  params.aggregates.min_particles = 8;
  const Catalogue c = analyze_snapshot(s, cloud_for(s.particles), params);
  ASSERT_EQ(c.planetesimals.size(), 1u);
  write_and_check(c);
  std::string header;
  const Table a = read_csv(dir / "aggregates.csv", header);
  ASSERT_EQ(a.size(), 1u);
  const double v_hull = (32.0 + 22.0 * units::pi / 3.0) * r * r * r;
  const double v_solid = 8.0 * 4.0 / 3.0 * units::pi * r * r * r;
  EXPECT_NEAR(std::stod(cell(a, header, 0, "hull_volume_m3")), v_hull, 1e-9 * v_hull);
  EXPECT_NEAR(std::stod(cell(a, header, 0, "packing_fraction")), v_solid / v_hull, 1e-9);
  EXPECT_EQ(c.planetesimals[0].hull_volume_m3, std::stod(cell(a, header, 0, "hull_volume_m3")));
}

}  // namespace
}  // namespace cairn
