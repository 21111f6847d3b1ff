// Issue 21: no shipped suite's run may stop on overlaps. For every grid point of every
// suite in data/suites/ (its first run: the stiffness does not depend on the seed):
//  1. the closed-form peak overlap x_max = v sqrt(mu/k_n) g(eps_n) (integrator/SSDEM.md
//     eq. 2.6) of the lightest pair at the impact speed measured for its a_sun stays <= 0.25
//     of a radius, half the overlap_stop_fraction the run would stop at. The speed: 90 m/s
//     at 0.2 AU, the largest effective impact speed x_peak / (sqrt(mu/k_n) g(eps_n)) measured
//     in the quick suite's grid (bench/RESULTS.md "Science check"), scaled as a_sun^(-1/2)
//     (infall speeds ~ sqrt(G M / R_cloud), R_cloud ~ a_sun);
//  2. for N <= 4000, the first steps of the run (reduced length) finish and the overlap
//     monitor (diagnostics.csv max_overlap_fraction, every step) stays <= 0.25. These steps
//     are the start of the collapse, where contacts are few: the margin is checked where it
//     can be, the collapse itself is checked by (1).
// paper.toml keeps the paper's own k_n = 1e11 (a reproduction); its eps_n = 0.9 points are
// estimated at 0.26, and the test holds them to half of the stop fraction plus 5 %.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "core/units.hpp"
#include "integrator/contacts.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/simulation.hpp"
#include "stats/suite.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

using namespace cairn;
using namespace cairn::stats;

namespace {

constexpr double kMeasuredSpeedAt02AU_m_s = 90.0;  // bench/RESULTS.md "Science check"
constexpr double kMaxPeakOverlap = 0.25;
constexpr std::uint64_t kShortRunSteps = 150;

std::string suite_path(const std::string& file) { return std::string(CAIRN_SOURCE_DIR) + "/data/suites/" + file; }

struct Point {
  std::string name;
  Scene scene;
};

// One scene per grid point (the first run of each).
std::vector<Point> grid_points(const std::string& file) {
  std::vector<Point> out;
  for (const SuiteRun& r : expand_suite(parse_suite_file(suite_path(file))))
    if (r.run_index == 1) out.push_back({r.name, parse_scene_text(r.scene_text, file + ":" + r.name)});
  return out;
}

double impact_speed_m_s(const Scene& s) { return kMeasuredSpeedAt02AU_m_s * std::sqrt(0.2 / s.cloud->a_sun_au); }

// The particles of a cloud (equal spheres: their masses and radii do not depend on the seed
// or on f, so one cloud per resolution serves every grid point; paper.toml's 1e5 once).
const Particles& cloud_particles(const Scene& s) {
  static std::map<std::tuple<std::uint64_t, double, double>, Particles> cache;
  const auto key = std::make_tuple(s.cloud->n_particles, s.cloud->mass_kg, s.cloud->particle_density_kg_m3);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, make_cloud(*s.cloud, s.run.seed, units::G_SI).particles).first;
  return it->second;
}

// Closed-form peak overlap fraction of the point's lightest pair at its impact speed.
double predicted_peak_overlap(const Scene& s) {
  const Particles& particles = cloud_particles(s);
  const ContactModel m = make_contact_model(*s.contacts, particles);
  const double r_min = *std::min_element(particles.radius_m.begin(), particles.radius_m.end());
  return max_overlap_m(m.k_n, m.lightest_pair_reduced_mass_kg, m.eps_n, impact_speed_m_s(s)) / r_min;
}

// Largest max_overlap_fraction of a short run of the point (kShortRunSteps steps, a row
// every step); fails the test when the run does not reach its end.
double short_run_peak_overlap(const std::string& file, const std::string& name) {
  const SuiteRun* run = nullptr;
  const auto runs = expand_suite(parse_suite_file(suite_path(file)));
  for (const auto& r : runs)
    if (r.name == name) run = &r;
  FlatScene flat = flat_scene_from_toml_text(run->scene_text, name);
  Scene probe = parse_scene_text(run->scene_text, name);
  const double dt = choose_timestep_s(*probe.contacts, make_contact_model(*probe.contacts, cloud_particles(probe)),
                                      probe.run.dt_s);
  const double t_end = static_cast<double>(kShortRunSteps) * dt;
  set_scene_value(flat, "run.t_end_s", SceneValue{t_end});
  set_scene_value(flat, "run.output_every_s", SceneValue{t_end});
  set_scene_value(flat, "run.diagnostics_every_steps", SceneValue{1LL});
  const Scene scene = parse_scene_text(scene_to_toml(flat), name);
  cairn::testing::TempDir dir("shipped_overlaps");
  RunOptions options;
  options.threads = 1;
  options.progress = ProgressMode::quiet;
  std::ostringstream log;
  options.log = &log;
  const RunResult result = run_simulation(scene, dir.file("run"), options);
  EXPECT_EQ(result.final_step, result.end_step) << name << ": " << log.str();
  const auto table = cairn::testing::read_csv_file(dir.file("run/diagnostics.csv"));
  double peak = 0.0;
  for (const auto& row : table.rows) peak = std::max(peak, std::stod(row[table.col("max_overlap_fraction")]));
  EXPECT_GE(table.rows.size(), static_cast<std::size_t>(kShortRunSteps)) << name;
  return peak;
}

void check_suite(const std::string& file, double limit) {
  const auto points = grid_points(file);
  ASSERT_FALSE(points.empty()) << file;
  for (const Point& p : points) {
    ASSERT_TRUE(p.scene.cloud && p.scene.contacts) << p.name;
    const double predicted = predicted_peak_overlap(p.scene);
    EXPECT_LE(predicted, limit) << file << " " << p.name << ": k_n too soft for " << impact_speed_m_s(p.scene)
                                << " m/s impacts";
    EXPECT_GT(predicted, 0.02) << file << " " << p.name << ": implausibly stiff (a unit slip?)";
    EXPECT_LE(2.0 * kMaxPeakOverlap, p.scene.contacts->overlap_stop_fraction) << p.name;
    if (p.scene.cloud->n_particles <= 4000) {
      const double monitored = short_run_peak_overlap(file, p.name);
      EXPECT_LE(monitored, kMaxPeakOverlap) << file << " " << p.name;
    }
  }
}

}  // namespace

TEST(ShippedSuiteOverlaps, EverySuiteFileIsChecked) {
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(CAIRN_SOURCE_DIR) + "/data/suites"))
    if (e.path().extension() == ".toml") files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"demo.toml", "ladder.toml", "paper.toml", "quick.toml"}))
      << "a new suite file: add a ShippedSuiteOverlaps test for it";
}

TEST(ShippedSuiteOverlaps, Demo) { check_suite("demo.toml", kMaxPeakOverlap); }
TEST(ShippedSuiteOverlaps, Quick) { check_suite("quick.toml", kMaxPeakOverlap); }
TEST(ShippedSuiteOverlaps, Ladder) { check_suite("ladder.toml", kMaxPeakOverlap); }
TEST(ShippedSuiteOverlaps, PaperKeepsThePublishedStiffness) {
  for (const Point& p : grid_points("paper.toml")) EXPECT_EQ(*p.scene.contacts->k_n, 1.0e11) << p.name;
  check_suite("paper.toml", 1.05 * kMaxPeakOverlap);
}

TEST(ShippedSuiteOverlaps, TheFormerQuickStiffnessFailsTheCheck) {
  // The check has teeth: k_n = 3.684e11 (quick.toml before issue 21) at eps_n = 0.9 and 90 m/s
  // gives 0.57, past the 0.5 at which s2-f0.4-eps0.9-mu0 r01 and r03 stopped.
  Scene s = grid_points("quick.toml").front().scene;
  s.contacts->k_n = 3.684e11;
  s.contacts->max_overlap.reset();
  s.contacts->reference_speed_m_s.reset();
  s.contacts->eps_n = 0.9;
  EXPECT_NEAR(predicted_peak_overlap(s), 0.574, 0.005);  // 90 * 53.32 s * 0.9497 / 7937 m
}
