#pragma once
// Small RAII and read/write helpers over the HDF5 C API, shared by the snapshot
// and catalogue writers. Errors become FileError naming the file and object.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <hdf5.h>

#include "core/particles.hpp"

namespace cairn::h5 {

// Owns an hid_t and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Silences HDF5's own error printing for the lifetime of the guard.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

Handle create_file(const std::string& path);             // truncates
// Throws FileError: "truncated: ..." when the file is shorter than its superblock
// declares, else "cannot open as HDF5".
Handle open_file_readonly(const std::string& path);

// Builds an HDF5 file in memory (core driver, no backing store), calls fill(root) on
// it and writes its image to `path` in one checked write (core/atomic_file.hpp,
// write_bytes_to_file). HDF5 itself never writes to the disk, so a full disk is one
// clear line ("FINAL: cannot write: ... (disk full?)"), every HDF5 object is closed on
// every path and no half-closed file stays open in the library until exit. HDF5's own
// error printing is off meanwhile. Use it through write_file_atomically for a final name.
void write_file_image(const std::string& path, const std::string& final_path,
                      const std::function<void(hid_t root)>& fill);

// When `path` starts with an HDF5 superblock whose end-of-file address lies past the
// file's size: "truncated: the file has X bytes, its HDF5 superblock declares Y".
std::optional<std::string> truncation_problem(const std::string& path);
Handle create_group(hid_t parent, const std::string& name, const std::string& file);
std::optional<Handle> open_group_if_exists(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& name);

// Attributes (scalar). Strings are written variable-length UTF-8 (as h5py does);
// both fixed and variable-length strings are read.
void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, std::int64_t value);
void write_attr(hid_t obj, const std::string& name, std::uint64_t value);
void write_attr(hid_t obj, const std::string& name, const std::string& value);
void write_attr_vec3(hid_t obj, const std::string& name, const Vec3& value);
std::optional<double> read_attr_double(hid_t obj, const std::string& name);
std::optional<std::int64_t> read_attr_int(hid_t obj, const std::string& name);
std::optional<std::string> read_attr_string(hid_t obj, const std::string& name);
std::optional<Vec3> read_attr_vec3(hid_t obj, const std::string& name);

// Datasets with a `units` attribute. [N] and [N,3] shapes.
void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& v,
                   const std::string& units, const std::string& file);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::uint64_t>& v,
                   const std::string& units, const std::string& file);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& v,
                   const std::string& units, const std::string& file);
void write_dataset(hid_t parent, const std::string& name, const std::vector<Vec3>& v,
                   const std::string& units, const std::string& file);

// The dataset's `units` attribute (absent: nullopt).
std::optional<std::string> read_units(hid_t parent, const std::string& name);

// Readers check presence, rank, shape ([n] or [n,3]) and type class. `path` is
// the dataset's full name for messages. expected_n < 0 accepts any length;
// `n_from` names the dataset that gave expected_n (in the length-mismatch message).
std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& file,
                                 const std::string& path, long long expected_n,
                                 const std::string& n_from = "/particles/id");
std::vector<std::uint64_t> read_uint64s(hid_t parent, const std::string& name,
                                        const std::string& file, const std::string& path,
                                        long long expected_n,
                                        const std::string& n_from = "/particles/id");
std::vector<Vec3> read_vec3s(hid_t parent, const std::string& name, const std::string& file,
                             const std::string& path, long long expected_n,
                             const std::string& n_from = "/particles/id");

}  // namespace cairn::h5
