// Suite files: grid expansion, run names, seeds and the scene text of each run,
// checked against hand-written expectations and the paper's Table 1.
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>
#include <toml.hpp>

#include "core/error.hpp"
#include "stats/suite.hpp"

using namespace cairn::stats;

namespace {

const char* small_suite = R"(
name = "small"
seed_base = 10

[base.run]
t_end_s = 100.0
dt_s = "auto"

[base.cloud]
n_particles = 100
f_rotation = 0.6

[base.contacts]
eps_n = 0.5

[[group]]
suite = "1"
runs_per_point = 2
[[group.axis]]
keys = ["cloud.f_rotation"]
label = "f"
values = [0.2, 1.0]

[[group]]
suite = "2"
set = { contacts = { mu_s = 0.5 } }
[[group.axis]]
keys = ["cloud.f_rotation"]
label = "f"
values = [0.4]
[[group.axis]]
keys = ["contacts.eps_n", "contacts.eps_t"]
label = "eps"
values = [[0.5, 0.5], [0.9, 0.8]]
)";

toml::value parse(const std::string& text) {
  std::istringstream in(text);
  return toml::parse(in, "run scene");
}

double number(const toml::value& root, const std::string& section, const std::string& key) {
  const toml::value& v = toml::find(root, section, key);
  return v.is_integer() ? static_cast<double>(v.as_integer()) : v.as_floating();
}

}  // namespace

TEST(Suite, ExpandsGroupsTimesRuns) {
  const Suite s = parse_suite_text(small_suite, "small.toml", ".");
  const auto runs = expand_suite(s);
  // group 1: 2 values x 2 runs; group 2: 1 x 2 values x 1 run.
  ASSERT_EQ(runs.size(), 6u);
  EXPECT_EQ(runs[0].name, "s1-f0.2-r01");
  EXPECT_EQ(runs[1].name, "s1-f0.2-r02");
  EXPECT_EQ(runs[2].name, "s1-f1-r01");
  EXPECT_EQ(runs[4].name, "s2-f0.4-eps0.5-r01");
  EXPECT_EQ(runs[5].name, "s2-f0.4-eps0.9_0.8-r01");
  std::set<std::uint64_t> seeds;
  for (const auto& r : runs) seeds.insert(r.seed);
  EXPECT_EQ(seeds.size(), runs.size());  // every cloud generated independently
  EXPECT_EQ(runs[0].seed, 10u);
  EXPECT_EQ(runs[5].seed, 15u);
  EXPECT_EQ(suite_label_from_run_name(runs[5].name), "2");
  EXPECT_EQ(suite_label_from_run_name("my_run"), "1");
}

TEST(Suite, SceneTextCarriesGridValuesAndBase) {
  const auto runs = expand_suite(parse_suite_text(small_suite, "small.toml", "."));
  const toml::value a = parse(runs[3].scene_text);  // s1-f1-r02
  EXPECT_DOUBLE_EQ(number(a, "cloud", "f_rotation"), 1.0);
  EXPECT_DOUBLE_EQ(number(a, "cloud", "n_particles"), 100.0);
  EXPECT_TRUE(toml::find(a, "cloud", "n_particles").is_integer());
  EXPECT_EQ(toml::find(a, "run", "dt_s").as_string().str, "auto");
  EXPECT_EQ(toml::find(a, "run", "seed").as_integer(), 13);
  const toml::value b = parse(runs[5].scene_text);  // s2 eps 0.9/0.8, mu_s fixed 0.5
  EXPECT_DOUBLE_EQ(number(b, "contacts", "eps_n"), 0.9);
  EXPECT_DOUBLE_EQ(number(b, "contacts", "eps_t"), 0.8);
  EXPECT_DOUBLE_EQ(number(b, "contacts", "mu_s"), 0.5);
  EXPECT_DOUBLE_EQ(number(b, "cloud", "f_rotation"), 0.4);
  EXPECT_TRUE(toml::find(b, "contacts", "eps_t").is_floating());
}

TEST(Suite, ErrorsNameTheKey) {
  try {  // not UTF-8, inside a string (toml11 3.7 reads past its buffer on this: fuzz_suite)
    parse_suite_text("caveat = 'N = 2000 \xe9'\n", "bad.toml", ".");
    FAIL() << "expected an error";
  } catch (const cairn::Error& e) {
    EXPECT_STREQ(e.what(), "bad.toml: line 1, column 20: not valid UTF-8 (a TOML file must be UTF-8 text)");
  }
  try {
    parse_suite_text("bogus = 1\n[base.run]\nt_end_s = 1.0\n[[group]]\n", "bad.toml", ".");
    FAIL() << "expected an error";
  } catch (const cairn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos);
  }
  const char* tuple_mismatch = R"(
[base.run]
t_end_s = 1.0
[[group]]
[[group.axis]]
keys = ["contacts.eps_n", "contacts.eps_t"]
values = [0.5]
)";
  EXPECT_THROW(parse_suite_text(tuple_mismatch, "t.toml", "."), cairn::FileError);
  EXPECT_THROW(parse_suite_text("[[group]]\n", "nobase.toml", "."), cairn::FileError);
}

namespace {
using Point = std::tuple<double, double, double, double, double, double>;
std::map<Point, int> table1_counts() {
  std::ifstream in(std::string(CAIRN_SOURCE_DIR) + "/data/paper/table1_suite_parameters.csv");
  std::string line;
  std::getline(in, line);  // header: suite,f,eps_n,eps_t,mu_s,mu_r,mu_t,runs
  std::map<Point, int> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() != 8) continue;
    out[{v[1], v[2], v[3], v[4], v[5], v[6]}] += static_cast<int>(v[7]);
  }
  return out;
}
std::map<Point, int> suite_counts(const std::string& file, std::uint64_t* n_particles) {
  const auto runs = expand_suite(parse_suite_file(std::string(CAIRN_SOURCE_DIR) + "/data/suites/" + file));
  std::map<Point, int> out;
  for (const auto& r : runs) {
    const toml::value s = parse(r.scene_text);
    out[{number(s, "cloud", "f_rotation"), number(s, "contacts", "eps_n"), number(s, "contacts", "eps_t"),
         number(s, "contacts", "mu_s"), number(s, "contacts", "mu_r"), number(s, "contacts", "mu_t")}] += 1;
    *n_particles = static_cast<std::uint64_t>(number(s, "cloud", "n_particles"));
  }
  return out;
}
}  // namespace

TEST(SuiteFiles, PaperSuiteIsTableOneExactly) {
  const auto expected = table1_counts();
  ASSERT_EQ(expected.size(), 14u);
  std::uint64_t n = 0;
  const auto got = suite_counts("paper.toml", &n);
  EXPECT_EQ(got, expected);
  int total = 0;
  for (const auto& [k, c] : got) total += c;
  EXPECT_EQ(total, 54);
  EXPECT_EQ(n, 100000u);
}

TEST(SuiteFiles, QuickSuiteHasTheSameGridAtLowerResolution) {
  std::uint64_t n = 0;
  EXPECT_EQ(suite_counts("quick.toml", &n), table1_counts());
  EXPECT_LT(n, 100000u);
}

TEST(SuiteFiles, DemoSuiteCoversSeveralRotationsAndContacts) {
  std::uint64_t n = 0;
  const auto got = suite_counts("demo.toml", &n);
  std::set<double> f, eps;
  int total = 0;
  for (const auto& [k, c] : got) {
    f.insert(std::get<0>(k));
    eps.insert(std::get<1>(k));
    total += c;
  }
  EXPECT_GE(f.size(), 3u);
  EXPECT_GE(eps.size(), 2u);
  EXPECT_LE(total, 12);
  EXPECT_GE(n, 500u);
  EXPECT_LE(n, 3000u);
}
