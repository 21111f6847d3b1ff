// PKDGRAV ss and tipsy readers, format detection, unit conversion, the ss
// writer and series listing. Fixtures are written byte by byte from the layout
// tables (tests/core/format_fixtures.hpp), never by Cairn's own writer.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>

#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/formats/code_units.hpp"
#include "core/formats/ss.hpp"
#include "core/formats/tipsy.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "format_checks.hpp"
#include "format_fixtures.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;
using namespace cairn::fixtures;

namespace {

// Hand-computed (outside Cairn) from AU = 1.495978707e11 m, M_sun = 1.98847e30 kg,
// G = 6.67430e-11: T = sqrt(AU^3 / (G M_sun)), V = AU / T.
constexpr double kPkdTimeUnit_s = 5022566.95133688;
constexpr double kPkdVelocityUnit_m_s = 29785.142169221028;
constexpr double kUnitRelTol = 1e-12;  // hand-computed constants carry 15 digits
// One unit in the last place: Cairn -> ss -> Cairn for SI values that no code-unit
// double maps onto exactly (non-power-of-two unit scales).
constexpr double kOneUlpRel = 2.3e-16;

class Formats : public FixtureFolder {};

std::vector<SsRecord> three_records() {
  return {
      {1.234e-12, 3.3e-9, {0.1, -0.2, 0.3}, {1e-3, 2e-3, -3e-3}, {10.0, -20.0, 30.0}, 3, 0},
      {2.5e-12, 4.4e-9, {-1.0 / 3.0, 2.0 / 7.0, 1e-5}, {4e-3, -5e-3, 6e-3}, {0.5, 0.25, -0.125}, 8, 1},
      {7.0e-13, 1.1e-9, {5.5, 6.5, -7.5}, {0.0, 0.0, 1e-7}, {0.0, 1.0, 0.0}, 12, 2},
  };
}

void expect_exact(const LoadedSnapshot& s, const std::vector<SsRecord>& recs, bool with_vel) {
  const Particles& p = s.snapshot.particles;
  ASSERT_EQ(p.size(), recs.size());
  const auto vec = [](const std::array<double, 3>& v) { return Vec3(v[0], v[1], v[2]); };
  for (std::size_t i = 0; i < recs.size(); ++i) {
    expect_particle_is(p, i, recs[i].mass, recs[i].radius, vec(recs[i].pos),
                       with_vel ? vec(recs[i].vel) : Vec3::Zero(), with_vel ? vec(recs[i].spin) : Vec3::Zero());
    EXPECT_EQ(s.color[i], recs[i].color);
    EXPECT_EQ(s.original_index[i], recs[i].org_idx);
  }
}

bool has_note(const LoadedSnapshot& s, const std::string& text) {
  for (const auto& n : s.notes)
    if (n.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

// ---- ss ------------------------------------------------------------------------

TEST_F(Formats, SsStandardBigEndianReadsBackExactly) {
  const auto recs = three_records();
  const std::string p = file("ss.000100", ss_standard(Endian::big, 0.75, recs));
  const LoadedSnapshot s = load_snapshot_any(p, identity_units());
  EXPECT_EQ(s.format, "pkdgrav-ss");
  EXPECT_EQ(s.variant, "standard-be");
  EXPECT_TRUE(s.has_velocity);
  EXPECT_TRUE(s.has_spin);
  EXPECT_EQ(s.snapshot.time_s, 0.75);
  EXPECT_EQ(s.snapshot.step, 100u);  // from the numbered name
  expect_exact(s, recs, true);
  EXPECT_FALSE(s.contact_pairs.has_value());
}

TEST_F(Formats, SsStandardLittleEndianReadsBackExactly) {
  const auto recs = three_records();
  const std::string p = file("native.ss", ss_standard(Endian::little, -2.5, recs));
  const LoadedSnapshot s = load_snapshot_any(p, identity_units());
  EXPECT_EQ(s.variant, "standard-le");
  EXPECT_EQ(s.snapshot.time_s, -2.5);
  expect_exact(s, recs, true);
}

TEST_F(Formats, SsReducedHasNoVelocityOrSpin) {
  // f32-representable values, so the reduced record holds them exactly.
  std::vector<SsRecord> recs = {
      {0.5, 0.125, {1.5, -2.25, 3.0}, {9, 9, 9}, {9, 9, 9}, 3, 0},
      {0.25, 0.0625, {-0.75, 0.5, 8.0}, {9, 9, 9}, {9, 9, 9}, 5, -4},
  };
  for (const Endian e : {Endian::big, Endian::little}) {
    const std::string p = file("ss.00010.r", ss_reduced(e, 1.0, recs));
    const LoadedSnapshot s = load_snapshot_any(p, identity_units());
    EXPECT_EQ(s.variant, e == Endian::big ? "reduced-be" : "reduced-le");
    EXPECT_FALSE(s.has_velocity);
    EXPECT_FALSE(s.has_spin);
    EXPECT_TRUE(has_note(s, "absent"));
    expect_exact(s, recs, false);
    EXPECT_EQ(s.aggregate_id[1], 3);  // -1 - (-4)
  }
}

TEST_F(Formats, SsLegacyHeaderWithPaddingWord) {
  const auto recs = three_records();
  const std::string p = file("legacy.ss", ss_standard(Endian::big, 0.5, recs, /*pad=*/0));
  const LoadedSnapshot s = load_snapshot_any(p, identity_units());
  EXPECT_EQ(s.variant, "legacy-be");
  EXPECT_TRUE(has_note(s, "padding"));
  expect_exact(s, recs, true);
}

TEST_F(Formats, SsNegativeOrgIdxMarksAggregates) {
  auto recs = three_records();
  recs[0].org_idx = -1;
  recs[1].org_idx = -1;
  recs[2].org_idx = -3;
  const LoadedSnapshot s = load_snapshot_any(file("agg.ss", ss_standard(Endian::big, 0.0, recs)));
  EXPECT_EQ(s.aggregate_id, (std::vector<std::int64_t>{0, 0, 2}));
  EXPECT_TRUE(has_note(s, "3 particles belong to 2 rigid aggregates"));
}

TEST_F(Formats, SsUnitsConvertToSiWithTheConstantsRecorded) {
  std::vector<SsRecord> recs = {{1e-9, 2e-10, {1.0, -2.0, 0.5}, {0.1, 0.0, -1.0}, {3.0, 0.0, 0.0}, 3, 0}};
  const LoadedSnapshot s = load_snapshot_any(file("u.ss", ss_standard(Endian::big, 2.0, recs)));
  const Particles& p = s.snapshot.particles;
  auto near = [](double got, double want) { EXPECT_NEAR(got, want, std::fabs(want) * kUnitRelTol) << want; };
  near(p.mass_kg[0], 1e-9 * 1.98847e30);
  near(p.radius_m[0], 2e-10 * 1.495978707e11);
  near(p.position_m[0].y(), -2.0 * 1.495978707e11);
  near(p.velocity_m_s[0].x(), 0.1 * kPkdVelocityUnit_m_s);
  near(p.velocity_m_s[0].z(), -1.0 * kPkdVelocityUnit_m_s);
  near(p.spin_rad_s[0].x(), 3.0 / kPkdTimeUnit_s);
  near(s.snapshot.time_s, 2.0 * kPkdTimeUnit_s);
  EXPECT_EQ(s.snapshot.G, units::G_SI);
  ASSERT_TRUE(s.code_units.has_value());
  near(s.code_units->time_s, kPkdTimeUnit_s);
  EXPECT_EQ(s.code_units->G_code, 1.0);
  EXPECT_TRUE(has_note(s, "149597870700 m"));
  EXPECT_TRUE(has_note(s, "1.98847e+30 kg"));
}

TEST_F(Formats, SsUserUnitOverridesSetG) {
  std::vector<SsRecord> recs = {{2.0, 0.5, {3.0, 0.0, 0.0}, {4.0, 0.0, 0.0}, {5.0, 0.0, 0.0}, 3, 0}};
  LoadOptions o;
  o.length_unit_m = 1e3;
  o.mass_unit_kg = 1e12;
  o.time_unit_s = 100.0;
  const LoadedSnapshot s = load_snapshot_any(file("o.ss", ss_standard(Endian::big, 1.0, recs)), o);
  const Particles& p = s.snapshot.particles;
  EXPECT_DOUBLE_EQ(p.mass_kg[0], 2e12);
  EXPECT_DOUBLE_EQ(p.position_m[0].x(), 3e3);
  EXPECT_DOUBLE_EQ(p.velocity_m_s[0].x(), 4.0 * 1e3 / 100.0);
  EXPECT_DOUBLE_EQ(p.spin_rad_s[0].x(), 5.0 / 100.0);
  EXPECT_DOUBLE_EQ(s.snapshot.time_s, 100.0);
  EXPECT_DOUBLE_EQ(s.snapshot.G, 1e9 / (1e12 * 1e4));  // G_code L^3 / (M T^2)
  EXPECT_TRUE(has_note(s, "user override"));
  o.time_unit_s = -1.0;
  EXPECT_THROW(load_snapshot_any(path("o.ss"), o), Error);
}

TEST_F(Formats, SsPointMassesAreAcceptedAndReported) {
  auto recs = three_records();
  recs[1].radius = 0.0;
  const LoadedSnapshot s = load_snapshot_any(file("pm.ss", ss_standard(Endian::big, 0.0, recs)));
  EXPECT_EQ(s.n_point_masses, 1u);
  EXPECT_TRUE(has_note(s, "no contacts can form"));
}

TEST_F(Formats, SsDemSidecarGivesContactPairs) {
  const auto recs = three_records();
  const std::string p = file("ss.00200", ss_standard(Endian::big, 0.5, recs));
  file("ss.00200.dem", ss_dem(0.5, {{1}, {0, 2}, {}}, 3, false));
  const LoadedSnapshot s = load_snapshot_any(p);
  ASSERT_TRUE(s.contact_pairs.has_value());
  EXPECT_EQ(*s.contact_pairs, (std::vector<IndexPair>{{0, 1}, {1, 2}}));
  // With the rotation dashpot and wall slots the record is longer.
  file("ss.00200.dem", ss_dem(0.5, {{2}, {}, {0, 1}}, 2, true, 1));
  const LoadedSnapshot d = load_snapshot_any(p);
  EXPECT_EQ(*d.contact_pairs, (std::vector<IndexPair>{{0, 2}, {1, 2}}));
  LoadOptions no_sidecars;
  no_sidecars.read_sidecars = false;
  EXPECT_FALSE(load_snapshot_any(p, no_sidecars).contact_pairs.has_value());
}

TEST_F(Formats, SsDemSidecarMisSizedOrInconsistentFails) {
  const std::string p = file("ss.00300", ss_standard(Endian::big, 0.5, three_records()));
  auto dem = ss_dem(0.5, {{1}, {0}, {}}, 2, false);
  // record = 48 + 2 * 56 = 160 bytes; file 24 + 3 * 160 = 504.
  ASSERT_EQ(dem.size(), 504u);
  dem.resize(500);
  file("ss.00300.dem", dem);
  const std::string e = error_of([&] { load_snapshot_any(p); });
  EXPECT_NE(e.find("expected 504 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("offset 500"), std::string::npos) << e;
  file("ss.00300.dem", ss_dem(0.5, {{1}, {0}}, 2, false));  // N = 2 for 3 particles
  EXPECT_NE(error_of([&] { load_snapshot_any(p); }).find("N = 2"), std::string::npos);
  file("ss.00300.dem", ss_dem(0.5, {{7}, {0}, {}}, 2, false));  // partner out of range
  EXPECT_NE(error_of([&] { load_snapshot_any(p); }).find("partner 7"), std::string::npos);
}

TEST_F(Formats, SsTruncatedOrMisSizedFailsNamingOffsetAndSize) {
  auto bytes = ss_standard(Endian::big, 0.5, three_records());
  ASSERT_EQ(bytes.size(), 16u + 3u * 96u);
  bytes.resize(300);
  std::string e = error_of([&] { load_snapshot_any(file("t.ss", bytes)); });
  EXPECT_NE(e.find("expected 304 bytes (16 + 96 x 3)"), std::string::npos) << e;
  EXPECT_NE(e.find("offset 300"), std::string::npos) << e;
  EXPECT_NE(e.find("record 2 at offset 208"), std::string::npos) << e;
  bytes = ss_standard(Endian::little, 0.5, three_records());
  bytes.push_back(0);
  e = error_of([&] { load_snapshot_any(file("t2.ss", bytes)); });
  EXPECT_NE(e.find("1 unexpected bytes after the last record, from offset 304"), std::string::npos) << e;
  auto red = ss_reduced(Endian::big, 0.5, three_records());
  red.resize(red.size() - 1);
  e = error_of([&] { load_snapshot_any(file("t3.r", red)); });
  EXPECT_NE(e.find("expected 100 bytes (16 + 28 x 3)"), std::string::npos) << e;
  e = error_of([&] { load_snapshot_any(file("tiny", {1, 2, 3})); });
  EXPECT_NE(e.find("tried: Cairn HDF5"), std::string::npos) << e;
  EXPECT_NE(e.find("PKDGRAV ss (file has 3 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("tipsy"), std::string::npos) << e;
}

TEST_F(Formats, DetectionIsByContentNotExtension) {
  const auto recs = three_records();
  EXPECT_EQ(load_snapshot_any(file("looks_like.h5", ss_standard(Endian::big, 0, recs))).format, "pkdgrav-ss");
  EXPECT_EQ(load_snapshot_any(file("snap.ss", tipsy(Endian::big, 0, {}, {{1.0f, {1, 2, 3}, {0, 0, 0}, 0.5f}}, {},
                                                     false, false)))
                .format,
            "tipsy");
  std::vector<std::uint8_t> junk(200, 0x41);
  const std::string e = error_of([&] { load_snapshot_any(file("junk.ss", junk)); });
  EXPECT_NE(e.find("unrecognised snapshot format (200 bytes)"), std::string::npos) << e;
  EXPECT_NE(e.find("REBOUND"), std::string::npos) << e;
}

// ---- ss writer -------------------------------------------------------------------

// Scaling by a unit that is not a power of two maps some pairs of neighbouring
// doubles onto one double, so ss -> SI -> ss can move a value by one unit in the
// last place; with unit 1 (an SI ss file) the round trip is byte for byte.
TEST_F(Formats, SsToCairnToSsWithinOneUlpAndByteExactInUnitOne) {
  const auto recs = three_records();
  const auto original = ss_standard(Endian::big, 0.75, recs);
  const LoadedSnapshot s = load_snapshot_any(file("in.ss", original));  // PKDGRAV -> SI units
  formats::SsWriteOptions w;
  w.color = s.color;
  w.org_idx = {0, 1, 2};
  const auto written = formats::encode_ss(s.snapshot, w, "mem");
  ASSERT_EQ(written.size(), original.size());
  const formats::SsFile a = formats::parse_ss(original, "original");
  const formats::SsFile b = formats::parse_ss(written, "written");
  EXPECT_NEAR(b.time, a.time, std::fabs(a.time) * kOneUlpRel);
  EXPECT_EQ(b.color, a.color);
  EXPECT_EQ(b.org_idx, a.org_idx);
  auto ulp = [](double got, double want) { EXPECT_NEAR(got, want, std::fabs(want) * kOneUlpRel) << want; };
  for (std::size_t i = 0; i < recs.size(); ++i) {
    ulp(b.particles.mass_kg[i], a.particles.mass_kg[i]);
    ulp(b.particles.radius_m[i], a.particles.radius_m[i]);
    for (int k = 0; k < 3; ++k) {
      ulp(b.particles.position_m[i][k], a.particles.position_m[i][k]);
      ulp(b.particles.velocity_m_s[i][k], a.particles.velocity_m_s[i][k]);
      ulp(b.particles.spin_rad_s[i][k], a.particles.spin_rad_s[i][k]);
    }
  }
  const LoadedSnapshot si = load_snapshot_any(path("in.ss"), identity_units());
  formats::SsWriteOptions unit_one = w;
  unit_one.length_unit_m = unit_one.mass_unit_kg = unit_one.time_unit_s = 1.0;
  EXPECT_EQ(formats::encode_ss(si.snapshot, unit_one, "mem"), original);
}

TEST_F(Formats, CairnToSsToCairnRoundTrip) {
  Snapshot snap;
  snap.time_s = 1.0e6;
  snap.step = 7;
  // Values a PKDGRAV file can hold exactly (code doubles times the unit) come back
  // bit for bit; other SI values within one unit in the last place (see above).
  const auto scales = formats::unit_scales(formats::ss_write_units(snap, {}));
  snap.particles.push_back(0, 3.0e-12 * scales.mass_kg, 1.0e-9 * scales.length_m,
                           Vec3(0.1, -0.2, 0.3) * scales.length_m, Vec3(1e-3, 0, 2e-3) * scales.velocity_m_s,
                           Vec3(5.0, 0, -1.0) * scales.spin_rad_s);
  snap.particles.push_back(1, 4.19e18, 150.0, Vec3(1.0e6, -2.5e5, 3.1e4), Vec3(0.3, -0.02, 0.001),
                           Vec3(1e-4, 2e-5, -3e-6));
  const std::string p = path("out.ss");
  formats::write_ss(p, snap);
  EXPECT_EQ(fs::file_size(p), 16u + 2u * 96u);
  const LoadedSnapshot back = load_snapshot_any(p);
  EXPECT_EQ(back.variant, "standard-be");
  const Particles& a = snap.particles;
  const Particles& b = back.snapshot.particles;
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.id, a.id);
  EXPECT_EQ(back.original_index, (std::vector<std::int64_t>{0, 1}));
  EXPECT_EQ(back.color, (std::vector<std::int32_t>{3, 3}));
  EXPECT_EQ(b.mass_kg[0], a.mass_kg[0]);
  EXPECT_EQ(b.radius_m[0], a.radius_m[0]);
  EXPECT_EQ(b.position_m[0], a.position_m[0]);
  EXPECT_EQ(b.velocity_m_s[0], a.velocity_m_s[0]);
  EXPECT_EQ(b.spin_rad_s[0], a.spin_rad_s[0]);
  auto ulp = [](double got, double want) { EXPECT_NEAR(got, want, std::fabs(want) * kOneUlpRel) << want; };
  ulp(b.mass_kg[1], a.mass_kg[1]);
  ulp(b.radius_m[1], a.radius_m[1]);
  ulp(back.snapshot.time_s, snap.time_s);
  for (int k = 0; k < 3; ++k) {
    ulp(b.position_m[1][k], a.position_m[1][k]);
    ulp(b.velocity_m_s[1][k], a.velocity_m_s[1][k]);
    ulp(b.spin_rad_s[1][k], a.spin_rad_s[1][k]);
  }
  EXPECT_EQ(back.snapshot.G, snap.G);
  // Little-endian (MPI-IO) output reads back the same.
  formats::SsWriteOptions le;
  le.order = formats::ByteOrder::little;
  formats::write_ss(path("le.ss"), snap, le);
  const LoadedSnapshot back_le = load_snapshot_any(path("le.ss"));
  EXPECT_EQ(back_le.variant, "standard-le");
  EXPECT_EQ(back_le.snapshot.particles.position_m, b.position_m);
}

TEST_F(Formats, SsAndItsHdf5ConversionGiveIdenticalParticles) {
  const std::string ss = file("ss.0000100", ss_standard(Endian::big, 0.25, three_records()));
  const LoadedSnapshot from_ss = load_snapshot_any(ss);
  const std::string h5 = path("snap_000100.h5");
  write_snapshot(h5, from_ss.snapshot);
  const LoadedSnapshot from_h5 = load_snapshot_any(h5);
  EXPECT_EQ(from_h5.format, "cairn-hdf5");
  expect_same_particles(from_ss.snapshot.particles, from_h5.snapshot.particles);
  EXPECT_EQ(from_ss.snapshot.time_s, from_h5.snapshot.time_s);
  EXPECT_EQ(from_ss.snapshot.G, from_h5.snapshot.G);
}

// ---- tipsy -----------------------------------------------------------------------

namespace {
struct TipsySet {
  std::vector<TipsyParticle> gas, dark, star;
};
TipsySet tipsy_set(bool float_exact) {
  // float_exact: values exactly representable in f32 (for float pos/vel files).
  const double third = float_exact ? 0.375 : 1.0 / 3.0;
  return {{{0.5f, {1.0, 2.0, third}, {-1.0, 0.25, 0.5}, 0.125f}},
          {{0.25f, {-4.0, third, 6.0}, {0.0, 1.5, -2.0}, 0.0625f}, {0.75f, {7.0, 8.0, -9.0}, {third, 0.0, 0.0}, 2.0f}},
          {{1.5f, {0.5, -0.5, third}, {3.0, 2.0, 1.0}, 0.03125f}}};
}
void expect_tipsy(const LoadedSnapshot& s, const TipsySet& t, bool dp, bool dv) {
  std::vector<TipsyParticle> all = t.gas;
  all.insert(all.end(), t.dark.begin(), t.dark.end());
  all.insert(all.end(), t.star.begin(), t.star.end());
  const Particles& p = s.snapshot.particles;
  ASSERT_EQ(p.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(p.id[i], i);
    EXPECT_EQ(p.mass_kg[i], static_cast<double>(all[i].mass));
    EXPECT_EQ(p.radius_m[i], static_cast<double>(all[i].softening));
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(p.position_m[i][k], dp ? all[i].pos[k] : static_cast<double>(static_cast<float>(all[i].pos[k])));
      EXPECT_EQ(p.velocity_m_s[i][k], dv ? all[i].vel[k] : static_cast<double>(static_cast<float>(all[i].vel[k])));
    }
  }
  EXPECT_FALSE(s.has_spin);
}
}  // namespace

TEST_F(Formats, TipsyStandardAndNativeFloatReadBackExactly) {
  const TipsySet t = tipsy_set(true);
  const LoadedSnapshot be = load_snapshot_any(
      file("a.bin", tipsy(Endian::big, 0.125, t.gas, t.dark, t.star, false, false)), identity_units());
  EXPECT_EQ(be.format, "tipsy");
  EXPECT_EQ(be.variant, "standard");
  EXPECT_EQ(be.snapshot.time_s, 0.125);
  expect_tipsy(be, t, false, false);
  const LoadedSnapshot le = load_snapshot_any(
      file("b.bin", tipsy(Endian::little, 0.125, t.gas, t.dark, t.star, false, false)), identity_units());
  EXPECT_EQ(le.variant, "native");
  expect_tipsy(le, t, false, false);
}

TEST_F(Formats, TipsyDoublePrecisionDetectedFromFileSize) {
  const TipsySet t = tipsy_set(false);
  const auto both = tipsy(Endian::little, 1.0, t.gas, t.dark, t.star, true, true);
  EXPECT_EQ(both.size(), 32u + 1u * 72u + 2u * 60u + 1u * 68u);
  const LoadedSnapshot s = load_snapshot_any(file("d.bin", both), identity_units());
  EXPECT_EQ(s.variant, "native+double-pos+double-vel");
  expect_tipsy(s, t, true, true);
  const LoadedSnapshot dp = load_snapshot_any(
      file("e.bin", tipsy(Endian::big, 1.0, t.gas, t.dark, t.star, true, false)), identity_units());
  EXPECT_EQ(dp.variant, "standard+double-pos");
  EXPECT_TRUE(has_note(dp, "double positions or double velocities alike"));
  expect_tipsy(dp, t, true, false);
}

TEST_F(Formats, TipsyPadWordExtendsCountsOnlyWhenTheSizeAgrees) {
  const TipsySet t = tipsy_set(true);
  // pad = 1 (as in a public ChaNGa file) would add 2^32 to N: the size says no.
  const LoadedSnapshot s = load_snapshot_any(
      file("p.bin", tipsy(Endian::big, 0.0, t.gas, t.dark, t.star, false, false, 1)), identity_units());
  EXPECT_EQ(s.snapshot.particles.size(), 4u);
}

TEST_F(Formats, TipsyTruncatedFailsNamingExpectedSizes) {
  const TipsySet t = tipsy_set(true);
  auto bytes = tipsy(Endian::big, 0.0, t.gas, t.dark, t.star, false, false);
  ASSERT_EQ(bytes.size(), 32u + 48u + 72u + 44u);
  bytes.resize(190);
  const std::string e = error_of([&] { load_snapshot_any(file("t.bin", bytes)); });
  EXPECT_NE(e.find("expected file size 196 (float)"), std::string::npos) << e;
  EXPECT_NE(e.find("file has 190"), std::string::npos) << e;
  EXPECT_NE(e.find("offset 190"), std::string::npos) << e;
}

// ---- series ----------------------------------------------------------------------

TEST_F(Formats, SeriesListsNumberedOutputsInNumericOrder) {
  const auto ss = ss_standard(Endian::big, 0.0, three_records());
  for (const char* n : {"ss.000200000", "ss.000100000", "ss.50", "ss.000100000.r", "ss.000100000.dem", "notes.txt"})
    file(n, ss);
  const auto list = list_snapshot_series(dir_.string());
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(fs::path(list[0]).filename(), "ss.50");
  EXPECT_EQ(fs::path(list[1]).filename(), "ss.000100000");
  EXPECT_EQ(fs::path(list[2]).filename(), "ss.000200000");
}

TEST_F(Formats, SeriesFallsBackToReducedOutputsAndPrefersCairn) {
  const auto red = ss_reduced(Endian::big, 0.0, three_records());
  file("ss.0020.r", red);
  file("ss.0010.r", red);
  auto list = list_snapshot_series(dir_.string());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(fs::path(list[0]).filename(), "ss.0010.r");
  file("snap_000002.h5", red);
  file("snap_000001.h5", red);
  list = list_snapshot_series(dir_.string());
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(fs::path(list[0]).filename(), "snap_000001.h5");
}
