// The registration's feature term (registration/register_surfaces.h, FeatureTerm) and the
// landmark-distance features (pipeline/feature_maps.h): the term's gradient against finite
// differences, a planted map that only the features can see is recovered, weight 0 changes
// nothing, the features match great-circle distances on a sphere, bad input is refused.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "atlas/basis/tangent_basis.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/feature_maps.h"
#include "atlas/qmap/surface.h"
#include "atlas/registration/constrained_basis.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/sphere/grid_ops.h"
#include "atlas/sphere/landmark_layout.h"
#include "atlas/sphere/s2.h"
#include "atlas/sphere/sphere_map.h"
#include "atlas/synth/shapes.h"
#include "planted.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::registration;

namespace {
double feature_mean_angle(const sphere::Grid& g, const Points& a, const Points& b) {
  double err = 0;
  for (int k = 0; k < g.size(); ++k) err += g.weights()[k] * sphere::angle_between(a.row(k), b.row(k));
  return err / g.weights().sum();
}

// A planted map gamma* on the sphere: the time-1 flow of a random degree-3 field that vanishes at
// the landmarks, tabulated on the grid. The surfaces are both the round unit-area sphere, so the
// q-map energy is smallest at the identity and only the features (h1(s) = s, h2 = gamma*) see
// gamma*; the answer is gamma = gamma*^-1 (then h2 o gamma = h1).
struct SpherePlanted {
  sphere::Grid g{36, 72};
  Points landmarks, f, gamma_star;
  SpherePlanted() {
    landmarks = sphere::standard_layout(g, 4);
    const ConstrainedBasis cb = constrained_basis(3, landmarks);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01;
    Eigen::VectorXd z(cb.null_space.cols());
    for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = n01(rng);
    Eigen::VectorXd c = cb.null_space * z;
    const Points v = basis::tangent_field_at(3, c, g.points());
    c *= 0.25 / v.rowwise().norm().maxCoeff();  // largest displacement about 0.25 rad
    gamma_star = test::flow(g.points(), c, 3);
    f = qmap::normalise(g, g.points());
    // two ellipsoids, so that the q-map part of an energy is not trivial
    f1 = qmap::normalise(g, synth::sample_grid(g, synth::ellipsoid(1.0, 0.8, 0.6)));
    f2 = qmap::normalise(g, synth::sample_grid(g, synth::ellipsoid(1.1, 0.7, 0.6)));
  }
  Points f1, f2;
  // h1(s) = s on the grid, h2 = gamma* (bilinear on the grid): three channels
  std::shared_ptr<const sphere::FieldSource> gamma_field() const {
    return std::make_shared<const sphere::FunctionFieldSource>(
        3, [grid = g, gs = gamma_star](const Points& s) { return Eigen::MatrixXd(sphere::interpolate(grid, gs, s)); });
  }
  FeatureTerm features(double weight) const {
    FeatureTerm t;
    t.weight = weight;
    t.target = g.points();
    t.source = gamma_field();
    return t;
  }
};
}  // namespace

TEST_CASE("feature term: the gradient agrees with finite differences", "[registration][features]") {
  const SpherePlanted P;
  const sphere::Grid& g = P.g;
  const Points& f1 = P.f1;
  const sphere::GridSurfaceSource f2(g, P.f2);
  const RegistrationEnergy plain(g, f1, f2, 4), with(g, f1, f2, 4, P.features(2));
  const basis::TangentBasis B(g, 4);
  // at the identity and at a map away from it
  const Points G1 = sphere::compose_exp(g, g.points(), B.field(3), 0.2);
  for (const Points* G : {&g.points(), &G1}) {
    const Rotation O = Rotation::Identity();
    const Eigen::VectorXd c = with.gradient(*G, O, 4) - plain.gradient(*G, O, 4);  // the feature part
    double worst = 0;
    const double scale = 2 * c.cwiseAbs().maxCoeff();
    for (int i = 0; i < B.size(); i += 3) {
      const double eps = 1e-4;
      auto Eh = [&](double e) {
        const Points Ge = sphere::compose_exp(g, *G, B.field(i), e);
        return with.energy(Ge, O) - plain.energy(Ge, O);
      };
      const double fd = (Eh(eps) - Eh(-eps)) / (2 * eps);
      worst = std::max(worst, std::abs(fd + 2 * c[i]) / scale);
    }
    // The analytic part uses the central-difference Jacobian of h~ = h2 o G on the grid while the
    // energy moves h~'s samples through bilinear cells of h2's grid: both are second-order
    // accurate in the grid step (pi / 36 here), so a few percent of the largest component is the
    // discretisation level; a wrong sign, factor or missing sin(theta) would be O(1).
    WARN("feature gradient vs finite differences: worst " << worst << " of the largest component");
    CHECK(worst < 0.05);
  }
}

TEST_CASE("feature term: a planted map that only the features see is recovered", "[registration][features]") {
  const SpherePlanted P;
  const sphere::Grid& g = P.g;
  const sphere::GridSurfaceSource f2(g, P.f);
  const double start = feature_mean_angle(g, P.gamma_star, g.points());  // the identity's error
  auto error_of = [&](const RegistrationResult& r) {  // gamma* o gamma against the identity
    return feature_mean_angle(g, sphere::normalised_rows(sphere::interpolate(g, P.gamma_star, r.gamma)), g.points());
  };
  RegistrationOptions plain;  // the coarse level (12 x 24) sees the features subsampled
  plain.degrees = {3, 6};
  plain.max_iterations = {60, 60};
  const RegistrationResult r0 = register_surfaces(g, P.f, f2, P.landmarks, Points(), plain);
  RegistrationOptions o = plain;
  o.features = P.features(100);  // the features dominate the q-map term, which prefers the identity
  const RegistrationResult r = register_surfaces(g, P.f, f2, P.landmarks, Points(), o);
  const double e0 = error_of(r0), e = error_of(r);
  WARN("planted on the sphere: identity error " << start << " rad; q-map energy alone " << e0 << "; with the features " << e
                                                 << " (" << r.iterations << " steps, feature energy " << r.final_feature_energy
                                                 << " of " << r.final_energy << ")");
  // Without features the round sphere's q-map energy keeps gamma at the identity (its minimum).
  CHECK(e0 > 0.8 * start);
  // With weight 100 the compromise with the q-map term sits about 1/100 of the way back towards
  // the identity; the rest is the bilinear tabulation of gamma* on 36 x 72 and degree 6 of the
  // fields: 5% of the start (measured 2.8% through the coarse level, 1.2% on the fine grid alone)
  // leaves room for round-off-level changes of the descent.
  CHECK(e < 0.05 * start);
  CHECK(r.final_energy <= r.initial_energy);
  // the reported feature part is the feature energy at the returned map, far below the identity's
  auto feature_energy = [&](const Points& G) {
    const Points d = g.points() - sphere::interpolate(g, P.gamma_star, G);
    return 100 * sphere::inner(g, d, d);
  };
  CHECK(r.final_feature_energy == Approx(feature_energy(r.gamma)).epsilon(1e-12));
  CHECK(r.final_feature_energy < 0.01 * feature_energy(g.points()));
  CHECK(r.min_jacobian > 0);
  const auto nodes = sphere::node_indices(g, P.landmarks);
  for (size_t k = 0; k < nodes.size(); ++k) CHECK((r.gamma.row(nodes[k]) - P.landmarks.row(k)).norm() <= 1e-10);
}

TEST_CASE("feature term: an inactive term (weight 0) changes nothing, bit for bit", "[registration][features]") {
  const SpherePlanted P;
  const sphere::GridSurfaceSource f2(P.g, P.f2);
  RegistrationOptions a;
  a.max_iterations = {10, 10, 10};
  RegistrationOptions b = a;
  b.features = P.features(0);
  for (const Points& landmarks : {P.landmarks, Points()}) {  // without landmarks: the rotation search too
    const RegistrationResult ra = register_surfaces(P.g, P.f1, f2, landmarks, Points(), a);
    const RegistrationResult rb = register_surfaces(P.g, P.f1, f2, landmarks, Points(), b);
    CHECK((ra.gamma.array() == rb.gamma.array()).all());
    CHECK(ra.final_energy == rb.final_energy);
    CHECK(ra.rotation_search_index == rb.rotation_search_index);
    CHECK(rb.final_feature_energy == 0);
  }
}

TEST_CASE("feature term: bad input gives a clear error", "[registration][features]") {
  const SpherePlanted P;
  const sphere::Grid& g = P.g;
  const sphere::GridSurfaceSource f2(g, P.f);
  RegistrationOptions o = {};
  o.features = P.features(1);
  o.features.target = Eigen::MatrixXd();  // a source without its target
  CHECK_THROWS_WITH(register_surfaces(g, P.f, f2, P.landmarks, Points(), o), Catch::Contains("0 rows, the grid has"));
  o.features.target = Eigen::MatrixXd(g.points()).topRows(10);
  CHECK_THROWS_WITH(register_surfaces(g, P.f, f2, P.landmarks, Points(), o), Catch::Contains("10 rows, the grid has"));
  o.features.target = Eigen::MatrixXd(g.points()).leftCols(2);
  CHECK_THROWS_WITH(register_surfaces(g, P.f, f2, P.landmarks, Points(), o), Catch::Contains("2 channels, its source 3"));
  Eigen::MatrixXd bad = g.points();
  bad(5, 1) = std::nan("");
  o.features.target = bad;
  CHECK_THROWS_AS(register_surfaces(g, P.f, f2, P.landmarks, Points(), o), NumericalError);
  o.features.target = g.points();
  o.features.weight = -1;
  CHECK_THROWS_WITH(register_surfaces(g, P.f, f2, P.landmarks, Points(), o), Catch::Contains("feature weight"));
  // a distance registers both ways: a term made for one ordered pair is refused there
  shape_space::DistanceOptions d;
  d.landmarks = P.landmarks;
  d.registration.features = P.features(1);
  CHECK_THROWS_WITH(shape_space::shape_distance(g, P.f, P.f, d), Catch::Contains("feature term"));
}

TEST_CASE("landmark-distance features: great-circle distances on a sphere", "[pipeline][features]") {
  // Radius 3 icosphere: d(x, l) = 3 angle(x, l); the features are d / sqrt(4 pi 9), saturated.
  mesh::TriMesh m = synth::icosphere(5);
  m.V *= 3.0;
  const std::vector<int> lm = {0, 100, 5000};
  pipeline::LandmarkFeatureOptions raw;
  raw.saturation = 0;
  const Eigen::MatrixXd F = pipeline::landmark_distance_features(m, lm, raw);
  const Eigen::MatrixXd S = pipeline::landmark_distance_features(m, lm);  // default saturation 0.5
  REQUIRE(F.rows() == m.V.rows());
  REQUIRE(F.cols() == 3);
  const double norm = std::sqrt(mesh::face_areas(m).sum());
  double worst = 0, mean = 0, worst_sat = 0;
  for (int j = 0; j < 3; ++j)
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
      const double truth = 3.0 * sphere::angle_between(m.V.row(v) / 3.0, m.V.row(lm[static_cast<size_t>(j)]) / 3.0) / norm;
      const double e = std::abs(F(v, j) - truth);
      worst = std::max(worst, e);
      mean += e / (3.0 * static_cast<double>(m.V.rows()));
      worst_sat = std::max(worst_sat, std::abs(S(v, j) - 0.5 * (1 - std::exp(-F(v, j) / 0.5))));
    }
  // The heat time of 1/500 of the area smooths the cone at the source over ~0.045 sqrt(area)
  // (the heat method's known bias near the source grows with t); the largest distance here is
  // pi 3 / sqrt(36 pi) = 0.89. Measured worst 0.0031 and mean 0.0012: 0.01 (about 1% of the
  // largest distance) and 0.003 bound them; with the default time h^2 the heat falls below
  // round-off far from the source and the distances there are noise.
  WARN("landmark features on a radius-3 sphere: mean error " << mean << ", worst " << worst << " (unit-area units)");
  CHECK(worst < 0.01);
  CHECK(mean < 0.003);
  CHECK(worst_sat < 1e-12);
  // sources read the features back through the embedding (here the unit sphere itself)
  const Points emb = m.V / 3.0;
  const auto src = pipeline::feature_source(m, emb, F);
  REQUIRE(src->channels() == 3);
  const Eigen::MatrixXd at = src->evaluate(emb.topRows(50));
  CHECK((at - F.topRows(50)).cwiseAbs().maxCoeff() < 1e-9);
  CHECK_THROWS_AS(pipeline::feature_source(m, emb, F.topRows(10)), InvalidArgument);
  CHECK_THROWS_WITH(pipeline::landmark_distance_features(m, {static_cast<int>(m.V.rows())}), Catch::Contains("out of range"));
  CHECK_THROWS_AS(pipeline::landmark_distance_features(m, {}), InvalidArgument);
  CHECK_THROWS_AS(pipeline::feature_term(sphere::Grid(12, 24), m, emb, F, m, emb, F.leftCols(2), 1.0), InvalidArgument);
}

TEST_CASE("HKS features: scale and rotation invariant, centred, larger on protrusions", "[pipeline][features]") {
  const synth::SyntheticMesh cm = synth::sample_mesh(synth::creature(), 3);
  const Eigen::MatrixXd H = pipeline::hks_features(cm.mesh);
  REQUIRE(H.cols() == 3);
  // the same shape three times larger and rotated: the signature is computed on the unit-area mesh
  mesh::TriMesh big = cm.mesh;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  big.V = (3.0 * cm.mesh.V * R.transpose()).eval();
  const Eigen::MatrixXd Hb = pipeline::hks_features(big);
  // the eigen-solver's tolerance (1e-10 relative) bounds the difference far below the channels' 0.1
  CHECK((H - Hb).cwiseAbs().maxCoeff() < 1e-6);
  // centred and scaled to rms 0.1 with vertex areas as weights
  Eigen::VectorXd w = Eigen::VectorXd::Zero(cm.mesh.V.rows());
  const Eigen::VectorXd fa = mesh::face_areas(cm.mesh);
  for (Eigen::Index f = 0; f < cm.mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) w[cm.mesh.F(f, k)] += fa[f] / 3.0;
  w /= w.sum();
  for (int c = 0; c < 3; ++c) {
    CHECK(std::abs(w.dot(H.col(c))) < 1e-12);
    CHECK(std::sqrt(w.dot(H.col(c).cwiseAbs2())) == Approx(0.1).epsilon(1e-12));
  }
  // the limb tips (the creature's landmarks) hold more heat at small t than most of the body:
  // each is above the 80th percentile of the first channel
  std::vector<double> sorted(H.col(0).data(), H.col(0).data() + H.rows());
  std::sort(sorted.begin(), sorted.end());
  const double p80 = sorted[sorted.size() * 8 / 10];
  for (int v : cm.landmark_vertices) CHECK(H(v, 0) > p80);
  pipeline::HksFeatureOptions bad;
  bad.times = {};
  CHECK_THROWS_AS(pipeline::hks_features(cm.mesh, bad), InvalidArgument);
  bad.times = {-1.0};
  CHECK_THROWS_AS(pipeline::hks_features(cm.mesh, bad), InvalidArgument);
  // the correspondence preset's features: the distances, then the HKS channels
  const Eigen::MatrixXd C = pipeline::correspondence_features(cm.mesh, cm.landmark_vertices);
  CHECK(C.cols() == static_cast<Eigen::Index>(cm.landmark_vertices.size()) + 3);
  CHECK((C.rightCols(3) - H).cwiseAbs().maxCoeff() == 0.0);
}
