#include "surface_inputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/sphere/grid_ops.h"

namespace atlas::app {


// target: the grid to resample onto; `force` resamples native-layout files too (else they keep
// their own grid and a mismatch is reported by the caller). Pole-layout files always resample.
Input load(const std::string& path, const std::optional<sphere::Grid>& target, bool force) {
  const std::string text = read_file(path);
  // peek at the header: an odd azimuth count means the pole-including layout
  std::istringstream in(text);
  std::string line;
  int n1 = 0, n2 = 0;
  while (std::getline(in, line)) {
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    if (ls >> n1 >> n2) break;
  }
  Input in_;
  in_.path = path;
  if (n2 % 2 == 1) {
    const sphere::PoleGrid pg = sphere::read_pole_grid(path);
    in_.grid = target.value_or(sphere::Grid());
    in_.f = sphere::resample_pole_grid(pg, in_.grid);
    in_.samples = pg.f;
    in_.sample_dirs.resize(pg.f.rows(), 3);
    for (int k = 0; k < pg.f.rows(); ++k) in_.sample_dirs.row(k) = pg.direction(k).transpose();
  } else {
    const sphere::GridSurface gs = sphere::read_grid_surface(path);
    in_.samples = gs.f;
    in_.sample_dirs = gs.grid.points();
    if (force && target && !(*target == gs.grid)) {
      in_.grid = *target;
      in_.f = sphere::interpolate(gs.grid, gs.f, target->points());
    } else {
      in_.grid = gs.grid;
      in_.f = gs.f;
    }
  }
  return in_;
}

Points landmark_dirs(const Input& in, const landmarks::LandmarkSet& set) {
  Points d(set.size(), 3);
  for (int k = 0; k < set.size(); ++k) d.row(k) = in.sample_dirs.row(set.items[k].vertex);
  return d;
}

mesh::VertexColors node_colors(const sphere::Grid& g) {
  const Points pts = sphere::grid_mesh_vertices(g, g.points());
  mesh::VertexColors c(pts.rows(), 3);
  for (int k = 0; k < pts.rows(); ++k) {
    const Vec3 s = pts.row(k).normalized();
    for (int d = 0; d < 3; ++d) c(k, d) = static_cast<std::uint8_t>(std::lround(127.5 * (1.0 + s[d])));
  }
  return c;
}

void export_pair(const std::string& dir, const sphere::Grid& g, const Points& f1, const Points& reg) {
  std::filesystem::create_directories(dir);
  const mesh::VertexColors c = node_colors(g);
  mesh::TriMesh m{sphere::grid_mesh_vertices(g, f1), sphere::grid_triangulation(g)};
  mesh::write_ply_colored(dir + "/fixed.ply", m, c);
  m.V = sphere::grid_mesh_vertices(g, reg);
  mesh::write_ply_colored(dir + "/moving_registered.ply", m, c);
  std::cout << "wrote " << dir << "/fixed.ply and " << dir
            << "/moving_registered.ply (same colour = corresponding points)\n";
}

void load_pair(const std::string& a, const std::string& b, const std::vector<int>& grid_arg, Input& A, Input& B) {
  std::optional<sphere::Grid> target;
  if (!grid_arg.empty()) {
    if (grid_arg.size() != 2) throw InvalidArgument("--grid needs two numbers: N_THETA N_PHI");
    target = sphere::Grid(grid_arg[0], grid_arg[1]);
  }
  const bool force = target.has_value();
  A = load(a, target, force);
  if (!target) target = A.grid;
  B = load(b, target, force);
  if (!(A.grid == B.grid))
    throw InvalidArgument(a + " is on a " + std::to_string(A.grid.n_theta()) + " x " + std::to_string(A.grid.n_phi()) +
                          " grid, " + b + " on " + std::to_string(B.grid.n_theta()) + " x " +
                          std::to_string(B.grid.n_phi()) + ": give --grid N_THETA N_PHI to resample both");
}

LandmarkSetup prepare_landmarks(const std::vector<std::string>& files, const Input& A, const Input& B,
                                const sphere::Grid& g) {
  if (files.size() != 2) throw InvalidArgument("--landmarks needs two files: one for A, one for B");
  const mesh::TriMesh ma{A.samples, Faces()}, mb{B.samples, Faces()};
  const auto la = landmarks::read_landmarks(files[0], ma), lb = landmarks::read_landmarks(files[1], mb);
  landmarks::check_collection({la, lb});
  const Points da = landmark_dirs(A, la), db = landmark_dirs(B, lb);
  LandmarkSetup s;
  s.count = la.size();
  s.standard = sphere::layout_from_positions(g, da);
  s.warp_a = sphere::warp_grid_map(g, s.standard, da);
  s.warp_b = sphere::warp_grid_map(g, s.standard, db);
  if (s.warp_a.min_jacobian <= 0 || s.warp_b.min_jacobian <= 0)
    throw NumericalError("the landmark warp folds even with " + std::to_string(std::max(s.warp_a.steps, s.warp_b.steps)) +
                         " steps: the landmark configurations of A and B are not compatible");
  return s;
}

}  // namespace atlas::app
