// The `cairn._cairn` extension module: one binding file per library (bind_core.cpp,
// bind_analysis.cpp, bind_shapes.cpp, bind_integrator.cpp); the package python/cairn/
// re-exports it and adds the table and DataFrame conveniences.
#include <pybind11/pybind11.h>

#include "core/error.hpp"
#include "core/version.hpp"
#include "python/bindings.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_cairn, m) {
  m.doc() = "Cairn's C++ libraries (core, analysis, shapes, integrator) for Python; use the `cairn` package.";
  m.attr("__version__") = cairn::version();
  m.attr("git_commit") = cairn::git_commit();
  m.attr("version_line") = cairn::version_line();

  // cairn.Error (ValueError): bad input; cairn.FileError (OSError and cairn.Error): a file
  // that cannot be read or written or whose content is malformed; cairn.SceneError: a scene key.
  static PyObject* error = PyErr_NewExceptionWithDoc(
      "cairn.Error", "Bad input to Cairn (a value, key, particle or file); a ValueError.", PyExc_ValueError,
      nullptr);
  py::tuple file_bases = py::make_tuple(py::reinterpret_borrow<py::object>(PyExc_OSError),
                                        py::reinterpret_borrow<py::object>(error));
  static PyObject* file_error = PyErr_NewExceptionWithDoc(
      "cairn.FileError", "A file Cairn cannot read or write, or whose content is malformed (OSError, cairn.Error).",
      file_bases.ptr(), nullptr);
  static PyObject* scene_error = PyErr_NewExceptionWithDoc(
      "cairn.SceneError", "A scene (TOML) key that is unknown, mistyped or out of range (cairn.Error).", error,
      nullptr);
  m.attr("Error") = py::reinterpret_borrow<py::object>(error);
  m.attr("FileError") = py::reinterpret_borrow<py::object>(file_error);
  m.attr("SceneError") = py::reinterpret_borrow<py::object>(scene_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cairn::FileError& e) {
      PyErr_SetString(file_error, e.what());
    } catch (const cairn::SceneError& e) {
      PyErr_SetString(scene_error, e.what());
    } catch (const cairn::Error& e) {
      PyErr_SetString(error, e.what());
    }
  });

  cairn::python::bind_core(m);
  cairn::python::bind_analysis(m);
  py::module_ shapes = m.def_submodule("shapes", "Inertia ellipsoids, Holsapple stresses and friction angles, hulls.");
  cairn::python::bind_shapes(shapes);
  cairn::python::bind_integrator(m);
}
