// Spherical parameterisation benchmark: for each mesh, time of the embedding and its distortion.
// Usage: param_bench [--theta T] [--working N] MESH...
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/param/param_quality.h"
#include "atlas/param/spherical_embedding.h"

using namespace atlas;

int main(int argc, char** argv) {
  param::EmbedOptions o;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--theta" && i + 1 < argc) o.area_exponent = std::atof(argv[++i]);
    else if (a == "--working" && i + 1 < argc) o.working_size = std::atoi(argv[++i]);
    else if (a == "--sweeps" && i + 1 < argc) o.level_sweeps = std::atoi(argv[++i]);
    else if (a == "--final" && i + 1 < argc) o.final_sweeps = std::atoi(argv[++i]);
    else files.push_back(a);
  }
  std::printf("%-28s %7s %8s %8s %6s %7s %7s %7s %7s %7s\n", "mesh", "V", "simp_s", "refine_s", "flips", "mean|l|",
              "p5", "p50", "p95", "energy");
  std::printf("    fidelity: mean g->m m->g p95 g->m m->g (percent of diagonal)\n");
  for (const auto& f : files) {
    mesh::TriMesh m = mesh::read_mesh(f);
    const auto rep = mesh::check_mesh(m);
    if (rep.verdict == mesh::Verdict::Repairable) m = mesh::repair_mesh(m).mesh;
    param::EmbedStats st;
    const Points u = param::embed_on_sphere(m, o, &st);
    const auto d = param::area_distortion(m, u);
    const param::SphericalMesh sm(m, u);
    const auto fi = param::resampling_fidelity(sm, sphere::Grid());
    std::string name = f.substr(f.find_last_of('/') + 1);
    std::printf("%-28s %7d %8.2f %8.2f %6d %7.3f %7.2f %7.2f %7.2f %7.3f\n", name.c_str(), st.vertices,
                st.seconds_simplify, st.seconds_refine, d.flipped, d.mean_abs_log, d.p5, d.p50, d.p95, st.energy);
    std::printf("    fidelity: %.3f %.3f  %.3f %.3f\n", 100 * fi.grid_to_mesh_mean, 100 * fi.mesh_to_grid_mean,
                100 * fi.grid_to_mesh_p95, 100 * fi.mesh_to_grid_p95);
    std::fflush(stdout);
  }
}
