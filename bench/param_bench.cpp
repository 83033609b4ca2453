// Spherical parameterisation benchmark: for each mesh, time of the embedding and its distortion.
// Usage: param_bench [--theta T] [--working N] MESH...
#include <algorithm>
#include <cmath>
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
    {
      double mx = 0; int longe = 0;
      for (int f2 = 0; f2 < m.F.rows(); ++f2)
        for (int k = 0; k < 3; ++k) {
          const double ang = std::acos(std::min(1.0, u.row(m.F(f2, k)).dot(u.row(m.F(f2, (k + 1) % 3)))));
          mx = std::max(mx, ang);
          if (ang > 0.1) ++longe;
        }
      std::vector<double> K;
      for (int f2 = 0; f2 < m.F.rows(); ++f2) {
        const Vec3 x0 = m.V.row(m.F(f2, 0)), q1 = Vec3(m.V.row(m.F(f2, 1))) - x0, q2 = Vec3(m.V.row(m.F(f2, 2))) - x0;
        const Vec3 u0 = u.row(m.F(f2, 0)), p1 = Vec3(u.row(m.F(f2, 1))) - u0, p2 = Vec3(u.row(m.F(f2, 2))) - u0;
        const double det2 = p1.cross(p2).squaredNorm(), A = 0.5 * q1.cross(q2).norm(), a = 0.5 * std::sqrt(det2);
        const double tr = (q1.squaredNorm() * p2.squaredNorm() - 2 * q1.dot(q2) * p1.dot(p2) + q2.squaredNorm() * p1.squaredNorm()) / det2;
        const double c = tr * a / A;  // K + 1/K
        K.push_back(0.5 * (c + std::sqrt(std::max(0.0, c * c - 4))));
      }
      std::sort(K.begin(), K.end());
      std::printf("    stretch ratio K percentiles 50/95/99/max %.2f %.2f %.2f %.1f\n", K[K.size() / 2], K[K.size() * 95 / 100], K[K.size() * 99 / 100], K.back());
      std::printf("    longest edge %.3f rad, %d edges > 0.1 rad\n", mx, longe);
    }
    std::printf("    fidelity: %.3f %.3f  %.3f %.3f\n", 100 * fi.grid_to_mesh_mean, 100 * fi.mesh_to_grid_mean,
                100 * fi.grid_to_mesh_p95, 100 * fi.mesh_to_grid_p95);
    std::fflush(stdout);
  }
}
