// The per-shape quality figures, worst first (see shape_quality.h).
#include "atlas/report/shape_quality.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "atlas/sphere/sphere_map.h"

namespace atlas::report {

std::vector<ShapeQuality> shape_quality(const io::AtlasReader& r) {
  const sphere::Grid g = r.grid();
  std::map<std::string, io::MeanRecord> means;
  for (const auto& name : r.mean_names()) means[name] = r.mean(name);
  const auto reg_keys = r.registration_keys();
  const std::set<std::pair<std::string, std::string>> regs(reg_keys.begin(), reg_keys.end());
  std::vector<ShapeQuality> rows;
  for (const auto& id : r.shape_ids()) {
    const io::ShapeRecord s = r.shape(id);
    ShapeQuality q;
    q.id = s.id;
    q.name = s.name;
    q.label = s.label;
    q.figures = s.quality;
    std::vector<std::string> candidates = {s.label, "all"};
    if (means.size() == 1) candidates.push_back(means.begin()->first);
    for (const auto& name : candidates) {
      const auto m = means.find(name);
      if (m == means.end()) continue;
      const auto at = std::find(m->second.shape_ids.begin(), m->second.shape_ids.end(), s.id);
      if (at == m->second.shape_ids.end()) continue;
      q.mean = name;
      q.to_mean = m->second.distances[static_cast<Eigen::Index>(at - m->second.shape_ids.begin())];
      if (regs.count({io::mean_key(name), s.id})) {  // the registration onto that mean, stored by the mean
        const io::RegistrationRecord reg = r.registration(io::mean_key(name), s.id);
        if (reg.energy.size()) q.energy = reg.energy[reg.energy.size() - 1];
        q.min_jacobian = sphere::min_jacobian(g, reg.gamma);
      }
      break;
    }
    rows.push_back(std::move(q));
  }
  // worst first: near folds (smallest Jacobian first), then by distance (largest first), then the
  // rest in atlas order
  auto rank = [](const ShapeQuality& q) { return q.low_jacobian() ? 0 : !std::isnan(q.to_mean) ? 1 : 2; };
  std::stable_sort(rows.begin(), rows.end(), [&](const ShapeQuality& a, const ShapeQuality& b) {
    const int ra = rank(a), rb = rank(b);
    if (ra != rb) return ra < rb;
    if (ra == 0) return a.min_jacobian < b.min_jacobian;
    if (ra == 1) return a.to_mean > b.to_mean;
    return false;
  });
  return rows;
}

}  // namespace atlas::report
