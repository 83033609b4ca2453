#include "atlas/pipeline/grid_inputs.h"

#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"

namespace atlas::pipeline {

GridInput read_grid_input(const std::string& path, const std::optional<sphere::Grid>& target, bool force) {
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
  GridInput out;
  out.path = path;
  if (n2 % 2 == 1) {
    const sphere::PoleGrid pg = sphere::read_pole_grid(path);
    out.grid = target.value_or(sphere::Grid());
    out.f = sphere::resample_pole_grid(pg, out.grid);
    out.samples = pg.f;
    out.sample_dirs.resize(pg.f.rows(), 3);
    for (int k = 0; k < pg.f.rows(); ++k) out.sample_dirs.row(k) = pg.direction(k).transpose();
  } else {
    const sphere::GridSurface gs = sphere::read_grid_surface(path);
    out.samples = gs.f;
    out.sample_dirs = gs.grid.points();
    if (force && target && !(*target == gs.grid)) {
      out.grid = *target;
      out.f = sphere::interpolate(gs.grid, gs.f, target->points());
    } else {
      out.grid = gs.grid;
      out.f = gs.f;
    }
  }
  return out;
}

namespace {
Points landmark_dirs(const GridInput& in, const landmarks::LandmarkSet& set) {
  Points d(set.size(), 3);
  for (int k = 0; k < set.size(); ++k) d.row(k) = in.sample_dirs.row(set.items[k].vertex);
  return d;
}
}  // namespace

SurfacePair read_surface_pair(const std::string& a, const std::string& b, const std::vector<int>& grid_size,
                              const std::vector<std::string>& landmark_files) {
  std::optional<sphere::Grid> target;
  if (!grid_size.empty()) {
    if (grid_size.size() != 2) throw InvalidArgument("a grid needs two numbers: N_THETA N_PHI");
    target = sphere::Grid(grid_size[0], grid_size[1]);
  }
  const bool force = target.has_value();
  const GridInput A = read_grid_input(a, target, force);
  if (!target) target = A.grid;
  const GridInput B = read_grid_input(b, target, force);
  if (!(A.grid == B.grid))
    throw InvalidArgument(a + " is on a " + std::to_string(A.grid.n_theta()) + " x " + std::to_string(A.grid.n_phi()) +
                          " grid, " + b + " on " + std::to_string(B.grid.n_theta()) + " x " +
                          std::to_string(B.grid.n_phi()) + ": give --grid N_THETA N_PHI to resample both");
  auto grid = std::make_shared<const sphere::Grid>(A.grid);
  // a surface that cannot be normalised (zero area, NaN) is a problem of its file
  auto usable = [&](const GridInput& in) {
    try {
      return qmap::normalise(*grid, in.f);
    } catch (const NumericalError& e) {
      throw IoError(in.path, std::string("not a usable surface: ") + e.what());
    } catch (const InvalidArgument& e) {
      throw IoError(in.path, std::string("not a usable surface: ") + e.what());
    }
  };
  const Points fa = usable(A), fb = usable(B);
  if (landmark_files.empty()) {
    return SurfacePair{grid, shape_space::PreShape::normalised(grid, A.f), shape_space::PreShape::normalised(grid, B.f),
                       0, Points(), {}, {}};
  }
  if (landmark_files.size() != 2) throw InvalidArgument("landmarks need two files: one for A, one for B");
  const mesh::TriMesh ma{A.samples, Faces()}, mb{B.samples, Faces()};
  const auto la = landmarks::read_landmarks(landmark_files[0], ma), lb = landmarks::read_landmarks(landmark_files[1], mb);
  landmarks::check_collection({la, lb});
  const Points da = landmark_dirs(A, la), db = landmark_dirs(B, lb);
  // A's landmarks set the layout: two of them on one grid node is a problem of A's landmark file
  const Points standard = [&] {
    try {
      return sphere::layout_from_positions(*grid, da);
    } catch (const InvalidArgument& e) {
      std::string why = e.what();
      if (why.rfind("layout_from_positions: ", 0) == 0) why = why.substr(23);
      throw IoError(landmark_files[0], why + " of " + A.path + " (landmarks closer than the grid spacing; a finer grid, or other landmarks)");
    }
  }();
  sphere::WarpResult wa, wb;
  auto warped = [&](const GridInput& in, const Points& f, const Points& dirs, sphere::WarpResult& w) {
    try {
      return shape_space::warp_to_layout(grid, f, dirs, standard, &w);
    } catch (const NumericalError& e) {
      throw NumericalError(in.path + ": " + e.what() + " (are the landmark configurations of A and B compatible?)");
    }
  };
  shape_space::PreShape pa = warped(A, fa, da, wa), pb = warped(B, fb, db, wb);
  return SurfacePair{grid, std::move(pa), std::move(pb), la.size(), standard, wa, wb};
}

}  // namespace atlas::pipeline
