// Which Python draws the report's pictures: the configured one ($CAIRN_PYTHON, else the
// python3 first on PATH) when it can import matplotlib and numpy, else /usr/bin/python3;
// report.md names the one that drew and why the others could not, or why none could.
// Fake interpreters are shell scripts that exit 1.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;

namespace {


std::string q(const fs::path& p) { return cairn::testing::shell_quoted(p); }
using cairn::testing::kTinyScene;

// `env -u CAIRN_PYTHON ENV cairn ARGS` (ENV: "NAME=value ..."), output to log; the exit code.
int cairn_with(const std::string& env, const std::string& args, const fs::path& log) {
  const std::string cmd = "env -u CAIRN_PYTHON " + env + " '" + CAIRN_BINARY + "' " + args + " >" + q(log) + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path fake_python(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "python3";
  std::ofstream(p) << "#!/bin/sh\necho 'fake python: nothing here' >&2\nexit 1\n";
  fs::permissions(p, fs::perms::owner_all);
  return p;
}

bool system_python_can_draw() {
  const std::string script = std::string(CAIRN_SOURCE_DIR) + "/scripts/plot_figures.py";
  return std::system(("/usr/bin/python3 '" + script + "' --check >/dev/null 2>&1").c_str()) == 0;
}

class ReportPythonE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ofstream(tmp.path() / "tiny.toml") << kTinyScene;
    ASSERT_EQ(cairn_with("", "run " + q(tmp.path() / "tiny.toml") + " --out " + q(run) + " --progress quiet",
                         tmp.path() / "run.log"),
              0)
        << read_text(tmp.path() / "run.log");
    ASSERT_EQ(cairn_with("", "analyze " + q(run), tmp.path() / "analyze.log"), 0) << read_text(tmp.path() / "analyze.log");
  }
  // Reports with `env` and returns report.md (the test fails when the command does).
  std::string report(const std::string& env, const std::string& extra = "") {
    const fs::path log = tmp.path() / "report.log";
    EXPECT_EQ(cairn_with(env, "report " + q(run) + " --no-gallery --no-html " + extra, log), 0) << read_text(log);
    return read_text(run / "report" / "report.md");
  }
  bool drew() const { return fs::exists(run / "report" / "figures" / "fig_growth_largest.png"); }

  cairn::testing::TempDir tmp{"report_python"};
  fs::path run = tmp.path() / "tiny";
};

}  // namespace

TEST_F(ReportPythonE2E, AFailingPython3OnPathGivesWayToTheSystemPython) {
  const fs::path fake = fake_python(tmp.path() / "bin");
  const std::string md = report("PATH=" + (tmp.path() / "bin").string() + ":/usr/bin:/bin");
  EXPECT_NE(md.find("python3 on PATH (`" + fake.string() + "`): `plot_figures.py --check` exited 1: fake python"),
            std::string::npos)
      << md;
  if (system_python_can_draw()) {
    EXPECT_NE(md.find("Pictures drawn by `/usr/bin/python3` (Python "), std::string::npos) << md;
    EXPECT_TRUE(drew());
  } else {
    EXPECT_NE(md.find("**Pictures not drawn:** no Python could draw them"), std::string::npos) << md;
    EXPECT_NE(md.find("`/usr/bin/python3`: "), std::string::npos) << md;
    EXPECT_FALSE(drew());
  }
}

TEST_F(ReportPythonE2E, NoPython3OnPathStillDrawsWithTheSystemPython) {
  fs::create_directories(tmp.path() / "empty");
  const std::string md = report("PATH=" + (tmp.path() / "empty").string());
  EXPECT_NE(md.find("python3 on PATH: none"), std::string::npos) << md;
  if (system_python_can_draw()) {
    EXPECT_NE(md.find("Pictures drawn by `/usr/bin/python3`"), std::string::npos) << md;
    EXPECT_TRUE(drew());
  } else {
    EXPECT_FALSE(drew());
  }
}

TEST_F(ReportPythonE2E, CairnPythonIsTheConfiguredInterpreter) {
  const fs::path fake = fake_python(tmp.path() / "elsewhere");
  const std::string md = report("CAIRN_PYTHON=" + fake.string());
  EXPECT_NE(md.find("$CAIRN_PYTHON (`" + fake.string() + "`): `plot_figures.py --check` exited 1"), std::string::npos)
      << md;
  EXPECT_EQ(md.find("python3 on PATH"), std::string::npos) << "$CAIRN_PYTHON replaces the PATH lookup\n" << md;
  EXPECT_EQ(drew(), system_python_can_draw());
}

// --python is used alone: when it cannot draw, report.md says why and every CSV is still written.
TEST_F(ReportPythonE2E, AnExplicitPythonThatCannotDrawIsNamedAndNothingElseIsTried) {
  const fs::path fake = fake_python(tmp.path() / "mine");
  const std::string md = report("", "--python " + q(fake));
  EXPECT_NE(md.find("**Pictures not drawn:** no Python could draw them: --python (`" + fake.string() +
                    "`): `plot_figures.py --check` exited 1"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("/usr/bin/python3`"), std::string::npos) << md;
  EXPECT_FALSE(drew());
  EXPECT_TRUE(fs::exists(run / "report" / "figures" / "fig_growth_largest.csv"));
  EXPECT_NE(read_text(run / "report" / "plot_log.txt").find("fake python: nothing here"), std::string::npos);
}
