// atlas landmarks detect MESH [-o FILE] [--count N] [--time T] [--radius R] [--eigenpairs K]
// Automatic landmarks: maxima of the heat kernel signature (landmarks/hks.h), written in the
// landmark file format (vertex indices of the mesh file as given, strongest first).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/hks.h"
#include "atlas/landmarks/landmark_set.h"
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

int run_detect(const DetectArgs& a) {
  if (!a.out.empty()) check_outputs({a.out}, a.force);
  const auto t0 = std::chrono::steady_clock::now();
  pipeline::MeshInputOptions mo;
  mo.max_hole_edges = a.max_hole;
  const pipeline::MeshInput in = pipeline::read_mesh_input(a.mesh, "", mo);
  const landmarks::DetectedLandmarks d = landmarks::detect_landmarks(in.mesh, a.opts);
  // back to the vertex numbers of the file (the safe repair may have renumbered them)
  std::vector<int> to_input(static_cast<size_t>(in.mesh.V.rows()), -1);
  for (size_t i = 0; i < in.vertex_map.size(); ++i)
    if (in.vertex_map[i] >= 0) to_input[static_cast<size_t>(in.vertex_map[i])] = static_cast<int>(i);
  landmarks::LandmarkSet set;
  set.source = a.out;
  for (size_t k = 0; k < d.vertices.size(); ++k) {
    landmarks::Landmark l;
    const int v = d.vertices[k];
    l.vertex = to_input[static_cast<size_t>(v)] >= 0 ? to_input[static_cast<size_t>(v)] : v;
    l.name = "hks" + std::to_string(k + 1);
    l.position = in.mesh.V.row(v).transpose();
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
  if (!a.out.empty()) {
    landmarks::write_landmarks(a.out, set);
    if (!a.quiet) std::printf("wrote %s\n", a.out.c_str());
  }
  return set.items.empty() ? 1 : 0;
}

}  // namespace

Runner add_landmarks(CLI::App& app) {
  auto* sub = app.add_subcommand("landmarks", "Automatic landmarks (heat kernel signature maxima)");
  sub->require_subcommand(1);
  auto* det = sub->add_subcommand("detect", "Detect landmarks on a mesh: maxima of the heat kernel signature");
  auto a = std::make_shared<DetectArgs>();
  det->add_option("mesh", a->mesh, "Mesh file (closed genus-0 surface)")->required();
  det->add_option("-o,--output", a->out, "Landmark file to write (vertex indices of MESH, strongest first)");
  det->add_option("--count", a->opts.count, "At most this many landmarks (0: every maximum)")->default_val(10)->check(CLI::Range(0, 1000));
  det->add_option("--time", a->opts.time, "HKS time t on the unit-area mesh")->default_val(0.1)->check(finite_range(1e-6, 100.0));
  det->add_option("--radius", a->opts.radius, "Radius of the maximum filter, in sqrt(area)")->default_val(0.1)->check(finite_range(1e-4, 2.0));
  det->add_option("--eigenpairs", a->opts.eigenpairs, "Laplace eigenpairs of the HKS")->default_val(100)->check(CLI::Range(2, 2000));
  det->add_option("--min-relative", a->opts.min_relative, "Drop maxima below mean + this x (strongest - mean)")
      ->default_val(0.02)
      ->check(finite_range(0.0, 1.0));
  add_max_hole_option(det, a->max_hole);
  add_force_option(det, a->force);
  det->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  return [det, a]() -> int {
    if (!det->parsed()) return -1;
    return run_detect(*a);
  };
}

}  // namespace atlas::app
