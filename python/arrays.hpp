#pragma once
// numpy <-> Cairn arrays for the bindings. One rule everywhere: a numpy array argument
// must already be float64 (no silent cast) and have the documented shape, else
// ValueError naming the argument; lists and scalars are converted. Contiguous, aligned
// float64 inputs are passed to the C++ spans without a copy.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/particles.hpp"

namespace cairn::python {

namespace py = pybind11;

using F64Array = py::array_t<double, py::array::c_style>;

// float64 array of any shape; `name` is the argument name in messages.
F64Array float64_array(py::handle obj, const std::string& name);
// (N,) float64; n_expected < 0: any N.
F64Array float64_vector(py::handle obj, const std::string& name, long n_expected = -1);
// (N, 3) float64.
F64Array float64_vec3s(py::handle obj, const std::string& name, long n_expected = -1);
// One 3-vector (x, y, z).
Vec3 vec3(py::handle obj, const std::string& name);
// (N,) non-negative integers (any numpy integer dtype, or a list) as uint64.
std::vector<std::uint64_t> id_vector(py::handle obj, const std::string& name, long n_expected);

// Views of a checked array as the spans the C++ libraries take (no copy).
std::span<const double> as_span(const F64Array& a);
std::span<const Vec3> as_vec3_span(const F64Array& a);

// Copies into the library's containers.
std::vector<double> to_vector(const F64Array& a);
std::vector<Vec3> to_vec3s(const F64Array& a);

// numpy arrays over memory owned by `owner` (no copy; the owner stays alive).
py::array_t<double> view(const std::vector<double>& v, py::handle owner);
py::array_t<double> view(const std::vector<Vec3>& v, py::handle owner);
py::array_t<std::uint64_t> view(const std::vector<std::uint64_t>& v, py::handle owner);

// numpy copies.
template <class T>
py::array_t<T> copy_array(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
py::array_t<double> copy_vec3s(const std::vector<Vec3>& v);
py::array_t<double> copy_vec3(const Vec3& v);
py::array_t<double> copy_matrix3(const Eigen::Matrix3d& m);

// The address a float64 argument reaches the C++ code at (for the no-copy tests).
std::uintptr_t data_address(py::handle obj, const std::string& name);

}  // namespace cairn::python
