#include "atlas/pipeline/feature_maps.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/landmarks/hks.h"
#include "atlas/mesh/heat_geodesic.h"
#include "atlas/mesh/laplace_beltrami.h"
#include "atlas/param/spherical_mesh.h"

namespace atlas::pipeline {

namespace {
void require_mesh(const mesh::TriMesh& mesh, const char* what) {
  const Eigen::Index nv = mesh.V.rows();
  ATLAS_REQUIRE(nv > 0 && mesh.F.rows() > 0 && mesh.F.minCoeff() >= 0 && mesh.F.maxCoeff() < nv,
                std::string(what) + ": empty mesh or a face index out of range");
}
}  // namespace

Eigen::MatrixXd landmark_distance_features(const mesh::TriMesh& mesh, const std::vector<int>& lm,
                                           const LandmarkFeatureOptions& opts) {
  ATLAS_REQUIRE(!lm.empty(), "landmark_distance_features: no landmarks");
  ATLAS_REQUIRE(opts.heat_time > 0 && std::isfinite(opts.heat_time) && opts.saturation >= 0 && std::isfinite(opts.saturation),
                "landmark_distance_features: heat_time must be > 0 and saturation >= 0");
  require_mesh(mesh, "landmark_distance_features");
  const Eigen::Index nv = mesh.V.rows();
  for (int v : lm)
    ATLAS_REQUIRE(v >= 0 && v < nv, "landmark_distance_features: landmark vertex " + std::to_string(v) +
                                        " out of range (the mesh has " + std::to_string(nv) + " vertices)");
  const double area = mesh::face_areas(mesh).sum();
  const double scale = 1.0 / std::sqrt(area);
  // The heat method's default time (the squared mean edge length h^2) is accurate near the source,
  // but its one implicit heat step decays like exp(-d / sqrt(t)): a few dozen edges away the heat
  // is below the solver's round-off relative to its peak (~1e-16), the direction of its gradient
  // is noise and so is the distance (between two TOSCA horse poses, 0.49 rms at the true
  // correspondence against 0.09-0.14 with the time below). A time of heat_time x area keeps
  // exp(-d / sqrt(t)) above 1e-15 for d up to 1.5 sqrt(area) at the default 1/500 (d / sqrt(t) = 34),
  // at the price of smoothing the field over about sqrt(t) = 0.045 sqrt(area).
  // HeatGeodesic's time is time_factor x h^2 with h its mean edge length over the faces: the same h
  double edges = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) edges += (mesh.V.row(mesh.F(f, k)) - mesh.V.row(mesh.F(f, (k + 1) % 3))).norm();
  const double h = edges / (3.0 * static_cast<double>(mesh.F.rows()));
  const mesh::HeatGeodesic hg(mesh, opts.heat_time * area / (h * h));
  Eigen::MatrixXd out(nv, static_cast<Eigen::Index>(lm.size()));
  for (size_t j = 0; j < lm.size(); ++j) out.col(static_cast<Eigen::Index>(j)) = hg.from_vertex(lm[j]).cwiseMax(0.0) * scale;
  // saturation: s (1 - exp(-d / s)) keeps the near field (slope 1 at the landmark) and flattens the
  // far field, where the distances of two poses differ most (the stretch of a pose adds up along a
  // path: on TOSCA cats the distances from a foot differ by 0.1-0.3 sqrt(area) at the far end)
  if (opts.saturation > 0) out = opts.saturation * (1.0 - (-out.array() / opts.saturation).exp());
  if (!out.allFinite()) throw NumericalError("landmark_distance_features: the heat method gave non-finite distances");
  return out;
}

Eigen::MatrixXd hks_features(const mesh::TriMesh& mesh, const HksFeatureOptions& opts) {
  ATLAS_REQUIRE(!opts.times.empty() && opts.scale >= 0 && std::isfinite(opts.scale), "hks_features: needs times and a scale >= 0");
  for (double t : opts.times) ATLAS_REQUIRE(t > 0 && std::isfinite(t), "hks_features: times must be > 0");
  require_mesh(mesh, "hks_features");
  const Eigen::Index nv = mesh.V.rows();
  const mesh::LaplaceSpectrum spectrum = mesh::laplace_spectrum(mesh, std::min<int>(opts.eigenpairs, static_cast<int>(nv) - 1));
  if (!spectrum.converged) throw NumericalError("hks_features: the Laplace eigen-solver did not converge");
  // vertex areas: a third of each adjacent face's
  Eigen::VectorXd w = Eigen::VectorXd::Zero(nv);
  const Eigen::VectorXd fa = mesh::face_areas(mesh);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) w[mesh.F(f, k)] += fa[f] / 3.0;
  w /= w.sum();
  Eigen::MatrixXd out(nv, static_cast<Eigen::Index>(opts.times.size()));
  for (size_t c = 0; c < opts.times.size(); ++c) {
    Eigen::VectorXd h = landmarks::heat_kernel_signature(spectrum, opts.times[c]).array().max(1e-300).log();
    const double mean = w.dot(h);
    h.array() -= mean;
    const double rms = std::sqrt(w.dot(h.cwiseAbs2()));
    // a signature that is constant up to round-off carries nothing: scaling its noise up to
    // `scale` would make features of it
    const bool flat = !(rms > 1e-9 * (1.0 + std::abs(mean)));
    out.col(static_cast<Eigen::Index>(c)) = flat ? Eigen::VectorXd::Zero(nv) : Eigen::VectorXd(h * (opts.scale / rms));
  }
  if (!out.allFinite()) throw NumericalError("hks_features: non-finite heat kernel signature");
  return out;
}

Eigen::MatrixXd correspondence_features(const mesh::TriMesh& mesh, const std::vector<int>& landmark_vertices,
                                        const LandmarkFeatureOptions& distances, const HksFeatureOptions& hks) {
  const Eigen::MatrixXd d = landmark_distance_features(mesh, landmark_vertices, distances);
  if (hks.scale == 0) return d;
  const Eigen::MatrixXd h = hks_features(mesh, hks);
  Eigen::MatrixXd out(d.rows(), d.cols() + h.cols());
  out << d, h;
  return out;
}

namespace {
// per-vertex values read through a spherical mesh's point location
class MeshFieldSource final : public sphere::FieldSource {
 public:
  MeshFieldSource(const mesh::TriMesh& mesh, const Points& embedding, Eigen::MatrixXd values)
      // stored embeddings are unit to the atlas's 1e-6; SphericalMesh wants 1e-9
      : locator_(mesh, embedding.rowwise().normalized()), values_(std::move(values)) {}
  Eigen::MatrixXd evaluate(const Points& s) const override { return locator_.interpolate(s, values_); }
  int channels() const override { return static_cast<int>(values_.cols()); }

 private:
  param::SphericalMesh locator_;
  Eigen::MatrixXd values_;
};
}  // namespace

std::shared_ptr<const sphere::FieldSource> feature_source(const mesh::TriMesh& mesh, const Points& embedding,
                                                          const Eigen::MatrixXd& features) {
  ATLAS_REQUIRE(features.rows() == mesh.V.rows() && embedding.rows() == mesh.V.rows(),
                "feature_source: features, embedding and mesh differ in their number of vertices");
  ATLAS_REQUIRE(features.cols() > 0, "feature_source: no features");
  return std::make_shared<const MeshFieldSource>(mesh, embedding, features);
}

registration::FeatureTerm feature_term(const sphere::Grid& grid, const mesh::TriMesh& mesh_a, const Points& embedding_a,
                                       const Eigen::MatrixXd& features_a, const mesh::TriMesh& mesh_b,
                                       const Points& embedding_b, const Eigen::MatrixXd& features_b, double weight) {
  ATLAS_REQUIRE(features_a.cols() == features_b.cols(), "feature_term: the shapes have " + std::to_string(features_a.cols()) +
                                                            " and " + std::to_string(features_b.cols()) + " features");
  registration::FeatureTerm t;
  t.weight = weight;
  t.target = feature_source(mesh_a, embedding_a, features_a)->evaluate(grid.points());
  t.source = feature_source(mesh_b, embedding_b, features_b);
  return t;
}

}  // namespace atlas::pipeline
