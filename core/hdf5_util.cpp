#include "core/hdf5_util.hpp"

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/file_checks.hpp"

namespace cairn::h5 {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && close_) close_(id_);
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

Handle::~Handle() {
  if (id_ >= 0 && close_) close_(id_);
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

Handle create_file(const std::string& path) {
  QuietErrors quiet;
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw FileError(path, "", "cannot create HDF5 file");
  return Handle(f, H5Fclose);
}

std::optional<std::string> truncation_problem(const std::string& path) {
  // Superblock layout (HDF5 file format spec, section II.A): signature at 0, 512, 1024, ...;
  // versions 0/1 give the offset size at byte 13 and the addresses (base, free space, EOF,
  // driver) from byte 24 (v0) or 28 (v1); versions 2/3 the offset size at byte 9 and the
  // addresses (base, extension, EOF, root) from byte 12. The EOF address is relative to base.
  static constexpr unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  unsigned char sb[64];
  for (std::uint64_t off = 0; off + 8 <= size && off <= (std::uint64_t{1} << 40); off = off == 0 ? 512 : off * 2) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(off));
    std::memset(sb, 0, sizeof sb);
    in.read(reinterpret_cast<char*>(sb), sizeof sb);
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got < 8 || std::memcmp(sb, kSignature, 8) != 0) continue;
    const int version = sb[8];
    std::size_t offsets = 0, addr = 0;
    if (version == 0 || version == 1) {
      offsets = sb[13];
      addr = version == 0 ? 24 : 28;
    } else if (version == 2 || version == 3) {
      offsets = sb[9];
      addr = 12;
    } else {
      return std::nullopt;
    }
    if (offsets != 8 && offsets != 4) return std::nullopt;
    const auto word = [&](std::size_t at) {
      std::uint64_t v = 0;
      for (std::size_t b = 0; b < offsets; ++b) v |= static_cast<std::uint64_t>(sb[at + b]) << (8 * b);
      return v;
    };
    if (addr + 3 * offsets > got) return "truncated: the file has " + std::to_string(size) + " bytes, too few for its HDF5 superblock";
    const std::uint64_t undefined = offsets == 8 ? ~std::uint64_t{0} : 0xffffffffu;
    const std::uint64_t base = word(addr), eof = word(addr + 2 * offsets);
    if (base == undefined || eof == undefined) return std::nullopt;
    const std::uint64_t end = (base == 0 ? off : base) + eof;
    if (end > size)
      return "truncated: the file has " + std::to_string(size) + " bytes, its HDF5 superblock declares " +
             std::to_string(end) + " (an interrupted copy or write?)";
    return std::nullopt;
  }
  return std::nullopt;
}

Handle open_file_readonly(const std::string& path) {
  require_regular_file(path);
  if (const auto problem = truncation_problem(path)) throw FileError(path, "", *problem);
  QuietErrors quiet;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw FileError(path, "", "cannot open as HDF5 (corrupt or truncated?)");
  return Handle(f, H5Fclose);
}

void write_file_image(const std::string& path, const std::string& final_path,
                      const std::function<void(hid_t root)>& fill) {
  std::vector<unsigned char> image;
  {
    QuietErrors quiet;
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // 1 MiB growth steps; backing_store = false: nothing is written to `path` by HDF5.
    if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), std::size_t{1} << 20, false) < 0 ||
        H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0)
      throw FileError(final_path, "", "HDF5: cannot set up an in-memory file");
    Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!f.valid()) throw FileError(final_path, "", "HDF5: cannot create the file (in memory)");
    fill(f.get());
    if (H5Fflush(f.get(), H5F_SCOPE_GLOBAL) < 0) throw FileError(final_path, "", "HDF5: flush failed");
    const ssize_t n = H5Fget_file_image(f.get(), nullptr, 0);
    if (n <= 0) throw FileError(final_path, "", "HDF5: cannot take the file image");
    image.resize(static_cast<std::size_t>(n));
    if (H5Fget_file_image(f.get(), image.data(), image.size()) != n)
      throw FileError(final_path, "", "HDF5: cannot take the file image");
  }
  write_bytes_to_file(path, final_path, image.data(), image.size());
}

Handle create_group(hid_t parent, const std::string& name, const std::string& file) {
  const hid_t g = H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw FileError(file, name, "cannot create group");
  return Handle(g, H5Gclose);
}

bool exists(hid_t parent, const std::string& name) {
  QuietErrors quiet;
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

std::optional<Handle> open_group_if_exists(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) return std::nullopt;
  QuietErrors quiet;
  const hid_t g = H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
  if (g < 0) return std::nullopt;
  return Handle(g, H5Gclose);
}

namespace {

void write_scalar_attr(hid_t obj, const std::string& name, hid_t type, const void* value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), type, value) < 0)
    throw Error("HDF5: cannot write attribute " + name);
}

std::optional<Handle> open_attr(hid_t obj, const std::string& name) {
  QuietErrors quiet;
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  const hid_t a = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
  if (a < 0) return std::nullopt;
  return Handle(a, H5Aclose);
}

hssize_t attr_points(hid_t attr) {
  Handle space(H5Aget_space(attr), H5Sclose);
  return H5Sget_simple_extent_npoints(space.get());
}

}  // namespace

void write_attr(hid_t obj, const std::string& name, double value) {
  write_scalar_attr(obj, name, H5T_NATIVE_DOUBLE, &value);
}
void write_attr(hid_t obj, const std::string& name, std::int64_t value) {
  write_scalar_attr(obj, name, H5T_NATIVE_INT64, &value);
}
void write_attr(hid_t obj, const std::string& name, std::uint64_t value) {
  write_scalar_attr(obj, name, H5T_NATIVE_UINT64, &value);
}
void write_attr(hid_t obj, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const char* p = value.c_str();
  write_scalar_attr(obj, name, type.get(), &p);
}
void write_attr_vec3(hid_t obj, const std::string& name, const Vec3& value) {
  const hsize_t dims[1] = {3};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, value.data()) < 0)
    throw Error("HDF5: cannot write attribute " + name);
}

namespace {

// A one-value attribute and its file type, when the attribute exists, holds one value and its
// type class is `cls` (or `also`).
struct ScalarAttr {
  Handle attr, type;
};
std::optional<ScalarAttr> open_scalar_attr(hid_t obj, const std::string& name, H5T_class_t cls,
                                           H5T_class_t also = H5T_NO_CLASS) {
  auto a = open_attr(obj, name);
  if (!a || attr_points(a->get()) != 1) return std::nullopt;
  Handle type(H5Aget_type(a->get()), H5Tclose);
  const H5T_class_t c = H5Tget_class(type.get());
  if (c != cls && (also == H5T_NO_CLASS || c != also)) return std::nullopt;
  return ScalarAttr{std::move(*a), std::move(type)};
}

}  // namespace

std::optional<double> read_attr_double(hid_t obj, const std::string& name) {
  const auto a = open_scalar_attr(obj, name, H5T_FLOAT, H5T_INTEGER);
  double v = 0.0;
  if (!a || H5Aread(a->attr.get(), H5T_NATIVE_DOUBLE, &v) < 0) return std::nullopt;
  return v;
}

std::optional<std::int64_t> read_attr_int(hid_t obj, const std::string& name) {
  const auto a = open_scalar_attr(obj, name, H5T_INTEGER);
  std::int64_t v = 0;
  if (!a || H5Aread(a->attr.get(), H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
  return v;
}

std::optional<std::string> read_attr_string(hid_t obj, const std::string& name) {
  const auto a = open_scalar_attr(obj, name, H5T_STRING);
  if (!a) return std::nullopt;
  const Handle& type = a->type;
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* p = nullptr;
    if (H5Aread(a->attr.get(), mem.get(), &p) < 0 || p == nullptr) return std::nullopt;
    std::string s(p);
    Handle space(H5Aget_space(a->attr.get()), H5Sclose);
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, &p);
    return s;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string s(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  if (H5Aread(a->attr.get(), mem.get(), s.data()) < 0) return std::nullopt;
  const auto end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  return s;
}

std::optional<Vec3> read_attr_vec3(hid_t obj, const std::string& name) {
  auto a = open_attr(obj, name);
  if (!a || attr_points(a->get()) != 3) return std::nullopt;
  Vec3 v;
  if (H5Aread(a->get(), H5T_NATIVE_DOUBLE, v.data()) < 0) return std::nullopt;
  return v;
}

std::optional<std::string> read_units(hid_t parent, const std::string& name) {
  QuietErrors quiet;
  if (!exists(parent, name)) return std::nullopt;
  const hid_t ds = H5Oopen(parent, name.c_str(), H5P_DEFAULT);
  if (ds < 0) return std::nullopt;
  Handle obj(ds, H5Oclose);
  return read_attr_string(obj.get(), "units");
}

namespace {

void write_raw(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type, int rank,
               const hsize_t* dims, const void* data, const std::string& units,
               const std::string& file) {
  Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  Handle ds(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                       H5P_DEFAULT),
            H5Dclose);
  if (!ds.valid()) throw FileError(file, name, "cannot create dataset");
  if (dims[0] > 0 && H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw FileError(file, name, "cannot write dataset (disk full?)");
  write_attr(ds.get(), "units", units);
}

struct Shape {
  int rank = 0;
  std::array<hsize_t, 2> dims{0, 0};
  H5T_class_t cls = H5T_NO_CLASS;
  bool is_signed = false;
  std::size_t size = 0;
};

Handle open_checked(hid_t parent, const std::string& name, const std::string& file,
                    const std::string& path, Shape& shape) {
  if (!exists(parent, name)) throw FileError(file, path, "missing dataset");
  QuietErrors quiet;
  Handle ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) throw FileError(file, path, "is not a readable dataset");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  shape.rank = H5Sget_simple_extent_ndims(space.get());
  if (shape.rank < 1 || shape.rank > 2)
    throw FileError(file, path, "has rank " + std::to_string(shape.rank) + ", expected 1 or 2");
  H5Sget_simple_extent_dims(space.get(), shape.dims.data(), nullptr);
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  shape.cls = H5Tget_class(type.get());
  shape.size = H5Tget_size(type.get());
  if (shape.cls == H5T_INTEGER) shape.is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
  return ds;
}

std::string shape_text(const Shape& s) {
  return s.rank == 1 ? "[" + std::to_string(s.dims[0]) + "]"
                     : "[" + std::to_string(s.dims[0]) + "," + std::to_string(s.dims[1]) + "]";
}

void check_length(const Shape& s, const std::string& file, const std::string& path,
                  long long expected_n, const std::string& n_from) {
  if (expected_n >= 0 && s.dims[0] != static_cast<hsize_t>(expected_n))
    throw FileError(file, path,
                    "has " + std::to_string(s.dims[0]) + " entries but N = " + std::to_string(expected_n) +
                        " (from " + n_from + ")");
}

// A declared shape whose data cannot be in the file (sparse or corrupt headers) is
// refused before allocating: the stored size of a contiguous, uncompressed dataset is
// at most the file size.
void check_fits_in_file(hid_t ds, const Shape& s, const std::string& file, const std::string& path) {
  const double elements = static_cast<double>(s.dims[0]) * (s.rank == 2 ? static_cast<double>(s.dims[1]) : 1.0);
  const double bytes = elements * static_cast<double>(s.size);
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(file, ec);
  if (ec) return;  // not a plain file name (in-memory files): nothing to compare
  Handle dcpl(H5Dget_create_plist(ds), H5Pclose);
  const bool filtered = dcpl.valid() && H5Pget_nfilters(dcpl.get()) > 0;
  if (!filtered && bytes > static_cast<double>(file_size) * 1.0001 + 4096.0)
    throw FileError(file, path,
                    "declares " + shape_text(s) + " entries (" + std::to_string(static_cast<long long>(bytes)) +
                        " bytes), more than the file's " + std::to_string(file_size) + " bytes (corrupt or truncated)");
}

void read_all(hid_t ds, hid_t mem_type, void* out, std::size_t n, const std::string& file,
              const std::string& path) {
  if (n == 0) return;
  QuietErrors quiet;
  if (H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    throw FileError(file, path, "cannot read (corrupt or truncated file?)");
}

// Opens dataset `name` of N entries ([N], or [N,3] when vec3) of class `cls`, checking its
// shape, its length against expected_n (when >= 0) and its size against the file's.
Handle open_column(hid_t parent, const std::string& name, const std::string& file, const std::string& path,
                   long long expected_n, const std::string& n_from, bool vec3, H5T_class_t cls, Shape& s) {
  Handle ds = open_checked(parent, name, file, path, s);
  if (vec3 ? (s.rank != 2 || s.dims[1] != 3) : s.rank != 1)
    throw FileError(file, path, "has shape " + shape_text(s) + (vec3 ? ", expected [N,3]" : ", expected [N]"));
  if (s.cls != cls)
    throw FileError(file, path, cls == H5T_FLOAT ? "must hold floating-point numbers" : "must hold integers");
  check_length(s, file, path, expected_n, n_from);
  check_fits_in_file(ds.get(), s, file, path);
  return ds;
}

}  // namespace

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& v,
                   const std::string& units, const std::string& file) {
  const hsize_t dims[1] = {v.size()};
  write_raw(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, dims, v.data(), units, file);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::uint64_t>& v,
                   const std::string& units, const std::string& file) {
  const hsize_t dims[1] = {v.size()};
  write_raw(parent, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, dims, v.data(), units, file);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& v,
                   const std::string& units, const std::string& file) {
  const hsize_t dims[1] = {v.size()};
  write_raw(parent, name, H5T_STD_I64LE, H5T_NATIVE_INT64, 1, dims, v.data(), units, file);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<Vec3>& v,
                   const std::string& units, const std::string& file) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  const hsize_t dims[2] = {v.size(), 3};
  write_raw(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, dims, v.data(), units, file);
}

std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& file,
                                 const std::string& path, long long expected_n,
                                 const std::string& n_from) {
  Shape s;
  const Handle ds = open_column(parent, name, file, path, expected_n, n_from, false, H5T_FLOAT, s);
  std::vector<double> v(s.dims[0]);
  read_all(ds.get(), H5T_NATIVE_DOUBLE, v.data(), v.size(), file, path);
  return v;
}

std::vector<std::uint64_t> read_uint64s(hid_t parent, const std::string& name,
                                        const std::string& file, const std::string& path,
                                        long long expected_n, const std::string& n_from) {
  Shape s;
  const Handle ds = open_column(parent, name, file, path, expected_n, n_from, false, H5T_INTEGER, s);
  std::vector<std::uint64_t> v(s.dims[0]);
  if (s.is_signed) {
    std::vector<std::int64_t> tmp(s.dims[0]);
    read_all(ds.get(), H5T_NATIVE_INT64, tmp.data(), tmp.size(), file, path);
    for (std::size_t i = 0; i < tmp.size(); ++i) {
      if (tmp[i] < 0)
        throw FileError(file, path, "particle index " + std::to_string(i) + " has a negative id");
      v[i] = static_cast<std::uint64_t>(tmp[i]);
    }
  } else {
    read_all(ds.get(), H5T_NATIVE_UINT64, v.data(), v.size(), file, path);
  }
  return v;
}

std::vector<Vec3> read_vec3s(hid_t parent, const std::string& name, const std::string& file,
                             const std::string& path, long long expected_n, const std::string& n_from) {
  Shape s;
  const Handle ds = open_column(parent, name, file, path, expected_n, n_from, true, H5T_FLOAT, s);
  std::vector<Vec3> v(s.dims[0]);
  read_all(ds.get(), H5T_NATIVE_DOUBLE, v.data(), v.size(), file, path);
  return v;
}

}  // namespace cairn::h5
