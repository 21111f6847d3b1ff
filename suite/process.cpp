#include "suite/process.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <set>

#include <fcntl.h>
#include <pthread.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/error.hpp"

extern char** environ;

namespace cairn::suite {

namespace {

// The children of run_process that are running, and the stop signal to pass on to
// them (0 when none was received).
struct LiveChildren {
  std::mutex mutex;
  std::set<pid_t> pids;
  int forward_signal = 0;
};
LiveChildren& live_children() {
  static LiveChildren c;
  return c;
}

void add_child(pid_t pid) {
  auto& c = live_children();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.pids.insert(pid);
  if (c.forward_signal != 0) ::kill(pid, c.forward_signal);  // started after the signal
}

void remove_child(pid_t pid) {
  auto& c = live_children();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.pids.erase(pid);
}

// SIGINT and SIGTERM are passed on as they are; SIGHUP as SIGTERM, the stop every
// `cairn run` answers with a final snapshot.
void forward_to_children(int received) {
  const int sig = received == SIGHUP ? SIGTERM : received;
  auto& c = live_children();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.forward_signal = sig;
  for (pid_t pid : c.pids) ::kill(pid, sig);
}

sigset_t stop_signal_set() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGHUP);  // a closed terminal or ssh session
  return s;
}

}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& log_path,
                          const std::vector<std::string>& extra_environment) {
  ProcessResult result;
  if (argv.empty()) {
    result.error = "no program given";
    return result;
  }
  std::vector<std::string> env_strings;
  std::set<std::string> overridden;
  for (const auto& e : extra_environment) overridden.insert(e.substr(0, e.find('=')));
  for (char** e = environ; e && *e; ++e) {
    const std::string entry(*e);
    if (!overridden.count(entry.substr(0, entry.find('=')))) env_strings.push_back(entry);
  }
  env_strings.insert(env_strings.end(), extra_environment.begin(), extra_environment.end());
  std::vector<char*> envp, args;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_copy = argv;
  for (auto& s : argv_copy) args.push_back(s.data());
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  // The parent may block the stop signals (ForwardStopSignals); the child must not.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none, stop = stop_signal_set();
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setsigdefault(&attributes, &stop);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &actions, &attributes, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (rc != 0) {
    result.error = "cannot start " + argv[0] + ": " + std::strerror(rc);
    return result;
  }
  add_child(pid);  // a signal forwarded since the spawn is sent to it here
  result.started = true;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      remove_child(pid);
      result.error = std::string("waitpid failed: ") + std::strerror(errno);
      return result;
    }
  }
  remove_child(pid);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) result.exit_code = 128 + WTERMSIG(status);
  return result;
}

ForwardStopSignals::ForwardStopSignals() {
  {
    auto& c = live_children();
    std::lock_guard<std::mutex> lock(c.mutex);
    c.forward_signal = 0;
  }
  const sigset_t stop = stop_signal_set();
  pthread_sigmask(SIG_BLOCK, &stop, &old_mask_);
  // The watcher takes the blocked signals synchronously (sigtimedwait), so nothing
  // runs in a signal handler; it polls done_ to end with its owner.
  watcher_ = std::thread([this, stop] {
    const timespec poll{0, 100'000'000};
    while (!done_.load()) {
      const int sig = sigtimedwait(&stop, nullptr, &poll);
      if (sig <= 0) continue;
      int expected = 0;
      received_.compare_exchange_strong(expected, sig);
      forward_to_children(sig);
    }
  });
}

ForwardStopSignals::~ForwardStopSignals() {
  done_.store(true);
  watcher_.join();
  {
    auto& c = live_children();
    std::lock_guard<std::mutex> lock(c.mutex);
    c.forward_signal = 0;
  }
  pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
}

std::string current_executable_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the running executable (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string find_cairn_resource(const std::string& relative_path) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* home = std::getenv("CAIRN_HOME")) roots.emplace_back(home);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    roots.push_back(exe.parent_path() / "..");
    roots.push_back(exe.parent_path() / ".." / "..");
    roots.push_back(exe.parent_path() / ".." / "share" / "cairn");
  }
  roots.emplace_back(CAIRN_SOURCE_DIR);  // the source tree, absolute (from CMake; __FILE__ is relative under ccache)
  for (const auto& root : roots) {
    const fs::path p = root / relative_path;
    if (fs::exists(p, ec)) return fs::weakly_canonical(p, ec).string();
  }
  return "";
}

}  // namespace cairn::suite
