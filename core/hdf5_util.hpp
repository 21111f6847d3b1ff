#pragma once
// Small RAII and read/write helpers over the HDF5 C API, shared by the snapshot
// and catalogue writers. Errors become FileError naming the file and object.
#include <cstdint>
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
Handle open_file_readonly(const std::string& path);      // throws FileError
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

// Readers check presence, rank, shape ([n] or [n,3]) and type class. `path` is
// the dataset's full name for messages. expected_n < 0 accepts any length.
std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& file,
                                 const std::string& path, long long expected_n);
std::vector<std::uint64_t> read_uint64s(hid_t parent, const std::string& name,
                                        const std::string& file, const std::string& path,
                                        long long expected_n);
std::vector<Vec3> read_vec3s(hid_t parent, const std::string& name, const std::string& file,
                             const std::string& path, long long expected_n);

}  // namespace cairn::h5
