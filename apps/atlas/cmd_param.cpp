// atlas param MESH [--landmarks FILE] -o OUT.grid.txt [--targets FILE] [--save-targets FILE]
//   [--landmarks-out FILE] [--sphere-mesh FILE] [--report FILE.json] [--n-theta N --n-phi M]
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/text_parse.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/sphere/grid_io.h"
#include "commands.h"
#include "param_report.h"

namespace atlas::app {
namespace {

struct ParamArgs {
  std::string mesh, landmarks, out, targets, save_targets, landmarks_out, sphere_mesh, report;
  int n_theta = sphere::Grid::kDefaultNTheta, n_phi = sphere::Grid::kDefaultNPhi, max_hole = 100;
  double area_weight = 2.0;
  int embedding_starts = param::ParamOptions{}.embedding_starts;
  bool force = false;
};

Points read_targets(const std::string& path, int n) {
  std::istringstream in(read_file(path));
  std::vector<Vec3> rows;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    const auto tok = text::split_ws(line);
    if (tok.empty()) continue;
    Vec3 v;
    if (tok.size() != 3 || !text::parse_double(tok[0], v.x()) || !text::parse_double(tok[1], v.y()) || !text::parse_double(tok[2], v.z()) ||
        !v.allFinite())
      throw IoError(path, "line " + std::to_string(line_no) + ": expected three finite numbers x y z");
    if (!(v.norm() > 0.5 && v.norm() < 2)) throw IoError(path, "line " + std::to_string(line_no) + ": not a unit vector");
    rows.push_back(v.normalized());
  }
  if (static_cast<int>(rows.size()) != n)
    throw IoError(path, std::to_string(rows.size()) + " target positions for " + std::to_string(n) + " landmarks");
  Points p(n, 3);
  for (int k = 0; k < n; ++k) p.row(k) = rows[k].transpose();
  return p;
}

int run_param(const ParamArgs& a) {
  // every usage error before any work or output
  if (a.landmarks.empty() && !a.targets.empty()) throw UsageError("--targets needs --landmarks");
  if (a.landmarks.empty() && !a.landmarks_out.empty()) throw UsageError("--landmarks-out needs --landmarks");
  if (!a.sphere_mesh.empty() && file_extension(a.sphere_mesh) != ".off" && file_extension(a.sphere_mesh) != ".ply")
    throw IoError(a.sphere_mesh, "cannot write format '" + file_extension(a.sphere_mesh) + "' (supported: .off .ply)");
  check_outputs({a.out, a.save_targets, a.landmarks_out, a.sphere_mesh, a.report}, a.force);
  pipeline::MeshInputOptions mo;
  mo.max_hole_edges = a.max_hole;
  const pipeline::MeshInput lm = pipeline::read_mesh_input(a.mesh, a.landmarks, mo);
  if (lm.repaired()) std::cout << a.mesh << ": repaired (" << lm.repair_note << ")\n";
  const sphere::Grid grid(a.n_theta, a.n_phi);
  std::optional<Points> targets;
  if (!a.targets.empty()) {
    if (a.landmarks.empty()) throw UsageError("--targets needs --landmarks");
    targets = read_targets(a.targets, lm.landmarks.size());
  }
  param::ParamOptions o;
  o.embed.area_weight = a.area_weight;
  o.embedding_starts = a.embedding_starts;
  o.mirror_pairs = lm.landmarks.mirror_pairs;  // a layout chosen here is mirror-symmetric
  const auto r = [&] {
    try {
      return param::parameterise_shape(lm.mesh, lm.landmarks.vertices(), targets, grid, o);
    } catch (const IoError&) {
      throw;
    } catch (const Error& e) {  // the library names the step; the user needs the file
      throw IoError(a.mesh, std::string("cannot be parameterised: ") + e.what());
    }
  }();
  print_param_report(a.mesh, static_cast<int>(lm.mesh.V.rows()), r);
  sphere::write_grid_surface(a.out, grid, r.samples, "atlas param " + a.mesh + " (mesh units, not normalised)");
  std::cout << "wrote " << a.out << "\n";
  if (!a.sphere_mesh.empty()) {
    mesh::write_mesh(a.sphere_mesh, mesh::TriMesh{r.embedding, lm.mesh.F});
    std::cout << "wrote " << a.sphere_mesh << " (the embedding as a mesh on the unit sphere)\n";
  }
  if (!a.save_targets.empty()) {
    std::string t = "# standard landmark positions on S^2 (x y z), one per landmark\n";
    char buf[128];
    for (int k = 0; k < r.targets.rows(); ++k) {
      std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g", r.targets(k, 0), r.targets(k, 1), r.targets(k, 2));
      t += buf;
      t += "  # " + lm.landmarks.items[k].name + "\n";
    }
    write_file_atomic(a.save_targets, t);
    std::cout << "wrote " << a.save_targets << "\n";
  }
  if (!a.landmarks_out.empty()) {
    if (a.landmarks.empty()) throw UsageError("--landmarks-out needs --landmarks");
    // the targets are grid nodes when chosen here; otherwise snap to the nearest node
    landmarks::LandmarkSet set;
    const Points nodes = grid.points();
    for (int k = 0; k < r.targets.rows(); ++k) {
      Eigen::Index best;
      (nodes.rowwise() - r.targets.row(k)).rowwise().squaredNorm().minCoeff(&best);
      landmarks::Landmark l;
      l.vertex = static_cast<int>(best);
      l.name = lm.landmarks.items[k].name;
      set.items.push_back(l);
    }
    set.mirror_pairs = lm.landmarks.mirror_pairs;
    landmarks::write_landmarks(a.landmarks_out, set);
    std::cout << "wrote " << a.landmarks_out << " (grid node indices of the landmarks)\n";
  }
  if (!a.report.empty()) {
    nlohmann::json j;
    j["mesh"] = a.mesh;
    j["vertices"] = lm.mesh.V.rows();
    j["grid"] = {a.n_theta, a.n_phi};
    for (const auto& [k, v] : param::quality_figures(r)) j[k] = v;
    for (const auto& [k, v] : lm.repair) j[k] = v;
    write_file_atomic(a.report, j.dump(2) + "\n");
    std::cout << "wrote " << a.report << "\n";
  }
  return r.distortion.flipped == 0 ? 0 : 1;
}

}  // namespace

Runner add_param(CLI::App& app) {
  auto args = std::make_shared<ParamArgs>();
  auto* sub = app.add_subcommand("param", "Map a closed genus-0 mesh onto the sphere and resample it on the grid");
  sub->add_option("mesh", args->mesh, "Mesh file (.off, .obj, .ply, .stl)")->required();
  sub->add_option("--landmarks", args->landmarks, "Landmark file of the mesh");
  sub->add_option("-o,--output", args->out, "Grid surface to write (text)")->required();
  sub->add_option("--targets", args->targets, "Standard landmark positions (x y z per line) to send the landmarks to");
  sub->add_option("--save-targets", args->save_targets, "Write the landmark positions used (for --targets of other shapes)");
  sub->add_option("--landmarks-out", args->landmarks_out, "Write the landmarks as grid node indices of the output");
  sub->add_option("--sphere-mesh", args->sphere_mesh, "Write the embedding as a mesh on the unit sphere");
  sub->add_option("--report", args->report, "Write the quality report as JSON");
  add_grid_options(sub, args->n_theta, args->n_phi);
  add_max_hole_option(sub, args->max_hole);
  add_area_weight_option(sub, args->area_weight);
  add_embedding_starts_option(sub, args->embedding_starts);
  add_force_option(sub, args->force);
  return [args] { return run_param(*args); };
}

}  // namespace atlas::app
