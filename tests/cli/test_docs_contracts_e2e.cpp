// Every name a user meets in Cairn's outputs and inputs is documented in docs/: the columns
// of every catalogue and report CSV, the attributes and datasets of catalogue.h5 and of a
// snapshot, the fields of provenance.json and of `cairn inspect/shape --json`, the `cairn
// shape` CSV columns and the suite file's keys. The names are read from what the binary
// writes and accepts (never from a list kept in this test), so a new column without its
// line in docs/ fails here. Also: no tracked file points outside the repository.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::run_cairn;
using cairn::testing::split_csv_line;

namespace {


const fs::path kSource = CAIRN_SOURCE_DIR;

std::string q(const fs::path& p) { return cairn::testing::shell_quoted(p); }
using cairn::testing::kTinyScene;

std::string doc(const std::string& relative) {
  const std::string text = read_text(kSource / relative);
  EXPECT_FALSE(text.empty()) << relative << " is missing or empty";
  return text;
}

bool is_word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// `name` as a whole word of text (not inside a longer identifier).
bool has_word(const std::string& text, const std::string& name) {
  for (auto at = text.find(name); at != std::string::npos; at = text.find(name, at + 1)) {
    const bool left = at == 0 || !is_word_char(text[at - 1]);
    const bool right = at + name.size() >= text.size() || !is_word_char(text[at + name.size()]);
    if (left && right) return true;
  }
  return false;
}

bool in_backticks(const std::string& text, const std::string& name) {
  return text.find("`" + name + "`") != std::string::npos;
}

std::vector<std::string> header_of(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  return split_csv_line(line);
}

// The keys of a JSON object and of the objects inside it (arrays' objects included).
void collect_keys(const nlohmann::json& j, std::set<std::string>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      out.insert(k);
      collect_keys(v, out);
    }
  } else if (j.is_array()) {
    for (const auto& v : j) collect_keys(v, out);
  }
}

// Every link path ("/particles/id") and every attribute name of an HDF5 file.
struct H5Names {
  std::set<std::string> paths, attributes;
};

herr_t on_attribute(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<H5Names*>(data)->attributes.insert(name);
  return 0;
}

herr_t on_link(hid_t group, const char* name, const H5L_info_t*, void* data) {
  auto* names = static_cast<H5Names*>(data);
  names->paths.insert(std::string("/") + name);
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj >= 0) {
    hsize_t n = 0;
    H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_NATIVE, &n, on_attribute, data);
    H5Oclose(obj);
  }
  return 0;
}

H5Names h5_names(const fs::path& file) {
  H5Names names;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  if (f < 0) return names;
  hsize_t n = 0;
  H5Aiterate2(f, H5_INDEX_NAME, H5_ITER_NATIVE, &n, on_attribute, &names);
  H5Lvisit(f, H5_INDEX_NAME, H5_ITER_NATIVE, on_link, &names);
  H5Fclose(f);
  return names;
}

// One analysed tiny run with its report, shared by the tests of this file.
class DocsContractsE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp = new cairn::testing::TempDir("docs_contracts");
    run = tmp->path() / "tiny";
    std::ofstream(tmp->path() / "tiny.toml") << kTinyScene;
    auto r = run_cairn("run " + q(tmp->path() / "tiny.toml") + " --out " + q(run) + " --progress quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_cairn("analyze " + q(run));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_cairn("report " + q(run) + " --no-plots --no-html");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete tmp;
    tmp = nullptr;
  }
  static fs::path first_snapshot() { return run / "snap_000000.h5"; }

  static cairn::testing::TempDir* tmp;
  static fs::path run;
};
cairn::testing::TempDir* DocsContractsE2E::tmp = nullptr;
fs::path DocsContractsE2E::run;

}  // namespace

TEST_F(DocsContractsE2E, EveryCatalogueColumnIsInDocsCatalogue) {
  const std::string md = doc("docs/catalogue.md");
  std::size_t n_checked = 0;
  for (const char* file : {"aggregates.csv", "systems.csv", "binaries.csv", "orbits.csv", "summary.csv", "growth.csv"}) {
    EXPECT_TRUE(in_backticks(md, file)) << file << " is not named in docs/catalogue.md";
    for (const auto& column : header_of(run / "catalogue" / file)) {
      EXPECT_TRUE(in_backticks(md, column)) << file << " column " << column << " is not in docs/catalogue.md";
      ++n_checked;
    }
  }
  EXPECT_GE(n_checked, 100u);
}

TEST_F(DocsContractsE2E, EveryCatalogueH5AttributeAndDatasetIsInDocsCatalogue) {
  const std::string md = doc("docs/catalogue.md");
  const H5Names names = h5_names(run / "catalogue" / "catalogue.h5");
  EXPECT_GE(names.attributes.size(), 10u);
  for (const auto& a : names.attributes)
    if (a != "units") EXPECT_TRUE(in_backticks(md, a)) << "catalogue.h5 attribute " << a << " is not in docs/catalogue.md";
  for (const auto& p : names.paths) {
    if (p == "/particles" || p == "/aggregates") continue;  // groups: named by their datasets
    EXPECT_TRUE(in_backticks(md, p)) << "catalogue.h5 dataset " << p << " is not in docs/catalogue.md";
  }
}

TEST_F(DocsContractsE2E, EveryProvenanceFieldIsDocumented) {
  const std::string catalogue = doc("docs/catalogue.md"), report = doc("docs/report.md");
  for (const fs::path& file : {run / "catalogue" / "provenance.json", run / "report" / "provenance.json"}) {
    std::set<std::string> keys;
    collect_keys(nlohmann::json::parse(read_text(file)), keys);
    EXPECT_GE(keys.size(), 6u) << file;
    for (const auto& k : keys) {
      EXPECT_TRUE(in_backticks(catalogue, k)) << file << " field " << k << " is not in docs/catalogue.md";
      EXPECT_TRUE(in_backticks(report, k)) << file << " field " << k << " is not in docs/report.md";
    }
  }
}

TEST_F(DocsContractsE2E, EveryReportFileAndColumnIsDocumented) {
  const std::string md = doc("stats/REPORT.md") + doc("docs/report.md");
  std::size_t n_files = 0;
  for (const char* folder : {"tables", "figures"}) {
    for (const auto& e : fs::directory_iterator(run / "report" / folder)) {
      if (e.path().extension() != ".csv") continue;
      ++n_files;
      std::string stem = e.path().stem().string();
      if (stem.rfind("phi_grid_", 0) == 0) stem = stem.substr(0, stem.find_last_not_of("0123456789.") + 1);
      EXPECT_TRUE(has_word(md, stem)) << folder << "/" << e.path().filename().string() << " is not in stats/REPORT.md";
      for (const auto& column : header_of(e.path()))
        EXPECT_TRUE(has_word(md, column)) << folder << "/" << e.path().filename().string() << " column " << column
                                          << " is in neither stats/REPORT.md nor docs/report.md";
    }
  }
  EXPECT_GE(n_files, 25u);
}

TEST_F(DocsContractsE2E, EveryJsonFieldAndShapeColumnIsInDocsOutputs) {
  const std::string md = doc("docs/outputs.md");
  // A converted copy shows converted_from; the run's snapshot has a catalogue beside it.
  const fs::path ss = tmp->path() / "copy.ss", back = tmp->path() / "back.h5";
  ASSERT_EQ(run_cairn("convert " + q(first_snapshot()) + " " + q(ss)).exit_code, 0);
  ASSERT_EQ(run_cairn("convert " + q(ss) + " " + q(back)).exit_code, 0);
  std::set<std::string> keys;
  for (const fs::path& file : {first_snapshot(), back}) {
    const auto r = run_cairn("inspect " + q(file) + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    collect_keys(j, keys);
    if (file == back) EXPECT_TRUE(j.at("converted_from").is_object()) << r.out;
    if (file != back) EXPECT_TRUE(j.at("catalogue").is_object()) << r.out;
  }
  const auto shape = run_cairn("shape --beta 0.2 --gamma 0.4 --omega 0.3 --json");
  ASSERT_EQ(shape.exit_code, 0) << shape.err;
  collect_keys(nlohmann::json::parse(shape.out), keys);
  EXPECT_GE(keys.size(), 30u);
  for (const auto& k : keys) EXPECT_TRUE(in_backticks(md, k)) << "JSON field " << k << " is not in docs/outputs.md";
  const auto csv = run_cairn("shape --beta 0:0.2:0.1 --gamma 0.3 --omega 0.2");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  for (const auto& column : split_csv_line(csv.out.substr(0, csv.out.find('\n'))))
    EXPECT_TRUE(in_backticks(md, column)) << "cairn shape CSV column " << column << " is not in docs/outputs.md";
}

TEST_F(DocsContractsE2E, EverySnapshotGroupDatasetAndAttributeIsInDocsSnapshot) {
  const std::string md = doc("docs/snapshot.md");
  const fs::path converted = tmp->path() / "provenance_copy.h5", ss = tmp->path() / "p.ss";
  ASSERT_EQ(run_cairn("convert " + q(first_snapshot()) + " " + q(ss)).exit_code, 0);
  ASSERT_EQ(run_cairn("convert " + q(ss) + " " + q(converted)).exit_code, 0);
  std::size_t n_checked = 0;
  for (const fs::path& file : {first_snapshot(), run / "snap_000333.h5", converted}) {
    if (!fs::exists(file)) continue;
    const H5Names names = h5_names(file);
    for (const auto& p : names.paths) {
      const std::string last = p.substr(p.rfind('/') + 1);
      EXPECT_TRUE(has_word(md, last)) << file.filename() << ": " << p << " is not in docs/snapshot.md";
      ++n_checked;
    }
    for (const auto& a : names.attributes) {
      EXPECT_TRUE(has_word(md, a)) << file.filename() << ": attribute " << a << " is not in docs/snapshot.md";
      ++n_checked;
    }
  }
  EXPECT_GE(n_checked, 20u);
}

// The suite parser names the keys it accepts when it meets an unknown one: each must be in
// docs/suite.md (as `key`, [key], [[key]] or [[group.key]]).
TEST_F(DocsContractsE2E, EverySuiteKeyTheParserAcceptsIsInDocsSuite) {
  const std::string md = doc("docs/suite.md");
  const std::string base = "name = \"x\"\n[base.run]\nt_end_s = 10.0\ndt_s = 1.0\n[base.cloud]\n";
  std::size_t n_checked = 0;
  for (const std::string& suite : {"zz_unknown = 1\n" + base + "[[group]]\n",
                                   base + "[[group]]\nzz_unknown = 1\n",
                                   base + "[[group]]\n[[group.axis]]\nkeys = [\"cloud.f_rotation\"]\n"
                                          "label = \"f\"\nvalues = [0.4]\nzz_unknown = 1\n"}) {
    const fs::path file = tmp->path() / "bad_suite.toml";
    std::ofstream(file, std::ios::trunc) << suite;
    const auto r = run_cairn("suite " + q(file) + " --out " + q(tmp->path() / "nowhere") + " --dry-run");
    EXPECT_EQ(r.exit_code, 1);
    const auto at = r.err.find("allowed: ");
    ASSERT_NE(at, std::string::npos) << r.err;
    std::stringstream list(r.err.substr(at + 9, r.err.find(')', at) - at - 9));
    for (std::string key; std::getline(list, key, ',');) {
      key.erase(0, key.find_first_not_of(' '));
      const bool documented = in_backticks(md, key) || md.find("[" + key + "]") != std::string::npos ||
                              md.find("[[group." + key + "]]") != std::string::npos;
      EXPECT_TRUE(documented) << "suite key " << key << " is not in docs/suite.md";
      ++n_checked;
    }
  }
  EXPECT_GE(n_checked, 12u);
}

TEST(DocsReferences, NoTrackedFilePointsOutsideTheRepository) {
  if (!fs::exists(kSource / ".git")) GTEST_SKIP() << "not a git checkout: the tracked files are unknown";
  FILE* pipe = ::popen(("git -C '" + kSource.string() + "' ls-files 2>/dev/null").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string listing;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) listing.append(buf, n);
  ::pclose(pipe);
  const std::string design = std::string("DESIGN") + ".md", shared = std::string("..") + "/shared";
  std::size_t n_files = 0;
  std::istringstream files(listing);
  for (std::string f; std::getline(files, f);) {
    ++n_files;
    const std::string text = read_text(kSource / f);
    EXPECT_EQ(text.find(design), std::string::npos) << f << " mentions " << design;
    EXPECT_EQ(text.find(shared), std::string::npos) << f << " points at " << shared;
  }
  EXPECT_GE(n_files, 100u);
}
