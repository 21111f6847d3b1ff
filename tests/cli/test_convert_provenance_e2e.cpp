// `cairn convert` records where its output came from: /provenance in a Cairn file (source
// path, format, snapshot index, every code unit with where it came from, the reader's
// notes, the command line, the version), and OUT.provenance.json beside an ss file.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "core/version.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::run_cairn;
using cairn::testing::TempDir;

namespace {

cairn::Snapshot two_particles() {
  cairn::Snapshot s;
  s.time_s = 3.0e4;
  s.step = 7;
  s.particles.push_back(1, 2.0e12, 500.0, cairn::Vec3(1.0e4, 0, 0), cairn::Vec3(0, 1.0, 0), cairn::Vec3(0, 0, 1e-4));
  s.particles.push_back(2, 3.0e12, 600.0, cairn::Vec3(-1.0e4, 0, 0), cairn::Vec3(0, -1.0, 0));
  return s;
}

}  // namespace

TEST(ConvertProvenance, CairnOutputRecordsSourceFormatUnitsCommandAndVersion) {
  const TempDir tmp("convert_provenance");
  const std::string h5 = tmp.file("start.h5"), ss = tmp.file("ss.000007"), back = tmp.file("back.h5");
  cairn::write_snapshot(h5, two_particles());
  ASSERT_EQ(run_cairn("convert " + h5 + " " + ss).exit_code, 0);
  const auto r = run_cairn("convert " + ss + " " + back + " --length-unit-m 1e9");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const cairn::Snapshot s = cairn::read_snapshot(back);
  ASSERT_TRUE(s.provenance.has_value());
  const cairn::ProvenanceRecord& p = *s.provenance;
  EXPECT_EQ(p.source_path, fs::canonical(ss).string());
  EXPECT_EQ(p.source_format, "pkdgrav-ss");
  EXPECT_EQ(p.source_variant, "standard-be");
  EXPECT_EQ(p.source_snapshot_index, 0u);
  EXPECT_EQ(p.source_n_snapshots, 1u);
  EXPECT_EQ(p.code_version, cairn::version_line());
  EXPECT_NE(p.command_line.find(" convert " + ss + " " + back + " --length-unit-m 1e9"), std::string::npos)
      << p.command_line;
  // The unit decisions: the flag's length, PKDGRAV's M_sun, and T from G = 1 in code units,
  // T = sqrt(L^3 / (G M)) (core/FORMATS.md "Units"), computed here independently.
  ASSERT_TRUE(p.length_unit_m && p.mass_unit_kg && p.time_unit_s && p.G_code);
  EXPECT_EQ(*p.length_unit_m, 1e9);
  EXPECT_EQ(*p.mass_unit_kg, cairn::units::M_sun_kg);
  EXPECT_EQ(*p.G_code, 1.0);
  const double T = std::sqrt(1e27 / (cairn::units::G_SI * cairn::units::M_sun_kg));
  EXPECT_NEAR(*p.time_unit_s, T, 1e-12 * T);
  EXPECT_EQ(p.length_unit_source, "user override (--length-unit-m)");
  EXPECT_EQ(p.mass_unit_source, "PKDGRAV convention: 1 M_sun");
  EXPECT_EQ(p.time_unit_source.rfind("derived: sqrt(G_code L^3 / (G M))", 0), 0u) << p.time_unit_source;
  // The reader's notes come along (the ss header and the unit line).
  bool units_note = false;
  for (const auto& n : p.notes) units_note |= n.rfind("units: G = 1", 0) == 0;
  EXPECT_TRUE(units_note);

  // Converting the converted file again names the earlier conversion in the notes.
  const std::string chain = tmp.file("chain.h5");
  ASSERT_EQ(run_cairn("convert " + back + " " + chain + " --format cairn").exit_code, 0);
  const cairn::Snapshot c = cairn::read_snapshot(chain);
  ASSERT_TRUE(c.provenance);
  EXPECT_EQ(c.provenance->source_format, "cairn-hdf5");
  EXPECT_FALSE(c.provenance->length_unit_m.has_value());  // SI file: no code units
  ASSERT_FALSE(c.provenance->notes.empty());
  EXPECT_EQ(c.provenance->notes.back(), "the source was itself converted from " + p.source_path + " (pkdgrav-ss) by: " +
                                            p.command_line);
}

TEST(ConvertProvenance, SsOutputGetsASidecarWithTheUnitsItIsWrittenIn) {
  const TempDir tmp("convert_provenance_ss");
  const std::string h5 = tmp.file("start.h5"), ss = tmp.file("out.ss");
  cairn::write_snapshot(h5, two_particles());
  const auto r = run_cairn("convert " + h5 + " " + ss + " --mass-unit-kg 1e20");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path sidecar = ss + ".provenance.json";
  ASSERT_TRUE(fs::exists(sidecar));
  const auto j = nlohmann::json::parse(read_text(sidecar));
  EXPECT_EQ(j.at("source_path"), fs::canonical(h5).string());
  EXPECT_EQ(j.at("source_format"), "cairn-hdf5");
  EXPECT_EQ(j.at("code_version"), cairn::version_line());
  EXPECT_EQ(j.at("length_unit_m"), cairn::units::AU_m);
  EXPECT_EQ(j.at("mass_unit_kg"), 1e20);
  EXPECT_EQ(j.at("mass_unit_source"), "user override (--mass-unit-kg)");
  EXPECT_EQ(j.at("G_code"), 1.0);
  const double T = std::sqrt(std::pow(cairn::units::AU_m, 3) / (cairn::units::G_SI * 1e20));
  EXPECT_NEAR(j.at("time_unit_s").get<double>(), T, 1e-12 * T);
  EXPECT_NE(j.at("command_line").get<std::string>().find(" convert " + h5 + " " + ss), std::string::npos);
}
