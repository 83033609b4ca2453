// atlas register A B [options]                       two grid-surface files
// atlas register ATLAS --fixed ID --moving ID        two parameterised shapes of an atlas (result stored)
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/mesh_io.h"
#include "atlas/qmap/procrustes.h"
#include "atlas/qmap/surface.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/landmark_warp.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/sphere/grid_ops.h"
#include "commands.h"
#include "surface_inputs.h"

namespace atlas::app {
namespace {

struct RegisterArgs {
  std::string a, b;
  std::vector<std::string> landmarks;
  std::vector<int> grid;
  std::vector<int> degrees = {3, 6, 10}, iterations = {60, 60, 80};
  double min_jacobian = registration::RegistrationOptions().min_jacobian;
  std::string fixed, moving, export_dir, save_gamma;
  bool no_search = false, no_rotation = false;
};

std::string options_json(const registration::RegistrationOptions& o, bool landmarks) {
  nlohmann::json j;
  j["degrees"] = o.degrees;
  j["max_iterations"] = o.max_iterations;
  j["coarse_factor"] = o.coarse_factor;
  j["rel_tol"] = o.rel_tol;
  j["kappa"] = o.kappa;
  j["armijo"] = o.armijo;
  j["min_jacobian"] = o.min_jacobian;
  j["rotation_every"] = o.rotation_every;
  j["optimise_rotation"] = o.optimise_rotation;
  j["rotation_search"] = o.rotation_search;
  j["gradient"] = o.gradient == registration::GradientForm::Discrete ? "discrete" : "continuum";
  j["landmarks"] = landmarks;
  return j.dump();
}

void report(const registration::RegistrationResult& r, double before) {
  std::cout << std::setprecision(6) << "E before " << before << " (identity, best rotation), after "
            << r.final_energy << " (" << std::setprecision(3) << 100.0 * r.final_energy / before << "%)\n"
            << "steps " << r.iterations << ", status " << registration::to_string(r.status) << ", min Jacobian "
            << r.min_jacobian << ", " << r.seconds << " s\n";
  for (const auto& l : r.levels)
    std::cout << "  degree " << l.degree << " on " << l.n_theta << " x " << l.n_phi << " (" << l.fields
              << " fields): " << l.iterations << " steps, E " << l.energy_start << " -> " << l.energy_end << "\n";
  std::cout << "rotation\n" << r.rotation << "\n";
}

double energy_before(const sphere::Grid& g, const Points& f1, const Points& f2) {
  return registration::rigid_energy(g, f1, f2);
}

int run_register(const RegisterArgs& a) {
  registration::RegistrationOptions o;
  o.degrees = a.degrees;
  o.max_iterations = a.iterations;
  o.rotation_search = !a.no_search;
  o.optimise_rotation = !a.no_rotation;
  o.min_jacobian = a.min_jacobian;
  if (o.degrees.size() != o.max_iterations.size())
    throw InvalidArgument("--degrees and --iterations need the same number of levels");

  if (file_extension(a.a) == ".h5") {  // atlas mode
    if (a.fixed.empty() || a.moving.empty()) throw InvalidArgument("atlas mode needs --fixed ID and --moving ID");
    io::ShapeRecord s1, s2;
    sphere::Grid g;
    Points lm;
    {
      const io::AtlasReader r(a.a);
      s1 = r.shape(a.fixed);
      s2 = r.shape(a.moving);
      g = r.grid();
      if (auto st = r.standard_landmarks()) lm = st->positions;
    }
    if (!s1.grid_surface || !s2.grid_surface)
      throw IoError(a.a, "shapes " + a.fixed + " and " + a.moving + " need grid surfaces (parameterise them first)");
    const sphere::GridSurfaceSource src(g, *s2.grid_surface);
    const double before = energy_before(g, *s1.grid_surface, *s2.grid_surface);
    const auto r = registration::register_surfaces(g, *s1.grid_surface, src, lm, Points(), o);
    report(r, before);
    io::RegistrationRecord rec;
    rec.fixed = a.fixed;
    rec.moving = a.moving;
    rec.rotation = r.rotation;
    rec.gamma = r.gamma;
    rec.energy = r.energy;
    rec.status = registration::to_string(r.status);
    rec.options_json = options_json(o, lm.rows() > 0);
    io::AtlasWriter w(a.a);
    w.put_registration(rec);
    w.commit();
    std::cout << "stored registration " << a.fixed << " <- " << a.moving << " in " << a.a << "\n";
    if (!a.export_dir.empty()) export_pair(a.export_dir, g, *s1.grid_surface, r.registered);
    return 0;
  }

  if (a.b.empty()) throw InvalidArgument("register needs two grid-surface files (or an atlas with --fixed/--moving)");
  Input A, B;
  load_pair(a.a, a.b, a.grid, A, B);
  const sphere::Grid g = A.grid;
  const Points f1 = qmap::normalise(g, A.f);
  const Points f2 = qmap::normalise(g, B.f);
  const double before = energy_before(g, f1, f2);
  Points lm, f1_target = f1, gamma0;
  if (!a.landmarks.empty()) {
    const LandmarkSetup ls = prepare_landmarks(a.landmarks, A, B, g);
    lm = ls.standard;
    f1_target = qmap::normalise(g, sphere::GridSurfaceSource(g, f1).evaluate(ls.warp_a.points));
    gamma0 = ls.warp_b.points;
    std::cout << ls.count << " landmarks; warp steps " << ls.warp_a.steps << "/" << ls.warp_b.steps << "\n";
  }
  const sphere::GridSurfaceSource src(g, f2);
  const auto r = registration::register_surfaces(g, f1_target, src, lm, gamma0, o);
  report(r, before);
  if (!a.save_gamma.empty()) {
    sphere::write_grid_surface(a.save_gamma, g, r.gamma, "registration gamma: unit vectors gamma(node)");
    std::cout << "wrote gamma to " << a.save_gamma << "\n";
  }
  if (!a.export_dir.empty()) export_pair(a.export_dir, g, f1_target, r.registered);
  return 0;
}

}  // namespace

Runner add_register(CLI::App& app) {
  auto args = std::make_shared<RegisterArgs>();
  auto* sub = app.add_subcommand("register", "Register surface B onto surface A (rotation + re-parameterisation)");
  sub->add_option("a", args->a, "Fixed grid-surface file, or an atlas (.h5)")->required();
  sub->add_option("b", args->b, "Moving grid-surface file");
  sub->add_option("--landmarks", args->landmarks, "Landmark files for A and B (sample indices or x y z)")->expected(2);
  sub->add_option("--grid", args->grid, "Resample both onto an N_THETA x N_PHI grid")->expected(2);
  sub->add_option("--degrees", args->degrees, "Harmonic degree per level")->delimiter(',');
  sub->add_option("--iterations", args->iterations, "Maximum steps per level")->delimiter(',');
  sub->add_option("--min-jacobian", args->min_jacobian, "Smallest accepted cell area ratio of gamma, initial landmark warp included, on each level's "
                  "grid [0.05]; 0.3 suits articulated poses")
      ->check(CLI::Range(1e-6, 0.99));
  sub->add_flag("--no-rotation-search", args->no_search, "Without landmarks: skip the 60 icosahedral starts");
  sub->add_flag("--no-rotation", args->no_rotation, "Do not optimise the rotation");
  sub->add_option("--fixed", args->fixed, "Atlas mode: id of the fixed shape");
  sub->add_option("--moving", args->moving, "Atlas mode: id of the moving shape");
  sub->add_option("--export", args->export_dir, "Write fixed.ply and moving_registered.ply with correspondence colours");
  sub->add_option("--save-gamma", args->save_gamma, "Write gamma (unit vectors per grid node) as a grid-surface file");
  return [args] { return run_register(*args); };
}

}  // namespace atlas::app
