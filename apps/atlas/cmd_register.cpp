// atlas register A B [options]                       two grid-surface files
// atlas register ATLAS --fixed ID --moving ID        two parameterised shapes of an atlas (result stored)
#include <iomanip>
#include <iostream>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/grid_export.h"
#include "atlas/pipeline/grid_inputs.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/sphere/grid_io.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/s2.h"
#include "commands.h"
#include "timing.h"

namespace atlas::app {
namespace {

struct RegisterArgs {
  std::string a, b;
  std::vector<std::string> landmarks;
  std::vector<int> grid;
  std::vector<int> degrees = {3, 6, 10}, iterations = {60, 60, 80};
  double min_jacobian = registration::RegistrationOptions().min_jacobian;
  double feature_weight = 0;
  std::string fixed, moving, export_dir, save_gamma;
  bool no_search = false, no_rotation = false, slide = false, force = false;
};

void report(const registration::RegistrationResult& r, double before, bool features = false) {
  if (features)  // the objective is the q-map energy plus the feature term; compare like with like
    std::cout << std::setprecision(6) << "objective (q-map energy + feature term) at the start " << r.initial_energy
              << ", after " << r.final_energy << " (" << std::setprecision(3) << 100.0 * r.final_energy / r.initial_energy
              << "%), of which the feature term " << std::setprecision(6) << r.final_feature_energy << "; q-map E at the identity "
              << before << "\n";
  else
    std::cout << std::setprecision(6) << "E before " << before << " (identity, best rotation), after "
              << r.final_energy << " (" << std::setprecision(3) << 100.0 * r.final_energy / before << "%)\n";
  std::cout << "steps " << r.iterations << ", status " << registration::to_string(r.status) << ", min Jacobian "
            << r.min_jacobian << ", " << r.seconds << " s\n";
  if (r.coarse_fraction < 1)
    std::cout << "note: only " << r.coarse_fraction << " of the coarse levels' map was kept (the rest would have gone below "
              << "the Jacobian floor on the full grid)\n";
  if (r.start_restored) std::cout << "note: the levels ended above the start's energy; the start is returned\n";
  for (const auto& l : r.levels)
    std::cout << "  degree " << l.degree << " on " << l.n_theta << " x " << l.n_phi << " (" << l.fields
              << " fields): " << l.iterations << " steps" << (l.slid ? " (" + std::to_string(l.slid) + " along the floor)" : "")
              << ", E " << l.energy_start << " -> " << l.energy_end << "\n";
  std::cout << "rotation\n" << r.rotation << "\n";
}

void exported(const std::string& dir) {
  std::cout << "wrote " << dir << "/fixed.ply and " << dir << "/moving_registered.ply (same colour = corresponding points)\n";
}

int run_register(const RegisterArgs& a) {
  const CommandClock clock;
  registration::RegistrationOptions o;
  o.degrees = a.degrees;
  o.max_iterations = a.iterations;
  o.rotation_search = !a.no_search;
  o.optimise_rotation = !a.no_rotation;
  o.min_jacobian = a.min_jacobian;
  o.slide_on_floor = a.slide;
  if (o.degrees.size() != o.max_iterations.size())
    throw UsageError("--degrees and --iterations need the same number of levels");
  std::vector<std::string> outputs = {a.save_gamma};
  if (!a.export_dir.empty()) outputs = pipeline::registered_pair_files(a.export_dir), outputs.push_back(a.save_gamma);
  check_outputs(outputs, a.force);

  if (file_extension(a.a) == ".h5") {  // atlas mode
    check_pair_mode(true, a.b, a.landmarks, a.grid, a.fixed, a.moving);
    const pipeline::StoredRegistration s = pipeline::register_in_atlas(a.a, a.fixed, a.moving, o, a.feature_weight);
    // the atlas part (reading the two shapes, storing the result and its commit): the call less the registration
    const double atlas_io = clock.elapsed() - s.result.seconds;
    report(s.result, s.energy_before, a.feature_weight > 0);
    std::cout << "stored registration " << s.fixed << " <- " << s.moving << " in " << a.a << "\n";
    const double t_out = clock.elapsed();
    if (!a.save_gamma.empty()) {  // the stored map: the moving shape's grid parameterisation at each node
      sphere::write_grid_surface(a.save_gamma, s.grid, s.result.gamma,
                                 "registration gamma: unit vectors gamma(node) on " + s.moving + "'s grid parameterisation");
      std::cout << "wrote gamma to " << a.save_gamma << "\n";
    }
    if (!a.export_dir.empty()) {
      pipeline::write_registered_pair(a.export_dir, s.grid, s.fixed_surface, s.result.registered);
      exported(a.export_dir);
    }
    std::cout << clock.line({{"atlas read and store", atlas_io}, {"registration", s.result.seconds},
                             {"export", clock.elapsed() - t_out}});
    return 0;
  }

  if (a.b.empty()) throw UsageError("register needs two grid-surface files (or an atlas with --fixed/--moving)");
  check_pair_mode(false, a.b, a.landmarks, a.grid, a.fixed, a.moving);
  if (a.no_search && !a.landmarks.empty())
    throw UsageError("--no-rotation-search is for registrations without landmarks (with them the landmarks give the start, and "
                     "no search is made)");
  if (a.feature_weight > 0) throw UsageError("--feature-weight needs the shapes' meshes: use the atlas mode (ATLAS --fixed ID --moving ID)");
  const pipeline::SurfacePair p = pipeline::read_surface_pair(a.a, a.b, a.grid, a.landmarks);
  const sphere::Grid& g = *p.grid;
  if (p.landmarks > 0) std::cout << p.landmarks << " landmarks; warp steps " << p.warp_a.steps << "/" << p.warp_b.steps << "\n";
  const double before = registration::rigid_energy(g, p.a.surface(), p.b.surface());
  const double input = clock.elapsed();
  const auto r = registration::register_surfaces(g, p.a.surface(), p.b.source(), p.standard, Points(), o);
  report(r, before);
  const double t_out = clock.elapsed();
  if (!a.save_gamma.empty()) {
    // gamma of B's own parameterisation: the registration's map, then B's landmark warp
    Points gamma = r.gamma;
    if (p.landmarks > 0) gamma = sphere::normalised_rows(sphere::interpolate(g, p.warp_b.points, r.gamma));
    sphere::write_grid_surface(a.save_gamma, g, gamma, "registration gamma: unit vectors gamma(node) on B's own parameterisation");
    std::cout << "wrote gamma to " << a.save_gamma << "\n";
  }
  if (!a.export_dir.empty()) {
    pipeline::write_registered_pair(a.export_dir, g, p.a.surface(), r.registered);
    exported(a.export_dir);
  }
  std::cout << clock.line({{"input", input}, {"registration", r.seconds}, {"output", clock.elapsed() - t_out}});
  return 0;
}

}  // namespace

Runner add_register(CLI::App& app) {
  auto args = std::make_shared<RegisterArgs>();
  auto* sub = app.add_subcommand("register", "Register surface B onto surface A (rotation + re-parameterisation)");
  sub->add_option("a", args->a, "Fixed grid-surface file, or an atlas (.h5)")->required();
  sub->add_option("b", args->b, "Moving grid-surface file");
  sub->add_option("--landmarks", args->landmarks, "Landmark files for A and B (sample indices or x y z)")->expected(2);
  sub->add_option("--grid", args->grid, "Resample both onto an N_THETA x N_PHI grid")->expected(2)->check(int_range(2, 8192));
  add_list_option(sub, "--degrees", args->degrees, "Harmonic degree per level (comma separated)", int_range(1, 40));
  add_list_option(sub, "--iterations", args->iterations, "Maximum steps per level (comma separated)", int_range(0, 100000));
  sub->add_option("--min-jacobian", args->min_jacobian, "Smallest accepted cell area ratio of gamma, initial landmark warp included, on each level's "
                  "grid [0.05]; 0.1 with --feature-weight 1 is the correspondence preset for poses of one class (docs/evaluation.md)")
      ->check(finite_range(1e-6, 0.99));
  sub->add_option("--feature-weight", args->feature_weight,
                  "Atlas mode: weight of the landmark-distance feature term [0 = off]; 1 with --min-jacobian 0.1 is the "
                  "dense-correspondence preset for poses of one class (docs/evaluation.md)")
      ->check(finite_range(0, 1e6));
  sub->add_flag("--slide-on-floor", args->slide,
               "Where every descent would shrink a cell below --min-jacobian, go on along directions that keep those cells "
               "(as distances do) instead of stopping: a lower E, not a better correspondence (docs/registration.md)");
  sub->add_flag("--no-rotation-search", args->no_search, "Without landmarks: skip the 60 icosahedral starts");
  sub->add_flag("--no-rotation", args->no_rotation, "Do not optimise the rotation");
  sub->add_option("--fixed", args->fixed, "Atlas mode: id or name of the fixed shape");
  sub->add_option("--moving", args->moving, "Atlas mode: id or name of the moving shape");
  sub->add_option("--export", args->export_dir, "Write fixed.ply and moving_registered.ply with correspondence colours");
  sub->add_option("--save-gamma", args->save_gamma, "Write gamma (unit vectors per grid node) as a grid-surface file");
  add_force_option(sub, args->force);
  return [args] { return run_register(*args); };
}

}  // namespace atlas::app
