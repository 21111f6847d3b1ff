#pragma once
// Runs the cairn binary (CAIRN_BINARY, set by tests/CMakeLists.txt) as a user
// would, and captures its standard output, standard error and exit code.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testing/text_file.hpp"

extern char** environ;

namespace cairn::testing {

struct CommandResult {
  int exit_code = -1;  // -1: the command did not exit normally
  std::string out;     // standard output
  std::string err;     // standard error
};

// Runs `command` in the shell and appends its standard output to `out`; the exit code,
// -1 when it did not exit normally or could not be started.
inline int run_shell(const std::string& command, std::string& out) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// `args` is appended to the binary's path as shell words (quote paths with spaces).
inline CommandResult run_cairn(const std::string& args) {
  static std::atomic<int> counter{0};
  const std::string err_file = (std::filesystem::temp_directory_path() /
                                ("cairn_test_err_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                                   .string();
  CommandResult r;
  r.exit_code = run_shell(std::string(CAIRN_BINARY) + " " + args + " 2>" + err_file, r.out);
  r.err = read_text(err_file);
  std::remove(err_file.c_str());
  return r;
}

// Starts the binary without waiting (for tests that signal it); returns its pid, -1 when it
// could not be started. Standard output goes to `out_file`; standard error to `err_file`, or
// to the same file as standard output when `err_file` is empty.
inline pid_t spawn_cairn(const std::vector<std::string>& args, const std::filesystem::path& out_file,
                         const std::filesystem::path& err_file = {}) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (err_file.empty())
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  else
    posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all = {CAIRN_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, CAIRN_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Waits for a spawned process; its exit code, -1 when it did not exit normally (or was not ours).
inline int wait_exit_code(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Polls `done` every 20 ms until it holds (true) or `timeout_s` has passed (false).
inline bool wait_until(const std::function<bool()>& done, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!done()) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

inline bool wait_for_file(const std::filesystem::path& p, double timeout_s) {
  return wait_until([&] { return std::filesystem::exists(p); }, timeout_s);
}

}  // namespace cairn::testing
