#pragma once
// The four binding files, one per library; each adds its functions to the module.
#include <pybind11/pybind11.h>

namespace cairn::python {

namespace py = pybind11;

void bind_core(pybind11::module_& m);         // Snapshot, read, write (core/formats.hpp, core/snapshot.hpp)
void bind_analysis(pybind11::module_& m);     // aggregates, hierarchy, analyze (analysis/)
void bind_shapes(pybind11::module_& m);       // ellipsoid, stresses, phi_min, hull (shapes/shapes.hpp)
void bind_integrator(pybind11::module_& m);   // Scene, run, resume (integrator/simulation.hpp)

}  // namespace cairn::python
