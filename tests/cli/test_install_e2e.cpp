// `cmake --install` into a scratch prefix, then the installed cairn used from another
// folder without CAIRN_HOME: it runs a tiny scene, and `cairn report` reads the installed
// share/cairn/data/paper (a marked value proves which copy it read); find_package(Cairn)
// builds and links a program against the installed libraries.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::TempDir;

namespace {

using cairn::testing::shell_quoted;

// Runs `cmd` (written to LOG.sh) in a shell with CAIRN_HOME unset; output to `log`.
int sh(const std::string& cmd, const fs::path& log) {
  const fs::path script = log.string() + ".sh";
  std::ofstream(script) << cmd << "\n";
  const std::string full = "env -u CAIRN_HOME sh " + shell_quoted(script) + " >" + shell_quoted(log) + " 2>&1";
  const int status = std::system(full.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool cmake_on_path() { return std::system("command -v cmake >/dev/null 2>&1") == 0; }

// build/release/cli/cairn -> build/release
fs::path build_dir() { return fs::path(CAIRN_BINARY).parent_path().parent_path(); }

// Installs into dir/prefix; returns the prefix (fails the test on error).
fs::path install_into(const fs::path& dir) {
  const fs::path prefix = dir / "prefix";
  // The "cairn" component: what the cairn target needs (not the Python module, built separately).
  const int rc = sh("cmake --install " + shell_quoted(build_dir()) + " --prefix " + shell_quoted(prefix) + " --component cairn",
                    dir / "install.log");
  EXPECT_EQ(rc, 0) << read_text(dir / "install.log");
  return prefix;
}

}  // namespace

TEST(InstallE2E, InstalledCairnRunsAndReportsFromAnotherFolderWithoutCairnHome) {
  if (!cmake_on_path()) GTEST_SKIP() << "cmake is not on PATH: the install test is skipped";
  const TempDir tmp("install_e2e");
  const fs::path prefix = install_into(tmp.path());
  const fs::path cairn = prefix / "bin" / "cairn";
  ASSERT_TRUE(fs::exists(cairn));
  for (const char* f : {"share/cairn/data/paper/headline_numbers.csv", "share/cairn/data/scenes/small.toml",
                        "share/cairn/data/suites/demo.toml", "share/cairn/scripts/plot_figures.py",
                        "include/cairn/core/scene.hpp", "include/cairn/core/formats/ss.hpp",
                        "include/cairn/analysis/catalogue.hpp", "lib/cmake/Cairn/CairnConfig.cmake",
                        "lib/cmake/Cairn/CairnTargets.cmake", "lib/libcairn_core.a", "lib/libcairn_stats.a"})
    EXPECT_TRUE(fs::exists(prefix / f)) << f;

  // Mark the installed copy of the published values: the report must quote the mark.
  const fs::path headline = prefix / "share/cairn/data/paper/headline_numbers.csv";
  std::string text = read_text(headline);
  const auto at = text.find("particles_per_cloud,100000,");
  ASSERT_NE(at, std::string::npos) << "data/paper/headline_numbers.csv changed; update this test";
  text.replace(at, std::string("particles_per_cloud,100000,").size(), "particles_per_cloud,123457,");
  std::ofstream(headline, std::ios::binary | std::ios::trunc) << text;

  const fs::path work = tmp.path() / "elsewhere";
  fs::create_directories(work);
  std::ofstream(work / "tiny.toml") << cairn::testing::kTinyScene;
  const std::string c = shell_quoted(cairn);
  const int rc = sh("cd " + shell_quoted(work) + " && " + c + " run tiny.toml --out suite/runs/tiny --progress quiet && " + c +
                        " analyze suite/runs/tiny && " + c + " report suite --no-plots",
                    tmp.path() / "run.log");
  ASSERT_EQ(rc, 0) << read_text(tmp.path() / "run.log");
  EXPECT_TRUE(fs::exists(work / "suite/runs/tiny/catalogue/aggregates.csv"));
  const std::string report = read_text(work / "suite/report/report.md");
  EXPECT_NE(report.find("N = 123457"), std::string::npos)
      << "report.md does not quote the installed share/cairn/data/paper:\n" << report.substr(0, 2000);
}

TEST(InstallE2E, FindPackageCairnBuildsAProgramAgainstTheInstalledLibraries) {
  if (!cmake_on_path()) GTEST_SKIP() << "cmake is not on PATH: the install test is skipped";
  const TempDir tmp("install_pkg_e2e");
  const fs::path prefix = install_into(tmp.path());
  const fs::path src = tmp.path() / "consumer";
  fs::create_directories(src);
  std::ofstream(src / "CMakeLists.txt") << "cmake_minimum_required(VERSION 3.25)\nproject(consumer CXX)\n"
                                           "set(CMAKE_CXX_STANDARD 20)\nfind_package(Cairn 0.1 REQUIRED)\n"
                                           "add_executable(consumer main.cpp)\n"
                                           "target_link_libraries(consumer PRIVATE cairn::core)\n";
  // Parses a scene through the installed library: the parsed value proves the link.
  std::ofstream(src / "main.cpp") << "#include <cstdio>\n#include \"core/scene.hpp\"\n#include \"core/version.hpp\"\n"
                                     "int main() {\n  const cairn::Scene s = cairn::parse_scene_text(\n"
                                     "      \"[run]\\nt_end_s = 42.5\\ndt_s = 1.0\\n[cloud]\\n\", \"inline\");\n"
                                     "  std::printf(\"t_end_s=%g %s\\n\", s.run.t_end_s, cairn::version_line().c_str());\n}\n";
  const fs::path build = tmp.path() / "consumer-build";
  const int rc = sh("cmake -S " + shell_quoted(src) + " -B " + shell_quoted(build) + " -DCMAKE_PREFIX_PATH=" + shell_quoted(prefix) +
                        " -DCMAKE_BUILD_TYPE=Release && cmake --build " + shell_quoted(build) + " -j1 && " +
                        shell_quoted(build / "consumer"),
                    tmp.path() / "consumer.log");
  const std::string log = read_text(tmp.path() / "consumer.log");
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("t_end_s=42.5 cairn "), std::string::npos) << log;
}
