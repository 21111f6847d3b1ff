// End to end: `cairn convert` between foreign formats and Cairn HDF5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "core/formats.hpp"
#include "core/snapshot.hpp"
#include "format_checks.hpp"
#include "format_fixtures.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;
using namespace cairn::fixtures;

namespace {

class Convert : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // Runs `cairn ARGS`; returns the exit status, keeps stderr in err_.
  int cairn(const std::string& args) {
    const ::cairn::testing::CommandResult r = ::cairn::testing::run_cairn(args);
    err_ = r.err;
    return r.exit_code;
  }
  ::cairn::testing::TempDir tmp_{"convert"};
  const fs::path dir_ = tmp_.path();
  std::string err_;
};

std::vector<SsRecord> records() {
  return {{1.234e-12, 3.3e-9, {0.1, -0.2, 0.3}, {1e-3, 2e-3, -3e-3}, {10.0, -20.0, 30.0}, 3, 0},
          {2.5e-12, 4.4e-9, {-1.0 / 3.0, 2.0 / 7.0, 1e-5}, {4e-3, -5e-3, 6e-3}, {0.5, 0.25, -0.125}, 8, 1}};
}

}  // namespace

TEST_F(Convert, SsToCairnAndBack) {
  save(path("ss.000100"), ss_standard(Endian::big, 0.5, records()));
  ASSERT_EQ(cairn("convert " + path("ss.000100") + " " + path("run.h5")), 0) << err_;
  const Snapshot h5 = read_snapshot(path("run.h5"));
  const LoadedSnapshot ss = load_snapshot_any(path("ss.000100"));
  expect_same_particles(h5.particles, ss.snapshot.particles);
  EXPECT_EQ(h5.time_s, ss.snapshot.time_s);
  EXPECT_EQ(h5.step, 100u);
  ASSERT_EQ(cairn("convert " + path("run.h5") + " " + path("back.ss")), 0) << err_;  // Cairn -> ss by default
  const LoadedSnapshot back = load_snapshot_any(path("back.ss"));
  EXPECT_EQ(back.format, "pkdgrav-ss");
  expect_same_particles(back.snapshot.particles, h5.particles);
  ASSERT_EQ(cairn("convert " + path("run.h5") + " " + path("le.ss") + " --byte-order little"), 0) << err_;
  EXPECT_EQ(load_snapshot_any(path("le.ss")).variant, "standard-le");
}

TEST_F(Convert, PointMassesNeedARadiusForCairnFiles) {
  save(path("sa.bin"), point_mass_archive());
  EXPECT_NE(cairn("convert " + path("sa.bin") + " " + path("pm.h5")), 0);
  EXPECT_NE(err_.find("--point-mass-radius-m"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(path("pm.h5")));
  ASSERT_EQ(cairn("convert " + path("sa.bin") + " " + path("pm.h5") + " --point-mass-radius-m 1000"), 0) << err_;
  const Snapshot s = read_snapshot(path("pm.h5"));
  EXPECT_EQ(s.particles.radius_m, (std::vector<double>{1000.0, 1000.0}));
  ASSERT_EQ(cairn("convert " + path("sa.bin") + " " + path("all") + " --all --point-mass-radius-m 1000"), 0)
      << err_;
  EXPECT_TRUE(fs::exists(path("all/" + snapshot_file_name(0))));
  EXPECT_TRUE(fs::exists(path("all/" + snapshot_file_name(2))));
  EXPECT_EQ(list_snapshot_series(path("all")).size(), 3u);
}

TEST_F(Convert, UnreadableInputFailsWithOneLine) {
  save(path("junk"), std::vector<std::uint8_t>(100, 0x42));
  EXPECT_NE(cairn("convert " + path("junk") + " " + path("out.h5")), 0);
  EXPECT_NE(err_.find("tried: Cairn HDF5"), std::string::npos) << err_;
  EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1) << err_;
  EXPECT_FALSE(fs::exists(path("out.h5")));
}
