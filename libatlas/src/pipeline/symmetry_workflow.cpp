#include "atlas/pipeline/symmetry_workflow.h"

#include <algorithm>
#include <chrono>
#include <memory>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/options_json.h"

namespace atlas::pipeline {

shape_space::MirrorPairs atlas_mirror_pairs(const std::string& atlas) {
  const io::AtlasReader r(atlas);
  if (auto st = r.standard_landmarks()) return st->mirror_pairs;
  return {};
}

std::vector<StoredSymmetry> symmetry_in_atlas(const std::string& atlas, const std::vector<std::string>& ids,
                                              const shape_space::SymmetryOptions& opts, bool store,
                                              const std::function<void(const SymmetryProgress&)>& progress) {
  std::vector<shape_space::PreShape> shapes;
  std::vector<StoredSymmetry> out;
  shape_space::MirrorPairs pairs;
  {
    const io::AtlasReader r(atlas);
    if (auto st = r.standard_landmarks()) pairs = st->mirror_pairs;
    std::vector<std::string> resolved;
    if (ids.empty()) {
      for (const auto& id : r.shape_ids())
        if (r.shape(id).grid_surface) resolved.push_back(id);
      if (resolved.empty()) throw IoError(atlas, "no parameterised shapes");
    } else {
      for (const auto& s : ids) {
        resolved.push_back(resolve_shape(r, s));
        if (std::count(resolved.begin(), resolved.end(), resolved.back()) > 1)
          throw InvalidArgument("symmetry: shape " + resolved.back() + " is given twice");
      }
    }
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& id : resolved) {
      shapes.push_back(load_pre_shape(r, id, grid));
      StoredSymmetry s;
      s.id = id;
      s.name = r.shape(id).name;
      out.push_back(std::move(s));
    }
  }
  for (size_t i = 0; i < shapes.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      out[i].result = shape_space::symmetry_score(shapes[i], pairs, opts);
    } catch (const Error& e) {
      throw IoError(atlas, "shape " + out[i].id + ": " + e.what());
    }
    out[i].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (progress) progress({static_cast<int>(i) + 1, static_cast<int>(shapes.size()), &out[i]});
  }
  if (store) {
    const std::string options = "{\"distance\": " + to_json(opts.distance) + ", \"mirror_pairs\": " +
                                std::to_string(pairs.size()) + "}";
    io::AtlasWriter w(atlas);
    for (const auto& s : out) {
      io::SymmetryRecord rec;
      rec.id = s.id;
      rec.asymmetry = s.result.asymmetry;
      rec.chord = s.result.chord;
      rec.symmetrised = s.result.symmetrised;
      rec.options_json = options;
      w.put_symmetry(rec);
    }
    w.commit();
  }
  return out;
}

}  // namespace atlas::pipeline
