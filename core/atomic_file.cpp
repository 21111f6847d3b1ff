#include "core/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <regex>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include "core/error.hpp"

namespace cairn {

namespace {
std::string temporary_name(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(final_path);
  const std::string name = "." + p.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                           std::to_string(counter++);
  return (p.parent_path() / name).string();
}

// A file-size limit (ulimit -f) raises SIGXFSZ, whose default action kills the process
// without a word; ignored, the write fails with EFBIG and is reported like a full disk.
void ignore_default_sigxfsz() {
  struct sigaction old {};
  if (sigaction(SIGXFSZ, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
    struct sigaction sa {};
    sa.sa_handler = SIG_IGN;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGXFSZ, &sa, nullptr);
  }
}

[[noreturn]] void fail_write(const std::string& path, const std::string& final_path, int fd, int err) {
  if (fd >= 0) ::close(fd);
  ::unlink(path.c_str());
  throw FileError(final_path, "", std::string("cannot write: ") + std::strerror(err) + " (disk full?)");
}
}  // namespace

void write_bytes_to_file(const std::string& path, const std::string& final_path, const void* data,
                         std::size_t size) {
  ignore_default_sigxfsz();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw FileError(final_path, "", std::string("cannot write: ") + std::strerror(err));
  }
  const auto* p = static_cast<const unsigned char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail_write(path, final_path, fd, n < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) fail_write(path, final_path, -1, errno);
}

bool is_atomic_temporary_name(const std::string& name) {
  static const std::regex pattern(R"(\..+\.tmp\.[0-9]+\.[0-9]+)");
  return std::regex_match(name, pattern);
}

void write_file_atomically(const std::string& final_path,
                           const std::function<void(const std::string& tmp_path)>& write) {
  const std::string tmp = temporary_name(final_path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec) {
    const std::string reason = ec.message();  // before the clean-up can overwrite it
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw FileError(final_path, "", "cannot rename the temporary file into place: " + reason);
  }
}

void write_text_file_atomically(const std::string& final_path, const std::string& text) {
  write_file_atomically(final_path, [&](const std::string& tmp) {
    write_bytes_to_file(tmp, final_path, text.data(), text.size());
  });
}

}  // namespace cairn
