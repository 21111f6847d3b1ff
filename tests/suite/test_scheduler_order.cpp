// suite/scheduler.hpp start_order: a local pool starts the most expensive runs first
// (N log2 N per step times the steps to t_end), ties in suite order, and the order leaves
// every run's name and seed as the suite file gives them. Checked on the shipped
// data/suites/ladder.toml, whose N = 4000 runs come last in the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "stats/suite.hpp"
#include "suite/scheduler.hpp"

namespace {

using cairn::stats::SuiteRun;

std::vector<SuiteRun> ladder_runs() {
  return cairn::stats::expand_suite(cairn::stats::parse_suite_file(std::string(CAIRN_SOURCE_DIR) +
                                                                   "/data/suites/ladder.toml"));
}

std::vector<std::string> names_in_start_order(const std::vector<SuiteRun>& runs) {
  std::vector<std::string> names;
  for (std::size_t i : cairn::suite::start_order(runs)) names.push_back(runs[i].name);
  return names;
}

// The N ladder's points and then the step ladder's at N = 500, three runs each.
std::vector<std::string> three_each(const std::vector<std::string>& points) {
  std::vector<std::string> names;
  for (const auto& p : points)
    for (const char* r : {"-r01", "-r02", "-r03"}) names.push_back(p + r);
  return names;
}

TEST(SchedulerStartOrder, ShippedLadderStartsLargestFirstTiesInSuiteOrder) {
  const auto runs = ladder_runs();
  ASSERT_EQ(runs.size(), 21u);
  // k_n ~ N^(-1/3) (scale_contacts_with_n) and m ~ 1/N give tau ~ sqrt(m / k_n) ~ N^(-1/3): the
  // steps grow as N^(1/3) times the steps per collision, and a run costs ~ N log2 N N^(1/3) spc.
  // Relative to N = 500 at 10 steps (500 * 8.97 * 7.94 * 10 = 3.56e5): N = 4000 21.4x,
  // N = 2000 7.8x, 40 steps at N = 500 4x, N = 1000 2.8x, 20 steps at N = 500 2x; N = 500 at
  // 10 steps in both ladders ties (same scene but the seed), so the N ladder's come first.
  EXPECT_EQ(names_in_start_order(runs), three_each({"sN-N4000", "sN-N2000", "sspc-spc40", "sN-N1000",
                                                    "sspc-spc20", "sN-N500", "sspc-spc10"}));
}

TEST(SchedulerStartOrder, IsAPermutationAndKeepsSeeds) {
  const auto runs = ladder_runs();
  auto order = cairn::suite::start_order(runs);
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
  // Seeds follow the suite file's order (seed_base = 1), whatever the start order.
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].seed, 1 + i);
}

TEST(SchedulerStartOrder, UnreadableScenesCostNothingAndGoLast) {
  auto runs = ladder_runs();
  const std::size_t bad = 9;  // sN-N4000-r01: `cairn run` will name the key
  ASSERT_EQ(runs[bad].name, "sN-N4000-r01");
  runs[bad].scene_text = "[run]\nt_end_s = \"soon\"\n";
  const auto names = names_in_start_order(runs);
  EXPECT_EQ(names.front(), "sN-N4000-r02");
  EXPECT_EQ(names.back(), "sN-N4000-r01");
}

}  // namespace
