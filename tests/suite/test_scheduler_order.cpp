// suite/scheduler.hpp start_order: a local pool starts the most expensive runs first
// (N log2 N per step times the steps to t_end), ties in suite order, and the order leaves
// every run's name and seed as the suite file gives them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "stats/suite.hpp"
#include "suite/scheduler.hpp"

namespace {

using cairn::stats::SuiteRun;

// Two groups: an N ladder listed cheapest first, then a step ladder at the smallest N.
const char* kSuite = R"(
name = "order"
seed_base = 1

[base.run]
t_end_s = 1.0e5
dt_s = "auto"
output_every_s = 5.0e4

[base.cloud]
n_particles = 100
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 0.2
scale_contacts_with_n = true
reference_k_n = 5.03e11

[base.contacts]
eps_n = 0.5
steps_per_collision = 10

[[group]]
suite = "N"
runs_per_point = 2
[[group.axis]]
keys = ["cloud.n_particles"]
label = "N"
values = [100, 200, 400]

[[group]]
suite = "spc"
runs_per_point = 1
[[group.axis]]
keys = ["contacts.steps_per_collision"]
label = "spc"
values = [10, 40]
)";

std::vector<SuiteRun> runs_of(const std::string& text) {
  return cairn::stats::expand_suite(cairn::stats::parse_suite_text(text, "order.toml", "."));
}

TEST(SchedulerStartOrder, LargestFirstTiesInSuiteOrder) {
  const auto runs = runs_of(kSuite);
  ASSERT_EQ(runs.size(), 8u);
  std::vector<std::string> names;
  for (std::size_t i : cairn::suite::start_order(runs)) names.push_back(runs[i].name);
  // k_n ~ N^(-1/3) and m ~ 1/N give tau ~ sqrt(m / k_n) ~ N^(-1/3), so the steps grow as
  // N^(1/3) and a run costs ~ N log2 N N^(1/3): N = 100: 100 * 6.64 * 4.64 = 3.08e3;
  // 200: 200 * 7.64 * 5.85 = 8.94e3; 400: 400 * 8.64 * 7.37 = 2.55e4; 40 steps per collision
  // at N = 100: 4 * 3.08e3 = 1.23e4. Equal costs keep the suite's order.
  const std::vector<std::string> expected = {"sN-N400-r01",  "sN-N400-r02",   "sspc-spc40-r01", "sN-N200-r01",
                                             "sN-N200-r02",  "sN-N100-r01",   "sN-N100-r02",    "sspc-spc10-r01"};
  EXPECT_EQ(names, expected);
}

TEST(SchedulerStartOrder, IsAPermutationAndKeepsSeeds) {
  const auto runs = runs_of(kSuite);
  auto order = cairn::suite::start_order(runs);
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
  // Seeds follow the suite file's order, whatever the start order.
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].seed, 1 + i);
}

TEST(SchedulerStartOrder, UnreadableScenesCostNothingAndKeepTheirPlace) {
  auto runs = runs_of(kSuite);
  runs[5].scene_text = "[run]\nt_end_s = \"soon\"\n";  // sN-N400-r02: cairn run will name the key
  std::vector<std::string> names;
  for (std::size_t i : cairn::suite::start_order(runs)) names.push_back(runs[i].name);
  EXPECT_EQ(names.front(), "sN-N400-r01");
  EXPECT_EQ(names.back(), "sN-N400-r02");
}

}  // namespace
