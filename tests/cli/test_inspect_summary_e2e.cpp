// `cairn inspect`'s particle summary against hand computations: extent, kinetic and spin
// energy, contact count, and the aggregates of the catalogue `cairn analyze` wrote beside it.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/snapshot.hpp"
#include "inspect_testing.hpp"
#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace fs = std::filesystem;
using cairn::testing::run_cairn;
using cairn::testing::TempDir;

namespace {

// The two spheres of inspect_testing.hpp moving at 3 and -1 m/s along y, the first
// spinning at 2 rad/s about z, with one stored contact.
cairn::Snapshot two_spheres() {
  cairn::Snapshot s = cairn::testing::two_spheres_at_rest();
  s.particles.velocity_m_s = {cairn::Vec3(0, 3, 0), cairn::Vec3(0, -1, 0)};
  s.particles.spin_rad_s[0] = cairn::Vec3(0, 0, 2);
  cairn::ContactHistory c;
  c.id_a = {1};
  c.id_b = {2};
  c.shear_m = {cairn::Vec3::Zero()};
  c.normal_prev = {cairn::Vec3::UnitX()};
  c.roll_rad = {cairn::Vec3::Zero()};
  c.twist_rad = {0.0};
  s.contacts = c;
  return s;
}

}  // namespace

TEST(InspectSummary, EnergiesExtentAndContactsMatchHandComputation) {
  const TempDir tmp("inspect_summary");
  const std::string file = tmp.file("s.h5");
  cairn::write_snapshot(file, two_spheres());
  const auto r = run_cairn("inspect --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // 1/2 (2 * 3^2 + 6 * 1^2) = 12 J; 1/2 (2/5 * 2 * 0.5^2) * 2^2 = 0.4 J.
  EXPECT_DOUBLE_EQ(j.at("kinetic_energy_J").get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j.at("spin_energy_J").get<double>(), 0.4);
  EXPECT_EQ(j.at("extent_min_m"), nlohmann::json({0.5, -0.5, -0.5}));
  EXPECT_EQ(j.at("extent_max_m"), nlohmann::json({5.5, 0.5, 0.5}));
  EXPECT_EQ(j.at("n_contacts"), 1);
  EXPECT_TRUE(j.at("catalogue").is_null());  // not analysed yet

  const auto text = run_cairn("inspect " + file);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  cairn::testing::expect_contains(text.out, {"kinetic energy    12 J", "spin energy       0.4 J",
                                             "x [0.5, 5.5]  y [-0.5, 0.5]  z [-0.5, 0.5] m", "contacts          1 persistent"});
}

TEST(InspectSummary, ShowsTheCatalogueBesideTheSnapshotAndRefusesAStaleOne) {
  const TempDir tmp("inspect_catalogue");
  const std::string file = tmp.file("s.h5");
  cairn::Snapshot s = two_spheres();
  s.contacts.reset();  // aggregates from geometry alone: the spheres do not touch
  cairn::write_snapshot(file, s);
  const auto a = run_cairn("analyze " + file);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const fs::path summary = tmp.path() / "s_catalogue" / "summary.csv";
  const auto table = cairn::testing::read_csv_file(summary);
  ASSERT_EQ(table.rows.size(), 1u);

  const auto r = run_cairn("inspect --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.at("catalogue").is_object()) << r.out;
  const auto& c = j.at("catalogue");
  EXPECT_EQ(c.at("directory"), (tmp.path() / "s_catalogue").string());
  // Two separate spheres are two aggregates, neither a planetesimal (>= 10 particles).
  EXPECT_EQ(c.at("n_aggregates"), 2);
  EXPECT_EQ(c.at("n_planetesimals"), 0);
  EXPECT_EQ(std::to_string(c.at("n_aggregates").get<long long>()), table.rows[0][table.col("n_aggregates")]);
  EXPECT_EQ(std::to_string(c.at("n_systems").get<long long>()), table.rows[0][table.col("n_systems")]);
  const auto text = run_cairn("inspect " + file);
  EXPECT_NE(text.out.find("aggregates        2 (0 planetesimals)"), std::string::npos) << text.out;

  // A catalogue of another step is not this snapshot's: not shown, and said so.
  cairn::Snapshot later = s;
  later.step = 4;
  cairn::write_snapshot(file, later);
  const auto stale = run_cairn("inspect --json " + file);
  ASSERT_EQ(stale.exit_code, 0) << stale.err;
  const auto js = nlohmann::json::parse(stale.out);
  EXPECT_TRUE(js.at("catalogue").is_null());
  ASSERT_FALSE(js.at("notes").empty());
  EXPECT_NE(js.at("notes").back().get<std::string>().find("is of step 3"), std::string::npos) << stale.out;
}
