// atlas query: the nearest shapes of an atlas to a new mesh or to a stored shape, with the
// geodesics that cannot enter the top K skipped (docs/statistics.md, "Retrieval").
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "atlas/pipeline/retrieval_workflow.h"
#include "commands.h"
#include "timing.h"
#include "progress.h"

namespace atlas::app {
namespace {

struct QueryArgs {
  std::string atlas, mesh, landmarks, shape;
  int k = 3, batch = 2;
  bool brute_force = false, one_way = false, json = false;
};

int run_query(const QueryArgs& a) {
  const CommandClock clock;
  if (a.mesh.empty() == a.shape.empty()) throw UsageError("query needs a mesh (with --landmarks) or --shape ID, not both");
  if (!a.mesh.empty() && a.landmarks.empty()) throw UsageError("a mesh query needs --landmarks FILE");
  if (!a.shape.empty() && !a.landmarks.empty()) throw UsageError("--landmarks goes with a mesh, not with --shape");
  stats::RetrievalOptions o;
  o.k = a.k;
  o.batch = a.batch;
  o.brute_force = a.brute_force;
  o.distance.symmetric = !a.one_way;
  std::optional<Progress> registrations, geodesics;
  auto progress = [&](const stats::RetrievalProgress& p) {
    if (p.geodesics == 0) {
      if (!registrations) registrations.emplace("registrations", 5.0);
      registrations->update(p.registered, p.candidates, "candidates");
    } else {
      if (!geodesics) geodesics.emplace("geodesics", 5.0);
      geodesics->update(p.geodesics, p.candidates, "computed (the rest may be skipped)");
    }
  };
  const pipeline::AtlasQuery q = a.mesh.empty() ? pipeline::query_shape(a.atlas, a.shape, o, progress)
                                                : pipeline::query_mesh(a.atlas, a.mesh, a.landmarks, o, progress);
  const auto& r = q.result;
  if (a.json) {
    nlohmann::json j;
    j["query"] = q.query;
    j["leave_one_out"] = !a.shape.empty();
    j["k"] = a.k;
    j["brute_force"] = a.brute_force;
    j["one_way"] = a.one_way;
    j["batch"] = a.batch;
    nlohmann::json nb = nlohmann::json::array();
    for (size_t i = 0; i < r.nearest.size(); ++i) {
      const size_t c = static_cast<size_t>(r.nearest[i]);
      nb.push_back({{"id", q.ids[c]}, {"label", q.labels[c]}, {"distance", r.distances[i]},
                    {"lower_bound", r.candidates[c].lower_bound}});
    }
    j["nearest"] = nb;
    nlohmann::json cs = nlohmann::json::array();
    for (size_t c = 0; c < r.candidates.size(); ++c) {
      const auto& x = r.candidates[c];
      nlohmann::json e = {{"id", q.ids[c]},       {"label", q.labels[c]},       {"lower_bound", x.lower_bound},
                          {"chord", x.chord},     {"norm_gap", x.norm_gap},     {"computed", x.computed},
                          {"registration_seconds", x.registration_seconds}};
      if (x.reverse_chord >= 0) e["reverse_chord"] = x.reverse_chord;
      e["distance"] = x.computed ? nlohmann::json(x.distance) : nlohmann::json(nullptr);
      if (x.computed) {
        e["flipped"] = x.flipped;
        e["geodesic_seconds"] = x.geodesic_seconds;
      }
      cs.push_back(e);
    }
    j["candidates"] = cs;
    j["geodesics_computed"] = r.computed;
    j["geodesics_skipped"] = r.skipped;
    j["skipped_fraction"] = r.skipped_fraction();
    j["seconds"] = r.seconds;
    j["registration_seconds"] = r.registration_seconds;
    j["geodesic_seconds"] = r.geodesic_seconds;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << (a.shape.empty() ? "query " : "query (left out of the candidates) ") << q.query << ": the "
            << r.nearest.size() << " nearest of " << q.ids.size() << " shapes\n";
  for (size_t i = 0; i < r.nearest.size(); ++i) {
    const size_t c = static_cast<size_t>(r.nearest[i]);
    std::cout << "  " << i + 1 << ". " << q.ids[c] << (q.labels[c].empty() ? "" : " (" + q.labels[c] + ")") << ": "
              << std::setprecision(6) << r.distances[i] << std::defaultfloat << "\n";
  }
  std::cout << "geodesics: " << r.computed << " computed, " << r.skipped << " skipped by the lower bound ("
            << std::setprecision(3) << 100 * r.skipped_fraction() << "%)" << (a.brute_force ? ", brute force" : "") << "; "
            << r.seconds << " s (registrations " << r.registration_seconds << " s, geodesics " << r.geodesic_seconds
            << " s)\n" << std::defaultfloat;
  std::cout << clock.line({{"retrieval", r.seconds}});
  return 0;
}

}  // namespace

Runner add_query(CLI::App& app) {
  auto args = std::make_shared<QueryArgs>();
  auto* sub = app.add_subcommand("query", "The K shapes of an atlas nearest to a mesh or to a stored shape (pruned, exact)");
  sub->add_option("atlas", args->atlas, "Atlas file (only read)")->required();
  sub->add_option("mesh", args->mesh, "A new mesh (not stored; needs --landmarks)");
  sub->add_option("--landmarks", args->landmarks, "The mesh's landmark file");
  sub->add_option("--shape", args->shape, "Query with a stored shape (id or name), left out of the candidates");
  sub->add_option("--k", args->k, "Neighbours wanted (default 3)")->default_val(3)->check(int_range(1, 1000000));
  sub->add_flag("--brute-force", args->brute_force, "Compute every geodesic (the reference ranking)");
  sub->add_option("--batch", args->batch, "Geodesics side by side per round after the first K (default 2)")
      ->default_val(2)
      ->check(int_range(1, 100000));
  sub->add_flag("--one-way", args->one_way, "The one-way distance (the shape registered onto one side only)");
  sub->add_flag("--json", args->json, "Neighbours, every candidate's bound and distance, and the counts as JSON");
  return [args] { return run_query(*args); };
}

}  // namespace atlas::app
