// REBOUND binary / Simulationarchive reader: 4.x typed fields (128-byte
// particles) and 5.x named fields (112-byte particles), later snapshots holding
// only the fields that changed from snapshot 0. Fixtures are written byte by
// byte from the layout tables (tests/core/format_fixtures.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <unistd.h>

#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/formats/rebound.hpp"
#include "core/units.hpp"
#include "format_checks.hpp"
#include "format_fixtures.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;
using namespace cairn::fixtures;

namespace {

class Rebound : public FixtureFolder {};

std::vector<RebParticle> initial() {
  return {{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.005, 0, 0},
          {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1e-3, 1e-4, 0, 0},
          {0.0, -2.5, 0.1, 0.7, 0.0, 0.01, 3e-6, 2e-5, 0, 0}};
}

std::vector<RebParticle> moved(double dt) {
  auto p = initial();
  for (auto& q : p) {
    q.x += q.vx * dt;
    q.y += q.vy * dt;
    q.z += q.vz * dt;
  }
  return p;
}

// Snapshot 0 complete; snapshot 1 changes t and particles; snapshot 2 only t;
// snapshot 3 adds a particle (N and particles change).
std::vector<std::vector<RebField>> archive_v3() {
  auto four = moved(3.0);
  four.push_back({4.0, 4.0, 4.0, -0.1, -0.2, -0.3, 5e-4, 3e-4, 0, 0});
  return {
      {{"", 0, le_f64(0.0)}, {"", 1, le_f64(1.0)}, {"", 3, le_f64(0.01)}, {"", 4, le_u32(3)},
       {"", 5, le_u32(0)}, {"", 7, le_u32(0xffffffffu)}, {"", 200, {1, 2, 3, 4, 5}},
       {"", 85, reb_particles_v3(initial())}, {"", 125, le_u32(3)}},
      {{"", 0, le_f64(1.5)}, {"", 85, reb_particles_v3(moved(1.5))}},
      {{"", 0, le_f64(2.0)}},
      {{"", 0, le_f64(3.0)}, {"", 4, le_u32(4)}, {"", 85, reb_particles_v3(four)}},
  };
}

void expect_particles(const LoadedSnapshot& s, const std::vector<RebParticle>& want) {
  const Particles& p = s.snapshot.particles;
  ASSERT_EQ(p.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
    expect_particle_is(p, i, want[i].m, want[i].r, Vec3(want[i].x, want[i].y, want[i].z),
                       Vec3(want[i].vx, want[i].vy, want[i].vz), Vec3::Zero());
}

}  // namespace

TEST_F(Rebound, V4ArchiveOverlaysLaterSnapshotsOnSnapshotZero) {
  const std::string p = file("sa.bin", rebound_archive("4.0.0", false, archive_v3()));
  EXPECT_EQ(count_snapshots_any(p), 4u);
  const auto all = load_snapshot_series_any(p, identity_units());
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[0].format, "rebound");
  EXPECT_EQ(all[0].variant, "sa-v3");
  const double times[] = {0.0, 1.5, 2.0, 3.0};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(all[k].snapshot.time_s, times[k]);
    EXPECT_EQ(all[k].snapshot_index, k);
    EXPECT_EQ(all[k].n_snapshots_in_file, 4u);
    ASSERT_TRUE(all[k].timestep_s.has_value());
    EXPECT_EQ(*all[k].timestep_s, 0.01);
    EXPECT_TRUE(all[k].has_velocity);
    EXPECT_FALSE(all[k].has_spin);
  }
  expect_particles(all[0], initial());
  expect_particles(all[1], moved(1.5));
  expect_particles(all[2], initial());  // only t changed: particles from snapshot 0
  auto four = moved(3.0);
  four.push_back({4.0, 4.0, 4.0, -0.1, -0.2, -0.3, 5e-4, 3e-4, 0, 0});
  expect_particles(all[3], four);
  // One snapshot: the last by default, any by index.
  EXPECT_EQ(load_snapshot_any(p, identity_units()).snapshot.time_s, 3.0);
  LoadOptions second = identity_units();
  second.snapshot_index = 1;
  expect_particles(load_snapshot_any(p, second), moved(1.5));
  second.snapshot_index = 4;
  EXPECT_NE(error_of([&] { load_snapshot_any(p, second); }).find("holds 4 snapshots"), std::string::npos);
}

TEST_F(Rebound, V5NamedFieldsWithNamesAndSizeT) {
  auto named = initial();
  named[0].name_ptr = 0x5000;
  named[2].name_ptr = 0x5010;
  Bytes names{Endian::little, {}};
  names.text("Sun");
  names.data.push_back(0);
  names.u64(0x5000);
  names.text("comet");
  names.data.push_back(0);
  names.u64(0x5010);
  const std::vector<std::vector<RebField>> snaps = {
      {{"t", 0, le_f64(0.0)}, {"G", 0, le_f64(1.0)}, {"dt", 0, le_f64(0.125)}, {"N", 0, le_u64(3)},
       {"N_var", 0, le_u64(0)}, {"N_active", 0, le_u64(std::numeric_limits<std::uint64_t>::max())},
       {"integrator.name", 0, {'w', 'h', 'f', 'a', 's', 't', 0}}, {"name_list", 0, names.data},
       {"particles", 0, reb_particles_v5(named)}, {"simulationarchive_version", 0, le_u32(5)}},
      {{"t", 0, le_f64(0.5)}, {"particles", 0, reb_particles_v5(moved(0.5))}},
      {{"t", 0, le_f64(1.0)}, {"dt", 0, le_f64(0.25)}},
  };
  const std::string p = file("sa5.bin", rebound_archive("5.0.0", true, snaps));
  const auto all = load_snapshot_series_any(p, identity_units());
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].variant, "sa-v5");
  expect_particles(all[0], initial());
  EXPECT_EQ(all[0].particle_names, (std::vector<std::string>{"Sun", "", "comet"}));
  expect_particles(all[1], moved(0.5));
  EXPECT_EQ(all[1].particle_names, (std::vector<std::string>{"", "", ""}));  // name pointers zero
  expect_particles(all[2], initial());
  EXPECT_EQ(all[2].snapshot.time_s, 1.0);
  EXPECT_EQ(*all[2].timestep_s, 0.25);
  EXPECT_EQ(*all[1].timestep_s, 0.125);
}

TEST_F(Rebound, HashIdsMasslessTestParticlesAndVariationalParticles) {
  auto ps = initial();
  ps[0].hash = 11;
  ps[1].hash = 22;
  ps[2].hash = 33;
  ps.push_back({9, 9, 9, 0, 0, 0, 0.0, 0.0, 44, 0});   // massless test particle
  ps.push_back({1, 1, 1, 1, 1, 1, 1.0, 0.0, 55, 0});   // variational particle
  const std::vector<std::vector<RebField>> snaps = {
      {{"", 0, le_f64(0.0)}, {"", 1, le_f64(1.0)}, {"", 4, le_u32(5)}, {"", 5, le_u32(1)},
       {"", 85, reb_particles_v3(ps)}, {"", 125, le_u32(3)}}};
  const LoadedSnapshot s = load_snapshot_any(file("h.bin", rebound_archive("4.2.0", false, snaps)), identity_units());
  const Particles& p = s.snapshot.particles;
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p.id, (std::vector<std::uint64_t>{11, 22, 33}));
  bool noted = false;
  for (const auto& n : s.notes) noted = noted || n.find("1 massless (test) particles dropped") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST_F(Rebound, UnitNamesFromPythonUnitHashes) {
  // Hash values as found in a real REBOUND 4.0.0 file for "au", "msun", "yr2pi".
  EXPECT_EQ(formats::rebound_hash("au"), 0x7fe5e95au);
  EXPECT_EQ(formats::rebound_hash("msun"), 0x6f2674a6u);
  EXPECT_EQ(formats::rebound_hash("yr2pi"), 0xf4370bd6u);
  const std::vector<std::vector<RebField>> snaps = {
      {{"", 0, le_f64(2.0)}, {"", 1, le_f64(1.0)}, {"", 4, le_u32(3)}, {"", 85, reb_particles_v3(initial())},
       {"", 125, le_u32(3)}, {"", 130, le_u32(0x7fe5e95au)}, {"", 131, le_u32(0x6f2674a6u)},
       {"", 132, le_u32(formats::rebound_hash("km"))}}};
  // "km" in a second length slot: the last length name wins; mass from "msun".
  const LoadedSnapshot s = load_snapshot_any(file("u.bin", rebound_archive("4.0.0", false, snaps)));
  ASSERT_TRUE(s.code_units.has_value());
  EXPECT_EQ(s.code_units->length_m, 1e3);
  EXPECT_EQ(s.code_units->mass_kg, units::M_sun_kg);
  EXPECT_EQ(s.snapshot.G, units::G_SI);
  EXPECT_EQ(s.snapshot.particles.mass_kg[1], 1e-3 * units::M_sun_kg);
}

TEST_F(Rebound, TruncatedOrMisSizedArchivesFailNamingOffsetAndSize) {
  auto bytes = rebound_archive("4.0.0", false, archive_v3());
  auto cut = bytes;
  cut.resize(cut.size() - 40);  // blob 12, end field 16, 12 bytes of snapshot 3's particles
  std::string e = error_of([&] { load_snapshot_any(file("cut.bin", cut)); });
  EXPECT_NE(e.find("snapshot 3: field 'particles' declares 512 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("offset "), std::string::npos) << e;
  cut = bytes;
  cut.resize(cut.size() - 6);  // inside the last blob
  e = error_of([&] { load_snapshot_any(file("cut2.bin", cut)); });
  EXPECT_NE(e.find("12-byte archive blob needs 12 bytes"), std::string::npos) << e;
  // N = 4 with only three particles stored.
  auto snaps = archive_v3();
  snaps[0][3] = {"", 4, le_u32(4)};
  LoadOptions first;
  first.snapshot_index = 0;
  e = error_of([&] { load_snapshot_any(file("n.bin", rebound_archive("4.0.0", false, snaps)), first); });
  EXPECT_NE(e.find("N = 4 needs a particles field of 4 x 128 = 512 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("holds 384"), std::string::npos) << e;
  // A blob whose offset does not match the snapshot's size.
  auto bad = bytes;
  bad[bad.size() - 8] ^= 0x01;  // offset_prev of the last blob
  e = error_of([&] { load_snapshot_any(file("blob.bin", bad)); });
  EXPECT_NE(e.find("inconsistent archive"), std::string::npos) << e;
  // The header only.
  e = error_of([&] { load_snapshot_any(file("h.bin", std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 64))); });
  EXPECT_NE(e.find("offset 64"), std::string::npos) << e;
}
