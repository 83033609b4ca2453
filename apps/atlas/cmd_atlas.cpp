// atlas init | add | info | export: building and inspecting the HDF5 atlas.
#include <chrono>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/sphere/grid.h"
#include "commands.h"
#include "param_report.h"
#include "progress.h"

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
  std::string auto_landmarks, template_mesh;
  std::string layout_from = "first";
  int batch = 1;
  int max_hole = 100;
  double area_weight = 2.0;
  int embedding_starts = param::ParamOptions{}.embedding_starts;
  bool param = true;
  // not given: into an atlas with parameterised shapes, what they were made with
  bool area_weight_given = false, embedding_starts_given = false;
};

int run_add(const AddArgs& a) {
  std::vector<pipeline::AddItem> items;
  if (!a.list.empty()) items = pipeline::read_add_list(a.list);
  if (!a.landmarks.empty() && a.landmarks.size() != a.meshes.size())
    throw UsageError(std::to_string(a.landmarks.size()) + " landmark files for " + std::to_string(a.meshes.size()) +
                          " meshes (give one --landmarks file per mesh, in the same order)");
  if (a.auto_landmarks.empty() != a.template_mesh.empty())
    throw UsageError("--auto-landmarks LANDMARKS and --template MESH go together (the template's landmark file and mesh)");
  if (a.landmarks.empty() && !a.meshes.empty() && a.auto_landmarks.empty())
    throw UsageError("--landmarks FILE is required for every mesh (or use --list, or --auto-landmarks with --template)");
  if (!a.name.empty() && a.meshes.size() > 1) throw UsageError("--name needs a single mesh");
  if (const std::string problem = pipeline::shape_name_problem(a.name); !problem.empty())
    throw UsageError("--name '" + a.name + "' " + problem);
  for (size_t i = 0; i < a.meshes.size(); ++i)
    items.push_back({a.meshes[i], a.landmarks.empty() ? std::string() : a.landmarks[i], a.label, a.name});
  if (items.empty()) throw UsageError("no meshes to add");
  pipeline::AddOptions o;
  o.template_mesh = a.template_mesh;
  o.template_landmarks = a.auto_landmarks;
  o.input.max_hole_edges = a.max_hole;
  o.param.embed.area_weight = a.area_weight;
  o.param.embedding_starts = a.embedding_starts;
  o.area_weight_from_atlas = !a.area_weight_given;
  o.embedding_starts_from_atlas = !a.embedding_starts_given;
  o.parameterise = a.param;
  o.batch = a.batch;
  o.typical_layout = a.layout_from == "typical";
  using Kind = pipeline::AddEvent::Kind;
  std::optional<Progress> layout_bar;
  const pipeline::AddSummary sum = pipeline::add_shapes(a.atlas, items, o, [&](const pipeline::AddEvent& e) {
    switch (e.kind) {
      case Kind::ChoosingLayout:  // the pre-pass of --layout-from typical: every new mesh read once
        if (!layout_bar) layout_bar.emplace("choosing the layout (reading the new shapes' landmarks)", 5.0);
        layout_bar->update(e.done, e.total, "meshes");
        break;
      case Kind::Skipped:
        std::cout << e.item->mesh << ": already present as " << e.id << " (same SHA-256), skipped\n";
        break;
      case Kind::Repaired:
        std::cout << e.item->mesh << ": repaired (" << e.message << ")\n";
        break;
      case Kind::LayoutKept:
        std::cerr << "atlas: note: --layout-from typical: " << e.message << "\n";
        break;
      case Kind::LayoutChosen:
      case Kind::TemplatePrepared:
        std::cout << e.message << "\n";
        break;
      case Kind::LandmarksCarried:
        std::cout << e.item->mesh << ": " << e.message << "\n";
        break;
      case Kind::Parameterised:
        print_param_report(e.item->mesh, e.vertices, *e.param);
        break;
      case Kind::Added:
        std::cout << e.item->mesh << ": added as " << e.id << " (" << std::fixed << std::setprecision(1) << 1000 * e.seconds
                  << " ms)\n" << std::defaultfloat;
        break;
      case Kind::Failed:  // one line on the error stream, naming the file and the problem
        std::cout.flush();
        std::cerr << "atlas: error: " << e.message << "\n";
        break;
    }
  });
  std::cout << "add: " << sum.added << " added, " << sum.skipped << " already present, " << sum.failed << " failed\n";
  const int total = sum.added + sum.skipped + sum.failed;
  if (sum.failed && total > 1)  // each reason has its own line above; with several meshes, how many
    std::cerr << "atlas: error: " << sum.failed << " of " << total << " meshes could not be added (each named above)"
              << (sum.added + sum.skipped > 0 ? "; the others are stored" : "") << "\n";
  return sum.failed ? 1 : 0;
}

// atlas info and check: bytes after the last complete commit
std::string torn_note(std::uint64_t bytes) {
  return std::to_string(bytes) +
         " bytes after the last complete commit are ignored: an interrupted commit left them, or the file was cut short "
         "(then the commits there are lost); the next write removes them";
}

struct InfoArgs {
  std::string atlas;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const io::AtlasReader r(a.atlas);
  const io::AtlasSummary s = r.summary();
  // every shape record is read (and checked) in both forms of the output: a damaged shape is an
  // error here, not a normal-looking summary (`atlas check` verifies everything)
  std::vector<io::ShapeRecord> records;
  for (const auto& id : r.shape_ids()) records.push_back(r.shape(id));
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
    j["means"] = r.mean_names();
    j["symmetry"] = r.symmetry_ids();
    j["queries"] = r.query_names();
    j["file_bytes"] = s.file_bytes;
    j["journal"] = {{"records", s.journal_records}, {"bytes", s.journal_bytes}, {"torn_bytes", s.torn_bytes}};
    nlohmann::json shapes = nlohmann::json::array();
    for (const io::ShapeRecord& sh : records) {
      shapes.push_back({{"id", sh.id},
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
            << "  means " << (s.means ? std::to_string(s.means) : std::string("none")) << "\n"
            << "  symmetry analyses " << (s.symmetries ? std::to_string(s.symmetries) : std::string("none")) << "\n"
            << "  queries " << (s.queries ? std::to_string(s.queries) : std::string("none")) << "\n"
            << "  PCA model " << (s.pca_modes ? std::to_string(s.pca_modes) + " modes" : "not built") << "\n"
            << "  file size " << std::fixed << std::setprecision(2) << s.file_bytes / 1048576.0 << " MiB";
  if (s.shapes) std::cout << " (" << std::setprecision(1) << s.file_bytes / 1024.0 / s.shapes << " KiB per shape)";
  std::cout << "\n";
  if (s.journal_records)
    std::cout << "  journal " << s.journal_records << " commits, " << std::setprecision(2) << s.journal_bytes / 1048576.0
              << " MiB not yet in the HDF5 image (atlas compact folds them in)\n";
  if (s.torn_bytes) std::cout << "  note: " << torn_note(s.torn_bytes) << "\n";
  return 0;
}

struct CompactArgs {
  std::string atlas;
};

int run_compact(const CompactArgs& a) {
  const io::AtlasSummary before = io::AtlasReader(a.atlas).summary();
  const auto t0 = std::chrono::steady_clock::now();
  {
    io::AtlasWriter w(a.atlas);
    w.compact();
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const io::AtlasSummary after = io::AtlasReader(a.atlas).summary();
  std::cout << a.atlas << ": folded " << before.journal_records << " journal commits (" << std::fixed << std::setprecision(2)
            << before.journal_bytes / 1048576.0 << " MiB) into the HDF5 image; " << after.file_bytes / 1048576.0
            << " MiB, " << std::setprecision(2) << secs << " s\n";
  return 0;
}

struct CheckArgs {
  std::string atlas;
  bool quiet = false;
};

int run_check(const CheckArgs& a) {
  const io::AtlasCheck c = io::check_atlas(a.atlas);
  if (!a.quiet)
    std::cout << a.atlas << ": " << c.shapes << " shapes, " << c.registrations << " registrations, " << c.geodesics
              << " geodesics; " << c.datasets << " datasets read, " << c.checksummed << " with checksums verified\n";
  for (const auto& p : c.problems) std::cout << "problem: " << p << "\n";
  if (c.datasets > c.checksummed && !a.quiet)
    std::cout << "note: " << c.datasets - c.checksummed
              << " datasets carry no checksum (scalars, and every dataset of files written before format 1.1); their values cannot be verified\n";
  if (c.torn_bytes) std::cout << "note: " << torn_note(c.torn_bytes) << "\n";
  std::cout << a.atlas << ": " << (c.ok() ? "ok" : std::to_string(c.problems.size()) + " problems") << "\n";
  return c.ok() ? 0 : 1;
}

struct ExportArgs {
  std::string atlas, shape, out;
  bool grid = false, force = false;
};

int run_export(const ExportArgs& a) {
  check_outputs({a.out}, a.force);
  const io::AtlasReader r(a.atlas);
  mesh::TriMesh m;
  if (a.shape.rfind("mean:", 0) == 0) {  // a stored mean: its grid surface
    const io::MeanRecord mean = r.mean(a.shape.substr(5));
    const sphere::Grid g = r.grid();
    m.V = sphere::grid_mesh_vertices(g, mean.surface);
    m.F = sphere::grid_triangulation(g);
    mesh::write_mesh(a.out, m);
    std::cout << "wrote " << a.out << " (mean " << mean.name << " of " << mean.shape_ids.size() << " shapes, " << m.V.rows()
              << " vertices)\n";
    return 0;
  }
  const std::string id = pipeline::resolve_shape(r, a.shape);
  const io::ShapeRecord s = r.shape(id);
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
  sub->add_option("--auto-landmarks", args->auto_landmarks,
                  "Template mode: the template's landmark file (with --template); meshes without landmarks get them "
                  "by matching (docs/landmarks.md)");
  sub->add_option("--template", args->template_mesh, "The template's mesh (with --auto-landmarks)");
  sub->add_option("--name", args->name, "Name of the shape (one mesh only; default: file stem)");
  sub->add_option("--layout-from", args->layout_from,
                  "Into an atlas without a layout: which new shape sets it, the first with landmarks or the most typical "
                  "(the medoid of the landmark distances; added first)")
      ->default_val("first")
      ->check(CLI::IsMember({"first", "typical"}));
  sub->add_option("--batch", args->batch, "Commit after this many shapes (each commit appends them to the journal)")
      ->default_val(1)
      ->check(int_range(1, 100000));
  add_max_hole_option(sub, args->max_hole);
  add_area_weight_option(sub, args->area_weight);
  add_embedding_starts_option(sub, args->embedding_starts);
  sub->add_flag("!--no-param", args->param, "Store the meshes only, without the spherical parameterisation");
  return [args, sub] {
    args->area_weight_given = sub->get_option("--area-weight")->count() > 0;
    args->embedding_starts_given = sub->get_option("--embedding-starts")->count() > 0;
    return run_add(*args);
  };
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
  sub->add_option("shape", args->shape, "Shape id (s000001) or name, or mean:NAME for a stored mean")->required();
  sub->add_option("-o,--output", args->out, "Output mesh (.off or .ply)")->required();
  sub->add_flag("--grid", args->grid, "Export the resampled grid surface instead of the original mesh");
  add_force_option(sub, args->force);
  return [args] { return run_export(*args); };
}

Runner add_compact(CLI::App& app) {
  auto args = std::make_shared<CompactArgs>();
  auto* sub = app.add_subcommand("compact", "Fold the commit journal into the atlas's HDF5 image (for other HDF5 readers)");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  return [args] { return run_compact(*args); };
}

Runner add_check(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  auto* sub = app.add_subcommand("check", "Verify every record and checksum of an atlas");
  sub->add_option("atlas", args->atlas, "Atlas file")->required();
  sub->add_flag("-q,--quiet", args->quiet, "Print only the problems and the verdict");
  return [args] { return run_check(*args); };
}

}  // namespace atlas::app
