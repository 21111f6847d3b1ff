#pragma once
// One writer per output folder. FolderLock holds an advisory lock (flock) on
// DIR/.cairn.lock, whose text names the holder (pid, what, start time). The kernel
// drops the lock when its holder exits however it exits (kill -9 included), so the
// successor of a crashed writer takes over at once; the file left behind is only a
// name and is reused. The lock is not inherited by child processes (O_CLOEXEC).
#include <string>

namespace cairn {

inline constexpr const char* kFolderLockFile = ".cairn.lock";

class FolderLock {
 public:
  // Takes the lock of `dir` (which must exist) for `what` (e.g. "cairn run", shown to
  // a second writer). Throws Error "DIR is in use by another writer (pid P: WHAT since
  // T); ..." when another process holds it, FileError when the lock file cannot be made.
  FolderLock(const std::string& dir, const std::string& what);
  ~FolderLock();
  FolderLock(FolderLock&& o) noexcept;
  FolderLock& operator=(FolderLock&&) = delete;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  const std::string& path() const { return path_; }
  // The holder recorded in the file before this process took it over (empty when the
  // file was new or named this process): e.g. "pid 4711: cairn run since ..." of a crashed writer.
  const std::string& previous_holder() const { return previous_; }

 private:
  int fd_ = -1;
  std::string path_;
  std::string previous_;
};

}  // namespace cairn
