#pragma once
// The parts of the shapeatlas._core module, one translation unit each (they compile in parallel).
#include <pybind11/pybind11.h>

namespace atlas::python {
/// Grid, meshes and landmarks, pre-shapes, parameterisation, grid-surface files.
void bind_geometry(pybind11::module_& m);
/// Registration, geodesics and distances, log and exp maps, Karcher mean, tangent PCA.
void bind_analysis(pybind11::module_& m);
/// The atlas file: create, open, list, add, compute and read results.
void bind_atlas(pybind11::module_& m);
}  // namespace atlas::python
