// atlas validate MESH... [--repair OUT] [--max-hole N] [--landmarks FILE...] [--quiet]
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "commands.h"

namespace atlas::app {
namespace {

struct ValidateArgs {
  std::vector<std::string> meshes;
  std::vector<std::string> landmark_files;
  std::string repair_out;
  int max_hole = 100;
  bool quiet = false, force = false;
};

std::string join_sizes(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size() && i < 8; ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  if (v.size() > 8) s += ", ...";
  return s;
}

void print_report(const std::string& path, const mesh::MeshReport& r) {
  std::cout << path << "\n"
            << "  vertices " << r.vertices << ", faces " << r.faces << ", edges " << r.edges << "\n"
            << "  connected components " << r.components << "\n"
            << "  boundary edges " << r.boundary_edges << " in " << r.boundary_loops << " loop(s)"
            << (r.boundary_loops ? " (edges per loop: " + join_sizes(r.boundary_loop_sizes) + ")" : "") << "\n"
            << "  non-manifold edges " << r.nonmanifold_edges << ", non-manifold vertices " << r.nonmanifold_vertices
            << "\n"
            << "  degenerate faces " << r.degenerate_faces << "\n"
            << "  duplicate vertices " << r.duplicate_vertices << ", unreferenced vertices " << r.unreferenced_vertices
            << ", non-finite coordinates " << r.nonfinite_vertices << "\n"
            << "  orientation "
            << (!r.orientable ? "impossible (non-orientable)"
                              : r.inconsistent_edges ? "inconsistent (" + std::to_string(r.inconsistent_edges) + " edges)"
                                                     : (r.signed_volume < 0 && r.boundary_edges == 0 ? "consistent, inward"
                                                                                                    : "consistent"))
            << "\n"
            << "  Euler characteristic " << r.euler << ", genus " << (r.genus >= 0 ? std::to_string(r.genus) : "undefined")
            << "\n";
}

int run_validate(const ValidateArgs& a) {
  int usable = 0, repairable = 0, bad = 0;
  std::vector<landmarks::LandmarkSet> sets;
  if (!a.landmark_files.empty() && a.landmark_files.size() != a.meshes.size()) {
    std::cerr << "atlas validate: " << a.landmark_files.size() << " landmark files for " << a.meshes.size()
              << " meshes (give one per mesh, in the same order)\n";
    return 2;
  }
  const bool many = a.meshes.size() > 1;
  auto repair_path = [&](const std::string& mesh) {
    return many ? (std::filesystem::path(a.repair_out) / (std::filesystem::path(mesh).stem().string() + ".off")).string()
                : a.repair_out;
  };
  if (!a.repair_out.empty()) {
    std::vector<std::string> outs;
    for (const auto& m : a.meshes) outs.push_back(repair_path(m));
    check_outputs(outs, a.force);
  }
  if (!a.repair_out.empty() && many) {
    std::error_code ec;
    std::filesystem::create_directories(a.repair_out, ec);
    if (ec) {
      std::cerr << "atlas: error: " << a.repair_out << ": cannot create the repair folder: " << ec.message() << "\n";
      return 1;
    }
  }
  bool landmarks_ok = true;
  bool all_meshes_ok = true;
  for (size_t i = 0; i < a.meshes.size(); ++i) {
    const std::string& path = a.meshes[i];
    mesh::TriMesh m;
    try {
      m = mesh::read_mesh(path);
    } catch (const IoError& e) {
      std::cout << path << ": not usable: " << e.problem() << "\n";
      ++bad;
      all_meshes_ok = false;
      continue;
    }
    mesh::CheckOptions co;
    co.max_hole_edges = a.max_hole;
    const mesh::MeshReport r = mesh::check_mesh(m, co);
    if (!a.quiet) print_report(path, r);
    std::string verdict = mesh::to_string(r.verdict);
    if (r.verdict != mesh::Verdict::Usable) verdict += ": " + r.reason;
    std::cout << (a.quiet ? path + ": " : "  verdict: ") << verdict << "\n";
    bool counted_usable = r.verdict == mesh::Verdict::Usable;
    if (r.verdict == mesh::Verdict::Repairable && !a.repair_out.empty()) {
      mesh::RepairOptions ro;
      ro.max_hole_edges = a.max_hole;
      const mesh::RepairResult rep = mesh::repair_mesh(m, ro);
      const std::string out = repair_path(path);
      mesh::write_mesh(out, rep.mesh);
      for (const auto& act : rep.actions) std::cout << "  repaired: " << act << "\n";
      std::cout << "  wrote " << out << "\n";
      counted_usable = true;
    }
    if (!a.landmark_files.empty()) {
      try {
        // on a mesh the safe repair makes usable, the landmarks are checked as every command
        // reads them: through the repair (a landmark on a dropped or merged vertex is an error)
        auto set = r.verdict == mesh::Verdict::NotUsable
                       ? landmarks::read_landmarks(a.landmark_files[i], m)
                       : pipeline::read_mesh_input(path, a.landmark_files[i], {a.max_hole, 3}).landmarks;
        for (const auto& l : set.items)
          if (l.snapped)
            std::cout << "  landmark " << (l.name.empty() ? "#" : l.name) << " snapped to vertex " << l.vertex
                      << " (distance " << std::setprecision(4) << l.snap_distance << ")\n";
        std::cout << "  landmarks: " << set.size() << " ok (" << a.landmark_files[i] << ")\n";
        sets.push_back(std::move(set));
      } catch (const IoError& e) {
        std::cout << "  landmarks: not usable: " << e.what() << "\n";
        landmarks_ok = false;
      }
    }
    if (r.verdict == mesh::Verdict::Usable) ++usable;
    else if (r.verdict == mesh::Verdict::Repairable) ++repairable;
    else ++bad;
    if (!counted_usable) all_meshes_ok = false;
  }
  if (landmarks_ok && sets.size() > 1) {
    try {
      landmarks::check_collection(sets);
      std::cout << "landmarks: " << sets.size() << " sets agree (" << sets.front().size() << " landmarks each)\n";
    } catch (const InvalidArgument& e) {
      std::cout << "landmarks: collection mismatch: " << e.what() << "\n";
      landmarks_ok = false;
    }
  }
  const int total = static_cast<int>(a.meshes.size());
  std::cout << "summary: " << total << " mesh(es): " << usable << " usable, " << repairable
            << " usable after safe repair" << (a.repair_out.empty() ? " (run with --repair)" : " (repaired)") << ", "
            << bad << " not usable\n";
  return all_meshes_ok && landmarks_ok ? 0 : 1;
}

}  // namespace

Runner add_validate(CLI::App& app) {
  auto args = std::make_shared<ValidateArgs>();
  auto* sub = app.add_subcommand("validate", "Check meshes: topology, geometry, verdict; optional safe repair");
  sub->add_option("meshes", args->meshes, "Mesh files (.off .obj .ply .stl)")->required();
  sub->add_option("--repair", args->repair_out,
                  "Write the safely repaired mesh here (.off or .ply); a folder when several meshes are given");
  sub->add_option("--max-hole", args->max_hole, "Largest boundary loop (edges) that --repair closes")
      ->default_val(100)
      ->check(int_range(3, 100000));
  sub->add_option("--landmarks", args->landmark_files, "Landmark file per mesh (same order) to validate too");
  sub->add_flag("-q,--quiet", args->quiet, "One line per mesh");
  add_force_option(sub, args->force);
  return [args] { return run_validate(*args); };
}

}  // namespace atlas::app
