#include "suite/suite_runner.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "integrator/simulation.hpp"

namespace cairn::suite {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFailureFile = "failed.txt";

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string last_non_empty_line(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    // A progress line that overwrites itself keeps only its last state.
    if (const auto cr = line.rfind('\r'); cr != std::string::npos) line = line.substr(cr + 1);
    if (!line.empty()) last = line;
  }
  return last;
}

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g s", s);
  return b;
}

}  // namespace

RunStage run_stage(const std::string& run_dir) {
  const fs::path dir(run_dir);
  const fs::path cat = dir / "catalogue";
  if (fs::exists(cat / "aggregates.csv") && fs::exists(cat / "systems.csv") && fs::exists(cat / "binaries.csv"))
    return RunStage::analysed;
  return list_run_snapshots(run_dir).empty() ? RunStage::fresh : RunStage::started;
}

std::string run_directory(const std::string& suite_directory, const std::string& run_name) {
  return (fs::path(suite_directory) / "runs" / run_name).string();
}

void write_suite_record(const stats::Suite& suite, const std::vector<stats::SuiteRun>& all_runs,
                        const std::string& suite_directory) {
  const fs::path root(suite_directory);
  fs::create_directories(root);
  write_text_file_atomically((root / "suite.toml").string(), suite.source_text);
  std::string list;
  for (const auto& r : all_runs) list += r.name + "\n";
  write_text_file_atomically((root / "runs.txt").string(), list);
}

void lay_out_suite_folder(const stats::Suite& suite, const std::vector<stats::SuiteRun>& all_runs,
                          const std::vector<stats::SuiteRun>& runs, const std::string& suite_directory) {
  write_suite_record(suite, all_runs, suite_directory);
  for (const stats::SuiteRun& run : runs) {
    const fs::path dir = run_directory(suite_directory, run.name);
    fs::create_directories(dir);
    // `cairn run` rewrites scene.toml as it ran it, so the suite's own text is kept in
    // suite_scene.toml and compared there.
    const fs::path ours = dir / "suite_scene.toml";
    if (run_stage(dir.string()) != RunStage::fresh) {
      if (fs::exists(ours) && read_text(ours) != run.scene_text)
        throw FileError(ours.string(), "run " + run.name,
                        "this run was started from a different scene than the suite now gives; use a new --out "
                        "folder (or delete the run folder to redo it)");
      continue;
    }
    write_text_file_atomically(ours.string(), run.scene_text);
    write_text_file_atomically((dir / "scene.toml").string(), run.scene_text);
  }
}

std::vector<std::string> read_run_list(const std::string& suite_directory) {
  const fs::path p = fs::path(suite_directory) / "runs.txt";
  const fs::path runs = fs::path(suite_directory) / "runs";
  if (!fs::exists(p) && fs::is_directory(runs)) {
    // A suite folder laid out before runs.txt was written: its run folders, by name.
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(runs))
      if (e.is_directory()) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    if (!names.empty()) return names;
  }
  if (!fs::exists(p))
    throw FileError(p.string(), "", "no run list: is " + suite_directory +
                                        " a suite folder (written by cairn suite --out or --emit-slurm)?");
  std::istringstream in(read_text(p));
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) names.push_back(line);
  if (names.empty()) throw FileError(p.string(), "", "the run list is empty");
  return names;
}

void record_run_failure(const std::string& run_dir, const std::string& what, const std::string& log_path) {
  fs::create_directories(run_dir);
  write_text_file_atomically((fs::path(run_dir) / kFailureFile).string(), what + "\n" + log_path + "\n");
}

void clear_run_failure(const std::string& run_dir) {
  std::error_code ec;
  fs::remove(fs::path(run_dir) / kFailureFile, ec);
}

const char* run_state_name(RunState s) {
  switch (s) {
    case RunState::not_started: return "not started";
    case RunState::running: return "running";
    case RunState::finished: return "finished";
    case RunState::failed: return "failed";
  }
  return "?";
}

RunStatus run_status(const std::string& suite_directory, const std::string& run_name) {
  RunStatus st;
  st.name = run_name;
  const fs::path dir = run_directory(suite_directory, run_name);
  const RunStage stage = run_stage(dir.string());
  if (stage == RunStage::analysed) {
    st.state = RunState::finished;
    return st;
  }
  if (fs::exists(dir / "scene.toml")) {
    try {
      st.t_end_s = parse_scene_file((dir / "scene.toml").string()).run.t_end_s;
    } catch (const Error&) {
      // A broken scene shows as an unknown t_end; `cairn run` names the fault.
    }
  }
  const auto snaps = list_run_snapshots(dir.string());
  for (auto it = snaps.rbegin(); it != snaps.rend() && !st.time_s; ++it) {
    try {
      st.time_s = read_snapshot(it->second).time_s;
    } catch (const Error&) {
      // A partial snapshot (the run was killed while writing): the previous one counts.
    }
  }
  if (fs::exists(dir / kFailureFile)) {
    st.state = RunState::failed;
    std::istringstream in(read_text(dir / kFailureFile));
    std::string log_path;
    std::getline(in, st.failure);
    std::getline(in, log_path);
    if (!log_path.empty()) st.log_last_line = last_non_empty_line(read_text(log_path));
    return st;
  }
  st.state = stage == RunStage::started ? RunState::running : RunState::not_started;
  return st;
}

std::string format_status(const std::vector<RunStatus>& runs) {
  std::size_t width = 0;
  for (const auto& r : runs) width = std::max(width, r.name.size());
  std::map<RunState, std::size_t> counts;
  std::ostringstream out;
  for (const auto& r : runs) {
    ++counts[r.state];
    out << r.name << std::string(width - r.name.size() + 2, ' ') << run_state_name(r.state);
    const auto at = [&] {
      if (!r.time_s) return std::string();
      std::string s = " at t = " + seconds_text(*r.time_s);
      if (r.t_end_s) {
        char pct[32];
        std::snprintf(pct, sizeof pct, " (%.0f %%)", 100.0 * *r.time_s / *r.t_end_s);
        s += " of " + seconds_text(*r.t_end_s) + pct;
      }
      return s;
    };
    if (r.state == RunState::running) out << at();
    if (r.state == RunState::failed) {
      out << ": " << r.failure << at();
      if (!r.log_last_line.empty()) out << "; log: " << r.log_last_line;
    }
    out << "\n";
  }
  out << runs.size() << " runs: " << counts[RunState::finished] << " finished, " << counts[RunState::running]
      << " running, " << counts[RunState::failed] << " failed, " << counts[RunState::not_started]
      << " not started\n";
  return out.str();
}

}  // namespace cairn::suite
