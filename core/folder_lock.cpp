#include "core/folder_lock.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "core/error.hpp"

namespace cairn {

namespace {

std::string read_all(int fd) {
  std::string text;
  char buf[512];
  ::lseek(fd, 0, SEEK_SET);
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > 4096) break;
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  return text;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

FolderLock::FolderLock(const std::string& dir, const std::string& what)
    : path_((std::filesystem::path(dir) / kFolderLockFile).string()) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw FileError(path_, "", std::string("cannot create the lock file: ") + std::strerror(err));
  }
  int rc = 0;
  do rc = ::flock(fd_, LOCK_EX | LOCK_NB);
  while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int err = errno;
    const std::string holder = read_all(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw Error(dir + " is in use by another writer (" + (holder.empty() ? "unknown process" : holder) +
                  "); wait for it to finish or stop it first (lock " + path_ + ")");
    throw FileError(path_, "", std::string("cannot lock: ") + std::strerror(err));
  }
  const std::string mine = "pid " + std::to_string(::getpid()) + ": ";
  const std::string before = read_all(fd_);
  if (!before.empty() && before.rfind(mine, 0) != 0) previous_ = before;
  const std::string text = mine + what + " since " + utc_now() + "\n";
  if (::ftruncate(fd_, 0) == 0 && ::lseek(fd_, 0, SEEK_SET) == 0) {
    [[maybe_unused]] const ssize_t n = ::write(fd_, text.data(), text.size());  // a name only
  }
}

FolderLock::FolderLock(FolderLock&& o) noexcept
    : fd_(o.fd_), path_(std::move(o.path_)), previous_(std::move(o.previous_)) {
  o.fd_ = -1;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace cairn
