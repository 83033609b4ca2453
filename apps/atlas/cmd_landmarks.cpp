// atlas landmarks detect MESH [-o FILE] [--count N] [--time T] [--radius R] [--eigenpairs K]
// atlas landmarks match A --landmarks A.txt B -o B.txt [--configurations N] [--votes V]
// Automatic landmarks: maxima of the heat kernel signature (landmarks/hks.h), written in the
// landmark file format (vertex indices of the mesh file as given, strongest first); and A's
// landmarks carried to B by signature candidates and Mobius voting (pipeline/auto_landmarks.h).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/pipeline/mesh_input.h"
#include "commands.h"

namespace atlas::app {
namespace {

struct DetectArgs {
  std::string mesh, out;
  landmarks::DetectOptions opts;
  int max_hole = 100;
  bool force = false, quiet = false;
};

// mesh vertex -> vertex of the file as given. A vertex the repair added (the centre of a closed
// hole) is not in the file: it takes the nearest vertex that is, which the file can name.
std::vector<int> file_numbers(const pipeline::MeshInput& in) {
  std::vector<int> to_input = pipeline::file_vertex_numbers(in);
  std::vector<int> out = to_input;
  for (size_t v = 0; v < out.size(); ++v) {
    if (out[v] >= 0) continue;
    double best = INFINITY;
    for (size_t u = 0; u < to_input.size(); ++u) {
      if (to_input[u] < 0) continue;
      const double d = (in.mesh.V.row(static_cast<Eigen::Index>(u)) - in.mesh.V.row(static_cast<Eigen::Index>(v))).squaredNorm();
      if (d < best) best = d, out[v] = to_input[u];
    }
  }
  return out;
}

int run_detect(const DetectArgs& a) {
  if (!a.out.empty()) check_outputs({a.out}, a.force);
  const auto t0 = std::chrono::steady_clock::now();
  pipeline::MeshInputOptions mo;
  mo.max_hole_edges = a.max_hole;
  const pipeline::MeshInput in = pipeline::read_mesh_input(a.mesh, "", mo);
  const landmarks::DetectedLandmarks d = landmarks::detect_landmarks(in.mesh, a.opts);
  const std::vector<int> to_input = file_numbers(in);  // the safe repair may have renumbered them
  landmarks::LandmarkSet set;
  set.source = a.out;
  for (size_t k = 0; k < d.vertices.size(); ++k) {
    landmarks::Landmark l;
    const int v = d.vertices[k];
    l.vertex = to_input[static_cast<size_t>(v)];
    l.name = "hks" + std::to_string(k + 1);
    l.position = in.mesh.V.row(in.vertex_map[static_cast<size_t>(l.vertex)]).transpose();  // the vertex the file names
    set.items.push_back(l);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    std::printf("%s: %lld vertices, area %.6g; %d eigenpairs (lambda up to %.4g at unit area, %d restarts), HKS at t = %g "
                "(truncation %.2g)\n",
                a.mesh.c_str(), static_cast<long long>(in.mesh.V.rows()), d.spectrum.area,
                static_cast<int>(d.spectrum.values.size()), d.spectrum.values[d.spectrum.values.size() - 1],
                d.spectrum.iterations, a.opts.time, d.truncation);
    std::printf("%zu landmarks (maxima over geodesic discs of radius %g sqrt(area)), strongest first:\n", set.items.size(),
                a.opts.radius);
    std::printf("  %-6s %8s %12s %12s %12s %12s\n", "name", "vertex", "x", "y", "z", "hks");
    for (size_t k = 0; k < set.items.size(); ++k) {
      const auto& l = set.items[k];
      std::printf("  %-6s %8d %12.6g %12.6g %12.6g %12.6g\n", l.name.c_str(), l.vertex, l.position.x(), l.position.y(),
                  l.position.z(), d.hks[k]);
    }
    if (in.repaired()) std::printf("note: %s (vertex numbers are those of the file)\n", in.repair_note.c_str());
    std::printf("time: %.2f s\n", seconds);
  }
  // a landmark file needs at least 3 landmarks (every reader refuses fewer): none is written then
  if (set.items.size() < 3)
    throw IoError(a.mesh, std::to_string(set.items.size()) + " signature maxima found, and a landmark file needs at least 3" +
                              (a.out.empty() ? std::string() : " (nothing written to " + a.out + ")") +
                              ": try a smaller --radius or --min-relative");
  if (!a.out.empty()) {
    landmarks::write_landmarks(a.out, set);
    if (!a.quiet) std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
}

struct MatchArgs {
  std::string a, a_landmarks, b, out;
  landmarks::MatchOptions opts;
  int max_hole = 100;
  bool force = false, quiet = false;
};

int run_match(const MatchArgs& a) {
  if (!a.out.empty()) check_outputs({a.out}, a.force);
  const auto t0 = std::chrono::steady_clock::now();
  pipeline::MeshInputOptions mo;
  mo.max_hole_edges = a.max_hole;
  const pipeline::LandmarkTemplate ta = pipeline::load_landmark_template(a.a, a.a_landmarks, mo);
  const pipeline::MeshInput ib = pipeline::read_mesh_input(a.b, "", mo);
  const pipeline::CarriedLandmarks carried = pipeline::carry_landmarks(ta, ib.mesh, a.b, a.opts);
  const landmarks::MatchResult& r = carried.match;
  const std::vector<int> to_b = file_numbers(ib);  // the output names vertices of the file as given
  landmarks::LandmarkSet set = carried.set;
  set.source = a.out;
  for (auto& l : set.items) {
    l.vertex = to_b[static_cast<size_t>(l.vertex)];
    l.position = ib.mesh.V.row(ib.vertex_map[static_cast<size_t>(l.vertex)]).transpose();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    std::printf("%s (%d landmarks) -> %s: %zu configurations, best first (cost: relative change of the landmarks' "
                "geodesic distances + %g x Mobius misfit - %g x orientation vote; votes)\n",
                a.a.c_str(), ta.landmarks.size(), a.b.c_str(), r.configurations.size(), a.opts.mobius_weight,
                a.opts.orientation_weight);
    for (size_t c = 0; c < r.configurations.size(); ++c) {
      const auto& k = r.configurations[c];
      std::printf("  %zu. cost %.4f (consistency %.4f, orientation %+.3f), votes %.4g:", c + 1, k.cost, k.error, k.orientation,
                  k.score);
      for (int v : r.configurations[c].vertices) std::printf(" %d", to_b[static_cast<size_t>(v)]);
      std::printf("\n");
    }
    std::printf("best, in A's order:\n  %-16s %8s %12s %12s %12s\n", "name", "vertex", "x", "y", "z");
    for (const auto& l : set.items)
      std::printf("  %-16s %8d %12.6g %12.6g %12.6g\n", l.name.c_str(), l.vertex, l.position.x(), l.position.y(), l.position.z());
    std::printf("time: %.2f s (A read and prepared: embedding %.2f s, spectrum %.2f s; B prepared and matched: %.2f s)\n",
                seconds, ta.shape.seconds_embed, ta.shape.seconds_spectrum, carried.seconds);
  }
  if (!a.out.empty()) {
    landmarks::write_landmarks(a.out, set);
    if (!a.quiet) std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
}

}  // namespace

Runner add_landmarks(CLI::App& app) {
  auto* sub = app.add_subcommand("landmarks", "Automatic landmarks (heat kernel signature maxima)");
  sub->require_subcommand(1);
  auto* det = sub->add_subcommand("detect", "Detect landmarks on a mesh: maxima of the heat kernel signature");
  auto a = std::make_shared<DetectArgs>();
  det->add_option("mesh", a->mesh, "Mesh file (closed genus-0 surface)")->required();
  det->add_option("-o,--output", a->out, "Landmark file to write (vertex indices of MESH, strongest first)");
  det->add_option("--count", a->opts.count, "At most this many landmarks (0: every maximum; a file needs at least 3)")->default_val(10)->check(int_range(0, 1000));
  det->add_option("--time", a->opts.time, "HKS time t on the unit-area mesh")->default_val(0.1)->check(finite_range(1e-6, 100.0));
  det->add_option("--radius", a->opts.radius, "Radius of the maximum filter, in sqrt(area)")->default_val(0.1)->check(finite_range(1e-4, 2.0));
  det->add_option("--eigenpairs", a->opts.eigenpairs, "Laplace eigenpairs of the HKS")->default_val(50)->check(int_range(2, 2000));
  det->add_option("--min-relative", a->opts.min_relative, "Drop maxima below mean + this x (strongest - mean)")
      ->default_val(0.02)
      ->check(finite_range(0.0, 1.0));
  add_max_hole_option(det, a->max_hole);
  add_force_option(det, a->force);
  det->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  auto* mat = sub->add_subcommand("match", "Carry A's landmarks to B (signature candidates and Mobius voting)");
  auto m = std::make_shared<MatchArgs>();
  mat->add_option("a", m->a, "Mesh A (with landmarks)")->required();
  mat->add_option("--landmarks", m->a_landmarks, "A's landmark file (at least 4)")->required();
  mat->add_option("b", m->b, "Mesh B")->required();
  mat->add_option("-o,--output", m->out, "B's landmark file to write (A's order and names)");
  mat->add_option("--configurations", m->opts.configurations, "Configurations listed")->default_val(5)->check(int_range(1, 100));
  mat->add_option("--votes", m->opts.votes, "Sampled triplets")->default_val(20000)->check(int_range(1, 10000000));
  mat->add_option("--candidates", m->opts.candidates, "Candidates per landmark")->default_val(6)->check(int_range(1, 100));
  mat->add_option("--seed", m->opts.seed, "Random seed of the voting")->default_val(1)->check(seed_value());
  mat->add_option("--orientation-weight", m->opts.orientation_weight,
                  "Weight of the dense orientation vote in the ranking (0: landmarks alone)")
      ->default_val(landmarks::MatchOptions().orientation_weight)
      ->check(finite_range(0.0, 100.0));
  add_max_hole_option(mat, m->max_hole);
  add_force_option(mat, m->force);
  mat->add_flag("-q,--quiet", m->quiet, "Print nothing but errors");
  return [det, a, mat, m]() -> int {
    if (det->parsed()) return run_detect(*a);
    if (mat->parsed()) return run_match(*m);
    return -1;
  };
}

}  // namespace atlas::app
