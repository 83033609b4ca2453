// atlas init | add | info | export: building and inspecting the HDF5 atlas.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/sha256.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/mesh/mesh_repair.h"
#include "atlas/sphere/grid.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/qmap/surface.h"
#include "commands.h"
#include "mesh_inputs.h"

namespace atlas::app {
namespace {

struct InitArgs {
  std::string atlas;
  int n_theta = sphere::Grid::kDefaultNTheta, n_phi = sphere::Grid::kDefaultNPhi;
  bool force = false;
};

int run_init(const InitArgs& a) {
  io::AtlasWriter::create(a.atlas, sphere::Grid(a.n_theta, a.n_phi), a.force);
  std::cout << "created " << a.atlas << " (grid " << a.n_theta << " x " << a.n_phi << ")\n";
  return 0;
}

struct AddArgs {
  std::string atlas;
  std::vector<std::string> meshes, landmarks;
  std::string list, label, name;
  int batch = 1;
  int max_hole = 100;
  double area_weight = 2.0;
  bool param = true;
};

struct AddItem {
  std::string mesh, landmarks, label, name;
};

std::vector<AddItem> read_list(const std::string& path) {
  // one shape per line: MESH LANDMARKS [LABEL [NAME]]; '#' comments; relative paths are relative to the list
  std::vector<AddItem> items;
  std::istringstream in(read_file(path));
  std::string line;
  int number = 0;
  const auto base = std::filesystem::path(path).parent_path();
  auto resolve = [&](const std::string& p) {
    return std::filesystem::path(p).is_absolute() || base.empty() ? p : (base / p).string();
  };
  while (std::getline(in, line)) {
    ++number;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    AddItem it;
    if (!(ls >> it.mesh)) continue;
    if (!(ls >> it.landmarks))
      throw IoError(path, "line " + std::to_string(number) + ": expected 'MESH LANDMARKS [LABEL [NAME]]'");
    ls >> it.label >> it.name;
    it.mesh = resolve(it.mesh);
    it.landmarks = resolve(it.landmarks);
    items.push_back(it);
  }
  return items;
}

int run_add(const AddArgs& a) {
  std::vector<AddItem> items;
  if (!a.list.empty()) items = read_list(a.list);
  if (!a.landmarks.empty() && a.landmarks.size() != a.meshes.size())
    throw InvalidArgument(std::to_string(a.landmarks.size()) + " landmark files for " + std::to_string(a.meshes.size()) +
                          " meshes (give one --landmarks file per mesh, in the same order)");
  if (a.landmarks.empty() && !a.meshes.empty())
    throw InvalidArgument("--landmarks FILE is required for every mesh (or use --list)");
  if (!a.name.empty() && a.meshes.size() > 1) throw InvalidArgument("--name needs a single mesh");
  for (size_t i = 0; i < a.meshes.size(); ++i) items.push_back({a.meshes[i], a.landmarks[i], a.label, a.name});
  if (items.empty()) throw InvalidArgument("no meshes to add");

  io::AtlasWriter w(a.atlas);
  std::vector<std::string> ref_names;  // landmark names of the collection
  {
    const auto ids = w.shape_ids();
    if (!ids.empty()) ref_names = io::AtlasReader(a.atlas).shape(ids.front()).landmark_names;
  }
  const sphere::Grid grid = w.grid();
  std::optional<Points> standard;
  if (auto st = io::AtlasReader(a.atlas).standard_landmarks()) standard = st->positions;
  param::ParamOptions param_opts;
  param_opts.embed.area_weight = a.area_weight;
  int added = 0, skipped = 0, failed = 0, pending = 0;
  for (const AddItem& it : items) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const std::string bytes = read_file(it.mesh);
      const std::string sha = sha256_hex(bytes);
      if (auto id = w.find_sha256(sha)) {
        std::cout << it.mesh << ": already present as " << *id << " (same SHA-256), skipped\n";
        ++skipped;
        continue;
      }
      LoadedMesh lm_in = load_mesh(it.mesh, it.landmarks, a.max_hole);
      landmarks::LandmarkSet lm = std::move(lm_in.landmarks);
      mesh::TriMesh m = std::move(lm_in.mesh);
      io::ShapeRecord s;
      for (const auto& [k, v] : lm_in.repair) s.quality[k] = v;
      if (!lm_in.repair_note.empty()) std::cout << it.mesh << ": repaired (" << lm_in.repair_note << ")\n";
      if (ref_names.empty()) {
        ref_names = lm.names();
      } else if (lm.names() != ref_names) {
        throw IoError(it.landmarks, std::to_string(lm.size()) + " landmarks named differently from the collection's " +
                                        std::to_string(ref_names.size()) +
                                        " (every shape needs the same landmarks, same names, same order)");
      }
      s.name = it.name.empty() ? std::filesystem::path(it.mesh).stem().string() : it.name;
      s.label = it.label;
      s.source_path = std::filesystem::absolute(it.mesh).string();
      s.sha256 = sha;
      s.mesh = std::move(m);
      s.landmark_vertices = lm.vertices();
      s.landmark_names = lm.names();
      s.landmark_points.resize(lm.size(), 3);
      for (int k = 0; k < lm.size(); ++k) s.landmark_points.row(k) = s.mesh.V.row(s.landmark_vertices[k]);
      if (a.param) {
        const param::ParamResult pr = param::parameterise_shape(s.mesh, s.landmark_vertices, standard, grid, param_opts);
        print_param_report(it.mesh, static_cast<int>(s.mesh.V.rows()), pr);
        if (pr.distortion.flipped > 0)
          throw NumericalError(std::to_string(pr.distortion.flipped) + " flipped faces in the spherical embedding");
        qmap::Normalisation nz;
        s.grid_surface = qmap::normalise(grid, pr.samples, &nz);
        s.centroid = nz.centroid;
        s.scale = nz.scale;
        s.embedding = pr.embedding;
        for (const auto& [k, v] : param::quality_figures(pr)) s.quality[k] = v;
        if (!standard && lm.size() > 0) {  // the first parameterised shape defines the layout
          standard = pr.targets;
          w.set_standard_landmarks({lm.names(), pr.targets, {}});
        }
      }
      const std::string id = w.add_shape(std::move(s));
      if (++pending >= a.batch) {
        w.commit();
        pending = 0;
      }
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::cout << it.mesh << ": added as " << id << " (" << std::fixed << std::setprecision(1) << ms << " ms)\n";
      ++added;
    } catch (const IoError& e) {
      std::cout << "error: " << e.what() << "\n";
      ++failed;
    } catch (const Error& e) {  // the parameterisation failed: this shape only
      std::cout << "error: " << it.mesh << ": " << e.what() << "\n";
      ++failed;
    }
  }
  w.commit();
  std::cout << "add: " << added << " added, " << skipped << " already present, " << failed << " failed\n";
  return failed ? 1 : 0;
}

struct InfoArgs {
  std::string atlas;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const io::AtlasReader r(a.atlas);
  const io::AtlasSummary s = r.summary();
  if (a.json) {
    nlohmann::json j;
    j["path"] = s.path;
    j["format_version"] = s.format_version;
    j["software_version"] = s.software_version;
    j["created"] = s.created;
    j["modified"] = s.modified;
    j["grid"] = {{"n_theta", s.n_theta}, {"n_phi", s.n_phi}};
    j["shapes"] = s.shapes;
    j["parameterised"] = s.parameterised;
    j["classes"] = s.classes;
    j["standard_landmarks"] = s.landmarks;
    j["registrations"] = s.registrations;
    j["geodesics"] = s.geodesics;
    j["distances"] = {{"present", s.has_distances}, {"computed", s.distances_computed}, {"total", s.distances_total}};
    j["pca_modes"] = s.pca_modes;
    j["file_bytes"] = s.file_bytes;
    nlohmann::json shapes = nlohmann::json::array();
    for (const auto& id : r.shape_ids()) {
      const io::ShapeRecord sh = r.shape(id);
      shapes.push_back({{"id", id},
                        {"name", sh.name},
                        {"label", sh.label},
                        {"vertices", sh.mesh.V.rows()},
                        {"faces", sh.mesh.F.rows()},
                        {"landmarks", sh.landmark_vertices.size()},
                        {"parameterised", sh.grid_surface.has_value()},
                        {"sha256", sh.sha256}});
    }
    j["shape_list"] = shapes;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << s.path << "\n"
            << "  format ShapeAtlas " << s.format_version << " (written by atlas " << s.software_version << ")\n"
            << "  created " << s.created << ", modified " << s.modified << "\n"
            << "  grid " << s.n_theta << " x " << s.n_phi << " (" << s.n_theta * s.n_phi << " nodes)\n"
            << "  shapes " << s.shapes << " (" << s.parameterised << " parameterised)\n";
  for (const auto& [label, n] : s.classes) std::cout << "    class " << (label.empty() ? "(none)" : label) << ": " << n << "\n";
  std::cout << "  standard landmarks " << (s.landmarks ? std::to_string(s.landmarks) : "not set") << "\n"
            << "  registrations " << s.registrations << ", geodesics " << s.geodesics << "\n"
            << "  distance matrix "
            << (s.has_distances ? std::to_string(s.distances_computed) + " of " + std::to_string(s.distances_total) +
                                      " entries computed"
                                : "not computed")
            << "\n"
            << "  PCA model " << (s.pca_modes ? std::to_string(s.pca_modes) + " modes" : "not built") << "\n"
            << "  file size " << std::fixed << std::setprecision(2) << s.file_bytes / 1048576.0 << " MiB";
  if (s.shapes) std::cout << " (" << std::setprecision(1) << s.file_bytes / 1024.0 / s.shapes << " KiB per shape)";
  std::cout << "\n";
  return 0;
}

struct ExportArgs {
  std::string atlas, shape, out;
  bool grid = false;
};

int run_export(const ExportArgs& a) {
  const io::AtlasReader r(a.atlas);
  std::string id = a.shape;
  const auto ids = r.shape_ids();
  if (std::find(ids.begin(), ids.end(), id) == ids.end()) {
    auto by_name = r.find_name(a.shape);
    if (!by_name) throw IoError(a.atlas, "no shape with id or name '" + a.shape + "'");
    id = *by_name;
  }
  const io::ShapeRecord s = r.shape(id);
  mesh::TriMesh m;
  if (a.grid) {
    if (!s.grid_surface) throw IoError(a.atlas, "shape " + id + " has no grid surface yet (not parameterised)");
    const sphere::Grid g = r.grid();
    m.V = sphere::grid_mesh_vertices(g, *s.grid_surface);
    m.F = sphere::grid_triangulation(g);
  } else {
    m = s.mesh;
  }
  mesh::write_mesh(a.out, m);
  std::cout << "wrote " << a.out << " (" << (a.grid ? "grid surface" : "mesh") << " of " << id << ", " << m.V.rows()
            << " vertices)\n";
  return 0;
}

}  // namespace

Runner add_init(CLI::App& app) {
  auto args = std::make_shared<InitArgs>();
  auto* sub = app.add_subcommand("init", "Create an empty atlas file");
  sub->add_option("atlas", args->atlas, "Atlas file to create (.h5)")->required();
  add_grid_options(sub, args->n_theta, args->n_phi);
  sub->add_flag("--force", args->force, "Overwrite an existing file");
  return [args] { return run_init(*args); };
}

Runner add_add(CLI::App& app) {
  auto args = std::make_shared<AddArgs>();
  auto* sub = app.add_subcommand("add", "Add meshes with landmarks to an atlas");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("meshes", args->meshes, "Mesh files");
  sub->add_option("--landmarks", args->landmarks, "Landmark file per mesh, same order");
  sub->add_option("--list", args->list, "Text file, one shape per line: MESH LANDMARKS [LABEL [NAME]]");
  sub->add_option("--label", args->label, "Class label of the meshes given on the command line");
  sub->add_option("--name", args->name, "Name of the shape (one mesh only; default: file stem)");
  sub->add_option("--batch", args->batch, "Commit after this many shapes (each commit copies the file)")
      ->default_val(1)
      ->check(CLI::Range(1, 100000));
  add_max_hole_option(sub, args->max_hole);
  add_area_weight_option(sub, args->area_weight);
  sub->add_flag("!--no-param", args->param, "Store the meshes only, without the spherical parameterisation");
  return [args] { return run_add(*args); };
}

Runner add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* sub = app.add_subcommand("info", "Summarise an atlas");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_flag("--json", args->json, "Machine-readable output, with the list of shapes");
  return [args] { return run_info(*args); };
}

Runner add_export(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* sub = app.add_subcommand("export", "Write a shape of an atlas as a mesh");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_option("shape", args->shape, "Shape id (s000001) or name")->required();
  sub->add_option("-o,--output", args->out, "Output mesh (.off or .ply)")->required();
  sub->add_flag("--grid", args->grid, "Export the resampled grid surface instead of the original mesh");
  return [args] { return run_export(*args); };
}

}  // namespace atlas::app
