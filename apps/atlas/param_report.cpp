#include "param_report.h"

#include <iomanip>
#include <iostream>

namespace atlas::app {

void print_param_report(const std::string& what, int vertices, const param::ParamResult& r) {
  const auto& d = r.distortion;
  const auto& f = r.fidelity;
  std::cout << std::fixed << what << ": " << vertices << " vertices, embedded in " << std::setprecision(2)
            << r.seconds_embed << " s (landmarks " << r.seconds_landmarks << " s, resampling " << r.seconds_resample
            << " s)\n"
            << "  flipped faces " << d.flipped << "; log(area ratio) mean |.| " << std::setprecision(3)
            << d.mean_abs_log << ", percentiles 5/50/95 " << d.p5 << " / " << d.p50 << " / " << d.p95 << "\n"
            << "  fidelity (% of diagonal): grid->mesh mean " << 100 * f.grid_to_mesh_mean << " p95 "
            << 100 * f.grid_to_mesh_p95 << "; mesh->grid mean " << 100 * f.mesh_to_grid_mean << " p95 "
            << 100 * f.mesh_to_grid_p95 << "\n";
  if (r.warp_steps > 0)
    std::cout << "  landmarks on their standard positions to " << std::scientific << std::setprecision(1)
              << r.landmark_error << " (chord; warp " << r.warp_steps << " steps)\n";
  std::cout << std::defaultfloat;
}

}  // namespace atlas::app
