#pragma once
// Typed errors for bad input and I/O. The library throws; only cli/ turns an
// exception into one line on standard error and a non-zero exit code.
#include <cassert>
#include <stdexcept>
#include <string>

// Internal invariants (a bug in Cairn, never bad input): checked in debug builds only.
// Bad input and I/O are reported with the exceptions below in every build.
#define CAIRN_ASSERT(condition) assert(condition)

namespace cairn {

// Base of every error that a user can act on (bad file, key, value or particle).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file that cannot be read or written, or whose content is malformed.
// The message starts with the file name; `where` names the dataset or offset.
class FileError : public Error {
 public:
  FileError(const std::string& file, const std::string& where, const std::string& what)
      : Error(file + (where.empty() ? "" : ": " + where) + ": " + what) {}
};

// A scene (TOML) key that is unknown, mistyped or out of range.
class SceneError : public Error {
 public:
  using Error::Error;
};

}  // namespace cairn
