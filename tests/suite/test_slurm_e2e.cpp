// A suite on a real one-node Slurm cluster (scripts/slurm-cluster: munged, slurmctld and
// slurmd from Debian's packages): `cairn suite --emit-slurm` with a 1-minute time limit,
// submitted with the emitted submit.sh. One run needs more compute than the limit allows,
// so it is stopped by Slurm's warning signal and requeued at least once; every run must
// still finish, the requeued run's final snapshot must equal bit for bit the same run done
// in one go, the report must cover the 4 runs and every attempt must have its log. The
// cluster is stopped afterwards and must leave no process and no file behind. Skipped
// (one line) when the cluster cannot be started here (no root, no sudo, no packages).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <hdf5.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "integrator/simulation.hpp"
#include "stats/suite.hpp"

namespace fs = std::filesystem;

namespace {

struct Shell {
  int exit_code = -1;
  std::string out;  // standard output and error
};

Shell sh(const std::string& cmd) {
  Shell r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

const std::string kCairn = CAIRN_BINARY;
const fs::path kClusterScript = fs::path(CAIRN_SOURCE_DIR) / "scripts" / "slurm-cluster";

// The base scene of every run: 200 particles, a collapse with contacts. `prefix` is ""
// for a scene file, "base." for a suite's base scene.
std::string base_scene(double t_end_s, const std::string& prefix) {
  char t_end[64];
  std::snprintf(t_end, sizeof t_end, "%.17g", t_end_s);
  return "[" + prefix + "run]\nt_end_s = " + t_end + "\ndt_s = \"auto\"\noutput_every_s = 2.0e5\n" +
         "[" + prefix + "cloud]\nn_particles = 200\nmass_kg = 4.19e18\nparticle_density_kg_m3 = 1000.0\n" +
         "a_sun_au = 1.0\nradius_over_rhill = 0.3\nf_rotation = 0.4\n" +
         "[" + prefix + "gravity]\ntheta = 0.5\n" +
         "[" + prefix + "contacts]\nk_n = 1.0e12\neps_n = 0.5\neps_t = 1.0\nsteps_per_collision = 10\n";
}

// Stops the cluster however the test ends.
struct ClusterGuard {
  std::string down_command;
  ~ClusterGuard() {
    if (!down_command.empty()) std::system((down_command + " >/dev/null 2>&1").c_str());
  }
};

// Every dataset of an HDF5 file, by path, as raw bytes of its stored type.
void collect(hid_t file, const std::string& group, std::map<std::string, std::string>& out) {
  H5G_info_t info{};
  const hid_t g = H5Gopen2(file, group.c_str(), H5P_DEFAULT);
  if (g < 0) return;
  H5Gget_info(g, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[512];
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    const std::string path = (group == "/" ? "/" : group + "/") + name;
    H5O_info_t oi{};
    H5Oget_info_by_name2(file, path.c_str(), &oi, H5O_INFO_BASIC, H5P_DEFAULT);
    if (oi.type == H5O_TYPE_GROUP) {
      collect(file, path, out);
    } else if (oi.type == H5O_TYPE_DATASET) {
      const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
      const hid_t t = H5Dget_type(d);
      const hid_t s = H5Dget_space(d);
      const hssize_t n = H5Sget_simple_extent_npoints(s);
      std::string bytes(static_cast<std::size_t>(n) * H5Tget_size(t), '\0');
      if (n > 0) H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
      out[path] = bytes;
      H5Sclose(s);
      H5Tclose(t);
      H5Dclose(d);
    }
  }
  H5Gclose(g);
}

std::map<std::string, std::string> datasets(const std::string& path) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << path;
  if (f < 0) return out;
  collect(f, "/", out);
  H5Fclose(f);
  return out;
}

// CPU time (user + system) of the children waited for so far.
double children_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  const auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

std::vector<std::string> pids_in(const fs::path& run_dir) {
  std::vector<std::string> pids;
  for (const char* d : {"munged", "slurmctld", "slurmd"}) {
    const std::string p = slurp(run_dir / (std::string(d) + ".pid"));
    if (!p.empty()) pids.push_back(p.substr(0, p.find_first_of(" \n")));
  }
  return pids;
}

// Processes whose command line or environment names `needle`.
std::vector<std::string> processes_naming(const std::string& needle) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid == std::to_string(::getpid())) continue;
    const std::string cmdline = slurp(e.path() / "cmdline");
    std::string environ_text = slurp(e.path() / "environ");
    if (cmdline.find(needle) != std::string::npos || environ_text.find(needle) != std::string::npos)
      found.push_back(pid + ": " + cmdline);
  }
  return found;
}

}  // namespace

TEST(SlurmEndToEnd, RequeuedRunsResumeExactlyAndTheReportWaitsForEveryRun) {
  const fs::path tmp = fs::temp_directory_path() / ("cairn_slurm_e2e_" + std::to_string(::getpid()));
  const fs::path cluster_dir = fs::temp_directory_path() / ("cairn-slurm-test-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const std::string cluster = "CAIRN_SLURM_DIR=" + q(cluster_dir) + " " + q(kClusterScript);
  const Shell up = sh(cluster + " up");
  if (up.exit_code == 2) {
    fs::remove_all(tmp);
    GTEST_SKIP() << "Slurm tests skipped: the one-node cluster cannot be started here: " << up.out;
  }
  ClusterGuard guard{cluster + " down"};
  ASSERT_EQ(up.exit_code, 0) << up.out;
  const std::string conf = "SLURM_CONF=" + q(cluster_dir / "etc" / "slurm.conf") + " ";
  const std::vector<std::string> daemon_pids = pids_in(cluster_dir / "run");
  EXPECT_EQ(daemon_pids.size(), 3u);

  // Calibration: how much simulated time this machine does per CPU second, so that the
  // long run needs about 30 CPU seconds wherever the test runs (more in fact: the late
  // phase of the collapse costs more per step than the calibrated first 1e6 s). CPU time,
  // not wall time: it does not depend on the load, and a single-threaded run's wall time is
  // at least its CPU time. slurmctld checks time limits every 30 s and sends the warning at
  // the first check at which fewer than --signal-before + 30 s remain: with a 1-minute limit
  // and --signal-before 40, that is the first check of the attempt, within 30 s of its
  // start. So the long run cannot finish in its first attempt and is requeued at least once
  // on any machine and under any load (load makes it slower, never faster).
  fs::create_directories(tmp / "calibration");
  std::ofstream(tmp / "calibration.toml") << base_scene(1.0e6, "");
  const double cpu_before_s = children_cpu_s();
  const Shell cal = sh("OMP_NUM_THREADS=1 '" + kCairn + "' run " + q(tmp / "calibration.toml") + " --out " +
                       q(tmp / "calibration") + " --progress quiet");
  ASSERT_EQ(cal.exit_code, 0) << cal.out;
  const double cpu_s = children_cpu_s() - cpu_before_s;
  ASSERT_GT(cpu_s, 0.0);
  const double long_t_end_s = std::max(2.0e6, std::round(30.0 * 1.0e6 / cpu_s / 1.0e5) * 1.0e5);
  char t_end_text[64];
  std::snprintf(t_end_text, sizeof t_end_text, "%.17g", long_t_end_s);

  // The suite: 3 short runs (suite 1) and one long run (suite 2).
  const std::string suite_text = "name = \"slurm-e2e\"\nseed_base = 11\n" + base_scene(2.0e5, "base.") +
                                 "[[group]]\nsuite = \"1\"\nruns_per_point = 3\n"
                                 "[[group]]\nsuite = \"2\"\nset = { run = { t_end_s = " +
                                 t_end_text + " } }\n";
  std::ofstream(tmp / "suite.toml") << suite_text;
  const fs::path out = tmp / "out";
  const Shell emit = sh("'" + kCairn + "' suite " + q(tmp / "suite.toml") + " --out " + q(out) +
                        " --emit-slurm --time 1 --signal-before 40");
  ASSERT_EQ(emit.exit_code, 0) << emit.out;
  EXPECT_FALSE(fs::exists(out / "runs")) << "--emit-slurm must not lay out run folders";
  const Shell submit = sh(conf + "bash " + q(out / "slurm" / "submit.sh"));
  ASSERT_EQ(submit.exit_code, 0) << submit.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(submit.out, m, std::regex("run array ([0-9]+) and report job ([0-9]+)"))) << submit.out;
  const std::string array_id = m[1], report_id = m[2];

  // The same long run in one go, here, meanwhile.
  const auto suite = cairn::stats::parse_suite_text(suite_text, "suite.toml", tmp.string());
  const auto runs = cairn::stats::expand_suite(suite);
  ASSERT_EQ(runs.size(), 4u);
  const std::string long_name = runs[3].name;
  std::ofstream(tmp / "long.toml") << runs[3].scene_text;
  auto reference = std::async(std::launch::async, [&] {
    return sh("OMP_NUM_THREADS=1 '" + kCairn + "' run " + q(tmp / "long.toml") + " --out " + q(tmp / "one_go") +
              " --progress quiet");
  });

  // Wait for the queue to drain. Slurm holds a requeued job for a fixed 2 minutes before
  // it may start again; the test lets it start 3 s later (scontrol update StartTime=now+3),
  // which changes nothing but the wait. Not at once: slurmd refuses a job whose new
  // credential is from the same second as its requeue ("Killing non-startable batch JobId=1:
  // Job credential revoked" in slurmctld.log, then the task ends with exit 1 and never
  // resumes), the 2-minute hold is there to avoid that. A task being requeued is missing from squeue for a
  // moment (and the report job may run then and wait again, see report.sh): the queue counts
  // as drained only when it has stayed empty for 10 polls in a row.
  bool drained = false;
  int empty_polls = 0;
  std::map<std::string, std::chrono::steady_clock::time_point> start_moved;  // job id -> when
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::minutes(8)) {
    const Shell queue = sh(conf + "squeue -h -o '%i %T %r'");
    const bool empty = queue.exit_code == 0 && queue.out.find_first_not_of(" \n") == std::string::npos;
    empty_polls = empty ? empty_polls + 1 : 0;
    if (empty_polls >= 10) {
      drained = true;
      break;
    }
    std::istringstream lines(queue.out);
    for (std::string id, state, reason; lines >> id >> state >> reason;) {
      // Once per hold: a later poll must not push the start back again.
      const auto now = std::chrono::steady_clock::now();
      if (state == "PENDING" && reason == "BeginTime" &&
          (!start_moved.count(id) || now - start_moved[id] > std::chrono::seconds(10))) {
        sh(conf + "scontrol update JobId=" + id + " StartTime=now+3");
        start_moved[id] = now;
      }
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  EXPECT_TRUE(drained) << sh(conf + "squeue").out;
  const Shell one_go = reference.get();
  EXPECT_EQ(one_go.exit_code, 0) << one_go.out;

  // Every run finished.
  const Shell status = sh("'" + kCairn + "' suite " + q(out) + " --status --check");
  EXPECT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("4 runs: 4 finished"), std::string::npos) << status.out;

  // Per-attempt logs: task a of array A logs to run_A_a.log (one line per attempt and its
  // outcome) and each attempt k to run_A_a_attempt<k>.log; every attempt but the last was
  // requeued.
  const fs::path logs = out / "slurm" / "logs";
  std::size_t long_attempts = 0;
  for (std::size_t a = 0; a < runs.size(); ++a) {
    const std::string stem = "run_" + array_id + "_" + std::to_string(a);
    const std::string task_log = slurp(logs / (stem + ".log"));
    ASSERT_FALSE(task_log.empty()) << stem;
    std::size_t attempts = 0, requeued = 0;
    for (std::size_t p = task_log.find(": attempt "); p != std::string::npos; p = task_log.find(": attempt ", p + 1))
      ++attempts;
    for (std::size_t p = task_log.find("requeued"); p != std::string::npos; p = task_log.find("requeued", p + 1))
      ++requeued;
    EXPECT_GE(attempts, 1u) << task_log;
    EXPECT_EQ(requeued, attempts - 1) << task_log;
    EXPECT_NE(task_log.find(runs[a].name + ": finished"), std::string::npos) << task_log;
    for (std::size_t k = 0; k < attempts; ++k) {
      const fs::path attempt_log = logs / (stem + "_attempt" + std::to_string(k) + ".log");
      EXPECT_TRUE(fs::exists(attempt_log)) << attempt_log;
      EXPECT_NE(slurp(attempt_log).find(runs[a].name), std::string::npos) << attempt_log;
    }
    EXPECT_FALSE(fs::exists(logs / (stem + "_attempt" + std::to_string(attempts) + ".log")));
    if (a == 3) long_attempts = attempts;
  }
  EXPECT_GE(long_attempts, 2u) << "the long run was never requeued";
  EXPECT_TRUE(fs::exists(logs / ("report_" + report_id + ".log")));

  // The requeued run's final snapshot equals the one-go run's, dataset for dataset.
  const auto snaps = cairn::list_run_snapshots((out / "runs" / long_name).string());
  const auto ref_snaps = cairn::list_run_snapshots((tmp / "one_go").string());
  ASSERT_FALSE(snaps.empty());
  ASSERT_FALSE(ref_snaps.empty());
  EXPECT_EQ(snaps.back().first, ref_snaps.back().first);
  const auto got = datasets(snaps.back().second);
  const auto want = datasets(ref_snaps.back().second);
  EXPECT_GE(want.size(), 6u);  // /particles/{id,mass,radius,position,velocity,spin} at least
  EXPECT_EQ(got.size(), want.size());
  for (const auto& [path, bytes] : want) {
    ASSERT_TRUE(got.count(path)) << path;
    EXPECT_TRUE(got.at(path) == bytes) << path << " differs";
  }

  // The report covers the 4 runs.
  EXPECT_TRUE(fs::exists(out / "report" / "report.md"));
  const std::string runs_csv = slurp(out / "report" / "tables" / "runs.csv");
  for (const auto& r : runs) EXPECT_NE(runs_csv.find(r.name), std::string::npos) << r.name << "\n" << runs_csv;
  std::size_t rows = 0;
  std::istringstream rl(runs_csv);
  for (std::string line; std::getline(rl, line);)
    if (!line.empty() && line[0] != '#') ++rows;
  EXPECT_EQ(rows, 1u + runs.size()) << runs_csv;  // header + one row per run

  // On failure, what slurmctld said about the jobs (the cluster folder is removed below).
  if (::testing::Test::HasFailure()) {
    std::istringstream log(slurp(cluster_dir / "log" / "slurmctld.log"));
    std::string job_lines;
    for (std::string line; std::getline(log, line);)
      if (line.find("JobId=") != std::string::npos) job_lines += line + "\n";
    ADD_FAILURE() << "slurmctld.log, job lines:\n" << job_lines << "report log:\n"
                  << slurp(logs / ("report_" + report_id + ".log"));
  }

  // Down: no daemon, no job process and no file left.
  const Shell down = sh(cluster + " down");
  guard.down_command.clear();
  EXPECT_EQ(down.exit_code, 0) << down.out;
  EXPECT_FALSE(fs::exists(cluster_dir));
  for (const auto& pid : daemon_pids) EXPECT_FALSE(fs::exists("/proc/" + pid)) << "daemon " << pid << " still runs";
  const auto left = processes_naming(cluster_dir.string());
  EXPECT_TRUE(left.empty()) << left.front();
  const auto left_jobs = processes_naming(out.string());
  EXPECT_TRUE(left_jobs.empty()) << left_jobs.front();

  if (!::testing::Test::HasFailure()) fs::remove_all(tmp);
}
