#include "atlas/pipeline/symmetry_workflow.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/options_json.h"
#include "atlas/param/spherical_mesh.h"
#include "atlas/pipeline/prepared_shape.h"
#include "atlas/core/threads.h"

#include <exception>

#ifdef ATLAS_WITH_OPENMP
#include <omp.h>
#endif

namespace atlas::pipeline {
namespace {
std::string json_number(double x) {  // round-trips (%.17g); the options are finite
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
int symmetry_thread() {
#ifdef ATLAS_WITH_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
}  // namespace

shape_space::MirrorPairs atlas_mirror_pairs(const std::string& atlas) {
  const io::AtlasReader r(atlas);
  if (auto st = r.standard_landmarks()) return st->mirror_pairs;
  return {};
}

std::vector<StoredSymmetry> symmetry_in_atlas(const std::string& atlas, const std::vector<std::string>& ids,
                                              const shape_space::SymmetryOptions& opts, bool store,
                                              const std::function<void(const SymmetryProgress&)>& progress,
                                              const SymmetryRun& run) {
  // checked before any embedding (minutes on articulated shapes), not only by the score itself
  ATLAS_REQUIRE(opts.symmetrise_rounds >= 0 && opts.symmetrise_rounds <= shape_space::SymmetryOptions::kMaxRounds,
                "symmetry: symmetrise_rounds must be 0 to " + std::to_string(shape_space::SymmetryOptions::kMaxRounds) +
                    " (got " + std::to_string(opts.symmetrise_rounds) + ")");
  // and the symmetric embedding's options: a failing embedding only leaves the stored score
  // standing, so bad options would otherwise pass unnoticed
  if (run.symmetric_embedding) param::check_symmetrize_options(run.symmetrize);
  std::vector<shape_space::PreShape> shapes;
  struct MeshData {  // what the symmetric embedding needs
    mesh::TriMesh mesh;
    Points embedding;
    std::vector<int> landmarks;
    double area_weight = 2.0;  // the energy the embedding was made with (its quality figure)
  };
  std::vector<std::optional<MeshData>> meshes;
  std::vector<std::optional<shape_space::PreShape>> sourced;  // a chunk's shapes with their meshes as sources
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
          throw InvalidArgument("the symmetry's shapes: " + resolved.back() + " is given twice");
      }
    }
    auto grid = std::make_shared<const sphere::Grid>(r.grid());
    for (const auto& id : resolved) {
      (void)r.shape(id);  // the whole record (mesh, landmarks) is checked before any work
      shapes.push_back(load_pre_shape(r, id, grid));
      meshes.emplace_back();
      sourced.emplace_back();
      StoredSymmetry s;
      s.id = id;  // its name is read with its mesh, per chunk
      out.push_back(std::move(s));
    }
  }
  // per chunk, from the stored mesh: the source the symmetrising rounds resample (exact; else the
  // grid surface, bilinearly) and what the symmetric embedding needs; dropped after the chunk, so
  // memory holds the meshes of one chunk only
  auto load_meshes = [&](int begin, int end) {
    const io::AtlasReader r(atlas);
    for (int i = begin; i < end; ++i) {
      io::ShapeRecord rec = r.shape(out[static_cast<size_t>(i)].id);
      out[static_cast<size_t>(i)].name = rec.name;
      const shape_space::PreShape& f = shapes[static_cast<size_t>(i)];
      const bool has_mesh = rec.embedding && rec.embedding->rows() == rec.mesh.V.rows();
      if (opts.symmetrise_rounds > 0 && has_mesh) {
        qmap::Normalisation norm;
        norm.centroid = rec.centroid;
        norm.scale = rec.scale;
        sourced[static_cast<size_t>(i)] = f.with_source(normalised_mesh_source(rec.mesh, *rec.embedding, norm));
      }
      if (run.symmetric_embedding && has_mesh && !pairs.empty() && !rec.landmark_vertices.empty() &&
          shape_space::is_mirror_symmetric(f.landmarks(), pairs))
      {
        // the pull relaxes with the energy this embedding was made with (absent: 2, as before it was recorded)
        const auto w = rec.quality.find("param_area_weight");
        const double theta = w != rec.quality.end() && std::isfinite(w->second) && w->second >= 0 && w->second <= 10 ? w->second : 2.0;
        meshes[static_cast<size_t>(i)] = MeshData{std::move(rec.mesh), std::move(*rec.embedding), rec.landmark_vertices, theta};
      }
    }
  };
  auto drop_meshes = [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      meshes[static_cast<size_t>(i)].reset();
      sourced[static_cast<size_t>(i)].reset();
    }
  };
  // shapes side by side, one analysis per thread (each is deterministic, so the results do not
  // depend on the thread count); results committed after every chunk of kChunk shapes, so an
  // interrupted --all keeps the finished chunks
  constexpr int kChunk = 8;
  const std::string options = "{\"distance\": " + to_json(opts.distance) + ", \"mirror_pairs\": " +
                              std::to_string(pairs.size()) +
                              ", \"symmetrise_rounds\": " + std::to_string(opts.symmetrise_rounds) +
                              ", \"symmetric_embedding\": " + (run.symmetric_embedding ? "true" : "false") +
                              (run.symmetric_embedding && std::isfinite(run.symmetrize.max_mirror_gap)
                                   ? ", \"max_mirror_gap\": " + json_number(run.symmetrize.max_mirror_gap)
                                   : "") +
                              // written only when not the default, so earlier records read as before
                              (run.symmetric_embedding && run.symmetrize.total_untangle_iterations !=
                                                              param::SymmetrizeOptions{}.total_untangle_iterations
                                   ? ", \"symmetrise_iterations\": " + std::to_string(run.symmetrize.total_untangle_iterations)
                                   : "") +
                              (run.symmetric_embedding && run.symmetrize.pull_sweeps != param::SymmetrizeOptions{}.pull_sweeps
                                   ? ", \"pull_sweeps\": " + std::to_string(run.symmetrize.pull_sweeps)
                                   : "");
  const int n = static_cast<int>(shapes.size());
  int done = 0;
  // a long stage of shape i starts (reported from the calling thread only, as the progress)
  auto stage = [&](int i, const char* what) {
    if (!progress || symmetry_thread() != 0) return;
#pragma omp critical(symmetry_progress)
    progress({done, n, &out[static_cast<size_t>(i)], what});
  };
  ThreadBudget budget;
  for (int start = 0; start < n; start += kChunk) {
    const int end = std::min(n, start + kChunk);
    load_meshes(start, end);
    std::vector<std::exception_ptr> errors(static_cast<size_t>(end - start));
#pragma omp parallel for schedule(dynamic, 1) num_threads(budget.threads()) if (budget.threads() > 1 && end - start > 1)
    for (int i = start; i < end; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        try {
          StoredSymmetry& st = out[static_cast<size_t>(i)];
          const auto& src = sourced[static_cast<size_t>(i)];
          const shape_space::PreShape& f = src ? *src : shapes[static_cast<size_t>(i)];
          st.result = shape_space::symmetry_score(f, pairs, opts);
          if (const auto& md = meshes[static_cast<size_t>(i)]) {
            // the same mesh on a mirror-symmetric embedding: kept when its geodesic is shorter (both
            // are computed lengths between the same two shapes; the distance is an infimum)
            // (an optional second candidate: should it fail, the stored embedding's score stands)
            try {
              stage(i, "symmetric embedding");
              const param::SymmetrizeResult se =
                  param::symmetrise_embedding(md->mesh, md->embedding, md->landmarks, pairs, f.landmarks(), [&] {
                    param::SymmetrizeOptions so = run.symmetrize;
                    so.area_weight = md->area_weight;
                    return so;
                  }());
              st.mirror_gap = se.mirror_gap;
              st.embedding_seconds = se.seconds;
              if (!se.skipped) {  // skipped: the reflection does not map the mesh onto itself
                st.embedding_asymmetry = se.asymmetry_after;
                stage(i, "score on the symmetric embedding");
                qmap::Normalisation nz;
                const Points fs =
                    qmap::normalise(f.grid(), param::SphericalMesh(md->mesh, se.embedding).resample(f.grid()), &nz);
                const shape_space::PreShape g(f.shared_grid(), fs, f.landmarks(),
                                              normalised_mesh_source(md->mesh, se.embedding, nz));
                shape_space::SymmetryResult alt = shape_space::symmetry_score(g, pairs, opts);
                if (alt.asymmetry < st.result.asymmetry) {
                  st.result = std::move(alt);
                  st.symmetric_embedding = true;
                }
              }
            } catch (const Error&) {
            }
          }
        } catch (const Error& e) {
          throw IoError(atlas, "shape " + out[static_cast<size_t>(i)].id + ": " + e.what());
        }
      } catch (...) {
        errors[static_cast<size_t>(i - start)] = std::current_exception();
      }
      out[static_cast<size_t>(i)].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
#pragma omp critical(symmetry_progress)
      {
        ++done;
        if (progress && symmetry_thread() == 0) progress({done, n, &out[static_cast<size_t>(i)], ""});
      }
    }
    drop_meshes(start, end);
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    if (store) {
      io::AtlasWriter w(atlas);
      for (int i = start; i < end; ++i) {
        const StoredSymmetry& st = out[static_cast<size_t>(i)];
        io::SymmetryRecord rec;
        rec.id = st.id;
        rec.asymmetry = st.result.asymmetry;
        rec.chord = st.result.chord;
        rec.symmetrised = st.result.symmetrised;
        // per shape: whether its score came from the symmetrised embedding
        rec.options_json = options + ", \"scored_on_symmetric_embedding\": " + (st.symmetric_embedding ? "true" : "false") + "}";
        w.put_symmetry(rec);
      }
      w.commit();
    }
  }
  if (progress && n > 0) progress({n, n, &out.back(), ""});
  return out;
}

}  // namespace atlas::pipeline
