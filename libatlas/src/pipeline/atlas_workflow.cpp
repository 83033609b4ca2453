#include "atlas/pipeline/atlas_workflow.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/sha256.h"
#include "atlas/landmarks/typical_shape.h"
#include "atlas/pipeline/auto_landmarks.h"
#include "atlas/pipeline/feature_maps.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/registration/register_surfaces.h"

namespace atlas::pipeline {

std::vector<AddItem> read_add_list(const std::string& path) {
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
    if (std::string extra; ls >> extra)  // a path with a space, or a column too many: not guessed
      throw IoError(path, "line " + std::to_string(number) + ": '" + extra +
                              "' after NAME (expected 'MESH LANDMARKS [LABEL [NAME]]'; paths and names cannot contain spaces)");
    it.mesh = resolve(it.mesh);
    it.landmarks = it.landmarks == "-" ? std::string() : resolve(it.landmarks);  // '-': none (the template mode)
    items.push_back(it);
  }
  return items;
}

TypicalItem typical_item(const std::vector<AddItem>& items, const MeshInputOptions& input, int min_items,
                         const std::function<void(int, int)>& progress) {
  std::vector<Eigen::MatrixXd> dist;
  std::vector<int> which;
  const int total = static_cast<int>(items.size());
  for (size_t k = 0; k < items.size(); ++k) {
    if (progress && k > 0) progress(static_cast<int>(k), total);
    if (items[k].landmarks.empty()) continue;
    try {  // an item that cannot be read takes no part (add_shapes reports it in its turn)
      const MeshInput in = read_mesh_input(items[k].mesh, items[k].landmarks, input);
      if (in.landmarks.size() < 2 || (!dist.empty() && in.landmarks.size() != dist.front().rows())) continue;
      dist.push_back(landmarks::scaled_landmark_distances(in.mesh, in.landmarks.vertices()));
      which.push_back(static_cast<int>(k));
    } catch (const std::exception&) {
    }
  }
  if (progress) progress(total, total);
  TypicalItem t;
  t.considered = static_cast<int>(dist.size());
  if (t.considered < std::max(min_items, 1)) return t;
  const std::vector<double> spread = landmarks::landmark_distance_spread(dist);
  const size_t best = static_cast<size_t>(std::min_element(spread.begin(), spread.end()) - spread.begin());
  t.index = which[best];
  t.spread = spread[best];
  t.first_spread = spread.front();
  return t;
}

bool has_shape_id_form(const std::string& name) {
  return name.size() == 7 && name[0] == 's' && name.find_first_not_of("0123456789", 1) == std::string::npos;
}

std::string shape_name_problem(const std::string& name) {
  return has_shape_id_form(name) ? "has the form of a shape id (s and 6 digits), so it could never be found by name: choose another"
                                 : "";
}

AddSummary add_shapes(const std::string& atlas, const std::vector<AddItem>& items, const AddOptions& o,
                      const std::function<void(const AddEvent&)>& on_event) {
  ATLAS_REQUIRE(o.batch >= 1, "add_shapes: batch must be >= 1");
  // a name given that has the form of a shape id could never be found by name (an id wins)
  for (const AddItem& it : items)
    if (const std::string problem = shape_name_problem(it.name); !problem.empty())
      throw InvalidArgument("the name '" + it.name + "' (for " + it.mesh + ") " + problem);
  auto emit = [&](AddEvent e) {
    if (on_event) on_event(e);
  };
  // the template mode: the template read and checked now (a bad one stops everything before any
  // work), prepared when the first new shape without landmarks needs it
  std::optional<LandmarkTemplate> tpl_store;
  bool tpl_prepared = false;
  if (!o.template_mesh.empty()) tpl_store = read_landmark_template(o.template_mesh, o.template_landmarks, o.input);
  io::AtlasWriter w(atlas);
  const sphere::Grid grid = w.grid();
  // the collection's landmark names (from the first shape) and its standard layout with pairs
  std::vector<std::string> ref_names;
  std::optional<io::StandardLandmarks> standard;
  param::ParamOptions param_opts = o.param;  // with the atlas's own where asked
  {
    const io::AtlasReader r(atlas);
    const auto ids = r.shape_ids();
    if (!ids.empty()) ref_names = r.shape(ids.front()).landmark_names;
    standard = r.standard_landmarks();
    if (o.parameterise && (o.area_weight_from_atlas || o.embedding_starts_from_atlas))
      if (const auto made = recorded_param_options(r)) {
        if (o.area_weight_from_atlas) param_opts.embed.area_weight = made->embed.area_weight;
        if (o.embedding_starts_from_atlas) param_opts.embedding_starts = made->embedding_starts;
      }
  }
  // the order of the work: as listed, or the most typical shape first when it is to set the layout
  std::vector<const AddItem*> order;
  for (const AddItem& it : items) order.push_back(&it);
  if (o.typical_layout && o.parameterise && standard && standard->positions.rows() > 0) {
    AddEvent ke;  // asked for, but there is nothing to choose: say so rather than ignore it silently
    ke.kind = AddEvent::Kind::LayoutKept;
    ke.message = "the atlas has a landmark layout already (" + std::to_string(standard->positions.rows()) +
                 " landmarks): the new shapes keep it; the most typical shape chooses a layout only for an atlas without one";
    emit(ke);
  }
  if (o.typical_layout && o.parameterise && !(standard && standard->positions.rows() > 0)) {
    // the pre-pass reads every new mesh once: report it as it goes
    const TypicalItem t = typical_item(items, o.input, 3, [&](int done, int total) {
      AddEvent pe;
      pe.kind = AddEvent::Kind::ChoosingLayout;
      pe.done = done;
      pe.total = total;
      emit(pe);
    });
    if (t.index >= 0) {
      const auto k = static_cast<size_t>(t.index);
      order.erase(order.begin() + static_cast<std::ptrdiff_t>(k));
      order.insert(order.begin(), &items[k]);
      AddEvent le;
      le.kind = AddEvent::Kind::LayoutChosen;
      le.item = &items[k];
      char figures[160];
      std::snprintf(figures, sizeof figures, ", the most typical of %d shapes (landmark-distance spread %.4f; the first listed: %.4f), sets the layout",
                    t.considered, t.spread, t.first_spread);
      le.message = items[k].mesh + figures;
      emit(le);
    }
  }
  AddSummary sum;
  int pending = 0;
  for (const AddItem* itp : order) {
    const AddItem& it = *itp;
    const auto t0 = std::chrono::steady_clock::now();
    AddEvent ev;
    ev.item = &it;
    try {
      const std::string sha = sha256_hex(read_file(it.mesh));
      if (auto id = w.find_sha256(sha)) {
        ev.kind = AddEvent::Kind::Skipped;
        ev.id = *id;
        emit(ev);
        ++sum.skipped;
        continue;
      }
      // the template mode: no landmark file, the template's landmarks carried over by matching
      // (the template's own mesh takes its landmark file)
      const LandmarkTemplate* tpl = it.landmarks.empty() && tpl_store ? &*tpl_store : nullptr;
      const bool is_template = tpl && sha == tpl->sha256;
      if (tpl && !is_template && !tpl_prepared) {
        const auto tp = std::chrono::steady_clock::now();
        tpl_store->shape = prepare_matching_shape(tpl_store->mesh);
        tpl_prepared = true;
        AddEvent te = ev;
        te.kind = AddEvent::Kind::TemplatePrepared;
        char figures[64];
        std::snprintf(figures, sizeof figures, " vertices, prepared in %.1f s",
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count());
        te.message = "landmark template " + tpl->mesh_path + ": " + std::to_string(tpl->landmarks.size()) + " landmarks from " +
                     tpl->landmark_path + ", " + std::to_string(tpl->mesh.V.rows()) + figures;
        emit(te);
      }
      MeshInput in = read_mesh_input(it.mesh, is_template ? tpl->landmark_path : it.landmarks, o.input);
      if (in.repaired()) {
        AddEvent rep = ev;
        rep.kind = AddEvent::Kind::Repaired;
        rep.message = in.repair_note;
        emit(rep);
      }
      std::map<std::string, double> carried_figures;
      if (tpl && !is_template) {
        CarriedLandmarks c = carry_landmarks(*tpl, in.mesh, it.mesh);
        in.landmarks = std::move(c.set);
        carried_figures = {{"auto_landmarks_cost", c.cost}, {"auto_landmarks_seconds", c.seconds}};
        if (std::isfinite(c.margin)) carried_figures["auto_landmarks_margin"] = c.margin;  // none without a runner-up
        AddEvent ce = ev;
        ce.kind = AddEvent::Kind::LandmarksCarried;
        char figures[96];
        std::snprintf(figures, sizeof figures, " (cost %.3f, runner-up %+.3f, %.2f s)", c.cost, c.margin, c.seconds);
        ce.message = std::to_string(in.landmarks.size()) + " landmarks carried from " + tpl->mesh_path + figures;
        emit(ce);
      }
      const landmarks::LandmarkSet& lm = in.landmarks;
      // what a landmark mismatch names: the shape's landmark file, the template's, or the mesh
      const std::string lm_source = !it.landmarks.empty() ? it.landmarks
                                    : tpl ? tpl->landmark_path + " (the template's landmarks, for " + it.mesh + ")"
                                          : it.mesh + " (given without landmarks)";
      if (ref_names.empty()) ref_names = lm.names();
      if (lm.names() != ref_names)
        throw IoError(lm_source, std::to_string(lm.size()) + " landmarks named differently from the collection's " +
                                        std::to_string(ref_names.size()) +
                                        " (every shape needs the same landmarks, same names, same order)");
      if (standard && standard->positions.rows() > 0 && lm.mirror_pairs != standard->mirror_pairs)
        throw IoError(lm_source, "its left/right pairs differ from the collection's (every shape needs the same pairs)");
      io::ShapeRecord s;
      s.quality = in.repair;
      for (const auto& [k, v] : carried_figures) s.quality[k] = v;
      s.name = it.name.empty() ? std::filesystem::path(it.mesh).stem().string() : it.name;
      s.label = it.label;
      s.source_path = std::filesystem::absolute(it.mesh).string();
      s.sha256 = sha;
      s.landmark_vertices = lm.vertices();
      s.landmark_names = lm.names();
      s.landmark_points.resize(lm.size(), 3);
      for (int k = 0; k < lm.size(); ++k) s.landmark_points.row(k) = in.mesh.V.row(s.landmark_vertices[k]);
      if (o.parameterise) {
        std::optional<Points> targets;
        if (standard) targets = standard->positions;
        param::ParamOptions po = param_opts;
        po.mirror_pairs = lm.mirror_pairs;  // the first shape's layout is then mirror-symmetric
        const PreparedShape ps = prepare_shape(in.mesh, s.landmark_vertices, targets, grid, po);
        AddEvent pe = ev;
        pe.kind = AddEvent::Kind::Parameterised;
        pe.param = &ps.param;
        pe.vertices = static_cast<int>(in.mesh.V.rows());
        emit(pe);
        s.grid_surface = ps.f;
        s.centroid = ps.normalisation.centroid;
        s.scale = ps.normalisation.scale;
        s.embedding = ps.param.embedding;
        for (const auto& [k, v] : param::quality_figures(ps.param)) s.quality[k] = v;
        if (!standard && lm.size() > 0) {  // the first parameterised shape defines the layout
          standard = io::StandardLandmarks{lm.names(), ps.param.targets, lm.mirror_pairs};
          w.set_standard_landmarks(*standard);
        }
      }
      s.mesh = std::move(in.mesh);
      ev.id = w.add_shape(std::move(s));
      if (++pending >= o.batch) {
        w.commit();
        pending = 0;
      }
      ev.kind = AddEvent::Kind::Added;
      ev.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      emit(ev);
      ++sum.added;
    } catch (const io::AtlasWriteError&) {  // the atlas cannot be written: stop (it is unchanged)
      throw;
    } catch (const IoError& e) {  // names the file already
      ev.kind = AddEvent::Kind::Failed;
      ev.message = e.what();
      emit(ev);
      ++sum.failed;
    } catch (const Error& e) {  // the parameterisation failed: this shape only
      ev.kind = AddEvent::Kind::Failed;
      ev.message = it.mesh + ": " + e.what();
      emit(ev);
      ++sum.failed;
    }
  }
  w.commit();
  return sum;
}

std::string resolve_shape(const io::AtlasReader& r, const std::string& id_or_name) {
  const auto ids = r.shape_ids();
  if (std::find(ids.begin(), ids.end(), id_or_name) != ids.end()) return id_or_name;  // an id wins over a name
  const auto by_name = r.find_names(id_or_name);
  if (by_name.size() == 1) return by_name.front();
  if (by_name.size() > 1) {
    std::string list;
    for (const auto& id : by_name) list += (list.empty() ? "" : ", ") + id;
    throw IoError(r.path(), "the name '" + id_or_name + "' is ambiguous: shapes " + list + " all have it (give the id)");
  }
  throw IoError(r.path(), "no shape with id or name '" + id_or_name + "'");
}

shape_space::PreShape load_pre_shape(const io::AtlasReader& r, const std::string& id, std::shared_ptr<const sphere::Grid> grid) {
  const std::optional<Points> surface = r.grid_surface(id);  // the mesh is not needed
  if (!surface) throw IoError(r.path(), "shape " + id + " has no grid surface (parameterise it first: atlas add)");
  if (!grid) grid = std::make_shared<const sphere::Grid>(r.grid());
  Points standard;
  if (auto st = r.standard_landmarks()) standard = st->positions;
  try {
    return shape_space::PreShape(std::move(grid), *surface, standard);
  } catch (const Error& e) {
    throw IoError(r.path(), "shape " + id + ": " + e.what());
  }
}

StoredRegistration register_in_atlas(const std::string& atlas, const std::string& fixed, const std::string& moving,
                                     const registration::RegistrationOptions& opts, double feature_weight) {
  StoredRegistration out;
  registration::RegistrationOptions o = opts;
  o.features = {};  // built here from the stored shapes, or none (and then not recorded)
  if (!(std::isfinite(feature_weight) && feature_weight >= 0))
    throw InvalidArgument("register_in_atlas: the feature weight must be finite and >= 0");
  shape_space::PreShape a = [&] {
    const io::AtlasReader r(atlas);
    out.fixed = resolve_shape(r, fixed);
    out.moving = resolve_shape(r, moving);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    shape_space::PreShape pa = load_pre_shape(r, out.fixed, grid);
    out.fixed_surface = pa.surface();
    if (feature_weight > 0) {
      const io::ShapeRecord sa = r.shape(out.fixed), sb = r.shape(out.moving);
      for (const io::ShapeRecord* s : {&sa, &sb}) {
        if (s->landmark_vertices.empty())
          throw IoError(r.path(), "shape " + s->id + " has no landmarks; the feature term needs them");
        if (!s->embedding) throw IoError(r.path(), "shape " + s->id + " has no stored embedding; the feature term needs it");
      }
      if (sa.landmark_vertices.size() != sb.landmark_vertices.size())
        throw IoError(r.path(), "shapes " + sa.id + " and " + sb.id + " have different numbers of landmarks");
      try {
        o.features = feature_term(*grid, sa.mesh, *sa.embedding, correspondence_features(sa.mesh, sa.landmark_vertices), sb.mesh,
                                  *sb.embedding, correspondence_features(sb.mesh, sb.landmark_vertices), feature_weight);
      } catch (const Error& e) {
        throw IoError(r.path(), "shapes " + sa.id + " and " + sb.id + ": the feature term could not be built: " + e.what());
      }
    }
    return pa;
  }();
  const shape_space::PreShape b = load_pre_shape(io::AtlasReader(atlas), out.moving, a.shared_grid());
  out.grid = a.grid();
  out.energy_before = registration::rigid_energy(a.grid(), a.surface(), b.surface());
  out.result = registration::register_surfaces(a.grid(), a.surface(), b.source(), a.landmarks(), Points(), o);
  io::RegistrationRecord rec;
  rec.fixed = out.fixed;
  rec.moving = out.moving;
  rec.rotation = out.result.rotation;
  rec.gamma = out.result.gamma;
  rec.energy = out.result.energy;
  rec.status = registration::to_string(out.result.status);
  rec.options_json = "{\"registration\": " + to_json(o) + ", \"landmarks\": " + std::to_string(a.landmarks().rows());
  if (o.features.active()) {  // what the maps were built from (they are rebuilt from the stored shapes)
    const LandmarkFeatureOptions fo;
    const HksFeatureOptions ho;
    std::ostringstream f;
    f.precision(17);
    f << ", \"features\": {\"kind\": \"landmark_distances+hks\", \"saturation\": " << fo.saturation << ", \"heat_time\": " << fo.heat_time
      << ", \"hks_times\": [";
    for (size_t k = 0; k < ho.times.size(); ++k) f << (k ? ", " : "") << ho.times[k];
    f << "], \"hks_scale\": " << ho.scale << ", \"hks_eigenpairs\": " << ho.eigenpairs << "}";
    rec.options_json += f.str();
  }
  rec.options_json += "}";
  io::AtlasWriter w(atlas);
  w.put_registration(rec);
  w.commit();
  return out;
}

StoredGeodesic geodesic_in_atlas(const std::string& atlas, const std::string& a, const std::string& b,
                                 const shape_space::DistanceOptions& opts, bool store_path) {
  StoredGeodesic out;
  shape_space::DistanceOptions o = opts;
  Points fa, fb;
  {
    const io::AtlasReader r(atlas);
    out.a = resolve_shape(r, a);
    out.b = resolve_shape(r, b);
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    const shape_space::PreShape pa = load_pre_shape(r, out.a, grid), pb = load_pre_shape(r, out.b, grid);
    out.grid = *grid;
    o.landmarks = pa.landmarks();
    fa = pa.surface();
    fb = pb.surface();
  }
  out.result = shape_space::shape_distance(out.grid, fa, fb, o);
  io::GeodesicRecord rec;
  rec.a = out.a;
  rec.b = out.b;
  rec.length = out.result.distance;
  if (store_path) rec.path = out.result.path.path;
  rec.shoot_a = out.result.path.shoot_a;
  rec.shoot_b = out.result.path.shoot_b;
  rec.options_json = "{\"distance\": " + to_json(o) + ", \"flipped\": " + (out.result.flipped ? "true" : "false") + "}";
  io::AtlasWriter w(atlas);
  w.put_geodesic(rec);
  w.commit();
  return out;
}

}  // namespace atlas::pipeline
