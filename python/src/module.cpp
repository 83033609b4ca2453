// The Python package's native part, shapeatlas._core (docs/python.md). Thin: every function calls
// one library function (the same ones the atlas commands call) and converts arrays. Arrays: a
// surface is a float64 (N, 3) C-ordered array (Points, row-major), passed in without a copy when
// it has that layout; the big arrays of results (surfaces, q-maps, gamma, shooting vectors) are
// returned as read-only views into the result object that owns them, not copies. Long calls
// release the GIL, so Python threads can run them side by side.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "atlas/core/version.h"
#include "bindings.h"

PYBIND11_MODULE(_core, m) {
  m.doc() = "ShapeAtlas: elastic shape analysis of genus-0 surfaces (native part; see the shapeatlas package).";
  m.attr("__version__") = atlas::kVersion;
  atlas::python::bind_geometry(m);
  atlas::python::bind_analysis(m);
  atlas::python::bind_atlas(m);
}
