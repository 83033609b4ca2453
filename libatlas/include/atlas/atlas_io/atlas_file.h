#pragma once
/// The persistent atlas: one HDF5 file per shape collection (schema in docs/atlas-format.md).
///
/// Commits (a journal after the HDF5 image; docs/atlas-format.md, "Commits and the journal"):
/// an AtlasWriter never changes a byte of a committed state. Its changes are staged in memory (a
/// small HDF5 file holding only them); commit() appends them to the atlas file, after its HDF5
/// image, as one journal record (header, index of the entries it holds, the staged file's image,
/// and the changed distance-matrix cells; hashed), then fsyncs. HDF5 ignores bytes after its end
/// of file, so the file stays a valid HDF5 atlas; readers apply the records in order (the newest
/// copy of an entry wins). A kill while appending leaves a prefix of the record, which readers
/// ignore and the next writer truncates: a commit is all or nothing and costs what it writes.
/// When the journal outgrows the image (at least 64 MiB), the writer compacts: a new file with
/// everything in its HDF5 image is written beside the atlas, fsynced and renamed over it
/// (copy-on-write, atomic on POSIX); stale files of dead writers are removed by the next writer.
/// A full disk is one clear AtlasWriteError ("no space left on device ... the atlas is as it
/// was"). A shape whose write fails is rolled back before anything else is written. Only plain
/// HDF5 readers (h5py, statismo) miss uncompacted commits: `atlas compact` folds them in. Do not
/// modify an atlas with other HDF5 writers (they would overwrite the journal).
/// Single writer: a writer holds an exclusive lock (flock) on `<atlas>.lock`, which also records
/// its pid; a second writer (or create() over it) fails at once with AtlasBusy ("... in use by
/// process N"). The lock dies with its process, so a killed writer never leaves a stale lock.
/// Readers open the committed file read-only and always see one complete commit.
/// Integrity: every non-empty dataset carries a Fletcher-32 checksum that HDF5 verifies on each
/// read (a damaged dataset is an IoError "... fails its checksum"); check_atlas() reads everything.
/// Every reader check (format name and version, presence, rank, shape and type of each dataset,
/// index ranges) throws atlas::IoError naming the file and the dataset.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/mesh/tri_mesh.h"
#include "atlas/sphere/grid.h"

namespace atlas::io {

inline constexpr const char* kFormatName = "ShapeAtlas";
inline constexpr int kFormatMajor = 1;  ///< readers refuse another major version
inline constexpr int kFormatMinor = 3;  ///< readers accept any minor version of their major (1: checksums, 2: /symmetry, 3: /queries)

/// Thrown when the atlas itself cannot be written (a full disk, a failed commit, a shape that
/// could not be stored): the batch must stop. The committed atlas is unchanged.
class AtlasWriteError : public IoError {
 public:
  AtlasWriteError(const std::string& path, const std::string& problem);
};

/// Thrown when another process holds the atlas for writing.
class AtlasBusy : public IoError {
 public:
  AtlasBusy(const std::string& path, long pid);
  long pid() const { return pid_; }

 private:
  long pid_;
};

/// One shape of the collection.
struct ShapeRecord {
  std::string id;           ///< assigned by add_shape ("s000001", ...)
  std::string name, label;  ///< label = class ("" when none)
  std::string source_path, sha256;  ///< source file and the SHA-256 of its bytes
  std::string added;        ///< ISO-8601 UTC time of the add (set by add_shape when empty)
  mesh::TriMesh mesh;       ///< original mesh (V #V x 3 in source units, F #F x 3)
  std::vector<int> landmark_vertices;        ///< n vertex ids into mesh
  std::vector<std::string> landmark_names;   ///< n names ("" when unnamed)
  Points landmark_points;   ///< n x 3 positions (source units)
  std::optional<Points> embedding;     ///< #V x 3 unit vectors: the spherical parameterisation
  std::optional<Points> grid_surface;  ///< #N x 3 normalised grid surface (centroid 0, area 1)
  Vec3 centroid = Vec3::Zero();        ///< normalisation removed from grid_surface
  double scale = 1.0;
  std::map<std::string, double> quality;  ///< named quality figures (flips, distortion, fidelity)
};

/// A registration of shape `moving` onto shape (or template) `fixed`.
struct RegistrationRecord {
  std::string fixed, moving;
  Rotation rotation = Rotation::Identity();
  Points gamma;                 ///< #N x 3: gamma(grid node), unit vectors
  Eigen::VectorXd energy;       ///< energy after each accepted step
  std::string status;
  std::string options_json;     ///< exact options used
  std::string software_version, created;  ///< set on write when empty
};

/// A geodesic between two shapes.
struct GeodesicRecord {
  std::string a, b;
  double length = 0.0;
  std::vector<Points> path;     ///< T+1 surfaces (#N x 3 each), may be empty
  std::optional<Points> shoot_a, shoot_b;  ///< shooting vectors at both ends (#N x 3)
  std::string options_json, software_version, created;
};

/// Pairwise distances with a mask of what has been computed.
struct DistanceMatrix {
  std::vector<std::string> ids;   ///< row/column shape ids
  Eigen::MatrixXd d;              ///< n x n
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> computed;  ///< n x n, 1 = valid
  std::string options_json, software_version, created;
};

/// A mean shape with a PCA model of its variation (tangent PCA of later stages).
/// Stored exactly in /stats/pca and, for statismo-style readers, as /model + /representer
/// (see docs/atlas-format.md).
struct PcaModel {
  Points mean;                ///< #N x 3 mean grid surface
  Eigen::MatrixXd basis;      ///< (3 #N) x k modes (orthonormal in the metric they were computed in: the pull-back metric at the mean for tangent PCA), row 3 i + c = component c at node i
  Eigen::VectorXd variance;   ///< k variances, decreasing
  double noise_variance = 0;  ///< isotropic noise variance (statismo's noiseVariance)
  std::vector<std::string> shape_ids;  ///< the shapes it was built from
  Eigen::MatrixXd scores;     ///< shapes x k scores (may be empty)
  std::string mean_name;      ///< the stored mean it is built at ("" = none)
  std::string options_json, software_version, created;
};

/// A mean shape (stats/karcher_mean.h) under a name, with what it was computed from. The
/// registrations of its shapes onto it are stored as registrations with fixed = "mean:NAME".
struct MeanRecord {
  std::string name;
  Points surface;                       ///< #N x 3 normalised grid surface (centroid 0, area 1)
  Points landmarks;                     ///< n x 3 standard landmark positions (may be empty)
  std::vector<std::string> shape_ids;   ///< the m shapes it is the mean of
  Eigen::VectorXd distances;            ///< m distances d(mean, shape)
  std::vector<Points> shooting;         ///< m shooting vectors at the mean (#N x 3 each)
  Eigen::VectorXd sum_squares, gradient_norm, step;  ///< per accepted iterate (index 0: the start)
  std::string status;                   ///< converged, max_iterations or no_descent
  std::string options_json, software_version, created;
};

/// The registration key of a mean's shapes: fixed = mean_key(name).
inline std::string mean_key(const std::string& name) { return "mean:" + name; }

/// The symmetry analysis of one shape (shape_space/symmetry.h), stored as /symmetry/ID.
struct SymmetryRecord {
  std::string id;               ///< the shape
  double asymmetry = 0;         ///< geodesic length between the shape and its mirror image
  double chord = 0;             ///< || Q(f) - Q(registered mirror) ||
  Points symmetrised;           ///< #N x 3 normalised grid surface: the geodesic's midpoint
  std::string options_json, software_version, created;  ///< set on write when empty
};

/// A query: a new mesh compared with the atlas's shapes without being stored as one (the query
/// stage of `atlas run`, pipeline/retrieval_workflow.h), stored as /queries/NAME.
struct QueryRecord {
  std::string name;                  ///< its key (no '/')
  std::string mesh, landmarks;       ///< the source files, as given
  std::string label;                 ///< its known class ("" when none), shown beside the prediction
  Points surface;                    ///< #N x 3 its normalised grid surface (centroid 0, area 1)
  std::vector<std::string> nearest;  ///< the nearest shapes' ids, nearest first
  Eigen::VectorXd distances;         ///< their distances (same order)
  std::string predicted;             ///< the k-NN vote of the labelled ones among them ("" when none)
  std::vector<std::string> mean_classes;  ///< classes with a class mean it was compared with (may be empty)
  Eigen::VectorXd mean_distances;         ///< d(class mean, query) per mean_classes
  std::string nearest_mean;          ///< the class of the nearest class mean ("" when none)
  int geodesics_computed = 0, geodesics_skipped = 0;  ///< retrieval's pruning
  /// What the result was computed from (JSON: the SHA-256 of the mesh and landmark files, the
  /// options, the candidates and the class means); a rerun reuses the record when it is equal.
  std::string options_json, software_version, created;  ///< set on write when empty
};

/// The standard landmark layout of the collection on S^2.
struct StandardLandmarks {
  std::vector<std::string> names;
  Points positions;                          ///< n x 3 unit vectors
  std::vector<std::pair<int, int>> mirror_pairs;  ///< left/right pairs (indices)
};

/// A compact description of an atlas (what `atlas info` prints).
struct AtlasSummary {
  std::string path, format_version, software_version, created, modified;
  int n_theta = 0, n_phi = 0;
  int shapes = 0, registrations = 0, geodesics = 0;
  std::map<std::string, int> classes;   ///< label -> count ("" = unlabelled)
  int landmarks = 0;                    ///< standard landmark count (0 = not set)
  bool has_distances = false;
  int pca_modes = 0;                    ///< modes of the stored PCA model (0 = none)
  int means = 0;                        ///< stored means
  int symmetries = 0;                   ///< shapes with a stored symmetry analysis
  int queries = 0;                      ///< stored queries
  long long distances_computed = 0, distances_total = 0;
  std::uintmax_t file_bytes = 0;
  int journal_records = 0;              ///< commits not yet folded into the HDF5 image
  std::uint64_t journal_bytes = 0;      ///< their size
  /// bytes after the last complete commit, ignored (an interrupted commit, or a file cut short
  /// inside its journal: the commits there are lost); the next writer removes them
  std::uint64_t torn_bytes = 0;
  int parameterised = 0;                ///< shapes with a grid surface
};

/// Read-only view of a committed atlas.
class AtlasReader {
 public:
  /// @throws IoError (missing file, not HDF5, not an atlas, wrong version, ...).
  explicit AtlasReader(const std::string& path);
  /// For check tools: opens an atlas whose journal has a damaged record, showing the commits
  /// before it (AtlasReader(path) refuses such a file with an IoError naming the damage).
  struct TolerateDamage {};
  AtlasReader(const std::string& path, TolerateDamage);
  ~AtlasReader();
  AtlasReader(const AtlasReader&) = delete;
  AtlasReader& operator=(const AtlasReader&) = delete;

  const std::string& path() const;
  sphere::Grid grid() const;
  std::vector<std::string> shape_ids() const;          ///< in the order they were added
  ShapeRecord shape(const std::string& id) const;
  /// Only the shape's normalised grid surface (#N x 3; ShapeRecord::grid_surface), without its
  /// mesh: what distances and their fingerprints read. nullopt when the shape is not
  /// parameterised. @throws IoError when there is no such shape or the dataset is damaged.
  std::optional<Points> grid_surface(const std::string& id) const;
  /// The id of the shape whose source had this SHA-256, if any.
  std::optional<std::string> find_sha256(const std::string& sha) const;
  /// The id of the shape with this name, if any.
  std::optional<std::string> find_name(const std::string& name) const;
  /// The ids of every shape with this name, in the order they were added (names need not be unique).
  std::vector<std::string> find_names(const std::string& name) const;
  std::optional<StandardLandmarks> standard_landmarks() const;
  std::vector<std::pair<std::string, std::string>> registration_keys() const;  ///< (fixed, moving)
  RegistrationRecord registration(const std::string& fixed, const std::string& moving) const;
  std::vector<std::pair<std::string, std::string>> geodesic_keys() const;
  GeodesicRecord geodesic(const std::string& a, const std::string& b) const;
  std::optional<DistanceMatrix> distances() const;
  std::optional<PcaModel> pca_model() const;
  std::vector<std::string> mean_names() const;  ///< in the order they were stored
  /// @throws IoError when there is no mean of that name.
  MeanRecord mean(const std::string& name) const;
  std::vector<std::string> symmetry_ids() const;  ///< shapes with a stored symmetry analysis
  /// @throws IoError when there is none for that shape.
  SymmetryRecord symmetry(const std::string& id) const;
  std::vector<std::string> query_names() const;  ///< stored queries, in the order they were stored
  /// @throws IoError when there is no query of that name.
  QueryRecord query(const std::string& name) const;
  AtlasSummary summary() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Exclusive writer with atomic commits (see the file comment).
class AtlasWriter {
 public:
  /// Create a new empty atlas (committed at once), and the missing folders of its path.
  /// @throws IoError if it exists and !overwrite, or a folder of its path is a file.
  static void create(const std::string& path, const sphere::Grid& grid, bool overwrite = false);

  /// Open an existing atlas for writing. @throws AtlasBusy, IoError.
  explicit AtlasWriter(const std::string& path);
  /// Uncommitted changes are discarded; the lock is released.
  ~AtlasWriter();
  AtlasWriter(const AtlasWriter&) = delete;
  AtlasWriter& operator=(const AtlasWriter&) = delete;

  /// Stage a new shape; returns its id. @throws InvalidArgument on inconsistent sizes,
  /// IoError if a shape with the same SHA-256 is already present.
  std::string add_shape(ShapeRecord shape);
  void set_standard_landmarks(const StandardLandmarks& lm);
  void put_registration(RegistrationRecord r);   ///< replaces an earlier one of the same pair
  void put_geodesic(GeodesicRecord g);
  void put_distances(DistanceMatrix d);
  /// Also writes the statismo-style /version, /model, /representer, /modelinfo.
  void put_pca_model(const PcaModel& m);
  /// Replaces a mean of the same name (and its registrations, put separately).
  void put_mean(const MeanRecord& m);
  /// Replaces an earlier analysis of the same shape. @throws InvalidArgument (no such shape, sizes).
  void put_symmetry(const SymmetryRecord& r);
  /// Replaces a query of the same name. @throws InvalidArgument (name, sizes, a nearest shape that
  /// is not in the atlas).
  void put_query(const QueryRecord& q);

  /// The state including staged changes.
  std::vector<std::string> shape_ids() const;
  std::optional<std::string> find_sha256(const std::string& sha) const;
  sphere::Grid grid() const;
  bool has_changes() const;

  /// Make the staged changes durable and visible, atomically: they are appended to the atlas
  /// file as one journal record (cost: what is written, not the size of the atlas). No-op
  /// without changes. When the journal outgrows the HDF5 image (and at least 64 MiB, or
  /// ATLAS_JOURNAL_LIMIT bytes), and after a PCA model, the commit also compacts.
  void commit();

  /// Commit what is staged, then fold the journal into the HDF5 image (copy-on-write: a new file
  /// written beside the atlas, fsynced and renamed over it). Cost: one copy of the atlas.
  /// Afterwards plain HDF5 readers (h5py, statismo) see every result. No-op without a journal.
  void compact();

  struct Impl;

 private:
  void append_record(const std::vector<char>& record);
  std::unique_ptr<Impl> impl_;
};

/// What check_atlas found.
struct AtlasCheck {
  std::vector<std::string> problems;  ///< one line each (object path and problem); empty = sound
  int shapes = 0, incomplete_shapes = 0, registrations = 0, geodesics = 0;
  int datasets = 0;        ///< datasets read in full
  int checksummed = 0;     ///< of those, with a Fletcher-32 checksum (verified by the read)
  /// bytes after the last complete commit, ignored (not a problem: an interrupted commit leaves
  /// them; but a file cut short inside its journal shows the same, its later commits lost)
  std::uint64_t torn_bytes = 0;
  bool ok() const { return problems.empty(); }
};

/// Verifies a whole atlas: the format, every dataset read in full (checksums verified), every
/// shape, registration, geodesic, distance matrix, landmark layout, PCA model, mean, symmetry
/// analysis and query read and checked
/// (sizes, index ranges, finite values, unit vectors where the schema says so, references to
/// shapes that exist). Cost: one read of the file. @throws IoError only when the file is not an
/// atlas at all (missing, not HDF5, wrong format); every other problem is listed in the result.
AtlasCheck check_atlas(const std::string& path);

/// Current UTC time as ISO-8601 ("2026-12-13T22:35:25Z").
std::string utc_now();

}  // namespace atlas::io
