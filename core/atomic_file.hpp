#pragma once
// Write-then-rename, so that no partial output ever appears under a final name.
#include <cstddef>
#include <functional>
#include <string>

namespace cairn {

// Calls write(tmp_path) with a temporary path next to `final_path`, then renames
// it onto `final_path`. On any exception the temporary file is removed and the
// exception propagates; `final_path` is untouched.
void write_file_atomically(const std::string& final_path,
                           const std::function<void(const std::string& tmp_path)>& write);

// Convenience: atomically write a whole text file.
void write_text_file_atomically(const std::string& final_path, const std::string& text);

// Writes `size` bytes to `path` (created or truncated) with checked POSIX calls; on any
// failure removes `path` and throws FileError "FINAL: cannot write: <reason> (disk full?)",
// FINAL being `final_path` (the name the user knows). SIGXFSZ (a file-size limit) is
// set to ignored when it has its default action at a call, so an exceeded limit is this
// error (EFBIG) and not a silent kill; a handler the program installed is left alone.
void write_bytes_to_file(const std::string& path, const std::string& final_path, const void* data,
                         std::size_t size);

// True when `name` is a temporary file of write_file_atomically for a file of `dir`
// (".NAME.tmp.PID.K"), as a crashed writer may leave behind.
bool is_atomic_temporary_name(const std::string& name);

}  // namespace cairn
