// Missing parts: a shape registered and joined by a geodesic to the same shape with a limb
// removed and capped, using the landmarks the two have in common.
//  1. synthetic: creature vs the creature without its front-left leg (and vs the intact creature
//     in the same pose, for comparison);
//  2. real (when the shared data are present): TOSCA horse0 vs horse5 with its hind-left lower
//     leg cut off and the hole closed; and, as a diagnostic, the same pair with the cut horse's
//     parameterisation started from the lost foot's landmark on the cap.
// Reports the area of the part along the geodesic (from its area on A towards 0), and the
// correspondence error on the common part next to the intact pair's. Writes the path surfaces
// as PLY files and a rendered strip (path.png) under --out (default out/missing_parts).
// Usage: missing_parts [--out DIR] [--area-weight THETA] [--min-jacobian J] [--degrees 3,6,10]
//        [--reverse (register the complete shape onto the one with the missing part)] [DATA_DIR]
// (THETA: the embedding's area weight; J: the registration's Jacobian floor; the defaults 0.5 and
// 0.3 are the correspondence preset of bench/correspondence and docs/evaluation.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "atlas/core/process.h"
#include "atlas/geodesic/path_straightening.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/heat_geodesic.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/synth/shapes.h"
#include "bench_options.h"
#include "map_points.h"
#include "render.h"

using namespace atlas;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
param::ParamOptions param_options;
registration::RegistrationOptions reg_options;
bool reverse = false;  // register A (the complete shape) onto B instead of B onto A

struct Prepared {
  mesh::TriMesh mesh;
  pipeline::PreparedShape s;
};

Prepared prepare(const mesh::TriMesh& m, const std::vector<int>& lm, const std::optional<Points>& targets,
                 const sphere::Grid& g) {
  return {m, pipeline::prepare_shape(m, lm, targets, g, param_options)};
}

struct PairOut {
  double mean_error = 0;       // over the evaluated vertices of A
  std::vector<double> part_area;  // area of A's part along the path (fractions of each surface's area)
  double part_area_identity = 0;  // B's area on A's part nodes with gamma = identity (parameterisations only)
  double length = 0, seconds = 0, energy_ratio = 0, energy = 0;
};

// The grid nodes whose point of A's sphere (the node itself, or gamma(node) when A is the moving
// shape) lies on a face of A touching a vertex flagged in `vert_part`.
std::vector<char> part_nodes(const Points& on_a, const Prepared& A, const std::vector<char>& vert_part) {
  const param::SphericalMesh sa(A.mesh, A.s.param.embedding);
  std::vector<char> part(static_cast<size_t>(on_a.rows()), 0);
  for (Eigen::Index i = 0; i < on_a.rows(); ++i) {
    Vec3 bary;
    const int f = sa.locate(on_a.row(i).transpose().normalized(), bary);
    if (f < 0) continue;
    for (int k = 0; k < 3; ++k)
      if (vert_part[A.mesh.F(f, k)]) part[static_cast<size_t>(i)] = 1;
  }
  return part;
}

// Register B onto A (or, with `reverse`, A onto B), straighten the path from A to B, follow A's
// part (the vertices flagged in `vert_part`) along it, and measure the correspondence error of A's
// vertices `eval` against B's vertices `truth`.
PairOut run_pair(const sphere::Grid& g, const Prepared& A, const Prepared& B, const std::vector<char>& vert_part,
                 const std::vector<int>& eval, const std::vector<int>& truth, const std::string& export_dir,
                 const Eigen::Matrix3d& view = Eigen::Matrix3d::Identity()) {
  const auto t0 = Clock::now();
  PairOut o;
  const Prepared& moving = reverse ? A : B;
  const Prepared& fixed = reverse ? B : A;
  const auto smn = pipeline::normalised_mesh_source(moving.mesh, moving.s.param.embedding, moving.s.normalisation);
  const auto reg = registration::register_surfaces(g, fixed.s.f, *smn, A.s.param.targets, Points(), reg_options);
  o.energy_ratio = reg.final_energy / reg.initial_energy;
  o.energy = reg.final_energy;
  auto path = geodesic::straighten(g, fixed.s.f, reg.registered);
  if (reverse) std::reverse(path.path.begin(), path.path.end());  // from A to B
  o.length = path.length;
  const std::vector<char> part = part_nodes(reverse ? reg.gamma : g.points(), A, vert_part);
  const Eigen::VectorXd& w = g.weights();
  auto part_fraction = [&](const Points& f, const std::vector<char>& nodes) {
    const Eigen::VectorXd a = qmap::area_factor(g, f);
    double part_area = 0, total = 0;
    for (int i = 0; i < g.size(); ++i) {
      total += a[i] * w[i];
      if (nodes[i]) part_area += a[i] * w[i];
    }
    return part_area / total;
  };
  for (const Points& f : path.path) o.part_area.push_back(part_fraction(f, part));
  o.part_area_identity = part_fraction(B.s.f, part_nodes(g.points(), A, vert_part));
  o.seconds = since(t0);
  if (!export_dir.empty()) {
    fs::create_directories(export_dir);
    std::vector<mesh::TriMesh> frames;
    for (size_t k = 0; k < path.path.size(); ++k) {
      frames.push_back({sphere::grid_mesh_vertices(g, path.path[k]), sphere::grid_triangulation(g)});
      mesh::write_mesh(export_dir + "/path_" + std::to_string(k) + ".ply", frames.back());
    }
    bench::render_strip(frames, view, 220).write(export_dir + "/path.png");
  }
  // correspondence on the evaluated vertices
  Points ua(static_cast<Eigen::Index>(eval.size()), 3);
  for (size_t k = 0; k < eval.size(); ++k) ua.row(static_cast<Eigen::Index>(k)) = A.s.param.embedding.row(eval[k]);
  const param::SphericalMesh sb(B.mesh, B.s.param.embedding);
  const auto mapped = reverse ? bench::map_inverse(g, reg.gamma, ua, sb) : bench::map_through(g, reg.gamma, ua, sb);
  const mesh::HeatGeodesic hg(B.mesh);
  const double norm = std::sqrt(mesh::face_areas(B.mesh).sum());
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < eval.size(); ++k) {
    if (mapped[k].face < 0) continue;
    sum += std::max(0.0, hg.from_point(mapped[k].face, mapped[k].bary)[truth[k]]) / norm;
    ++n;
  }
  o.mean_error = sum / n;
  return o;
}

void print(const char* what, const PairOut& o) {
  std::printf("%s: length %.4f, E %.5f (after/before %.3f), %.1f s (registration + geodesic); correspondence error on the common part %.4f\n",
              what, o.length, o.energy, o.energy_ratio, o.seconds, o.mean_error);
  std::printf("  part area along the geodesic (fraction of each surface):");
  for (double a : o.part_area) std::printf(" %.4f", a);
  std::printf("\n  B's area on A's part with gamma = identity (the parameterisations alone): %.4f\n", o.part_area_identity);
}
}  // namespace

int main(int argc, char** argv) {
  atlas::init_process(argv);
  std::string out = "out/missing_parts", data = ATLAS_SHARED_DATA;
  param_options.embed.area_weight = 0.5;
  reg_options.min_jacobian = 0.3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--reverse") reverse = true;
    else if (a == "--area-weight" && i + 1 < argc) param_options.embed.area_weight = std::atof(argv[++i]);
    else if (a == "--min-jacobian" && i + 1 < argc) reg_options.min_jacobian = std::atof(argv[++i]);
    else if (a == "--degrees" && i + 1 < argc) bench::set_degrees(reg_options, argv[++i]);
    else data = a;
  }
  const sphere::Grid g;
  {
    std::printf("== synthetic creature without its front-left leg\n");
    synth::CreatureOptions oa, ob, om;
    ob.leg_bend_deg = {25.0, 30.0, -10.0, -25.0};
    om = ob;
    om.missing_leg = 0;
    const auto sa = synth::creature(oa), sb = synth::creature(ob), sm = synth::creature(om);
    const auto ma = synth::sample_mesh(sa, 5), mb = synth::sample_mesh(sb, 5), mm = synth::sample_mesh(sm, 5);
    // common landmarks: all but the front-left foot (index 2 of the intact creature)
    auto common = [](const std::vector<int>& v) { return std::vector<int>{v[0], v[1], v[3], v[4], v[5]}; };
    const Prepared A = prepare(ma.mesh, common(ma.landmark_vertices), std::nullopt, g);
    const Prepared B = prepare(mb.mesh, common(mb.landmark_vertices), A.s.param.targets, g);
    const Prepared M = prepare(mm.mesh, mm.landmark_vertices, A.s.param.targets, g);
    // A's front-left leg: vertices whose creature parameter lies in the leg's cap (0.45 rad)
    const Vec3 leg = sa.landmark_params.row(2).transpose().normalized();
    std::vector<char> vpart(ma.mesh.V.rows(), 0);
    std::vector<int> eval, truth;
    for (Eigen::Index v = 0; v < ma.mesh.V.rows(); ++v) {
      const double ang = std::acos(std::clamp(ma.on_sphere.row(v).dot(leg), -1.0, 1.0));
      vpart[v] = ang < 0.45;
      // common part, away from the leg's rim; vertex k of every creature mesh is the same
      // icosphere point, so it is its own ground truth (the sample_mesh landmark insertions
      // are the same in A and B, but M has one landmark vertex fewer: compare by position)
      if (ang > 0.6 && v % 10 == 0) eval.push_back(static_cast<int>(v));
    }
    // truth in B: the same index; in M: the vertex at the same icosphere point
    truth = eval;
    std::vector<int> truth_m;
    for (int v : eval) {
      Eigen::Index best;
      (mm.on_sphere.rowwise() - ma.on_sphere.row(v)).rowwise().squaredNorm().minCoeff(&best);
      truth_m.push_back(static_cast<int>(best));
    }
    print("intact pair (A, B)", run_pair(g, A, B, vpart, eval, truth, ""));
    Eigen::Matrix3d side;
    side << -1, 0, 0, 0, 0, 1, 0, 1, 0;  // camera y = world z, looking from +y: the left side, where the leg goes
    print("missing leg (A, M)", run_pair(g, A, M, vpart, eval, truth_m, out + "/synthetic", side));
  }
  const std::string tosca = data + "/tosca_hires";
  if (!fs::is_directory(tosca)) {
    std::printf("SKIPPED: real data not found (%s)\n", tosca.c_str());
    return 0;
  }
  {
    std::printf("== TOSCA horse0 vs horse5 with the hind-left lower leg cut off and closed\n");
    const pipeline::MeshInput ia = pipeline::read_mesh_input(tosca + "/horse0.off", std::string(ATLAS_SOURCE_DIR) + "/datasets/landmarks/tosca/horse.txt");
    const pipeline::MeshInput ib = pipeline::read_mesh_input(tosca + "/horse5.off", "");  // orientation repair only
    for (const auto* in : {&ia, &ib})
      for (size_t v = 0; v < in->vertex_map.size(); ++v)
        if (in->vertex_map[v] != static_cast<int>(v)) throw std::runtime_error(in->path + ": repair renumbered vertices");
    const mesh::TriMesh& a = ia.mesh;
    const mesh::TriMesh& b = ib.mesh;
    const std::vector<int> ids = ia.landmarks.vertices();  // nose, tail, FL, FR, HL, HR, left ear, right ear
    // the cut, chosen on horse0 and carried by the ground truth: hind-left leg below z = 45
    double ymin = a.V.col(1).minCoeff(), ymax = a.V.col(1).maxCoeff();
    const double yc = 0.5 * (ymin + ymax);
    std::vector<char> cut(a.V.rows(), 0);
    for (Eigen::Index v = 0; v < a.V.rows(); ++v) cut[v] = a.V(v, 0) > 0 && a.V(v, 1) > yc && a.V(v, 2) < 45;
    mesh::TriMesh c = b;
    std::vector<int> keep;
    for (Eigen::Index f = 0; f < b.F.rows(); ++f)
      if (!cut[b.F(f, 0)] && !cut[b.F(f, 1)] && !cut[b.F(f, 2)]) keep.push_back(static_cast<int>(f));
    c.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
    for (size_t k = 0; k < keep.size(); ++k) c.F.row(static_cast<Eigen::Index>(k)) = b.F.row(keep[k]);
    mesh::RepairOptions ro;
    ro.max_hole_edges = 400;
    const auto rep = mesh::repair_mesh(c, ro);
    const mesh::TriMesh cm = rep.mesh;
    std::printf("cut mesh: %d vertices, %d faces (%d holes closed)\n", static_cast<int>(cm.V.rows()),
                static_cast<int>(cm.F.rows()), rep.holes_closed);
    std::vector<int> common = ids;  // all but the hind-left foot
    common.erase(common.begin() + 4);
    std::vector<int> common_c;
    for (int v : common) common_c.push_back(rep.vertex_map[v]);
    const Prepared A = prepare(a, common, std::nullopt, g);
    const Prepared B = prepare(b, common, A.s.param.targets, g);
    const Prepared C = prepare(cm, common_c, A.s.param.targets, g);
    std::vector<int> eval, truth_c;
    for (Eigen::Index v = 0; v < a.V.rows(); v += 40)
      if (!cut[v] && rep.vertex_map[v] >= 0 && !(a.V(v, 0) > 0 && a.V(v, 1) > yc && a.V(v, 2) < 55)) {
        eval.push_back(static_cast<int>(v));
        truth_c.push_back(rep.vertex_map[v]);
      }
    print("intact pair (horse0, horse5)", run_pair(g, A, B, cut, eval, eval, ""));
    Eigen::Matrix3d side;
    side << 0, 1, 0, 0, 0, 1, 1, 0, 0;  // camera x = world y (head to tail), y = world z: from the left
    print("cut leg (horse0, horse5 cut)", run_pair(g, A, C, cut, eval, truth_c, out + "/horse", side));
    // The same cut horse, its parameterisation given one more landmark: the lost foot's, put on the
    // cap's centre (the vertex the hole closing added) and sent to where A's foot lies on A's
    // sphere. The registration still holds only the common landmarks; this only changes where it
    // starts (A's leg nodes on the cap), to see whether the energy prefers the retracted map.
    std::vector<char> hit(static_cast<size_t>(cm.V.rows()), 0);
    for (int v : rep.vertex_map)
      if (v >= 0) hit[static_cast<size_t>(v)] = 1;
    const int cap = static_cast<int>(std::find(hit.begin(), hit.end(), 0) - hit.begin());
    if (rep.holes_closed == 1 && cap < cm.V.rows()) {
      std::vector<int> lm_cap = common_c;
      lm_cap.insert(lm_cap.begin() + 4, cap);
      Points t_cap(A.s.param.targets.rows() + 1, 3);
      t_cap << A.s.param.targets.topRows(4), A.s.param.embedding.row(ids[4]).normalized(), A.s.param.targets.bottomRows(A.s.param.targets.rows() - 4);
      const Prepared Ccap = prepare(cm, lm_cap, t_cap, g);
      print("cut leg, started from the lost foot on the cap", run_pair(g, A, Ccap, cut, eval, truth_c, out + "/horse_cap", side));
    }
  }
}
