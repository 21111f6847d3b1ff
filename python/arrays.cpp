#include "python/arrays.hpp"

#include <algorithm>
#include <cstring>

namespace cairn::python {

namespace {

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    if (k) s += ", ";
    s += std::to_string(a.shape(k));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtype_text(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

}  // namespace

F64Array float64_array(py::handle obj, const std::string& name) {
  if (obj.is_none()) throw py::value_error(name + ": expected a float64 array, got None");
  if (py::isinstance<py::array>(obj)) {
    const auto a = py::reinterpret_borrow<py::array>(obj);
    if (!a.dtype().is(py::dtype::of<double>()))
      throw py::value_error(name + ": dtype " + dtype_text(a) +
                            ", expected float64 (convert with .astype(numpy.float64))");
    // Contiguous and aligned: the same buffer; otherwise one C-ordered copy.
    return F64Array::ensure(a);
  }
  try {
    py::array a = py::array::ensure(obj);
    if (!a) throw py::error_already_set();
    if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u' &&
        a.dtype().kind() != 'b')
      throw py::value_error("");
    return F64Array::ensure(a.attr("astype")("float64"));
  } catch (const py::error_already_set&) {
  } catch (const py::value_error&) {
  }
  throw py::value_error(name + ": expected numbers (a float64 array or a list of numbers), got " +
                        py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
}

F64Array float64_vector(py::handle obj, const std::string& name, long n_expected) {
  F64Array a = float64_array(obj, name);
  if (a.ndim() != 1)
    throw py::value_error(name + ": shape " + shape_text(a) + ", expected (N,)");
  if (n_expected >= 0 && a.shape(0) != n_expected)
    throw py::value_error(name + ": " + std::to_string(a.shape(0)) + " values, expected " +
                          std::to_string(n_expected) + " (one per particle)");
  return a;
}

F64Array float64_vec3s(py::handle obj, const std::string& name, long n_expected) {
  F64Array a = float64_array(obj, name);
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(name + ": shape " + shape_text(a) + ", expected (N, 3)");
  if (n_expected >= 0 && a.shape(0) != n_expected)
    throw py::value_error(name + ": " + std::to_string(a.shape(0)) + " rows, expected " +
                          std::to_string(n_expected) + " (one per particle)");
  return a;
}

Vec3 vec3(py::handle obj, const std::string& name) {
  F64Array a = float64_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(name + ": shape " + shape_text(a) + ", expected (3,)");
  return Vec3(a.data()[0], a.data()[1], a.data()[2]);
}

std::vector<std::uint64_t> id_vector(py::handle obj, const std::string& name, long n_expected) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::value_error(name + ": expected an integer array");
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u')
    throw py::value_error(name + ": dtype " + dtype_text(a) + ", expected integers (uint64 or int64)");
  if (a.ndim() != 1) throw py::value_error(name + ": shape " + shape_text(a) + ", expected (N,)");
  if (a.shape(0) != n_expected)
    throw py::value_error(name + ": " + std::to_string(a.shape(0)) + " values, expected " +
                          std::to_string(n_expected) + " (one per particle)");
  if (kind == 'i') {
    const auto s = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    std::vector<std::uint64_t> out(static_cast<std::size_t>(s.shape(0)));
    for (py::ssize_t i = 0; i < s.shape(0); ++i) {
      if (s.data()[i] < 0)
        throw py::value_error(name + "[" + std::to_string(i) + "] = " + std::to_string(s.data()[i]) +
                              ": ids must be non-negative");
      out[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(s.data()[i]);
    }
    return out;
  }
  const auto s = py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  return std::vector<std::uint64_t>(s.data(), s.data() + s.shape(0));
}

std::span<const double> as_span(const F64Array& a) {
  return {a.data(), static_cast<std::size_t>(a.size())};
}

std::span<const Vec3> as_vec3_span(const F64Array& a) {
  // Vec3 is three packed doubles (static_assert below), so a C-ordered (N, 3) buffer is a Vec3 array.
  static_assert(sizeof(Vec3) == 3 * sizeof(double) && alignof(Vec3) == alignof(double));
  return {reinterpret_cast<const Vec3*>(a.data()), static_cast<std::size_t>(a.shape(0))};
}

std::vector<double> to_vector(const F64Array& a) {
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::vector<Vec3> to_vec3s(const F64Array& a) {
  const auto s = as_vec3_span(a);
  return std::vector<Vec3>(s.begin(), s.end());
}

py::array_t<double> view(const std::vector<double>& v, py::handle owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(v.size())}, {py::ssize_t(sizeof(double))}, v.data(),
                             owner);
}

py::array_t<double> view(const std::vector<Vec3>& v, py::handle owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)},
                             {py::ssize_t(sizeof(Vec3)), py::ssize_t(sizeof(double))},
                             v.empty() ? nullptr : v.data()->data(), owner);
}

py::array_t<std::uint64_t> view(const std::vector<std::uint64_t>& v, py::handle owner) {
  return py::array_t<std::uint64_t>({static_cast<py::ssize_t>(v.size())},
                                    {py::ssize_t(sizeof(std::uint64_t))}, v.data(), owner);
}

py::array_t<double> copy_vec3s(const std::vector<Vec3>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)});
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data()->data(), v.size() * sizeof(Vec3));
  return a;
}

py::array_t<double> copy_vec3(const Vec3& v) {
  py::array_t<double> a(3);
  for (int k = 0; k < 3; ++k) a.mutable_data()[k] = v[k];
  return a;
}

py::array_t<double> copy_matrix3(const Eigen::Matrix3d& m) {
  py::array_t<double> a({3, 3});
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.mutable_at(r, c) = m(r, c);
  return a;
}

std::uintptr_t data_address(py::handle obj, const std::string& name) {
  const F64Array a = float64_array(obj, name);
  return reinterpret_cast<std::uintptr_t>(a.data());
}

}  // namespace cairn::python
