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
#include <sys/prctl.h>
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

// Why the child could not start, sent to the parent through a close-on-exec pipe (nothing
// arrives when the exec succeeds).
struct StartFailure {
  int step = 0;  // kStepExec, kStepLog, kStepDeathSignal
  int error = 0;  // errno
};
constexpr int kStepExec = 1, kStepLog = 2, kStepDeathSignal = 3;

// The child between fork and exec: the parent has other threads, so only async-signal-safe
// calls (no allocation; everything was made before the fork). Never returns.
[[noreturn]] void exec_child(const char* program, char* const* args, char* const* envp, const char* log_path,
                             pid_t parent, int report_fd) {
  auto fail = [report_fd](int step) {
    const StartFailure f{step, errno};
    [[maybe_unused]] const ssize_t n = ::write(report_fd, &f, sizeof f);
    ::_exit(127);
  };
  // The stop signals at their default action first (the parent's handlers, if any, mean
  // nothing here); a death signal that comes before the exec then kills at once, or, when
  // the parent's thread had it blocked (ForwardStopSignals), at the unblocking below.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &default_action, nullptr);
  // Die with the parent however it dies (kill -9 included): SIGTERM, on which `cairn run`
  // writes a final snapshot and exits, freeing its folder's lock. Linux sends it when the
  // forking thread ends; run_process's thread waits for this child, so that is the process.
  if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) fail(kStepDeathSignal);
  if (::getppid() != parent) ::_exit(128 + SIGTERM);  // the parent died before the prctl
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  const int in = ::open("/dev/null", O_RDONLY);
  if (in >= 0 && in != STDIN_FILENO) {
    ::dup2(in, STDIN_FILENO);
    ::close(in);
  }
  if (log_path) {
    const int fd = ::open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd < 0) fail(kStepLog);
    if (::dup2(fd, STDOUT_FILENO) < 0 || ::dup2(fd, STDERR_FILENO) < 0) fail(kStepLog);
    if (fd != STDOUT_FILENO && fd != STDERR_FILENO) ::close(fd);
  }
  ::execve(program, args, envp);
  fail(kStepExec);
  ::_exit(127);  // not reached (fail exits)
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

  // fork + exec rather than posix_spawn: only a forked child can ask, before its exec, to be
  // sent SIGTERM when the parent dies (prctl PR_SET_PDEATHSIG), so a kill -9 of
  // `cairn suite` leaves no `cairn run` behind.
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0) {
    result.error = "cannot start " + argv[0] + ": pipe: " + std::strerror(errno);
    return result;
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(report[0]);
    ::close(report[1]);
    result.error = "cannot start " + argv[0] + ": fork: " + std::strerror(err);
    return result;
  }
  if (pid == 0) {
    ::close(report[0]);
    exec_child(argv_copy[0].c_str(), args.data(), envp.data(), log_path.empty() ? nullptr : log_path.c_str(), parent,
               report[1]);
  }
  ::close(report[1]);
  add_child(pid);  // a signal forwarded since the fork is sent to it here
  StartFailure failure;
  ssize_t n = 0;
  do n = ::read(report[0], &failure, sizeof failure);
  while (n < 0 && errno == EINTR);
  ::close(report[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      remove_child(pid);
      result.error = std::string("waitpid failed: ") + std::strerror(errno);
      return result;
    }
  }
  remove_child(pid);
  if (n == static_cast<ssize_t>(sizeof failure)) {
    result.error = "cannot start " + argv[0] + ": " +
                   (failure.step == kStepLog           ? "cannot open the log " + log_path + ": "
                    : failure.step == kStepDeathSignal ? std::string("prctl(PR_SET_PDEATHSIG): ")
                                                       : std::string()) +
                   std::strerror(failure.error);
    return result;
  }
  result.started = true;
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
