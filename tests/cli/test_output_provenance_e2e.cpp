// Provenance of what `cairn analyze` and `cairn report` write: every output folder holds a
// provenance.json naming the command line, the cairn version and commit, the input, and
// every file of the folder (checked against the folder itself); catalogue.h5 carries the
// same in attributes; the CSV layouts are untouched (header first, no comment line); the
// report's pictures carry the command in their PNG text chunks.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "analysis/catalogue_io.hpp"
#include "core/version.hpp"
#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::run_cairn;

namespace {


std::string q(const fs::path& p) { return cairn::testing::shell_quoted(p); }
using cairn::testing::kTinyScene;

nlohmann::json read_json(const fs::path& p) {
  EXPECT_TRUE(fs::exists(p)) << p;
  return nlohmann::json::parse(read_text(p));
}

// Every regular file under dir except provenance.json and the writer's .cairn.lock, relative to dir.
std::set<std::string> files_in(const fs::path& dir, bool recursive) {
  std::set<std::string> out;
  auto take = [&](const fs::directory_entry& e) {
    if (e.is_regular_file() && e.path().filename() != "provenance.json" && e.path().filename() != ".cairn.lock") out.insert(fs::relative(e.path(), dir).string());
  };
  if (recursive)
    for (const auto& e : fs::recursive_directory_iterator(dir)) take(e);
  else
    for (const auto& e : fs::directory_iterator(dir)) take(e);
  return out;
}

std::set<std::string> listed(const nlohmann::json& j) {
  std::set<std::string> out;
  for (const auto& f : j.at("files")) out.insert(f.get<std::string>());
  EXPECT_EQ(out.size(), j.at("files").size()) << "a file is listed twice";
  return out;
}

std::string h5_string_attr(const fs::path& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  std::string value = "(absent)";
  if (H5Aexists(f, name) > 0) {
    const hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    char* s = nullptr;
    if (H5Tis_variable_str(t) > 0 && H5Aread(a, t, &s) >= 0 && s) {
      value = s;
      H5free_memory(s);
    }
    H5Tclose(t);
    H5Aclose(a);
  }
  H5Fclose(f);
  return value;
}

void expect_record(const nlohmann::json& j, const std::string& command_part, const fs::path& input) {
  EXPECT_NE(j.at("command_line").get<std::string>().find(command_part), std::string::npos) << j.dump(2);
  EXPECT_EQ(j.at("code_version"), cairn::version_line());
  EXPECT_EQ(j.at("version"), cairn::version());
  EXPECT_EQ(j.at("git_commit"), cairn::git_commit());
  EXPECT_EQ(j.at("input"), fs::weakly_canonical(input).string());
}

// The catalogue CSVs keep their layout: the first line is the header the writer defines.
void expect_plain_csv(const fs::path& dir) {
  const cairn::Catalogue empty;
  for (const auto& [file, header] : {std::pair<std::string, std::string>{"aggregates.csv", cairn::aggregates_csv(empty)},
                                     {"systems.csv", cairn::systems_csv(empty)},
                                     {"binaries.csv", cairn::binaries_csv(empty)},
                                     {"orbits.csv", cairn::orbits_csv(empty)}}) {
    const std::string text = read_text(dir / file);
    EXPECT_EQ(text.substr(0, text.find('\n') + 1), header) << dir / file;
    EXPECT_EQ(text.find('#'), std::string::npos) << dir / file;
  }
}

// The tiny scene run into `run` (its scene file written beside it in `dir`).
void run_tiny_scene(const fs::path& dir, const fs::path& run) {
  std::ofstream(dir / "tiny.toml") << kTinyScene;
  const auto r = run_cairn("run " + q(dir / "tiny.toml") + " --out " + q(run) + " --progress quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace

TEST(OutputProvenanceE2E, AnalyzeRecordsTheCommandVersionAndInputInEveryCatalogueFolder) {
  const cairn::testing::TempDir tmp("provenance_analyze");
  const fs::path run = tmp.path() / "tiny";
  ASSERT_NO_FATAL_FAILURE(run_tiny_scene(tmp.path(), run));
  auto r = run_cairn("analyze " + q(run) + " --hill-factor 0.9");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // RUN/catalogue: the final catalogue and growth.csv, made from the run folder.
  const fs::path cat = run / "catalogue";
  const auto top = read_json(cat / "provenance.json");
  expect_record(top, " analyze " + run.string() + " --hill-factor 0.9", run);
  EXPECT_EQ(listed(top), files_in(cat, false));
  EXPECT_TRUE(listed(top).count("growth.csv"));
  expect_plain_csv(cat);
  EXPECT_EQ(read_text(cat / "growth.csv").rfind("time_s,step,largest_mass_kg,", 0), 0u);

  // One folder per snapshot, each naming its snapshot; catalogue.h5 says the same.
  std::size_t n_snapshot_folders = 0;
  for (const auto& e : fs::directory_iterator(cat)) {
    if (!e.is_directory()) continue;
    ++n_snapshot_folders;
    const fs::path snapshot = run / (e.path().filename().string() + ".h5");
    ASSERT_TRUE(fs::exists(snapshot)) << snapshot;
    const auto j = read_json(e.path() / "provenance.json");
    expect_record(j, " analyze ", snapshot);
    EXPECT_EQ(listed(j), files_in(e.path(), false)) << e.path();
    const fs::path h5 = e.path() / "catalogue.h5";
    EXPECT_EQ(h5_string_attr(h5, "command_line"), j.at("command_line").get<std::string>());
    EXPECT_EQ(h5_string_attr(h5, "git_commit"), cairn::git_commit());
    EXPECT_EQ(h5_string_attr(h5, "code_version"), cairn::version_line());
    EXPECT_EQ(h5_string_attr(h5, "source"), fs::weakly_canonical(snapshot).string());
  }
  EXPECT_GE(n_snapshot_folders, 3u);

  // One snapshot into --out: the snapshot is the input.
  const fs::path one = tmp.path() / "one";
  r = run_cairn("analyze " + q(run / "snap_000000.h5") + " --out " + q(one));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(one / "provenance.json");
  expect_record(j, " analyze " + (run / "snap_000000.h5").string() + " --out " + one.string(), run / "snap_000000.h5");
  EXPECT_EQ(listed(j), files_in(one, false));
  expect_plain_csv(one);
}

TEST(OutputProvenanceE2E, ReportListsEveryFileItWroteWithTheCommandAndVersion) {
  const cairn::testing::TempDir tmp("provenance_report");
  const fs::path run = tmp.path() / "tiny";
  ASSERT_NO_FATAL_FAILURE(run_tiny_scene(tmp.path(), run));
  ASSERT_EQ(run_cairn("analyze " + q(run)).exit_code, 0);
  const auto r = run_cairn("report " + q(run) + " --gallery-count 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const fs::path report = run / "report";
  const auto j = read_json(report / "provenance.json");
  expect_record(j, " report " + run.string() + " --gallery-count 1", run);
  EXPECT_EQ(listed(j), files_in(report, true)) << "provenance.json must list exactly the files of report/";
  EXPECT_TRUE(listed(j).count("report.html"));
  EXPECT_TRUE(listed(j).count("tables/table2_planetesimals_per_cloud.csv"));
  // report.md says the same in words.
  const std::string md = read_text(report / "report.md");
  EXPECT_NE(md.find("Written by `" + j.at("command_line").get<std::string>() + "` with " + cairn::version_line()),
            std::string::npos)
      << md.substr(0, 600);
  // Column layouts unchanged: table 2's header is the first line.
  EXPECT_EQ(read_text(report / "tables" / "table2_planetesimals_per_cloud.csv")
                .rfind("suite,f,eps,mu,N_p_mean,N_p_3sigma_se,n_runs,eps_t,mu_r,mu_t\n", 0),
            0u);
  // Each picture names its command and the version in its PNG text chunks.
  const fs::path png = report / "figures" / "fig_growth_largest.png";
  if (fs::exists(png)) {
    const std::string bytes = read_text(png);
    EXPECT_NE(bytes.find(std::string("Source") + '\0' + j.at("command_line").get<std::string>()), std::string::npos);
    EXPECT_NE(bytes.find(std::string("Software") + '\0' + cairn::version_line()), std::string::npos);
  }
}
