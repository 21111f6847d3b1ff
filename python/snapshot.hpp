#pragma once
// The Python Snapshot: a LoadedSnapshot (core/formats.hpp) owned by the Python object;
// shared by the core, analysis and integrator bindings.
#include "core/formats.hpp"

namespace cairn::python {

struct PySnapshot {
  LoadedSnapshot loaded;
};

}  // namespace cairn::python
