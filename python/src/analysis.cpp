// shapeatlas._core: registration, geodesics and distances, log and exp maps, Karcher mean,
// tangent PCA. Options are keyword arguments with the library's defaults.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>

#include "atlas/core/error.h"
#include "atlas/geodesic/path_straightening.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/shape_space/tangent_space.h"
#include "atlas/stats/karcher_mean.h"
#include "atlas/stats/tangent_pca.h"
#include "bindings.h"

namespace py = pybind11;
using py::arg;

namespace atlas::python {
namespace {

constexpr auto kView = py::return_value_policy::reference_internal;

// one grid and one landmark layout (as log_map requires): the distance holds each shape's
// landmarks at `a`'s positions, so shapes prepared with other layouts would be compared wrongly
void same_grid(const shape_space::PreShape& a, const shape_space::PreShape& b) {
  if (a.grid() != b.grid()) throw InvalidArgument("the two shapes are on different grids");
  if (a.landmarks().rows() != b.landmarks().rows() ||
      (a.landmarks().rows() > 0 && (a.landmarks() - b.landmarks()).cwiseAbs().maxCoeff() >= 1e-12))
    throw InvalidArgument("the two shapes have different landmark layouts (" + std::to_string(a.landmarks().rows()) + " and " +
                          std::to_string(b.landmarks().rows()) +
                          " landmarks, or other positions): prepare both with one standard layout (parameterise(..., standard=...))");
}

shape_space::DistanceOptions distance_options(const shape_space::PreShape& a, bool symmetric) {
  shape_space::DistanceOptions o;
  o.symmetric = symmetric;
  o.landmarks = a.landmarks();
  return o;
}

}  // namespace

void bind_analysis(py::module_& m) {
  py::class_<registration::RegistrationResult>(m, "Registration", "A registration of `moving` onto `fixed` (register()).")
      .def_readonly("gamma", &registration::RegistrationResult::gamma, "gamma(grid node), (N, 3) unit vectors.")
      .def_readonly("rotation", &registration::RegistrationResult::rotation, "The rotation O, (3, 3).")
      .def_readonly("registered", &registration::RegistrationResult::registered, "O (f2 o gamma), (N, 3).")
      .def_readonly("energy", &registration::RegistrationResult::energy, "E after every accepted step.")
      .def_readonly("initial_energy", &registration::RegistrationResult::initial_energy)
      .def_readonly("final_energy", &registration::RegistrationResult::final_energy)
      .def_readonly("iterations", &registration::RegistrationResult::iterations)
      .def_readonly("min_jacobian", &registration::RegistrationResult::min_jacobian, "Smallest cell area ratio of gamma.")
      .def_property_readonly("status", [](const registration::RegistrationResult& r) { return std::string(registration::to_string(r.status)); })
      .def_readonly("seconds", &registration::RegistrationResult::seconds);

  m.def(
      "register",
      [](const shape_space::PreShape& fixed, const shape_space::PreShape& moving) {
        same_grid(fixed, moving);
        py::gil_scoped_release release;
        return shape_space::register_for_distance(fixed.grid(), fixed.surface(), moving.surface(), distance_options(fixed, false));
      },
      arg("fixed"), arg("moving"), R"(Register `moving` onto `fixed`: the rotation and the landmark-preserving
re-parameterisation gamma that minimise || Q(fixed) - Q(O (moving o gamma)) ||^2, from the
identity, with the library's default options (the registration stage of shape_distance).)");

  py::class_<shape_space::DistanceResult>(m, "Geodesic", "A geodesic between two shapes (geodesic()).")
      .def_readonly("distance", &shape_space::DistanceResult::distance, "Its length, the shape distance.")
      .def_readonly("flipped", &shape_space::DistanceResult::flipped, "True: a was registered onto b.")
      .def_readonly("registration", &shape_space::DistanceResult::registration)
      .def_property_readonly("path", [](const shape_space::DistanceResult& r) { return r.path.path; },
                             "The T+1 surfaces of the path, a list of (N, 3) arrays (copies).")
      .def_property_readonly("energy", [](const shape_space::DistanceResult& r) { return r.path.energy; })
      .def_property_readonly("speed_ratio", [](const shape_space::DistanceResult& r) { return r.path.speed_ratio(); },
                             "E / L^2 of the path (1: constant speed).")
      .def_property_readonly("shoot_a", [](const shape_space::DistanceResult& r) -> const Points& { return r.path.shoot_a; }, kView)
      .def_property_readonly("shoot_b", [](const shape_space::DistanceResult& r) -> const Points& { return r.path.shoot_b; }, kView)
      .def_readonly("seconds", &shape_space::DistanceResult::seconds);

  m.def(
      "geodesic",
      [](const shape_space::PreShape& a, const shape_space::PreShape& b, bool symmetric) {
        same_grid(a, b);
        py::gil_scoped_release release;
        return shape_space::shape_distance(a.grid(), a.surface(), b.surface(), distance_options(a, symmetric));
      },
      arg("a"), arg("b"), arg("symmetric") = true, R"(The geodesic between two shapes on one grid: registration (both ways with
symmetric=True, keeping the shorter, so d(a, b) = d(b, a)), then path straightening under the
pull-back of the L2 metric on q-maps. What `atlas geodesic` computes.)");

  m.def(
      "shape_distance",
      [](const shape_space::PreShape& a, const shape_space::PreShape& b, bool symmetric) {
        same_grid(a, b);
        py::gil_scoped_release release;
        return shape_space::shape_distance(a.grid(), a.surface(), b.surface(), distance_options(a, symmetric)).distance;
      },
      arg("a"), arg("b"), arg("symmetric") = true, "The shape distance d(a, b): geodesic(a, b, symmetric).distance.");

  py::class_<shape_space::LogResult>(m, "LogMap", "log_mu(f) (log_map()).")
      .def_readonly("v", &shape_space::LogResult::v, "The tangent vector at mu, (N, 3); its norm at mu is the distance.")
      .def_readonly("distance", &shape_space::LogResult::distance)
      .def_readonly("registered", &shape_space::LogResult::registered, "Where the geodesic ends, (N, 3).")
      .def_readonly("registration", &shape_space::LogResult::registration);
  m.def(
      "log_map",
      [](const shape_space::PreShape& mu, const shape_space::PreShape& f) {
        same_grid(mu, f);
        py::gil_scoped_release release;
        return shape_space::log_map(mu, f);
      },
      arg("mu"), arg("f"), "The log map: f registered onto mu, the shooting vector of the geodesic from mu.");

  py::class_<shape_space::ExpResult>(m, "ExpMap", "exp_mu(v) (exp_map()).")
      .def_readonly("f", &shape_space::ExpResult::f, "exp_mu(v), (N, 3) (not normalised).")
      .def_readonly("length", &shape_space::ExpResult::length)
      .def_property_readonly("status", [](const shape_space::ExpResult& r) { return std::string(shape_space::to_string(r.status)); })
      .def_property_readonly("converged", [](const shape_space::ExpResult& r) { return r.status == shape_space::ExpStatus::Converged; });
  m.def(
      "exp_map",
      [](const shape_space::PreShape& mu, const Points& v) {
        py::gil_scoped_release release;
        return shape_space::exp_map(mu, v, shape_space::ExpOptions::matching(shape_space::LogOptions().path));
      },
      arg("mu"), arg("v"), R"(The exp map: the geodesic from mu with initial velocity v ((N, 3)), shot by Newton steps
on the discretisation log_map's paths use, so exp_map(mu, log_map(mu, f).v) returns the registered f.)");

  m.def("q_map", [](const sphere::Grid& g, const Points& f) { return qmap::q_map(g, f); }, arg("grid"), arg("f"),
        "Q(f) = sqrt(|a|) f of a surface on a grid, (N, 3).");
  m.def("l2_norm", [](const sphere::Grid& g, const Points& x) { return sphere::norm(g, x); }, arg("grid"), arg("x"),
        "The L2 norm on the sphere of an (N, 3) field (the quadrature of the grid).");
  m.def("inner", &shape_space::inner, arg("mu"), arg("v"), arg("w"),
        "<<v, w>>_mu: the pull-back of the L2 metric on q-maps at mu.");
  m.def("norm", &shape_space::norm, arg("mu"), arg("v"), "||v||_mu.");

  py::class_<stats::KarcherIteration>(m, "KarcherIteration")
      .def_readonly("sum_squares", &stats::KarcherIteration::sum_squares)
      .def_readonly("gradient_norm", &stats::KarcherIteration::gradient_norm)
      .def_readonly("step", &stats::KarcherIteration::step);
  py::class_<stats::KarcherResult>(m, "KarcherMean", "A Karcher mean (karcher_mean()).")
      .def_readonly("mean", &stats::KarcherResult::mean)
      .def_readonly("start", &stats::KarcherResult::start, "Index of the starting shape.")
      .def_readonly("trace", &stats::KarcherResult::trace, "Every accepted iterate (trace[0]: the start).")
      .def_property_readonly("shooting", [](const stats::KarcherResult& r) {
        std::vector<Points> v;
        for (const auto& l : r.logs) v.push_back(l.v);
        return v;
      }, "The shooting vectors at the mean, one (N, 3) array per shape.")
      .def_property_readonly("distances", [](const stats::KarcherResult& r) {
        std::vector<double> d;
        for (const auto& l : r.logs) d.push_back(l.distance);
        return d;
      })
      .def_property_readonly("status", [](const stats::KarcherResult& r) { return std::string(stats::to_string(r.status)); })
      .def_readonly("seconds", &stats::KarcherResult::seconds);
  m.def(
      "karcher_mean",
      [](const std::vector<shape_space::PreShape>& shapes, int max_iterations, double tolerance) {
        stats::KarcherOptions o;
        o.max_iterations = max_iterations;
        o.tolerance = tolerance;
        py::gil_scoped_release release;
        return stats::karcher_mean(shapes, o);
      },
      arg("shapes"), arg("max_iterations") = stats::KarcherOptions().max_iterations,
      arg("tolerance") = stats::KarcherOptions().tolerance,
      R"(The Karcher mean by gradient descent in shape space (docs/statistics.md): log maps of every
shape at the current mean (in parallel), a step along their average with the exp map; stops when
||vbar|| <= tolerance sqrt(F / N) or after max_iterations.)");

  py::class_<stats::TangentPca>(m, "TangentPca", "Tangent PCA at a mean (tangent_pca()).")
      .def_readonly("variance", &stats::TangentPca::variance, "The eigenvalues lambda_k, decreasing.")
      .def_readonly("modes", &stats::TangentPca::modes, "Metric-orthonormal modes, (N, 3) each.")
      .def_readonly("scores", &stats::TangentPca::scores, "(shapes, k) scores <<v_i, e_k>>_mu.")
      .def_readonly("total_variance", &stats::TangentPca::total_variance)
      .def_property_readonly("explained", &stats::TangentPca::explained, "Explained-variance ratios.");
  m.def(
      "tangent_pca",
      [](const shape_space::PreShape& mu, const std::vector<Points>& v, int modes) {
        py::gil_scoped_release release;
        return stats::tangent_pca(mu, v, modes);
      },
      arg("mu"), arg("shooting"), arg("modes") = 0,
      "Tangent PCA of shooting vectors at mu under the pull-back metric (modes <= 0: all).");
}

}  // namespace atlas::python
