// shapeatlas._core: grid, meshes, landmarks, pre-shapes, parameterisation, grid-surface files.
#include <pybind11/eigen.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "atlas/core/error.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/grid_inputs.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/shape_space/pre_shape.h"
#include "atlas/sphere/grid.h"
#include "bindings.h"

namespace py = pybind11;
using py::arg;

namespace atlas::python {

void bind_geometry(py::module_& m) {
  // the library's errors as Python exceptions (one base class; the message names the file and
  // the problem); registered base first, so the more derived translator is tried first
  auto& error = py::register_exception<Error>(m, "Error");
  py::register_exception<IoError>(m, "IoError", error.ptr());
  py::register_exception<NumericalError>(m, "NumericalError", error.ptr());
  py::register_exception<InvalidArgument>(m, "InvalidArgument", error.ptr());

  py::class_<sphere::Grid, std::shared_ptr<sphere::Grid>>(m, "Grid", R"(An equiangular grid on the sphere: n_theta rings of n_phi nodes
(node (i, j) at theta = (i + 1/2) pi / n_theta, phi = 2 pi j / n_phi; no node on a pole).
Default 72 x 144 (10368 nodes). Surfaces on a grid are float64 arrays of shape (size, 3).)")
      .def(py::init<int, int>(), arg("n_theta") = sphere::Grid::kDefaultNTheta, arg("n_phi") = sphere::Grid::kDefaultNPhi)
      .def_property_readonly("n_theta", &sphere::Grid::n_theta)
      .def_property_readonly("n_phi", &sphere::Grid::n_phi)
      .def_property_readonly("size", &sphere::Grid::size, "Number of nodes N = n_theta n_phi.")
      .def_property_readonly("points", &sphere::Grid::points, py::return_value_policy::reference_internal,
                             "Unit vectors of the nodes, (N, 3), a read-only view.")
      .def_property_readonly("weights", &sphere::Grid::weights, py::return_value_policy::reference_internal,
                             "Quadrature weight of every node, (N,), a read-only view (they sum to 4 pi).")
      .def(py::self == py::self)
      .def("__hash__", [](const sphere::Grid& g) { return py::hash(py::make_tuple(g.n_theta(), g.n_phi())); })
      .def("__repr__", [](const sphere::Grid& g) {
        return "Grid(" + std::to_string(g.n_theta()) + ", " + std::to_string(g.n_phi()) + ")";
      });

  m.def(
      "read_mesh",
      [](const std::string& path) {
        mesh::TriMesh t = mesh::read_mesh(path);
        return py::make_tuple(Points(std::move(t.V)), Faces(std::move(t.F)));
      },
      arg("path"), R"(Read a triangle mesh (OFF, PLY, OBJ, STL) as it is in the file.
Returns (vertices float64 (V, 3), faces int32 (F, 3)). Raises IoError naming the file.)");

  m.def(
      "read_mesh_input",
      [](const std::string& path, const std::string& landmarks) {
        pipeline::MeshInput in = pipeline::read_mesh_input(path, landmarks, {});
        py::dict d;
        d["vertices"] = Points(std::move(in.mesh.V));
        d["faces"] = Faces(std::move(in.mesh.F));
        d["landmarks"] = in.landmarks.vertices();
        d["landmark_names"] = in.landmarks.names();
        d["repair"] = in.repair_note;
        return d;
      },
      arg("path"), arg("landmarks") = "",
      R"(Read a mesh and its landmark file as `atlas add` does: checked (closed, manifold, genus 0) and
safely repaired. Returns a dict: vertices (V, 3), faces (F, 3), landmarks (vertex indices),
landmark_names, repair (what the repair did, '' when nothing). Raises IoError naming the file.)");

  py::class_<shape_space::PreShape>(m, "PreShape", R"(A shape in the pre-shape space: a surface on a grid, centred and of unit
area, with its landmarks at standard positions. Immutable; copies share their data.)")
      .def(py::init([](const sphere::Grid& grid, const Points& f, const Points& landmarks, bool normalise) {
             return normalise ? shape_space::PreShape::normalised(grid, f, landmarks) : shape_space::PreShape(grid, f, landmarks);
           }),
           arg("grid"), arg("surface"), arg("landmarks") = Points(), arg("normalise") = true,
           R"(surface: (N, 3) on grid; landmarks: (n, 3) unit vectors at grid nodes (may be empty).
normalise=True centres it and scales it to unit area first; False requires that already.)")
      .def_property_readonly("grid", [](const shape_space::PreShape& s) { return std::make_shared<sphere::Grid>(s.grid()); },
                             "The grid (a copy; grids compare equal by size).")
      .def_property_readonly("surface", &shape_space::PreShape::surface, py::return_value_policy::reference_internal,
                             "The surface f, (N, 3), a read-only view.")
      .def_property_readonly("q", &shape_space::PreShape::q, py::return_value_policy::reference_internal,
                             "Its q-map sqrt(|a|) f, (N, 3), a read-only view.")
      .def_property_readonly("landmarks", &shape_space::PreShape::landmarks, py::return_value_policy::reference_internal,
                             "Standard landmark positions, (n, 3), a read-only view.")
      .def_property_readonly("landmark_nodes", &shape_space::PreShape::landmark_nodes, "Their grid node indices.")
      .def("__repr__", [](const shape_space::PreShape& s) {
        return "PreShape(grid " + std::to_string(s.grid().n_theta()) + " x " + std::to_string(s.grid().n_phi()) + ", " +
               std::to_string(s.landmarks().rows()) + " landmarks)";
      });

  m.def(
      "parameterise",
      [](const std::string& mesh_path, const std::string& landmark_path, const sphere::Grid& grid,
         std::optional<Points> standard) {
        py::gil_scoped_release release;
        if (standard) {  // positions given in single precision (a float32 array): the grid nodes they round
          const Points nodes = grid.points();
          for (Eigen::Index k = 0; k < standard->rows(); ++k) {
            if (std::abs(standard->row(k).norm() - 1.0) < 1e-14) continue;  // double precision: as given
            Eigen::Index best = 0;
            const double gap = (nodes.rowwise() - standard->row(k)).rowwise().squaredNorm().minCoeff(&best);
            if (gap < 1e-12) standard->row(k) = nodes.row(best);  // within 1e-6: float32's resolution
          }
        }
        const pipeline::MeshInput in = pipeline::read_mesh_input(mesh_path, landmark_path, {});
        const pipeline::PreparedShape s = [&] {
          try {
            return pipeline::prepare_shape(in.mesh, in.landmarks.vertices(), standard, grid);
          } catch (const InvalidArgument& e) {  // the library names the step; the caller needs the file too
            throw InvalidArgument(mesh_path + ": cannot be parameterised: " + e.what());
          } catch (const NumericalError& e) {
            throw NumericalError(mesh_path + ": cannot be parameterised: " + e.what());
          }
        }();
        auto g = std::make_shared<const sphere::Grid>(grid);
        return pipeline::to_pre_shape(s, g, standard ? *standard : s.param.targets);
      },
      arg("mesh"), arg("landmarks"), arg("grid") = sphere::Grid(), arg("standard") = py::none(),
      R"(A mesh file with its landmark file as a pre-shape: checked and repaired, mapped onto the sphere
with its landmarks sent to `standard` ((n, 3) unit vectors; None: its own layout, which the
returned shape's .landmarks then gives for the next meshes), resampled on `grid`, normalised.
What `atlas add` does to each mesh. Raises IoError (files), NumericalError (parameterisation).)");

  m.def(
      "read_surface_pair",
      [](const std::string& a, const std::string& b, const std::vector<std::string>& landmarks,
         const std::vector<int>& grid) {
        std::optional<pipeline::SurfacePair> p;
        {
          py::gil_scoped_release release;
          p.emplace(pipeline::read_surface_pair(a, b, grid, landmarks));
        }
        return py::make_tuple(p->a, p->b);
      },
      arg("a"), arg("b"), arg("landmarks") = std::vector<std::string>(), arg("grid") = std::vector<int>(),
      R"(Two grid-surface files as pre-shapes on one grid, as `atlas geodesic A B` reads them:
landmarks = [file_a, file_b] (or []), grid = [n_theta, n_phi] to resample (or [] for A's).
Returns (a, b); both carry the standard landmark layout (a.landmarks).)");
}

}  // namespace atlas::python
