// Faults around `cairn analyze` (issue 20): a full disk while the catalogue is written
// (a file-size limit, `ulimit -f`, in a child shell) and a truncated snapshot in the
// middle of a run folder.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "analysis/testing_clumps.hpp"
#include "core/hdf5_util.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using testing::read_text;

// k clumps far apart (planetesimals of 13 particles each) and `loose` single particles,
// so that catalogue.h5 (one row per particle) is much larger than the CSV tables (one
// row per planetesimal).
Snapshot make_snapshot(int k, int loose, double t_s) {
  Snapshot s;
  s.time_s = t_s;
  s.step = static_cast<std::uint64_t>(t_s);
  std::uint64_t id = 0;
  for (int j = 0; j < k; ++j)
    testing::add_clump(s.particles, Vec3(1e6 * j, 0, 0), Vec3(0, 1.0 * j, 0), 1000.0, id);
  for (int j = 0; j < loose; ++j)
    s.particles.push_back(id++, testing::sphere_mass(1000.0), 1000.0, Vec3(0, 1e6 * (j + 1), 1e5), Vec3::Zero());
  CloudInfo c;
  c.mass_kg = 2.0 * (13.0 * k + loose) * testing::sphere_mass(1000.0);
  c.radius_m = 1e8;
  c.a_sun_m = units::AU_m;
  s.cloud = c;
  return s;
}

struct Outcome {
  int exit_code = -1;  // -1: killed by a signal (a crash)
  std::string err;
};

// `cairn ARGS` in a shell whose file-size limit is `limit_kib` KiB, SIGXFSZ ignored as a
// tester's shell would (cairn ignores it too), so a write past the limit fails with EFBIG
// as on a full disk.
Outcome run_limited(const std::string& args, int limit_kib, const fs::path& err_file) {
  const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(limit_kib) + "; exec '" +
                          std::string(CAIRN_BINARY) + "' " + args + "\" 2>'" + err_file.string() + "' >/dev/null";
  const int status = std::system(cmd.c_str());
  Outcome o;
  // system() runs /bin/sh: a signal death of cairn shows as 128 + signal from the shell.
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.err = read_text(err_file);
  return o;
}

std::size_t count_lines_starting(const std::string& text, const std::string& prefix) {
  std::size_t n = 0, at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    n += text.compare(at, prefix.size(), prefix) == 0;
    at = end + 1;
  }
  return n;
}

std::vector<std::string> temporaries_in(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// A catalogue.h5 that exists must open and carry its format attribute.
bool catalogue_h5_is_whole(const fs::path& p) {
  h5::QuietErrors quiet;
  const hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  h5::Handle file(f, H5Fclose);
  const auto format = h5::read_attr_string(file.get(), "format");
  return format && *format == "cairn-catalogue";
}

TEST(ReliabilityAnalyze, FullDiskGivesOneLineAndNoBrokenCatalogue) {
  testing::TempDir tmp("rel_analyze_disk");
  const fs::path snap = tmp.path() / "snap.h5";
  write_snapshot(snap.string(), make_snapshot(3, 3000, 100.0));  // catalogue.h5 ~ 3000 x 16 bytes
  ASSERT_LT(fs::file_size(snap), 400u * 1024u);
  // An unlimited run gives the reference sizes.
  const fs::path ref = tmp.path() / "ref";
  const auto ok = testing::run_cairn("analyze '" + snap.string() + "' --out '" + ref.string() + "'");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto h5_size = fs::file_size(ref / "catalogue.h5");
  const auto csv_size = fs::file_size(ref / "aggregates.csv");
  ASSERT_GT(h5_size, 4 * csv_size + 8192) << "the fixture should make catalogue.h5 the large file";

  // Limits from "almost nothing fits" to "the CSVs fit but catalogue.h5 does not" (not 0:
  // the limit applies to the error file too, and the error line must fit).
  for (const int limit_kib : {1, 2, 4, static_cast<int>(h5_size / 1024 / 2), static_cast<int>(h5_size / 1024) - 1}) {
    SCOPED_TRACE("ulimit -f " + std::to_string(limit_kib));
    const fs::path out = tmp.path() / ("out_" + std::to_string(limit_kib));
    const Outcome r = run_limited("analyze '" + snap.string() + "' --out '" + out.string() + "'", limit_kib,
                                  tmp.path() / "err.txt");
    EXPECT_EQ(r.exit_code, 1) << r.err;  // not 0, not 139 (segfault), not 153 (SIGXFSZ)
    EXPECT_EQ(count_lines_starting(r.err, "cairn: "), 1u) << r.err;
    EXPECT_NE(r.err.find("disk full"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << r.err;  // HDF5's own error stack stays silent
    EXPECT_EQ(r.err.find("written"), std::string::npos) << r.err;    // nothing claims success
    EXPECT_FALSE(fs::exists(out / "catalogue.h5")) << "a broken catalogue.h5 was renamed into place";
    EXPECT_FALSE(fs::exists(out / "aggregates.csv")) << "a catalogue folder with tables but no catalogue.h5";
    EXPECT_TRUE(temporaries_in(out).empty()) << temporaries_in(out).front();
  }

  // A catalogue already in place stays as it was when the new one cannot be written.
  const std::string before = read_text(ref / "aggregates.csv");
  write_snapshot(snap.string(), make_snapshot(4, 3000, 200.0));
  const Outcome r = run_limited("analyze '" + snap.string() + "' --out '" + ref.string() + "'",
                                static_cast<int>(h5_size / 1024) - 1, tmp.path() / "err.txt");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(read_text(ref / "aggregates.csv"), before);
  EXPECT_TRUE(catalogue_h5_is_whole(ref / "catalogue.h5"));
  EXPECT_TRUE(temporaries_in(ref).empty()) << temporaries_in(ref).front();
}

TEST(ReliabilityAnalyze, TruncatedSnapshotMidRunIsSkippedWithAWarningNamingIt) {
  testing::TempDir tmp("rel_analyze_trunc");
  const fs::path run = tmp.path() / "run";
  fs::create_directories(run);
  for (int k : {1, 2, 3, 4}) write_snapshot((run / snapshot_file_name(10 * k)).string(), make_snapshot(k + 1, 5, 1000.0 * k));
  // The second snapshot loses its last byte (a crash or a full disk while it was copied).
  const fs::path bad = run / snapshot_file_name(20);
  fs::resize_file(bad, fs::file_size(bad) - 1);

  const auto r = testing::run_cairn("analyze '" + run.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: skipped " + bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1 of 4 snapshots skipped"), std::string::npos) << r.err;
  const fs::path out = run / "catalogue";
  // The final catalogue is the last snapshot's: 5 clumps = 5 planetesimals.
  const auto summary = testing::read_csv_file(out / "summary.csv");
  ASSERT_EQ(summary.rows.size(), 1u);
  EXPECT_EQ(summary.rows[0][summary.col("n_planetesimals")], "5");
  EXPECT_EQ(summary.rows[0][summary.col("time_s")], "4000");
  EXPECT_FALSE(fs::exists(out / "snap_000020"));
  for (const char* stem : {"snap_000010", "snap_000030", "snap_000040"}) EXPECT_TRUE(fs::exists(out / stem / "catalogue.h5")) << stem;
  // growth.csv holds the three readable snapshots, in time order.
  const auto growth = testing::read_csv_file(out / "growth.csv");
  ASSERT_EQ(growth.rows.size(), 3u);
  EXPECT_EQ(growth.rows[0][growth.col("time_s")], "1000");
  EXPECT_EQ(growth.rows[1][growth.col("time_s")], "3000");
  EXPECT_EQ(growth.rows[2][growth.col("time_s")], "4000");

  // A truncated final snapshot: the final catalogue is the last readable one's, and it says so.
  const fs::path last = run / snapshot_file_name(40);
  fs::resize_file(last, fs::file_size(last) / 2);
  const auto r2 = testing::run_cairn("analyze '" + run.string() + "' --out '" + (tmp.path() / "cat2").string() + "'");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_NE(r2.err.find("warning: skipped " + last.string()), std::string::npos) << r2.err;
  EXPECT_NE(r2.err.find("the final catalogue is that of " + (run / snapshot_file_name(30)).string()), std::string::npos)
      << r2.err;
  const auto summary2 = testing::read_csv_file(tmp.path() / "cat2" / "summary.csv");
  EXPECT_EQ(summary2.rows.at(0)[summary2.col("time_s")], "3000");

  // No snapshot readable: an error, not an empty catalogue.
  for (int k : {1, 3}) fs::resize_file(run / snapshot_file_name(10 * k), 100);
  const auto r3 = testing::run_cairn("analyze '" + run.string() + "' --out '" + (tmp.path() / "cat3").string() + "'");
  EXPECT_EQ(r3.exit_code, 1) << r3.err;
  EXPECT_NE(r3.err.find("no snapshot of the run can be read"), std::string::npos) << r3.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "cat3" / "summary.csv"));
}

}  // namespace
}  // namespace cairn
