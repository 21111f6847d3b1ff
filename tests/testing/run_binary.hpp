#pragma once
// Runs the cairn binary (CAIRN_BINARY, set by tests/CMakeLists.txt) as a user
// would, and captures its standard output, standard error and exit code.
#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace cairn::testing {

struct CommandResult {
  int exit_code = -1;  // -1: the command did not exit normally
  std::string out;     // standard output
  std::string err;     // standard error
};

// `args` is appended to the binary's path as shell words (quote paths with spaces).
inline CommandResult run_cairn(const std::string& args) {
  static std::atomic<int> counter{0};
  const std::string err_file = (std::filesystem::temp_directory_path() /
                                ("cairn_test_err_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                                   .string();
  const std::string cmd = std::string(CAIRN_BINARY) + " " + args + " 2>" + err_file;
  CommandResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (FILE* f = std::fopen(err_file.c_str(), "r")) {
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) r.err.append(buf.data(), n);
    std::fclose(f);
  }
  std::remove(err_file.c_str());
  return r;
}

}  // namespace cairn::testing
