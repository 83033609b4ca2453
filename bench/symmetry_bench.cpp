// Symmetry scores on real shapes (docs/statistics.md, "Symmetry"): for each TOSCA class (cat, dog,
// horse) pose 0 is parameterised with its mirror-symmetric layout, the next pose onto the same layout,
// and two deliberately asymmetric copies of pose 0 are made by pushing its front-left foot outward
// (+x, the left side) with a smooth Gaussian bump (standard deviation 0.08 of the bounding-box
// diagonal, push 0.06, 0.12 and 0.25 of it) applied to the mesh on pose 0's embedding, so that pose 0 and its
// deformed copies share one parameterisation and differ only by the deformation; a third copy is
// the pushed mesh parameterised afresh (what atlas add would store; scripts/deform_mesh.py and
// scripts/tosca_symmetry.sh); and a copy with its left half (x beyond the plane of the pairs'
// midpoints) stretched 30% across, on the same parameterisation and re-embedded. Prints each score, its
// chord, the time per score and the round scored, and the symmetrised midpoints' scores for pose 0, the
// copy pushed 0.12 and the stretched copy, at the default grid (72 x 144). The shapes made from meshes
// carry them as their sources (the rounds resample the mesh; the deformed copies on pose 0's
// parameterisation are the deformed vertices on pose 0's embedding). ROUNDS: the symmetrising
// rounds of the parameterisation (shape_space::SymmetryOptions::symmetrise_rounds; default 2).
// Usage: symmetry_bench [DATA_DIR] [ROUNDS]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "atlas/core/process.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/shape_space/symmetry.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

// Points of `p` (mesh units) pushed by push * exp(-|x - c|^2 / (2 sigma^2)).
Points pushed(const Points& p, const Vec3& c, const Vec3& push, double sigma) {
  Points out = p;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double w = std::exp(-(p.row(i).transpose() - c).squaredNorm() / (2 * sigma * sigma));
    out.row(i) += w * push.transpose();
  }
  return out;
}

// Points of `p` with their left side (x > xc) stretched away from the plane x = xc by the factor
// 1 + alpha, through a smooth step of width w: x' = xc + (x - xc) (1 + alpha / (1 + exp(-(x - xc) / w))),
// increasing in x, so the mesh stays valid.
Points stretched(const Points& p, double xc, double alpha, double w) {
  Points out = p;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double d = p(i, 0) - xc;
    out(i, 0) = xc + d * (1 + alpha / (1 + std::exp(-d / w)));
  }
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  const std::string data = argc > 1 ? argv[1] : ATLAS_SHARED_DATA;
  shape_space::SymmetryOptions so;
  if (argc > 2) so.symmetrise_rounds = std::atoi(argv[2]);
  const std::string tosca = data + "/tosca_hires";
  if (!fs::is_directory(tosca)) {
    std::printf("no TOSCA data in %s\n", tosca.c_str());
    return 0;
  }
  auto grid = std::make_shared<const sphere::Grid>();
  std::printf("symmetrising rounds: %d\n", so.symmetrise_rounds);
  std::printf("%-6s %-28s %10s %8s %8s %6s\n", "class", "shape", "asymmetry", "chord", "seconds", "round");
  for (const char* cls : {"cat", "dog", "horse"}) {
    const std::string lm = std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/tosca/" + cls + ".txt";
    const auto in0 = pipeline::read_mesh_input(tosca + "/" + cls + "0.off", lm);
    const auto& pairs = in0.landmarks.mirror_pairs;
    param::ParamOptions po;
    po.mirror_pairs = pairs;
    const auto ps0 = pipeline::prepare_shape(in0.mesh, in0.landmarks.vertices(), std::nullopt, *grid, po);
    const Points& standard = ps0.param.targets;
    auto score = [&](const char* what, const shape_space::PreShape& f) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = shape_space::symmetry_score(f, pairs, so);
      std::printf("%-6s %-28s %10.4f %8.4f %8.2f %3d/%-2d%s\n", cls, what, r.asymmetry, r.chord, seconds_since(t0),
                  r.scored_round, r.rounds, r.resampled ? " (resampled)" : "");
      std::fflush(stdout);
      return r;
    };
    // every shape made from a mesh carries it as its source, so that the symmetrising rounds
    // resample the mesh itself; "same parameterisation": the deformed vertices on pose 0's embedding
    auto on_embedding = [&](const Points& V) {
      mesh::TriMesh m = in0.mesh;
      m.V = V;
      qmap::Normalisation nz;
      const Points f = qmap::normalise(*grid, param::SphericalMesh(m, ps0.param.embedding).resample(*grid), &nz);
      return shape_space::PreShape(grid, f, standard, pipeline::normalised_mesh_source(m, ps0.param.embedding, nz));
    };
    const auto r0 = score("pose 0", pipeline::to_pre_shape(ps0, grid, standard, &in0.mesh));
    score("  its symmetrised midpoint", shape_space::PreShape(grid, r0.symmetrised, standard));
    int k1 = 1;  // the next pose there is (TOSCA's horses skip some numbers)
    while (k1 < 40 && !fs::exists(tosca + "/" + cls + std::to_string(k1) + ".off")) ++k1;
    const auto in1 = pipeline::read_mesh_input(tosca + "/" + cls + std::to_string(k1) + ".off", lm);
    const auto ps1 = pipeline::prepare_shape(in1.mesh, in1.landmarks.vertices(), standard, *grid);
    score(("pose " + std::to_string(k1)).c_str(), pipeline::to_pre_shape(ps1, grid, standard, &in1.mesh));
    // the bump at the front-left foot, in mesh units
    int foot = -1;
    for (int k = 0; k < in0.landmarks.size(); ++k)
      if (in0.landmarks.items[static_cast<size_t>(k)].name == "front_left_foot") foot = k;
    const Vec3 c = in0.landmarks.items[static_cast<size_t>(foot)].position;
    const double diag = (in0.mesh.V.colwise().maxCoeff() - in0.mesh.V.colwise().minCoeff()).norm();
    for (double push : {0.06, 0.12, 0.25}) {
      char what[64];
      std::snprintf(what, sizeof what, "pose 0, foot pushed %.2f", push);
      const auto r = score(what, on_embedding(pushed(in0.mesh.V, c, Vec3(push * diag, 0, 0), 0.08 * diag)));
      if (push > 0.1 && push < 0.2) {
        std::snprintf(what, sizeof what, "  its symmetrised midpoint");
        score(what, shape_space::PreShape(grid, r.symmetrised, standard));
      }
    }
    mesh::TriMesh m = in0.mesh;
    m.V = pushed(in0.mesh.V, c, Vec3(0.12 * diag, 0, 0), 0.08 * diag);
    const auto psm = pipeline::prepare_shape(m, in0.landmarks.vertices(), standard, *grid);
    score("pushed 0.12, re-embedded", pipeline::to_pre_shape(psm, grid, standard, &m));
    // the left half stretched 30% in x (the plane: the mean x of the pairs' midpoints)
    double xc = 0;
    for (auto [a, b] : pairs)
      xc += 0.5 * (in0.landmarks.items[static_cast<size_t>(a)].position.x() + in0.landmarks.items[static_cast<size_t>(b)].position.x());
    xc /= static_cast<double>(pairs.size());
    const auto r = score("left half stretched 30%",
                         on_embedding(stretched(in0.mesh.V, xc, 0.3, 0.02 * diag)));
    score("  its symmetrised midpoint", shape_space::PreShape(grid, r.symmetrised, standard));
    {  // cross-check: the mesh reflected in x = xc (faces reversed, landmarks relabelled), parameterised
       // onto the layout like any shape, and its distance to pose 0 (both registration directions)
      mesh::TriMesh mm = in0.mesh;
      mm.V.col(0) = (2 * xc - in0.mesh.V.col(0).array()).matrix();
      mm.F.col(1) = in0.mesh.F.col(2);
      mm.F.col(2) = in0.mesh.F.col(1);
      const auto pi = shape_space::mirror_permutation(in0.landmarks.size(), pairs);
      std::vector<int> lv;
      for (int k = 0; k < in0.landmarks.size(); ++k) lv.push_back(in0.landmarks.vertices()[static_cast<size_t>(pi[static_cast<size_t>(k)])]);
      const auto psr = pipeline::prepare_shape(mm, lv, standard, *grid);
      shape_space::DistanceOptions o;
      o.landmarks = standard;
      const auto t0 = std::chrono::steady_clock::now();
      const auto d = shape_space::shape_distance(*grid, pipeline::to_pre_shape(ps0, grid, standard).surface(),
                                                 pipeline::to_pre_shape(psr, grid, standard).surface(), o);
      std::printf("%-6s %-28s %10.4f %8.4f %8.2f\n", cls, "d(pose 0, reflected mesh)", d.distance, d.path.chord, seconds_since(t0));
    }
    m.V = stretched(in0.mesh.V, xc, 0.3, 0.02 * diag);
    const auto pss = pipeline::prepare_shape(m, in0.landmarks.vertices(), standard, *grid);
    score("stretched 30%, re-embedded", pipeline::to_pre_shape(pss, grid, standard, &m));
  }
  return 0;
}
