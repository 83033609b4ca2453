// shapeatlas._core: the atlas file. An Atlas is a path: every call opens the file (read-only for
// reads, as the one writer for writes: io::AtlasWriter, atomic commits, AtlasBusy when another
// writer holds it) and closes it again, so a Python session and the atlas commands can take turns
// on one file. The computations are the pipeline's, as in the commands.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/retrieval_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/pipeline/symmetry_workflow.h"
#include "bindings.h"

namespace py = pybind11;
using py::arg;

namespace atlas::python {
namespace {

struct Atlas {
  std::string path;
};

py::dict shape_dict(const io::ShapeRecord& s) {
  py::dict d;
  d["id"] = s.id;
  d["name"] = s.name;
  d["label"] = s.label;
  d["source"] = s.source_path;
  d["sha256"] = s.sha256;
  d["added"] = s.added;
  d["vertices"] = s.mesh.V;
  d["faces"] = s.mesh.F;
  d["landmarks"] = s.landmark_vertices;
  d["landmark_names"] = s.landmark_names;
  d["landmark_points"] = s.landmark_points;
  d["surface"] = s.grid_surface ? py::cast(*s.grid_surface) : py::none();
  d["quality"] = s.quality;
  return d;
}

py::dict matrix_dict(const io::DistanceMatrix& m) {
  py::dict d;
  d["ids"] = m.ids;
  d["matrix"] = m.d;
  d["computed"] = Eigen::MatrixXi(m.computed.cast<int>());
  d["options"] = m.options_json;
  return d;
}

std::vector<std::string> ids_or_class(const std::string& atlas, const std::vector<std::string>& ids, const std::string& label) {
  if (!ids.empty()) return ids;
  const io::AtlasReader r(atlas);
  return pipeline::shapes_of_class(r, label);
}

}  // namespace

void bind_atlas(py::module_& m) {
  // AtlasBusy is an IoError in the library, and so in Python
  py::register_exception<io::AtlasBusy>(m, "AtlasBusy", m.attr("IoError").ptr());

  py::class_<Atlas>(m, "Atlas", R"(An HDF5 atlas file (docs/atlas-format.md): shapes, landmarks, registrations,
geodesics, distances, means and the PCA model. Atlas(path) opens an existing one;
Atlas.create(path, grid) makes a new one. Each call opens and closes the file.)")
      .def(py::init([](const std::string& path) {
             io::AtlasReader r(path);  // it exists and is an atlas
             return Atlas{path};
           }),
           arg("path"))
      .def_static(
          "create",
          [](const std::string& path, const sphere::Grid& grid, bool overwrite) {
            io::AtlasWriter::create(path, grid, overwrite);
            return Atlas{path};
          },
          arg("path"), arg("grid") = sphere::Grid(), arg("overwrite") = false, "A new, empty atlas on `grid` (`atlas init`).")
      .def_readonly("path", &Atlas::path)
      .def_property_readonly("grid", [](const Atlas& a) { return std::make_shared<sphere::Grid>(io::AtlasReader(a.path).grid()); })
      .def("shape_ids", [](const Atlas& a) { return io::AtlasReader(a.path).shape_ids(); }, "Shape ids in the order they were added.")
      .def("shape", [](const Atlas& a, const std::string& id) {
             const io::AtlasReader r(a.path);
             return shape_dict(r.shape(pipeline::resolve_shape(r, id)));
           }, arg("id"), "One shape (by id or name) as a dict: mesh, landmarks, grid surface (None if not parameterised), quality.")
      .def("pre_shape", [](const Atlas& a, const std::string& id) {
             const io::AtlasReader r(a.path);
             return pipeline::load_pre_shape(r, pipeline::resolve_shape(r, id));
           }, arg("id"), "A parameterised shape as a PreShape (with the atlas's standard landmarks).")
      .def("info", [](const Atlas& a) {
             const io::AtlasSummary s = io::AtlasReader(a.path).summary();
             py::dict d;
             d["shapes"] = s.shapes;
             d["parameterised"] = s.parameterised;
             d["classes"] = s.classes;
             d["landmarks"] = s.landmarks;
             d["grid"] = py::make_tuple(s.n_theta, s.n_phi);
             d["registrations"] = s.registrations;
             d["geodesics"] = s.geodesics;
             d["means"] = s.means;
             d["pca_modes"] = s.pca_modes;
             d["distances_computed"] = s.distances_computed;
             d["distances_total"] = s.distances_total;
             return d;
           }, "What `atlas info` prints, as a dict.")
      .def(
          "add",
          [](const Atlas& a, const std::vector<std::tuple<std::string, std::string, std::string, std::string>>& items,
             const std::string& list, int batch, const std::string& layout, std::optional<int> embedding_starts,
             std::optional<double> area_weight) {
            if (layout != "first" && layout != "typical")
              throw py::value_error("layout must be 'first' or 'typical', not '" + layout + "'");
            if (embedding_starts && (*embedding_starts < 1 || *embedding_starts > param::EmbedOptions::kMaxStart + 1))
              throw py::value_error("embedding_starts must be 1 to " + std::to_string(param::EmbedOptions::kMaxStart + 1) +
                                    ", not " + std::to_string(*embedding_starts));
            // the range of `atlas add --area-weight`
            if (area_weight && !(*area_weight >= 0 && *area_weight <= 10))
              throw py::value_error("area_weight must be 0 to 10, not " + std::to_string(*area_weight));
            std::vector<pipeline::AddItem> todo;
            if (!list.empty()) todo = pipeline::read_add_list(list);
            for (const auto& [mesh, lm, label, name] : items) todo.push_back({mesh, lm, label, name});
            pipeline::AddOptions o;
            o.batch = batch;
            o.typical_layout = layout == "typical";
            // as `atlas add`: an option not given takes the value the atlas's shapes were made with
            // (none yet: 3 starts, area weight 2); one given wins
            o.param.embed.area_weight = area_weight.value_or(2.0);
            o.param.embedding_starts = embedding_starts.value_or(param::ParamOptions{}.embedding_starts);
            o.area_weight_from_atlas = !area_weight;
            o.embedding_starts_from_atlas = !embedding_starts;
            std::vector<std::string> added, failed;
            std::string layout_from;
            pipeline::AddSummary s;
            {
              py::gil_scoped_release release;
              s = pipeline::add_shapes(a.path, todo, o, [&](const pipeline::AddEvent& e) {
                if (e.kind == pipeline::AddEvent::Kind::Added) added.push_back(e.id);
                if (e.kind == pipeline::AddEvent::Kind::Failed) failed.push_back(e.message);
                if (e.kind == pipeline::AddEvent::Kind::LayoutChosen) layout_from = e.item->mesh;
              });
            }
            // the failures are in the result, and also warned (RuntimeWarning, one per mesh, each naming its
            // file), so that a script that does not look at `failed` does not go on unaware
            for (const auto& m : failed)
              if (PyErr_WarnEx(PyExc_RuntimeWarning, ("shapeatlas: not added: " + m).c_str(), 1) != 0)
                throw py::error_already_set();  // warnings turned into errors (-W error)
            py::dict d;
            d["added"] = added;
            d["skipped"] = s.skipped;
            d["failed"] = failed;
            d["layout_from"] = layout_from;
            return d;
          },
          arg("items") = std::vector<std::tuple<std::string, std::string, std::string, std::string>>(), arg("list") = "",
          arg("batch") = 1, arg("layout") = "first", arg("embedding_starts") = py::none(), arg("area_weight") = py::none(),
          R"(Add meshes (`atlas add`): items = [(mesh, landmarks, label, name), ...] ('' for none)
and/or a list file. Each is checked, parameterised and stored; a file already present is skipped;
a failure is reported (in `failed`, and as a RuntimeWarning naming the file) and the others go on. layout = 'typical': into an atlas without a layout,
the most typical new shape is added first and sets it (`atlas add --layout-from typical`).
embedding_starts: starts of each spherical embedding, 1-8 (`atlas add --embedding-starts`);
area_weight: the embedding energy's area weight, 0-10 (`--area-weight`). Either one left None takes
the value the atlas's parameterised shapes were made with (none yet: 3 starts, weight 2), as the
command does without its flag.
Returns {added: [ids], skipped: n, failed: [messages], layout_from: the mesh that set the layout
by that rule, or ''}.)")
      .def(
          "register",
          [](const Atlas& a, const std::string& fixed, const std::string& moving) {
            py::gil_scoped_release release;
            return pipeline::register_in_atlas(a.path, fixed, moving).result;
          },
          arg("fixed"), arg("moving"), "Register and store (/registrations/FIXED__MOVING), as `atlas register`.")
      .def(
          "geodesic",
          [](const Atlas& a, const std::string& x, const std::string& y, bool symmetric, bool store_path) {
            shape_space::DistanceOptions o;
            o.symmetric = symmetric;
            py::gil_scoped_release release;
            return pipeline::geodesic_in_atlas(a.path, x, y, o, store_path).result;
          },
          arg("a"), arg("b"), arg("symmetric") = true, arg("store_path") = false,
          "The geodesic between two stored shapes, stored under /geodesics (as `atlas geodesic ATLAS --fixed A --moving B`).")
      .def(
          "distances",
          [](const Atlas& a, const std::vector<std::string>& ids, bool symmetric, int batch,
             const std::function<void(int, int)>& progress) {
            shape_space::DistanceOptions o;
            o.symmetric = symmetric;
            std::optional<pipeline::StoredDistances> r;
            {
              py::gil_scoped_release release;
              r = pipeline::distances_in_atlas(a.path, ids, o, batch, [&](const pipeline::DistancesProgress& p) {
                if (progress) {
                  py::gil_scoped_acquire gil;
                  progress(p.done, p.total);
                }
              });
            }
            py::dict d = matrix_dict(r->matrix);
            d["computed_now"] = r->computed;
            d["reused"] = r->reused;
            return d;
          },
          arg("ids") = std::vector<std::string>(), arg("symmetric") = true, arg("batch") = 8, arg("progress") = nullptr,
          R"(The distance matrix of the shapes `ids` (default: all parameterised), computing only the
missing pairs (in parallel, committed every `batch` pairs), as `atlas distances`. Returns
{ids, matrix (n, n), computed (n, n) 0/1, options, computed_now, reused}.)")
      .def("stored_distances", [](const Atlas& a) -> py::object {
             const auto d = io::AtlasReader(a.path).distances();
             return d ? py::object(matrix_dict(*d)) : py::object(py::none());
           }, "The stored /distances (every shape ever asked for), or None.")
      .def(
          "mean",
          [](const Atlas& a, const std::string& name, const std::vector<std::string>& ids, const std::string& label,
             int max_iterations) {
            const std::vector<std::string> which = ids_or_class(a.path, ids, label);
            stats::KarcherOptions o;
            o.max_iterations = max_iterations;
            py::gil_scoped_release release;
            return pipeline::mean_in_atlas(a.path, which, name, o).result;
          },
          arg("name") = "mean", arg("ids") = std::vector<std::string>(), arg("label") = "",
          arg("max_iterations") = stats::KarcherOptions().max_iterations,
          "The Karcher mean of `ids` (or of class `label`, or of all shapes), stored as mean:NAME (`atlas mean`).")
      .def("mean_names", [](const Atlas& a) { return io::AtlasReader(a.path).mean_names(); })
      .def("load_mean", [](const Atlas& a, const std::string& name) { return pipeline::load_mean(io::AtlasReader(a.path), name); },
           arg("name"), "A stored mean as a PreShape.")
      .def(
          "pca",
          [](const Atlas& a, const std::string& mean, int modes) {
            py::gil_scoped_release release;
            return pipeline::pca_in_atlas(a.path, mean, modes).pca;
          },
          arg("mean") = "mean", arg("modes") = 0, "Tangent PCA at a stored mean, stored as the atlas's PCA model (`atlas pca`).")
      .def("pca_model", [](const Atlas& a) -> py::object {
             const auto p = io::AtlasReader(a.path).pca_model();
             if (!p) return py::none();
             py::dict d;
             d["mean_name"] = p->mean_name;
             d["variance"] = p->variance;
             d["scores"] = p->scores;
             d["shape_ids"] = p->shape_ids;
             d["basis"] = p->basis;
             return d;
           }, "The stored PCA model (variance, scores, shape_ids, basis (3N, k)), or None.")
      .def(
          "query",
          [](const Atlas& a, const std::string& mesh, const std::string& landmarks, const std::string& shape, int k,
             bool brute_force) {
            if (mesh.empty() == shape.empty()) throw InvalidArgument("query: give a mesh (with its landmark file) or a stored shape");
            stats::RetrievalOptions o;
            o.k = k;
            o.brute_force = brute_force;
            std::optional<pipeline::AtlasQuery> q;
            {
              py::gil_scoped_release release;
              q = shape.empty() ? pipeline::query_mesh(a.path, mesh, landmarks, o) : pipeline::query_shape(a.path, shape, o);
            }
            std::vector<std::string> ids, labels;
            for (int i : q->result.nearest) {
              ids.push_back(q->ids[static_cast<size_t>(i)]);
              labels.push_back(q->labels[static_cast<size_t>(i)]);
            }
            py::dict d;
            d["ids"] = ids;
            d["labels"] = labels;
            d["distances"] = q->result.distances;
            d["computed"] = q->result.computed;
            d["skipped"] = q->result.skipped;
            return d;
          },
          arg("mesh") = "", arg("landmarks") = "", arg("shape") = "", arg("k") = 3, arg("brute_force") = false,
          R"(The k nearest parameterised shapes by the elastic distance (`atlas query`), with the pruning
that skips geodesics which cannot enter the top k (the ranking is the brute-force one): of a new
mesh with its landmark file (not stored), or of a stored shape (id or name; left out of the
candidates). Returns {ids, labels, distances} nearest first, and the geodesics computed and skipped.)")
      .def(
          "classify",
          [](const Atlas& a, const std::string& mesh, const std::string& landmarks, int k) {
            std::optional<pipeline::MeshClassification> c;
            {
              py::gil_scoped_release release;
              c = pipeline::classify_mesh(a.path, mesh, landmarks, k);
            }
            py::dict d;
            d["predicted"] = c->predicted;
            d["neighbours"] = c->neighbours;
            d["labels"] = c->labels;
            return d;
          },
          arg("mesh"), arg("landmarks"), arg("k") = 1,
          R"(A new mesh (with its landmark file, not stored) classified by its k nearest labelled shapes
(`atlas classify ATLAS MESH`). Returns {predicted, neighbours [(id, distance)] nearest first, labels}.)")
      .def(
          "symmetry",
          [](const Atlas& a, const std::vector<std::string>& ids, int rounds, bool store, bool symmetric_embedding,
             std::optional<double> max_mirror_gap, int symmetrise_iterations, int pull_sweeps) {
            shape_space::SymmetryOptions o;
            o.symmetrise_rounds = rounds;
            pipeline::SymmetryRun run;
            run.symmetric_embedding = symmetric_embedding;
            // the command's ranges (symmetry_in_atlas checks the options again, before any work)
            if (max_mirror_gap && !(*max_mirror_gap >= 0 && *max_mirror_gap <= 1))
              throw InvalidArgument("symmetry: max_mirror_gap must be 0 to 1 (None: every mesh), not " +
                                    std::to_string(*max_mirror_gap));
            if (symmetrise_iterations < 0 || symmetrise_iterations > param::kMaxUntangleBudget)
              throw InvalidArgument("symmetry: symmetrise_iterations must be 0 to " +
                                    std::to_string(param::kMaxUntangleBudget) + ", not " +
                                    std::to_string(symmetrise_iterations));
            if (pull_sweeps < 0 || pull_sweeps > param::kMaxPullSweeps)
              throw InvalidArgument("symmetry: pull_sweeps must be 0 to " + std::to_string(param::kMaxPullSweeps) +
                                    ", not " + std::to_string(pull_sweeps));
            if (max_mirror_gap) run.symmetrize.max_mirror_gap = *max_mirror_gap;
            run.symmetrize.total_untangle_iterations = symmetrise_iterations;
            run.symmetrize.pull_sweeps = pull_sweeps;
            std::vector<pipeline::StoredSymmetry> runs;
            {
              py::gil_scoped_release release;
              runs = pipeline::symmetry_in_atlas(a.path, ids, o, store, {}, run);
            }
            py::list out;
            for (const auto& s : runs) {
              py::dict d;
              d["id"] = s.id;
              d["name"] = s.name;
              d["asymmetry"] = s.result.asymmetry;
              d["chord"] = s.result.chord;
              d["rounds"] = s.result.rounds;
              d["scored_round"] = s.result.scored_round;
              d["resampled"] = s.result.resampled;
              d["symmetric_embedding"] = s.symmetric_embedding;
              d["mirror_gap"] = s.mirror_gap;
              d["embedding_asymmetry"] = s.embedding_asymmetry;
              d["symmetrised"] = s.result.symmetrised;
              d["seconds"] = s.seconds;
              out.append(d);
            }
            return out;
          },
          arg("ids") = std::vector<std::string>(), arg("rounds") = shape_space::SymmetryOptions().symmetrise_rounds,
          arg("store") = false, arg("symmetric_embedding") = true, arg("max_mirror_gap") = py::none(),
          arg("symmetrise_iterations") = param::SymmetrizeOptions{}.total_untangle_iterations,
          arg("pull_sweeps") = param::SymmetrizeOptions{}.pull_sweeps,
          R"(Asymmetry of stored shapes (`atlas symmetry`): the elastic distance of each shape (`ids`, ids or
names; default all parameterised) to its mirror image with the paired landmarks swapped, after
`rounds` rounds that make its parameterisation mirror-symmetric, and its symmetrised shape (the
geodesic's midpoint). symmetric_embedding: also score the mesh on a mirror-symmetric embedding and
keep the shorter geodesic (False = `--plain-embedding`; mirror_gap: the mean distance of a reflected
vertex to the mesh over its bounding-box diagonal, -1 where no mesh was measured). As the command's
options: max_mirror_gap (`--max-mirror-gap`; None: every mesh), symmetrise_iterations
(`--symmetrise-iterations`, the embedding's untangling budget), pull_sweeps (`--pull-sweeps`; 0: the
steps alone); bad values raise InvalidArgument before any work. store=True writes /symmetry/ID.
Returns [{id, name, asymmetry, chord, rounds, scored_round, resampled, symmetric_embedding,
mirror_gap, embedding_asymmetry (the symmetric embedding's mean chord to its mirror, -1: none made),
symmetrised (N, 3), seconds}].)")
      .def("__repr__", [](const Atlas& a) { return "Atlas('" + a.path + "')"; });
}

}  // namespace atlas::python
