// The HDF5 atlas: schema (docs/atlas-format.md), reader, copy-on-write writer with a lock.
#include "atlas/atlas_io/atlas_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <cstdlib>
#include <map>
#include <set>
#include <string>

#include "atlas/core/file_util.h"
#include "atlas/core/log.h"
#include "atlas/core/version.h"
#include "h5_util.h"
#include "journal.h"

namespace atlas::io {
namespace fs = std::filesystem;
using h5::Ctx;
using h5::Id;

AtlasBusy::AtlasBusy(const std::string& path, long pid)
    : IoError(path, "atlas is in use by process " + std::to_string(pid) + " (another writer holds it)"), pid_(pid) {}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

namespace {

// Fault injection for the crash-safety tests (tests/e2e/atlas_crash_test.cpp): with
// ATLAS_FAULT=POINT[:N] in the environment, the process kills itself with SIGKILL the N-th time
// (default 1) it reaches the named point of a write. The points, in the order a commit passes them:
// work_copied (the staging file is in memory, nothing changed yet), staged (the changes are in
// it), flushed (the journal record is in memory), torn (half the record is appended to the atlas),
// appended (the whole record is written, not yet fsynced), synced (it is fsynced), committed; when
// the commit compacts the journal: compact_written (the compacted atlas is written to a temporary
// file and fsynced, not yet renamed), compact_renamed (renamed over the atlas); and create_written
// (a new atlas written to its temporary name, not yet renamed). Points named fail_* throw an
// IoError instead (an injected write failure): fail_shape_half (a shape's group half written),
// fail_commit_write (writing the commit's record or the compacted atlas).
// True the N-th time the named point is reached (the kill itself is the caller's).
bool fault_hit(const char* name) {
  static const auto spec = [] {
    std::pair<std::string, int> p{"", 0};
    if (const char* env = std::getenv("ATLAS_FAULT")) {
      std::string s = env;
      const auto colon = s.find(':');
      p.first = s.substr(0, colon);
      p.second = colon == std::string::npos ? 1 : std::atoi(s.c_str() + colon + 1);
    }
    return p;
  }();
  if (spec.first.empty() || spec.first != name) return false;
  static int seen = 0;
  return ++seen == spec.second;
}

void fault_point(const char* name) {
  if (!fault_hit(name)) return;
  if (std::string(name).rfind("fail_", 0) == 0) throw IoError(name, "injected write failure (ATLAS_FAULT)");
  ::kill(::getpid(), SIGKILL);
}

const char* kAxesPoints = "row: vertex or node, col: x y z";

std::vector<hsize_t> dims2(Eigen::Index r, Eigen::Index c) {
  return {static_cast<hsize_t>(r), static_cast<hsize_t>(c)};
}

Points to_points(const std::vector<double>& v, hsize_t rows) {
  Points p(static_cast<Eigen::Index>(rows), 3);
  if (rows) std::memcpy(p.data(), v.data(), sizeof(double) * v.size());
  return p;
}

void write_points(const Ctx& c, hid_t loc, const std::string& name, const Points& p, const std::string& units) {
  h5::write_f64(c, loc, name, p.data(), dims2(p.rows(), 3), kAxesPoints, units);
}

Points read_points(const Ctx& c, hid_t loc, const std::string& name, const std::string& where, long long rows = -1) {
  std::vector<hsize_t> d;
  const auto v = h5::read_f64(c, loc, name, where, {rows, 3}, d);
  return to_points(v, d[0]);
}

std::string pair_key(const std::string& a, const std::string& b) { return a + "__" + b; }

// ---- open and check ---------------------------------------------------------------------

Id open_file(const std::string& path, unsigned flags) {
  h5::quiet();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, "no such atlas file");
  if (fs::is_directory(path, ec)) throw IoError(path, "is a directory, not an atlas file");
  check_regular_file(path);  // a FIFO or a device would block or never end
  const htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) throw IoError(path, "not an HDF5 file (no HDF5 signature; wrong file or corrupt)");
  Id f(H5Fopen(path.c_str(), flags, H5P_DEFAULT));
  if (!f.valid()) throw IoError(path, "cannot open the HDF5 file (truncated or corrupt)");
  return f;
}

void check_format(const Ctx& c, hid_t f) {
  Id root(H5Gopen2(f, "/", H5P_DEFAULT));
  if (!root.valid()) throw IoError(c.file, "cannot open the root group (corrupt file)");
  if (!h5::has_attr(root, "format"))
    throw IoError(c.file, "not a ShapeAtlas file (the root has no 'format' attribute)");
  const std::string name = h5::attr_string(c, root, "format", "/");
  if (name != kFormatName)
    throw IoError(c.file, "not a ShapeAtlas file (format is '" + name + "', expected '" + kFormatName + "')");
  const long long major = h5::attr_int(c, root, "format_version_major", "/");
  const long long minor = h5::attr_int(c, root, "format_version_minor", "/");
  if (major != kFormatMajor)
    throw IoError(c.file, "atlas format version " + std::to_string(major) + "." + std::to_string(minor) +
                              " is not supported (this software reads version " + std::to_string(kFormatMajor) + ".x)");
}

sphere::Grid read_grid(const Ctx& c, hid_t f) {
  Id g = h5::open_group(c, f, "grid");
  const long long nt = h5::attr_int(c, g, "n_theta", "/grid"), np = h5::attr_int(c, g, "n_phi", "/grid");
  if (nt < 2 || np < 4 || np % 2 || nt > 100000 || np > 100000)
    throw IoError(c.file, "/grid has an invalid size " + std::to_string(nt) + " x " + std::to_string(np));
  return sphere::Grid(static_cast<int>(nt), static_cast<int>(np));
}

// ---- shapes ---------------------------------------------------------------------------------

void write_shape(const Ctx& c, hid_t f, const ShapeRecord& s) {
  if (h5::exists(f, "shapes/" + s.id)) throw IoError(c.file, "shape id " + s.id + " is taken (damaged /shapes)");
  Id g = h5::create_group(c, f, "shapes/" + s.id);
  h5::set_attr(c, g, "id", s.id);
  h5::set_attr(c, g, "name", s.name);
  h5::set_attr(c, g, "label", s.label);
  h5::set_attr(c, g, "source_path", s.source_path);
  h5::set_attr(c, g, "sha256", s.sha256);
  h5::set_attr(c, g, "added", s.added);
  Id m = h5::create_group(c, g, "mesh");
  write_points(c, m, "V", s.mesh.V, "source length units");
  h5::write_i32(c, m, "F", s.mesh.F.data(), dims2(s.mesh.F.rows(), 3), "row: face, col: corner (0-based vertex ids)");
  Id l = h5::create_group(c, g, "landmarks");
  h5::write_i32(c, l, "vertices", s.landmark_vertices.data(), {s.landmark_vertices.size()}, "landmark (0-based vertex id)");
  write_points(c, l, "points", s.landmark_points, "source length units");
  h5::write_strings(c, l, "names", s.landmark_names);
  fault_point("fail_shape_half");
  if (s.embedding) write_points(c, g, "embedding", *s.embedding, "unit sphere");
  if (s.grid_surface) {
    write_points(c, g, "grid_surface", *s.grid_surface, "normalised (centroid 0, area 1)");
    Id ds(H5Dopen2(g, "grid_surface", H5P_DEFAULT));
    h5::set_attr(c, ds, "centroid", std::vector<double>{s.centroid.x(), s.centroid.y(), s.centroid.z()});
    h5::set_attr(c, ds, "scale", s.scale);
  }
  Id q = h5::create_group(c, g, "quality");
  for (const auto& [k, v] : s.quality) h5::set_attr(c, q, k, v);
  // completion flag, written last (the commit is atomic anyway; this guards partial copies)
  h5::set_attr(c, g, "complete", 1LL);
}

// The group of shape `id`; IoError when there is none.
Id open_shape(const Ctx& c, hid_t f, const std::string& id) {
  if (!h5::exists(f, "shapes/" + id)) throw IoError(c.file, "no shape '" + id + "' (missing group /shapes/" + id + ")");
  return h5::open_group(c, f, "shapes/" + id);
}

// The shape group's grid surface (#grid_nodes x 3) and its normalisation attributes, checked;
// nullopt when the shape is not parameterised.
std::optional<Points> read_grid_surface(const Ctx& c, hid_t g, const std::string& where, int grid_nodes, Vec3* centroid,
                                        double* scale) {
  if (!h5::exists(g, "grid_surface")) return std::nullopt;
  Points out = read_points(c, g, "grid_surface", where, grid_nodes);
  Id ds(H5Dopen2(g, "grid_surface", H5P_DEFAULT));
  const auto cv = h5::attr_doubles(c, ds, "centroid", where + "/grid_surface");
  if (cv.size() != 3) throw IoError(c.file, "attribute 'centroid' on " + where + "/grid_surface needs 3 values");
  const double sc = h5::attr_double(c, ds, "scale", where + "/grid_surface");
  if (centroid) *centroid = Vec3(cv[0], cv[1], cv[2]);
  if (scale) *scale = sc;
  return out;
}

ShapeRecord read_shape(const Ctx& c, hid_t f, const std::string& id, int grid_nodes) {
  const std::string where = "/shapes/" + id;
  Id g = open_shape(c, f, id);
  ShapeRecord s;
  s.id = id;
  s.name = h5::attr_string(c, g, "name", where);
  s.label = h5::attr_string(c, g, "label", where);
  s.source_path = h5::attr_string(c, g, "source_path", where);
  s.sha256 = h5::attr_string(c, g, "sha256", where);
  s.added = h5::attr_string(c, g, "added", where);
  Id m = h5::open_group(c, g, "mesh");
  s.mesh.V = read_points(c, m, "V", where + "/mesh");
  std::vector<hsize_t> d;
  const auto F = h5::read_i32(c, m, "F", where + "/mesh", {-1, 3}, d);
  s.mesh.F.resize(static_cast<Eigen::Index>(d[0]), 3);
  if (d[0]) std::memcpy(s.mesh.F.data(), F.data(), sizeof(int) * F.size());
  if (s.mesh.F.size() && (s.mesh.F.minCoeff() < 0 || s.mesh.F.maxCoeff() >= s.mesh.V.rows()))
    throw IoError(c.file, "dataset " + where + "/mesh/F has a vertex index out of range");
  Id l = h5::open_group(c, g, "landmarks");
  s.landmark_vertices = h5::read_i32(c, l, "vertices", where + "/landmarks", {-1}, d);
  const long long n = static_cast<long long>(s.landmark_vertices.size());
  s.landmark_points = read_points(c, l, "points", where + "/landmarks", n);
  s.landmark_names = h5::read_strings(c, l, "names", where + "/landmarks");
  if (static_cast<long long>(s.landmark_names.size()) != n)
    throw IoError(c.file, "dataset " + where + "/landmarks/names has " + std::to_string(s.landmark_names.size()) +
                              " entries, expected " + std::to_string(n));
  for (int v : s.landmark_vertices)
    if (v < 0 || v >= s.mesh.V.rows())
      throw IoError(c.file, "dataset " + where + "/landmarks/vertices has an index out of range");
  if (h5::exists(g, "embedding")) s.embedding = read_points(c, g, "embedding", where, s.mesh.V.rows());
  s.grid_surface = read_grid_surface(c, g, where, grid_nodes, &s.centroid, &s.scale);
  if (h5::exists(g, "quality")) {
    Id q = h5::open_group(c, g, "quality");
    for (const auto& k : h5::attr_names(q)) s.quality[k] = h5::attr_double(c, q, k, where + "/quality");
  }
  return s;
}

std::vector<std::string> shape_ids(const Ctx& c, hid_t f) {
  if (!h5::exists(f, "shapes")) return {};
  Id g = h5::open_group(c, f, "shapes");
  std::vector<std::string> ids;
  for (const auto& name : h5::children(c, g, "/shapes")) {
    Id s(H5Gopen2(g, name.c_str(), H5P_DEFAULT));
    if (s.valid() && h5::has_attr(s, "complete") && h5::attr_int(c, s, "complete", "/shapes/" + name) == 1)
      ids.push_back(name);
  }
  return ids;
}

std::optional<std::string> find_attr(const Ctx& c, hid_t f, const std::string& attr, const std::string& value) {
  for (const auto& id : shape_ids(c, f)) {
    Id g = h5::open_group(c, f, "shapes/" + id);
    if (h5::attr_string(c, g, attr, "/shapes/" + id) == value) return id;
  }
  return std::nullopt;
}

// ---- registrations, geodesics, distances, landmarks -----------------------------------------

void stamp(const Ctx& c, hid_t g, const std::string& options, const std::string& version, const std::string& created) {
  h5::set_attr(c, g, "options", options);
  h5::set_attr(c, g, "software_version", version.empty() ? std::string(kVersion) : version);
  h5::set_attr(c, g, "created", created.empty() ? utc_now() : created);
}

// the attributes stamp() writes
void read_stamp(const Ctx& c, hid_t g, const std::string& where, std::string& options, std::string& version,
                std::string& created) {
  options = h5::attr_string(c, g, "options", where);
  version = h5::attr_string(c, g, "software_version", where);
  created = h5::attr_string(c, g, "created", where);
}

RegistrationRecord read_registration(const Ctx& c, hid_t f, const std::string& fixed, const std::string& moving,
                                     int nodes) {
  const std::string path = "registrations/" + pair_key(fixed, moving), where = "/" + path;
  if (!h5::exists(f, path)) throw IoError(c.file, "no registration of " + moving + " onto " + fixed + " (missing " + where + ")");
  Id g = h5::open_group(c, f, path);
  RegistrationRecord r;
  r.fixed = h5::attr_string(c, g, "fixed", where);
  r.moving = h5::attr_string(c, g, "moving", where);
  r.status = h5::attr_string(c, g, "status", where);
  read_stamp(c, g, where, r.options_json, r.software_version, r.created);
  std::vector<hsize_t> d;
  const auto rot = h5::read_f64(c, g, "rotation", where, {3, 3}, d);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.rotation(i, j) = rot[3 * i + j];
  r.gamma = read_points(c, g, "gamma", where, nodes);
  const auto e = h5::read_f64(c, g, "energy", where, {-1}, d);
  r.energy = Eigen::Map<const Eigen::VectorXd>(e.data(), static_cast<Eigen::Index>(e.size()));
  return r;
}

GeodesicRecord read_geodesic(const Ctx& c, hid_t f, const std::string& a, const std::string& b, int nodes) {
  const std::string path = "geodesics/" + pair_key(a, b), where = "/" + path;
  if (!h5::exists(f, path)) throw IoError(c.file, "no geodesic between " + a + " and " + b + " (missing " + where + ")");
  Id g = h5::open_group(c, f, path);
  GeodesicRecord r;
  r.a = h5::attr_string(c, g, "a", where);
  r.b = h5::attr_string(c, g, "b", where);
  r.length = h5::attr_double(c, g, "length", where);
  read_stamp(c, g, where, r.options_json, r.software_version, r.created);
  if (h5::exists(g, "path")) {
    std::vector<hsize_t> d;
    const auto v = h5::read_f64(c, g, "path", where, {-1, nodes, 3}, d);
    for (hsize_t t = 0; t < d[0]; ++t) {
      Points p(nodes, 3);
      std::memcpy(p.data(), v.data() + t * nodes * 3, sizeof(double) * nodes * 3);
      r.path.push_back(std::move(p));
    }
  }
  if (h5::exists(g, "shoot_a")) r.shoot_a = read_points(c, g, "shoot_a", where, nodes);
  if (h5::exists(g, "shoot_b")) r.shoot_b = read_points(c, g, "shoot_b", where, nodes);
  return r;
}

std::optional<DistanceMatrix> read_distances(const Ctx& c, hid_t f) {
  if (!h5::exists(f, "distances")) return std::nullopt;
  Id g = h5::open_group(c, f, "distances");
  DistanceMatrix m;
  m.ids = h5::read_strings(c, g, "ids", "/distances");
  const long long n = static_cast<long long>(m.ids.size());
  std::vector<hsize_t> d;
  const auto v = h5::read_f64(c, g, "matrix", "/distances", {n, n}, d);
  m.d = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), n, n);
  const auto k = h5::read_u8(c, g, "computed", "/distances", {n, n}, d);
  m.computed = Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(k.data(), n, n);
  read_stamp(c, g, "/distances", m.options_json, m.software_version, m.created);
  return m;
}

std::optional<StandardLandmarks> read_standard(const Ctx& c, hid_t f) {
  if (!h5::exists(f, "standard_landmarks")) return std::nullopt;
  Id g = h5::open_group(c, f, "standard_landmarks");
  StandardLandmarks s;
  s.names = h5::read_strings(c, g, "names", "/standard_landmarks");
  s.positions = read_points(c, g, "positions", "/standard_landmarks", static_cast<long long>(s.names.size()));
  std::vector<hsize_t> d;
  const auto p = h5::read_i32(c, g, "mirror_pairs", "/standard_landmarks", {-1, 2}, d);
  for (hsize_t i = 0; i < d[0]; ++i) s.mirror_pairs.emplace_back(p[2 * i], p[2 * i + 1]);
  return s;
}

std::optional<PcaModel> read_pca(const Ctx& c, hid_t f, int nodes) {
  if (!h5::exists(f, "stats/pca")) return std::nullopt;
  Id g = h5::open_group(c, f, "stats/pca");
  const std::string where = "/stats/pca";
  PcaModel m;
  m.mean = read_points(c, g, "mean", where, nodes);
  std::vector<hsize_t> d;
  const auto b = h5::read_f64(c, g, "basis", where, {3LL * nodes, -1}, d);
  m.basis = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      b.data(), static_cast<Eigen::Index>(d[0]), static_cast<Eigen::Index>(d[1]));
  const auto v = h5::read_f64(c, g, "variance", where, {static_cast<long long>(d[1])}, d);
  m.variance = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  m.noise_variance = h5::attr_double(c, g, "noise_variance", where);
  m.shape_ids = h5::read_strings(c, g, "shape_ids", where);
  if (h5::exists(g, "scores")) {
    const auto sc = h5::read_f64(c, g, "scores", where, {static_cast<long long>(m.shape_ids.size()), m.variance.size()}, d);
    m.scores = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        sc.data(), static_cast<Eigen::Index>(d[0]), static_cast<Eigen::Index>(d[1]));
  }
  if (h5::has_attr(g, "mean")) m.mean_name = h5::attr_string(c, g, "mean", where);
  read_stamp(c, g, where, m.options_json, m.software_version, m.created);
  return m;
}

MeanRecord read_mean(const Ctx& c, hid_t f, const std::string& name, int nodes) {
  const std::string path = "means/" + name, where = "/" + path;
  if (name.empty() || name.find('/') != std::string::npos || !h5::exists(f, path))
    throw IoError(c.file, "no mean named '" + name + "'");
  Id g = h5::open_group(c, f, path);
  MeanRecord m;
  m.name = name;
  m.status = h5::attr_string(c, g, "status", where);
  read_stamp(c, g, where, m.options_json, m.software_version, m.created);
  m.surface = read_points(c, g, "surface", where, nodes);
  m.landmarks = read_points(c, g, "landmarks", where);
  m.shape_ids = h5::read_strings(c, g, "shape_ids", where);
  const long long n = static_cast<long long>(m.shape_ids.size());
  std::vector<hsize_t> d;
  auto vec = [&](const char* ds, long long len) {
    const auto v = h5::read_f64(c, g, ds, where, {len}, d);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  m.distances = vec("distances", n);
  m.sum_squares = vec("sum_squares", -1);
  m.gradient_norm = vec("gradient_norm", m.sum_squares.size());
  m.step = vec("step", m.sum_squares.size());
  const auto v = h5::read_f64(c, g, "shooting", where, {n, nodes, 3}, d);
  for (long long i = 0; i < n; ++i) {
    Points p(nodes, 3);
    std::memcpy(p.data(), v.data() + i * nodes * 3, sizeof(double) * nodes * 3);
    m.shooting.push_back(std::move(p));
  }
  return m;
}

SymmetryRecord read_symmetry(const Ctx& c, hid_t f, const std::string& id, int nodes) {
  const std::string path = "symmetry/" + id, where = "/" + path;
  if (id.empty() || id.find('/') != std::string::npos || !h5::exists(f, path))
    throw IoError(c.file, "no symmetry analysis of shape '" + id + "' (run atlas symmetry --store)");
  Id g = h5::open_group(c, f, path);
  SymmetryRecord r;
  r.id = id;
  r.asymmetry = h5::attr_double(c, g, "asymmetry", where);
  r.chord = h5::attr_double(c, g, "chord", where);
  read_stamp(c, g, where, r.options_json, r.software_version, r.created);
  r.symmetrised = read_points(c, g, "symmetrised", where, nodes);
  return r;
}

QueryRecord read_query(const Ctx& c, hid_t f, const std::string& name, int nodes) {
  const std::string path = "queries/" + name, where = "/" + path;
  if (name.empty() || name.find('/') != std::string::npos || !h5::exists(f, path))
    throw IoError(c.file, "no query named '" + name + "'");
  Id g = h5::open_group(c, f, path);
  QueryRecord q;
  q.name = name;
  q.mesh = h5::attr_string(c, g, "mesh", where);
  q.landmarks = h5::attr_string(c, g, "landmarks", where);
  q.label = h5::attr_string(c, g, "label", where);
  q.predicted = h5::attr_string(c, g, "predicted", where);
  q.nearest_mean = h5::attr_string(c, g, "nearest_mean", where);
  q.geodesics_computed = static_cast<int>(h5::attr_int(c, g, "geodesics_computed", where));
  q.geodesics_skipped = static_cast<int>(h5::attr_int(c, g, "geodesics_skipped", where));
  read_stamp(c, g, where, q.options_json, q.software_version, q.created);
  q.surface = read_points(c, g, "surface", where, nodes);
  std::vector<hsize_t> d;
  auto vec = [&](const char* ds, size_t len) {
    const auto v = h5::read_f64(c, g, ds, where, {static_cast<long long>(len)}, d);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  q.nearest = h5::read_strings(c, g, "nearest", where);
  q.distances = vec("distances", q.nearest.size());
  q.mean_classes = h5::read_strings(c, g, "mean_classes", where);
  q.mean_distances = vec("mean_distances", q.mean_classes.size());
  return q;
}

void set_checksummed_format(hid_t fapl) { H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18); }

// An HDF5 file image opened in memory under a name of its own (HDF5 copies the bytes).
Id open_image(const std::string& label, const char* bytes, size_t n, bool writable) {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fapl_core(fapl, 1 << 20, 0);
  set_checksummed_format(fapl);
  if (H5Pset_file_image(fapl, const_cast<char*>(bytes), n) < 0) return Id();
  static std::atomic<long> serial{0};
  const std::string name = label + ".in-memory-" + std::to_string(::getpid()) + "-" + std::to_string(serial++);
  return Id(H5Fopen(name.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl));
}

// The groups whose children are the atlas's top-level entries; every other entry is a single
// path (standard_landmarks, distances, stats/pca and the statismo groups).
const char* const kEntryGroups[] = {"shapes", "registrations", "geodesics", "means", "symmetry", "queries"};

}  // namespace

namespace {
// The first problem HDF5 finds reading every dataset of an image ("" when none): names the
// dataset of a journal record that fails its hash.
std::string diagnose_image(const std::string& file, const std::vector<char>& bytes);
}  // namespace

// The committed state of an atlas: its HDF5 image and the journal records after it (journal.h).
// An entry (a top-level path such as shapes/s000003) is read from the newest record that holds
// it, else from the HDF5 image.
class View {
 public:
  // tolerant: open despite a damaged journal record (check_atlas reports it); the state is then
  // the commits before it
  explicit View(const std::string& path, bool tolerant = false) {
    ctx_.file = path;
    base_ = open_file(path, H5F_ACC_RDONLY);
    check_format(ctx_, base_);
    nodes_ = read_grid(ctx_, base_).size();
    haddr_t eoa = 0;
    void* handle = nullptr;
    if (H5Fget_eoa(base_, &eoa) < 0 || H5Fget_vfd_handle(base_, H5P_DEFAULT, &handle) < 0 || !handle)
      throw IoError(path, "cannot locate the end of the HDF5 image");
    fd_ = *static_cast<int*>(handle);  // the file HDF5 opened: the journal is read from the same inode
    try {
      scan_ = journal::scan(fd_, eoa);
    } catch (const std::runtime_error& e) {
      throw IoError(path, e.what());
    }
    if (!scan_.damage.empty() && !tolerant)
      throw IoError(path, scan_.damage + "; `atlas check` lists what precedes it");
    for (size_t i = 0; i < scan_.records.size(); ++i)
      for (const auto& e : scan_.records[i].entries) where_[e.path] = i;
  }

  const Ctx& ctx() const { return ctx_; }
  hid_t base() const { return base_; }
  int nodes() const { return nodes_; }
  const journal::Scan& scan() const { return scan_; }

  // the newest journal entry at a path (nullptr: the HDF5 image holds it, if anything does)
  const journal::Entry* entry(const std::string& path) const {
    const auto it = where_.find(path);
    if (it == where_.end()) return nullptr;
    for (const auto& e : scan_.records[it->second].entries)
      if (e.path == path) return &e;
    return nullptr;
  }

  // the file to read an entry from
  hid_t layer(const std::string& path) const {
    const auto it = where_.find(path);
    return it == where_.end() ? static_cast<hid_t>(base_) : image(it->second, "/" + path + "/");
  }

  // a record's HDF5 image, opened once (its data hash checked on the way; `what` names the
  // entry being read, for the message)
  hid_t image(size_t i, const std::string& what = "") const {
    auto it = images_.find(i);
    if (it != images_.end()) return it->second;
    std::vector<char> bytes;
    std::string dist;
    try {
      read_record(i, bytes, dist);
    } catch (const IoError& e) {
      if (what.empty()) throw;
      throw IoError(ctx_.file, "cannot read " + what + ": " + e.problem());
    }
    if (bytes.empty()) throw IoError(ctx_.file, "journal record " + std::to_string(scan_.records[i].seq) + " holds no HDF5 image");
    Id f = open_image(ctx_.file, bytes.data(), bytes.size(), false);
    if (!f.valid()) throw IoError(ctx_.file, "journal record " + std::to_string(scan_.records[i].seq) + " holds a damaged HDF5 image");
    return images_.emplace(i, std::move(f)).first->second;
  }

  // every record's data checked against its hash, so that a writer refuses a file with a record
  // damaged after it was written instead of committing after it (the damage would stay hidden
  // behind commits that succeed). It reads the whole journal, as a writer's distance commit does
  // anyway (the matrix applies every record's cells); the journal is at most about the image's
  // size, since a commit compacts it beyond that.
  void verify_records() const {
    std::vector<char> image;
    std::string dist;
    for (size_t i = 0; i < scan_.records.size(); ++i) read_record(i, image, dist);  // throws IoError naming it
  }

  void read_record(size_t i, std::vector<char>& image, std::string& dist) const {
    const journal::Record& r = scan_.records[i];
    bool ok = false;
    try {
      ok = journal::read_data(fd_, r, image, dist);
    } catch (const std::runtime_error& e) {
      throw IoError(ctx_.file, e.what());
    }
    if (!ok) {
      const std::string which = diagnose_image(ctx_.file, image);
      throw IoError(ctx_.file, "journal record " + std::to_string(r.seq) + " at byte " + std::to_string(r.offset) +
                                   " fails its checksum (damaged file)" + (which.empty() ? "" : ": " + which));
    }
  }

  // the children of an entry group: those of the HDF5 image first (shapes: complete ones only),
  // then those the journal adds, in commit order
  std::vector<std::string> children(const std::string& group) const {
    std::vector<std::string> out;
    if (group == "shapes") {
      out = io::shape_ids(ctx_, base_);
    } else if (h5::exists(base_, group)) {
      Id g = h5::open_group(ctx_, base_, group);
      out = h5::children(ctx_, g, "/" + group);
    }
    std::set<std::string> seen(out.begin(), out.end());
    const std::string prefix = group + "/";
    for (const auto& r : scan_.records)
      for (const auto& e : r.entries)
        if (e.path.rfind(prefix, 0) == 0 && e.path.find('/', prefix.size()) == std::string::npos &&
            seen.insert(e.path.substr(prefix.size())).second)
          out.push_back(e.path.substr(prefix.size()));
    return out;
  }

  // an attribute of an entry group's child (from the journal index or the HDF5 image)
  std::string attr(const std::string& path, const std::string& name) const {
    if (const journal::Entry* e = entry(path)) {
      const auto it = e->attrs.find(name);
      if (it == e->attrs.end()) throw IoError(ctx_.file, "journal entry " + path + " lacks attribute " + name);
      return it->second;
    }
    Id g = h5::open_group(ctx_, base_, path);
    return h5::attr_string(ctx_, g, name, "/" + path);
  }

  bool has(const std::string& path) const { return where_.count(path) || h5::exists(base_, path); }

  // /distances of the HDF5 image with the journal's changes applied in order
  std::optional<DistanceMatrix> distances() const {
    std::optional<DistanceMatrix> m = read_distances(ctx_, base_);
    for (size_t i = 0; i < scan_.records.size(); ++i) {
      if (!scan_.records[i].dist_len) continue;
      std::vector<char> img;
      std::string text;
      read_record(i, img, text);
      journal::DistanceDelta d;
      try {
        d = journal::decode_distances(text);
      } catch (const std::runtime_error& e) {
        throw IoError(ctx_.file, "journal record " + std::to_string(scan_.records[i].seq) + ": " + e.what());
      }
      apply(m, d);
    }
    return m;
  }

  std::string modified() const {
    if (!scan_.records.empty() && !scan_.records.back().time.empty()) return scan_.records.back().time;
    Id root(H5Gopen2(base_, "/", H5P_DEFAULT));
    return h5::attr_string(ctx_, root, "modified", "/");
  }

  static void apply(std::optional<DistanceMatrix>& m, const journal::DistanceDelta& d) {
    if (!m) m = DistanceMatrix{};
    const Eigen::Index n = static_cast<Eigen::Index>(m->ids.size());
    if (m->d.rows() != n) {
      m->d = Eigen::MatrixXd::Zero(n, n);
      m->computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(n, n);
    }
    if (d.reset) {
      m->d.setZero();
      m->computed.setZero();
    }
    if (d.has_ids && d.ids != m->ids) {
      const Eigen::Index k = static_cast<Eigen::Index>(d.ids.size());
      Eigen::MatrixXd nd = Eigen::MatrixXd::Zero(k, k);
      Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> nc =
          Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Zero(k, k);
      std::map<std::string, Eigen::Index> old;
      for (Eigen::Index i = 0; i < n; ++i) old[m->ids[static_cast<size_t>(i)]] = i;
      for (Eigen::Index i = 0; i < k; ++i)
        for (Eigen::Index j = 0; j < k; ++j) {
          const auto a = old.find(d.ids[static_cast<size_t>(i)]), b = old.find(d.ids[static_cast<size_t>(j)]);
          if (a != old.end() && b != old.end()) {
            nd(i, j) = m->d(a->second, b->second);
            nc(i, j) = m->computed(a->second, b->second);
          }
        }
      m->ids = d.ids;
      m->d = std::move(nd);
      m->computed = std::move(nc);
    }
    if (d.has_stamp) {
      m->options_json = d.options;
      m->software_version = d.version;
      m->created = d.created;
    }
    std::map<std::string, Eigen::Index> at;
    for (size_t i = 0; i < m->ids.size(); ++i) at[m->ids[i]] = static_cast<Eigen::Index>(i);
    for (const auto& e : d.entries) {
      const auto a = at.find(e.row), b = at.find(e.col);
      if (a == at.end() || b == at.end()) continue;
      m->d(a->second, b->second) = e.d;
      m->computed(a->second, b->second) = e.computed ? 1 : 0;
    }
  }

 private:
  Ctx ctx_;
  Id base_;
  int fd_ = -1;
  int nodes_ = 0;
  journal::Scan scan_;
  std::map<std::string, size_t> where_;  // entry path -> newest record holding it
  mutable std::map<size_t, Id> images_;
};

namespace {

std::vector<std::pair<std::string, std::string>> pair_keys(const View& v, const std::string& group, const char* a,
                                                           const char* b) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& name : v.children(group)) {
    const std::string path = group + "/" + name;
    out.emplace_back(v.attr(path, a), v.attr(path, b));
  }
  return out;
}

std::optional<std::string> find_attr(const View& v, const std::string& attr, const std::string& value) {
  for (const auto& id : v.children("shapes"))
    if (v.attr("shapes/" + id, attr) == value) return id;
  return std::nullopt;
}
std::vector<std::string> find_attrs(const View& v, const std::string& attr, const std::string& value) {
  std::vector<std::string> out;
  for (const auto& id : v.children("shapes"))
    if (v.attr("shapes/" + id, attr) == value) out.push_back(id);
  return out;
}

AtlasSummary summarise(const View& v) {
  const Ctx& c = v.ctx();
  const hid_t f = v.base();
  AtlasSummary s;
  s.path = c.file;
  Id root(H5Gopen2(f, "/", H5P_DEFAULT));
  s.format_version = std::to_string(h5::attr_int(c, root, "format_version_major", "/")) + "." +
                     std::to_string(h5::attr_int(c, root, "format_version_minor", "/"));
  s.software_version = h5::attr_string(c, root, "software_version", "/");
  s.created = h5::attr_string(c, root, "created", "/");
  s.modified = v.modified();
  const sphere::Grid g = read_grid(c, f);
  s.n_theta = g.n_theta();
  s.n_phi = g.n_phi();
  for (const auto& id : v.children("shapes")) {
    const std::string path = "shapes/" + id;
    s.classes[v.attr(path, "label")]++;
    if (const journal::Entry* e = v.entry(path)) {
      if (e->attrs.count("grid") && e->attrs.at("grid") == "1") ++s.parameterised;
    } else {
      Id sg = h5::open_group(c, f, path);
      if (h5::exists(sg, "grid_surface")) ++s.parameterised;
    }
    ++s.shapes;
  }
  s.registrations = static_cast<int>(v.children("registrations").size());
  s.geodesics = static_cast<int>(v.children("geodesics").size());
  if (auto lm = read_standard(c, v.layer("standard_landmarks"))) s.landmarks = static_cast<int>(lm->names.size());
  if (auto d = v.distances()) {
    s.has_distances = true;
    s.distances_total = static_cast<long long>(d->ids.size()) * static_cast<long long>(d->ids.size());
    s.distances_computed = d->computed.cast<long long>().sum();
  }
  if (v.has("stats/pca")) {
    Id p = h5::open_group(c, v.layer("stats/pca"), "stats/pca");
    Id ds(H5Dopen2(p, "variance", H5P_DEFAULT));
    Id sp(H5Dget_space(ds));
    s.pca_modes = static_cast<int>(H5Sget_simple_extent_npoints(sp));
  }
  s.means = static_cast<int>(v.children("means").size());
  s.symmetries = static_cast<int>(v.children("symmetry").size());
  s.queries = static_cast<int>(v.children("queries").size());
  std::error_code ec;
  s.file_bytes = fs::file_size(c.file, ec);
  s.journal_records = static_cast<int>(v.scan().records.size());
  s.journal_bytes = v.scan().valid_end - v.scan().base_end;
  if (v.scan().damage.empty() && v.scan().file_size > v.scan().valid_end) s.torn_bytes = v.scan().file_size - v.scan().valid_end;
  return s;
}

void write_distances(const Ctx& c, hid_t f, const DistanceMatrix& d) {
  const Eigen::Index n = static_cast<Eigen::Index>(d.ids.size());
  h5::remove(c, f, "distances");
  Id g = h5::create_group(c, f, "distances");
  h5::write_strings(c, g, "ids", d.ids);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m = d.d;
  const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> k = d.computed;
  h5::write_f64(c, g, "matrix", m.data(), dims2(n, n), "row: shape, col: shape (order of ids)", "elastic distance");
  h5::write_u8(c, g, "computed", k.data(), dims2(n, n), "row: shape, col: shape; 1 = computed");
  stamp(c, g, d.options_json, d.software_version, d.created);
}

// The journal lines that turn the committed matrix `old` into `d` (journal.h).
journal::DistanceDelta distance_delta(const std::optional<DistanceMatrix>& old, const DistanceMatrix& d) {
  journal::DistanceDelta out;
  const Eigen::Index n = static_cast<Eigen::Index>(d.ids.size());
  std::map<std::string, Eigen::Index> at;
  if (old)
    for (size_t i = 0; i < old->ids.size(); ++i) at[old->ids[i]] = static_cast<Eigen::Index>(i);
  out.has_ids = !old || old->ids != d.ids;
  if (out.has_ids) out.ids = d.ids;
  const std::string created = d.created.empty() ? (old ? old->created : utc_now()) : d.created;
  out.has_stamp = !old || old->options_json != d.options_json || old->software_version != d.software_version ||
                  old->created != created;
  out.options = d.options_json;
  out.version = d.software_version;
  out.created = created;
  std::vector<journal::DistanceDelta::Cell> changed, full;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = d.d(i, j);
      const bool k = d.computed(i, j) != 0;
      const journal::DistanceDelta::Cell cell{d.ids[static_cast<size_t>(i)], d.ids[static_cast<size_t>(j)], v, k};
      if (k || v != 0) full.push_back(cell);
      double ov = 0;
      bool ok = false;
      const auto a = at.find(cell.row), b = at.find(cell.col);
      if (a != at.end() && b != at.end()) {
        ov = old->d(a->second, b->second);
        ok = old->computed(a->second, b->second) != 0;
      }
      if (ok != k || !(ov == v || (std::isnan(ov) && std::isnan(v)))) changed.push_back(cell);
    }
  if (full.size() < changed.size()) {
    out.reset = true;
    out.entries = std::move(full);
  } else {
    out.entries = std::move(changed);
  }
  return out;
}

void touch_modified(const Ctx& c, hid_t f) {
  Id root(H5Gopen2(f, "/", H5P_DEFAULT));
  h5::set_attr(c, root, "modified", utc_now());
  h5::set_attr(c, root, "software_version", std::string(kVersion));
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

// ---- reader ---------------------------------------------------------------------------------

struct AtlasReader::Impl {
  Impl(const std::string& path, bool tolerant) : view(path, tolerant) {}
  View view;
  const Ctx& ctx() const { return view.ctx(); }
  int nodes() const { return view.nodes(); }
};

AtlasReader::AtlasReader(const std::string& path) : impl_(std::make_unique<Impl>(path, false)) {}
AtlasReader::AtlasReader(const std::string& path, TolerateDamage) : impl_(std::make_unique<Impl>(path, true)) {}
AtlasReader::~AtlasReader() = default;

const std::string& AtlasReader::path() const { return impl_->ctx().file; }
sphere::Grid AtlasReader::grid() const { return read_grid(impl_->ctx(), impl_->view.base()); }
std::vector<std::string> AtlasReader::shape_ids() const { return impl_->view.children("shapes"); }
ShapeRecord AtlasReader::shape(const std::string& id) const {
  return read_shape(impl_->ctx(), impl_->view.layer("shapes/" + id), id, impl_->nodes());
}
std::optional<Points> AtlasReader::grid_surface(const std::string& id) const {
  const Ctx& c = impl_->ctx();
  Id g = open_shape(c, impl_->view.layer("shapes/" + id), id);
  return read_grid_surface(c, g, "/shapes/" + id, impl_->nodes(), nullptr, nullptr);
}
std::optional<std::string> AtlasReader::find_sha256(const std::string& sha) const {
  return find_attr(impl_->view, "sha256", sha);
}
std::optional<std::string> AtlasReader::find_name(const std::string& name) const {
  return find_attr(impl_->view, "name", name);
}
std::vector<std::string> AtlasReader::find_names(const std::string& name) const {
  return find_attrs(impl_->view, "name", name);
}
std::optional<StandardLandmarks> AtlasReader::standard_landmarks() const {
  return read_standard(impl_->ctx(), impl_->view.layer("standard_landmarks"));
}
std::vector<std::pair<std::string, std::string>> AtlasReader::registration_keys() const {
  return pair_keys(impl_->view, "registrations", "fixed", "moving");
}
RegistrationRecord AtlasReader::registration(const std::string& fixed, const std::string& moving) const {
  return read_registration(impl_->ctx(), impl_->view.layer("registrations/" + pair_key(fixed, moving)), fixed, moving,
                           impl_->nodes());
}
std::vector<std::pair<std::string, std::string>> AtlasReader::geodesic_keys() const {
  return pair_keys(impl_->view, "geodesics", "a", "b");
}
GeodesicRecord AtlasReader::geodesic(const std::string& a, const std::string& b) const {
  return read_geodesic(impl_->ctx(), impl_->view.layer("geodesics/" + pair_key(a, b)), a, b, impl_->nodes());
}
std::optional<DistanceMatrix> AtlasReader::distances() const { return impl_->view.distances(); }
std::optional<PcaModel> AtlasReader::pca_model() const {
  return read_pca(impl_->ctx(), impl_->view.layer("stats/pca"), impl_->nodes());
}
AtlasSummary AtlasReader::summary() const { return summarise(impl_->view); }
std::vector<std::string> AtlasReader::mean_names() const { return impl_->view.children("means"); }
MeanRecord AtlasReader::mean(const std::string& name) const {
  return read_mean(impl_->ctx(), impl_->view.layer("means/" + name), name, impl_->nodes());
}
std::vector<std::string> AtlasReader::symmetry_ids() const { return impl_->view.children("symmetry"); }
SymmetryRecord AtlasReader::symmetry(const std::string& id) const {
  return read_symmetry(impl_->ctx(), impl_->view.layer("symmetry/" + id), id, impl_->nodes());
}
std::vector<std::string> AtlasReader::query_names() const { return impl_->view.children("queries"); }
QueryRecord AtlasReader::query(const std::string& name) const {
  return read_query(impl_->ctx(), impl_->view.layer("queries/" + name), name, impl_->nodes());
}

// ---- writer ---------------------------------------------------------------------------------

namespace {

// The file a path names, symbolic links resolved (the lock, the working copy and the rename act
// on it, so that a link to an atlas is never replaced by a copy and two links share one lock).
std::string resolve_target(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) throw IoError(path, "cannot resolve the path: " + ec.message());
  return p.string();
}

std::string sibling(const std::string& real, const std::string& tag) {
  const fs::path p(real);
  return (p.parent_path() / ("." + p.filename().string() + tag + std::to_string(::getpid()))).string();
}

// The exclusive writer lock on `<real>.lock` (flock: dies with its process).
int take_lock(const std::string& shown, const std::string& real) {
  const std::string lock = real + ".lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) throw IoError(shown, "cannot open the lock file " + lock + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {0};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    const long pid = n > 0 ? std::strtol(buf, nullptr, 10) : -1;
    ::close(fd);
    throw AtlasBusy(shown, pid);
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
    // the lock is held; the pid is only informative
  }
  return fd;
}

std::string storage_error(int err) {
  if (err == ENOSPC) return "no space left on device";
  if (err == EDQUOT) return "disk quota exceeded";
  if (err == EFBIG) return "file size limit exceeded";
  return std::strerror(err);
}

// Writes `bytes` to `tmp` (mode `mode`) and fsyncs it; on failure removes it and throws
// AtlasWriteError naming the atlas.
void write_image(const std::string& shown, const std::string& tmp, const std::vector<char>& bytes, mode_t mode,
                 const char* what) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) throw AtlasWriteError(shown, std::string("cannot ") + what + ": cannot create " + tmp + ": " + storage_error(errno));
  size_t done = 0;
  int err = 0;
  try {
    fault_point("fail_commit_write");
  } catch (const IoError&) {
    err = EIO;
  }
  while (!err && done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
    } else {
      done += static_cast<size_t>(n);
    }
  }
  if (!err && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && !err) err = errno;
  if (err) {
    ::unlink(tmp.c_str());
    throw AtlasWriteError(shown, std::string("cannot ") + what + ": " + storage_error(err) +
                                     " (nothing was changed: the atlas is as it was)");
  }
}

// An HDF5 file held in memory (the core driver, no backing store): writers change it there and
// write its image to disk themselves, so no HDF5 call ever writes to the disk (a full disk is
// reported by write_image, never inside HDF5).
// File format versions from HDF5 1.8 on: the superblock, object headers, B-trees and heaps carry
// checksums that HDF5 verifies when it reads them, so a damaged file is an error, not a crash
// inside the library (which the older structures, without checksums, can cause: found by the
// fuzzer). Every HDF5 reader since 1.8 (2008) reads them. Not the 1.10 format: its superblock
// records "open for writing", and an image taken from the open in-memory copy would carry that.
// (set_checksummed_format is defined above, with the reader.)

// The HDF5 image of the committed file (its first `bytes` bytes, without the journal) opened in
// memory under a name of its own, so that it is a different HDF5 file even while readers of the
// same process hold the committed one open (HDF5 refuses a second, writable open of an open file).
Id open_in_memory(const std::string& real, std::uint64_t bytes) {
  std::string data(static_cast<size_t>(bytes), '\0');
  {
    const int fd = ::open(real.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return Id();
    size_t done = 0;
    while (done < data.size()) {
      const ssize_t n = ::pread(fd, data.data() + done, data.size() - done, static_cast<off_t>(done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    ::close(fd);
    if (done != data.size()) return Id();
  }
  return open_image(real, data.data(), data.size(), true);
}

// A new empty HDF5 file in memory, laid out like an atlas (tracked creation order): a new atlas
// is built in one, and the changes of a commit are staged in one (its image becomes the
// commit's journal record).
Id create_in_memory(const std::string& label) {
  Id fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_link_creation_order(fcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fapl_core(fapl, 1 << 16, 0);
  set_checksummed_format(fapl);
  static std::atomic<long> serial{0};
  const std::string name = label + ".staged-" + std::to_string(::getpid()) + "-" + std::to_string(serial++);
  return Id(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, fcpl, fapl));
}

// Bob Jenkins' lookup3 hash (hashlittle), the checksum of HDF5's metadata.
std::uint32_t lookup3(const unsigned char* k, size_t length) {
  auto rot = [](std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); };
  std::uint32_t a, b, c;
  a = b = c = 0xdeadbeefu + static_cast<std::uint32_t>(length);
  auto word = [&](size_t i, size_t n) {  // n <= 4 little-endian bytes from k + i
    std::uint32_t w = 0;
    for (size_t j = 0; j < n; ++j) w |= static_cast<std::uint32_t>(k[i + j]) << (8 * j);
    return w;
  };
  size_t i = 0;
  while (length > 12) {
    a += word(i, 4);
    b += word(i + 4, 4);
    c += word(i + 8, 4);
    a -= c; a ^= rot(c, 4);  c += b;
    b -= a; b ^= rot(a, 6);  a += c;
    c -= b; c ^= rot(b, 8);  b += a;
    a -= c; a ^= rot(c, 16); c += b;
    b -= a; b ^= rot(a, 19); a += c;
    c -= b; c ^= rot(b, 4);  b += a;
    length -= 12;
    i += 12;
  }
  if (length == 0) return c;
  a += word(i, std::min<size_t>(length, 4));
  if (length > 4) b += word(i + 4, std::min<size_t>(length - 4, 4));
  if (length > 8) c += word(i + 8, length - 8);
  c ^= b; c -= rot(b, 14);
  a ^= c; a -= rot(c, 11);
  b ^= a; b -= rot(a, 25);
  c ^= b; c -= rot(b, 16);
  a ^= c; a -= rot(c, 4);
  b ^= a; b -= rot(a, 14);
  c ^= b; c -= rot(b, 24);
  return c;
}

// HDF5 1.10's H5Fget_file_image writes the image's end-of-file address into a version 2
// superblock without updating the superblock's checksum, so the image would not open; the
// checksum is recomputed here (layout: signature 8, version, offset size O, length size,
// flags, then 4 addresses of O bytes, then the checksum of all that).
void fix_superblock_checksum(std::vector<char>& image) {
  if (image.size() < 12 || std::memcmp(image.data(), "\x89HDF\r\n\x1a\n", 8) != 0) return;
  const int version = static_cast<unsigned char>(image[8]);
  if (version < 2) return;  // versions 0 and 1 carry no checksum
  const size_t O = static_cast<unsigned char>(image[9]);
  const size_t n = 12 + 4 * O;
  if (image.size() < n + 4) return;
  const std::uint32_t sum = lookup3(reinterpret_cast<const unsigned char*>(image.data()), n);
  for (int j = 0; j < 4; ++j) image[n + j] = static_cast<char>((sum >> (8 * j)) & 0xff);
}

std::vector<char> file_image(const Ctx& c, hid_t f) {
  if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) throw AtlasWriteError(c.file, "cannot flush the working copy");
  const ssize_t n = H5Fget_file_image(f, nullptr, 0);
  if (n <= 0) throw AtlasWriteError(c.file, "cannot take the image of the working copy");
  std::vector<char> buf(static_cast<size_t>(n));
  if (H5Fget_file_image(f, buf.data(), buf.size()) != n) throw AtlasWriteError(c.file, "cannot take the image of the working copy");
  fix_superblock_checksum(buf);
  return buf;
}

}  // namespace

AtlasWriteError::AtlasWriteError(const std::string& path, const std::string& problem) : IoError(path, problem) {}

struct AtlasWriter::Impl {
  std::string path, real;  // as given (for messages) and resolved (for the file operations)
  Ctx ctx, work_ctx;
  int lock_fd = -1;
  Id work;  // the staged changes, an HDF5 file in memory (when there are any)
  std::optional<DistanceMatrix> distances;  // a staged distance matrix
  std::unique_ptr<View> committed;          // the committed state (stable: this writer holds the lock)
  sphere::Grid grid;
  int nodes = 0;

  ~Impl() {
    work.reset();
    committed.reset();
    if (lock_fd >= 0) ::close(lock_fd);
  }

  hid_t working() {
    if (work.valid()) return work;
    work_ctx.file = path;  // messages name the atlas, not the staging file
    work = create_in_memory(real);
    if (!work.valid()) throw AtlasWriteError(path, "cannot create the staging file in memory");
    for (const char* g : kEntryGroups) h5::create_group(work_ctx, work, g);
    fault_point("work_copied");
    return work;
  }
  void discard() {
    work.reset();
    distances.reset();
  }
  void reopen() { committed = std::make_unique<View>(path); }
};

void AtlasWriter::create(const std::string& path, const sphere::Grid& grid, bool overwrite) {
  h5::quiet();
  {  // the missing folders of a new atlas are made, as for every other output
    const fs::path parent = fs::path(path).parent_path();
    std::error_code pe;
    if (!parent.empty()) {
      if (fs::exists(parent, pe) && !fs::is_directory(parent, pe))
        throw IoError(path, parent.string() + " is not a folder, so the atlas cannot be created in it");
      if (!fs::exists(parent, pe)) make_output_dir(parent.string());
    }
  }
  const std::string real = resolve_target(path);
  // the lock first: an init --force during another writer's run would hand it a different grid
  const int lock_fd = take_lock(path, real);
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }
  } unlock{lock_fd};
  std::error_code ec;
  if (fs::exists(real, ec) && !overwrite) throw IoError(path, "already exists (use a new name, or overwrite)");
  if (fs::exists(real, ec) && !fs::is_regular_file(real, ec)) throw IoError(path, "exists and is not a regular file");
  const std::string tmp = sibling(real, ".new-");
  const Ctx c{path};
  std::vector<char> image;
  {
    Id f = create_in_memory(tmp);
    if (!f.valid()) throw IoError(path, "cannot create the atlas file in memory");
    Id root(H5Gopen2(f, "/", H5P_DEFAULT));
    h5::set_attr(c, root, "format", std::string(kFormatName));
    h5::set_attr(c, root, "format_version_major", static_cast<long long>(kFormatMajor));
    h5::set_attr(c, root, "format_version_minor", static_cast<long long>(kFormatMinor));
    h5::set_attr(c, root, "software_version", std::string(kVersion));
    h5::set_attr(c, root, "created", utc_now());
    h5::set_attr(c, root, "modified", utc_now());
    h5::set_attr(c, root, "description", std::string("ShapeAtlas collection; schema in docs/atlas-format.md"));
    Id g = h5::create_group(c, f, "grid");
    h5::set_attr(c, g, "n_theta", static_cast<long long>(grid.n_theta()));
    h5::set_attr(c, g, "n_phi", static_cast<long long>(grid.n_phi()));
    h5::set_attr(c, g, "layout", std::string("theta_i = (i + 1/2) pi / n_theta, phi_j = 2 pi j / n_phi; node k = i * n_phi + j"));
    std::vector<double> th(grid.n_theta()), ph(grid.n_phi()), w(grid.n_theta());
    for (int i = 0; i < grid.n_theta(); ++i) {
      th[i] = grid.theta(i);
      w[i] = grid.ring_weight(i);
    }
    for (int j = 0; j < grid.n_phi(); ++j) ph[j] = grid.phi(j);
    h5::write_f64(c, g, "theta", th.data(), {th.size()}, "ring", "radians (colatitude)");
    h5::write_f64(c, g, "phi", ph.data(), {ph.size()}, "column", "radians (azimuth)");
    h5::write_f64(c, g, "ring_weights", w.data(), {w.size()}, "ring", "steradians per node");
    h5::create_group(c, f, "shapes");
    h5::create_group(c, f, "registrations");
    h5::create_group(c, f, "geodesics");
    Id st = h5::create_group(c, f, "stats");
    h5::set_attr(c, st, "note", std::string("reserved for mean, PCA, classification and symmetry results"));
    image = file_image(c, f);
  }
  write_image(path, tmp, image, 0644, "create the atlas");
  fault_point("create_written");
  if (std::rename(tmp.c_str(), real.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw IoError(path, "cannot move the new atlas into place: " + err);
  }
  fsync_path(fs::path(real).parent_path().string(), true);
}

AtlasWriter::AtlasWriter(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->ctx.file = path;
  {
    // validate the committed file first (clear errors for a wrong or damaged file)
    const View v(path);
    impl_->grid = read_grid(impl_->ctx, v.base());
    impl_->nodes = impl_->grid.size();
  }
  impl_->real = resolve_target(path);
  impl_->lock_fd = take_lock(path, impl_->real);
  impl_->reopen();  // the state under the lock
  impl_->committed->verify_records();  // a damaged record refuses the writer before any work
  // working files of writers that died are garbage now
  const fs::path p(impl_->real);
  const std::string prefix = "." + p.filename().string() + ".work-";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(p.parent_path(), ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
}

AtlasWriter::~AtlasWriter() = default;

std::string AtlasWriter::add_shape(ShapeRecord s) {
  const Ctx& c = impl_->ctx;
  const Eigen::Index nv = s.mesh.V.rows();
  ATLAS_REQUIRE(s.mesh.F.size() == 0 || (s.mesh.F.minCoeff() >= 0 && s.mesh.F.maxCoeff() < nv),
                "add_shape: face index out of range");
  ATLAS_REQUIRE(s.landmark_names.size() == s.landmark_vertices.size() &&
                    s.landmark_points.rows() == static_cast<Eigen::Index>(s.landmark_vertices.size()),
                "add_shape: landmark vertices, names and points differ in count");
  ATLAS_REQUIRE(!s.embedding || s.embedding->rows() == nv, "add_shape: embedding size does not match the mesh");
  ATLAS_REQUIRE(!s.grid_surface || s.grid_surface->rows() == impl_->nodes,
                "add_shape: grid surface does not match the atlas grid");
  if (!s.sha256.empty())
    if (auto existing = find_sha256(s.sha256))
      throw IoError(c.file, "a shape with SHA-256 " + s.sha256.substr(0, 12) + "... is already present (" + *existing + ")");
  hid_t f = impl_->working();
  // the next id: after the image's next_id and after every id committed or staged (a damaged
  // next_id never reuses one)
  long long next = 1;
  if (h5::exists(impl_->committed->base(), "shapes")) {
    Id base_shapes = h5::open_group(c, impl_->committed->base(), "shapes");
    if (h5::has_attr(base_shapes, "next_id")) next = h5::attr_int(c, base_shapes, "next_id", "/shapes");
    for (const auto& name : h5::children(c, base_shapes, "/shapes"))
      if (name.size() == 7 && name[0] == 's') next = std::max(next, std::atoll(name.c_str() + 1) + 1);
  }
  for (const auto& name : shape_ids())
    if (name.size() == 7 && name[0] == 's') next = std::max(next, std::atoll(name.c_str() + 1) + 1);
  Id shapes = h5::open_group(impl_->work_ctx, f, "shapes");
  if (next < 1 || next > 999999) throw IoError(c.file, "/shapes: next_id " + std::to_string(next) + " is out of range (damaged?)");
  char id[32];
  std::snprintf(id, sizeof id, "s%06lld", next);
  s.id = id;
  if (s.added.empty()) s.added = utc_now();
  try {
    write_shape(impl_->work_ctx, f, s);
    h5::set_attr(impl_->work_ctx, shapes, "next_id", next + 1);
  } catch (const Error& e) {
    // roll the shape back: nothing of it may reach a commit
    if (h5::exists(f, "shapes/" + s.id) && H5Ldelete(f, ("shapes/" + s.id).c_str(), H5P_DEFAULT) < 0) {
      impl_->discard();
      throw AtlasWriteError(c.file, std::string("writing shape ") + s.id + " failed (" + e.what() +
                                        ") and could not be undone: the uncommitted changes were discarded");
    }
    throw IoError(c.file, std::string("writing shape ") + s.id + " failed, nothing of it was kept: " + e.what());
  }
  return s.id;
}

void AtlasWriter::set_standard_landmarks(const StandardLandmarks& lm) {
  ATLAS_REQUIRE(lm.positions.rows() == static_cast<Eigen::Index>(lm.names.size()),
                "set_standard_landmarks: names and positions differ in count");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  h5::remove(c, f, "standard_landmarks");
  Id g = h5::create_group(c, f, "standard_landmarks");
  h5::write_strings(c, g, "names", lm.names);
  write_points(c, g, "positions", lm.positions, "unit sphere");
  std::vector<int> pairs;
  for (auto [a, b] : lm.mirror_pairs) {
    pairs.push_back(a);
    pairs.push_back(b);
  }
  h5::write_i32(c, g, "mirror_pairs", pairs.data(), {lm.mirror_pairs.size(), 2}, "pair, (left, right) landmark index");
}

void AtlasWriter::put_registration(RegistrationRecord r) {
  ATLAS_REQUIRE(r.gamma.rows() == impl_->nodes, "put_registration: gamma does not match the atlas grid");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  const std::string path = "registrations/" + pair_key(r.fixed, r.moving);
  h5::remove(c, f, path);
  Id g = h5::create_group(c, f, path);
  h5::set_attr(c, g, "fixed", r.fixed);
  h5::set_attr(c, g, "moving", r.moving);
  h5::set_attr(c, g, "status", r.status);
  stamp(c, g, r.options_json, r.software_version, r.created);
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rot = r.rotation;
  h5::write_f64(c, g, "rotation", rot.data(), {3, 3}, "row-major 3x3, y = R x", "");
  write_points(c, g, "gamma", r.gamma, "unit sphere: gamma(grid node)");
  h5::write_f64(c, g, "energy", r.energy.data(), {static_cast<hsize_t>(r.energy.size())}, "accepted step", "");
}

void AtlasWriter::put_geodesic(GeodesicRecord r) {
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  const int n = impl_->nodes;
  for (const auto& p : r.path) ATLAS_REQUIRE(p.rows() == n, "put_geodesic: a path surface does not match the grid");
  const std::string path = "geodesics/" + pair_key(r.a, r.b);
  h5::remove(c, f, path);
  Id g = h5::create_group(c, f, path);
  h5::set_attr(c, g, "a", r.a);
  h5::set_attr(c, g, "b", r.b);
  h5::set_attr(c, g, "length", r.length);
  stamp(c, g, r.options_json, r.software_version, r.created);
  if (!r.path.empty()) {
    std::vector<double> flat;
    flat.reserve(r.path.size() * n * 3);
    for (const auto& p : r.path) flat.insert(flat.end(), p.data(), p.data() + p.size());
    h5::write_f64(c, g, "path", flat.data(), {r.path.size(), static_cast<hsize_t>(n), 3},
                  "step t = 0..T, node, x y z", "normalised");
  }
  if (r.shoot_a) write_points(c, g, "shoot_a", *r.shoot_a, "tangent at a");
  if (r.shoot_b) write_points(c, g, "shoot_b", *r.shoot_b, "tangent at b");
}

void AtlasWriter::put_distances(DistanceMatrix d) {
  const Eigen::Index n = static_cast<Eigen::Index>(d.ids.size());
  ATLAS_REQUIRE(d.d.rows() == n && d.d.cols() == n && d.computed.rows() == n && d.computed.cols() == n,
                "put_distances: matrix sizes do not match the ids");
  if (d.software_version.empty()) d.software_version = kVersion;
  impl_->distances = std::move(d);  // the commit records only the cells that changed
}

void AtlasWriter::put_pca_model(const PcaModel& m) {
  const int n = impl_->nodes;
  const Eigen::Index k = m.variance.size();
  ATLAS_REQUIRE(m.mean.rows() == n, "put_pca_model: mean does not match the atlas grid");
  ATLAS_REQUIRE(m.basis.rows() == 3 * n && m.basis.cols() == k, "put_pca_model: basis must be (3 #N) x k");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  // exact copy for libatlas
  h5::remove(c, f, "stats/pca");
  {
    Id g = h5::create_group(c, f, "stats/pca");
    write_points(c, g, "mean", m.mean, "normalised");
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> b = m.basis;
    h5::write_f64(c, g, "basis", b.data(), dims2(3 * n, k), "row: 3 node + component, col: mode", "");
    h5::write_f64(c, g, "variance", m.variance.data(), {static_cast<hsize_t>(k)}, "mode", "");
    h5::set_attr(c, g, "noise_variance", m.noise_variance);
    h5::write_strings(c, g, "shape_ids", m.shape_ids);
    if (m.scores.size()) {
      ATLAS_REQUIRE(m.scores.rows() == static_cast<Eigen::Index>(m.shape_ids.size()) && m.scores.cols() == k,
                    "put_pca_model: scores must be shapes x k");
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> sc = m.scores;
      h5::write_f64(c, g, "scores", sc.data(), dims2(sc.rows(), k), "row: shape (order of shape_ids), col: mode", "");
    }
    if (!m.mean_name.empty()) h5::set_attr(c, g, "mean", m.mean_name);
    stamp(c, g, m.options_json, m.software_version, m.created);
  }
  // statismo-style layout: points of the grid mesh (nodes + 2 poles), float32, point-major
  const sphere::Grid& grid = impl_->grid;
  const Faces F = sphere::grid_triangulation(grid);
  const Points P = sphere::grid_mesh_vertices(grid, m.mean);
  const int np = n + 2, nphi = grid.n_phi();
  Eigen::MatrixXd B(3 * np, k);  // pole rows: the mean of the nearest ring, as for the points
  B.topRows(3 * n) = m.basis;
  for (int c3 = 0; c3 < 3; ++c3)
    for (Eigen::Index j = 0; j < k; ++j) {
      double north = 0, south = 0;
      for (int q = 0; q < nphi; ++q) {
        north += m.basis(3 * q + c3, j);
        south += m.basis(3 * (n - nphi + q) + c3, j);
      }
      B(3 * n + c3, j) = north / nphi;
      B(3 * (n + 1) + c3, j) = south / nphi;
    }
  for (const char* g : {"version", "model", "representer", "modelinfo"}) h5::remove(c, f, g);
  auto write_float = [&](hid_t loc, const std::string& name, const std::vector<float>& v, const std::vector<hsize_t>& dims) {
    Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    Id dcpl = h5::dataset_create_plist(dims);
    Id ds(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
    if (!ds.valid() || (!v.empty() && H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0))
      throw IoError(c.file, "cannot write statismo dataset " + name);
  };
  auto write_int = [&](hid_t loc, const std::string& name, const std::vector<int>& v, const std::vector<hsize_t>& dims) {
    Id space(dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    Id dcpl = h5::dataset_create_plist(dims);
    Id ds(H5Dcreate2(loc, name.c_str(), H5T_STD_I32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
    if (!ds.valid() || H5Dwrite(ds, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      throw IoError(c.file, "cannot write statismo dataset " + name);
  };
  {
    Id g = h5::create_group(c, f, "version");
    write_int(g, "majorVersion", {0}, {});
    write_int(g, "minorVersion", {9}, {});
  }
  {
    Id g = h5::create_group(c, f, "model");
    std::vector<float> mean(3 * np), basis(static_cast<size_t>(3 * np * k)), var(k);
    for (int i = 0; i < np; ++i)
      for (int c3 = 0; c3 < 3; ++c3) mean[3 * i + c3] = static_cast<float>(P(i, c3));
    for (int r = 0; r < 3 * np; ++r)
      for (Eigen::Index j = 0; j < k; ++j) basis[r * k + j] = static_cast<float>(B(r, j));
    for (Eigen::Index j = 0; j < k; ++j) var[j] = static_cast<float>(m.variance[j]);
    write_float(g, "mean", mean, {static_cast<hsize_t>(3 * np)});
    write_float(g, "pcaBasis", basis, {static_cast<hsize_t>(3 * np), static_cast<hsize_t>(k)});
    write_float(g, "pcaVariance", var, {static_cast<hsize_t>(k)});
    write_float(g, "noiseVariance", {static_cast<float>(m.noise_variance)}, {1});
  }
  {
    Id g = h5::create_group(c, f, "representer");
    h5::set_attr(c, g, "name", std::string("itkStandardMeshRepresenter"));
    h5::set_attr(c, g, "version", std::string("0.1"));
    h5::set_attr(c, g, "datasetType", std::string("POLYGON_MESH"));
    std::vector<float> pts(3 * np);
    std::vector<int> cells(3 * F.rows());
    for (int i = 0; i < np; ++i)
      for (int c3 = 0; c3 < 3; ++c3) pts[c3 * np + i] = static_cast<float>(P(i, c3));  // 3 x N
    for (Eigen::Index t = 0; t < F.rows(); ++t)
      for (int c3 = 0; c3 < 3; ++c3) cells[c3 * F.rows() + t] = F(t, c3);  // 3 x F
    write_float(g, "points", pts, {3, static_cast<hsize_t>(np)});
    write_int(g, "cells", cells, {3, static_cast<hsize_t>(F.rows())});
  }
  {
    Id g = h5::create_group(c, f, "modelinfo");
    h5::write_strings(c, g, "build-time", {m.created.empty() ? utc_now() : m.created});
    Id b = h5::create_group(c, g, "modelBuilder-0");
    h5::write_strings(c, b, "builderName", {"ShapeAtlas tangent PCA (atlas " + std::string(kVersion) + ")"});
    h5::write_strings(c, b, "buildTime", {m.created.empty() ? utc_now() : m.created});
  }
}

void AtlasWriter::put_mean(const MeanRecord& m) {
  const int n = impl_->nodes;
  const Eigen::Index k = static_cast<Eigen::Index>(m.shape_ids.size());
  ATLAS_REQUIRE(!m.name.empty() && m.name.find('/') == std::string::npos && m.name.find("__") == std::string::npos,
                "put_mean: a mean needs a name without '/' or '__'");
  ATLAS_REQUIRE(m.surface.rows() == n, "put_mean: the surface does not match the atlas grid");
  ATLAS_REQUIRE(m.distances.size() == k && static_cast<Eigen::Index>(m.shooting.size()) == k,
                "put_mean: distances and shooting vectors must have one entry per shape");
  ATLAS_REQUIRE(m.gradient_norm.size() == m.sum_squares.size() && m.step.size() == m.sum_squares.size(),
                "put_mean: the trace vectors differ in length");
  for (const auto& v : m.shooting) ATLAS_REQUIRE(v.rows() == n, "put_mean: a shooting vector does not match the grid");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  const std::string path = "means/" + m.name;
  h5::remove(c, f, path);
  Id g = h5::create_group(c, f, path);
  h5::set_attr(c, g, "status", m.status);
  stamp(c, g, m.options_json, m.software_version, m.created);
  write_points(c, g, "surface", m.surface, "normalised (centroid 0, area 1)");
  write_points(c, g, "landmarks", m.landmarks, "unit sphere");
  h5::write_strings(c, g, "shape_ids", m.shape_ids);
  h5::write_f64(c, g, "distances", m.distances.data(), {static_cast<hsize_t>(k)}, "shape (order of shape_ids)", "elastic distance");
  std::vector<double> flat;
  flat.reserve(static_cast<size_t>(k) * n * 3);
  for (const auto& v : m.shooting) flat.insert(flat.end(), v.data(), v.data() + v.size());
  h5::write_f64(c, g, "shooting", flat.data(), {static_cast<hsize_t>(k), static_cast<hsize_t>(n), 3},
                "shape, node, x y z: tangent vector at the mean", "");
  const hsize_t it = static_cast<hsize_t>(m.sum_squares.size());
  h5::write_f64(c, g, "sum_squares", m.sum_squares.data(), {it}, "iterate (0: the start)", "sum of squared distances");
  h5::write_f64(c, g, "gradient_norm", m.gradient_norm.data(), {it}, "iterate (0: the start)", "");
  h5::write_f64(c, g, "step", m.step.data(), {it}, "iterate (0: the start)", "");
}

void AtlasWriter::put_symmetry(const SymmetryRecord& r) {
  const int n = impl_->nodes;
  ATLAS_REQUIRE(r.symmetrised.rows() == n, "put_symmetry: the symmetrised surface does not match the atlas grid");
  ATLAS_REQUIRE(std::isfinite(r.asymmetry) && std::isfinite(r.chord), "put_symmetry: non-finite score");
  const auto ids = shape_ids();
  ATLAS_REQUIRE(std::find(ids.begin(), ids.end(), r.id) != ids.end(), "put_symmetry: no shape '" + r.id + "'");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  const std::string path = "symmetry/" + r.id;
  h5::remove(c, f, path);
  Id g = h5::create_group(c, f, path);
  h5::set_attr(c, g, "asymmetry", r.asymmetry);
  h5::set_attr(c, g, "chord", r.chord);
  stamp(c, g, r.options_json, r.software_version, r.created);
  write_points(c, g, "symmetrised", r.symmetrised, "normalised (centroid 0, area 1)");
}

void AtlasWriter::put_query(const QueryRecord& q) {
  const int n = impl_->nodes;
  ATLAS_REQUIRE(!q.name.empty() && q.name.find('/') == std::string::npos, "put_query: a query needs a name without '/'");
  ATLAS_REQUIRE(q.surface.rows() == n, "put_query: the surface does not match the atlas grid");
  ATLAS_REQUIRE(q.distances.size() == static_cast<Eigen::Index>(q.nearest.size()) &&
                    q.mean_distances.size() == static_cast<Eigen::Index>(q.mean_classes.size()),
                "put_query: one distance per nearest shape and per class mean needed");
  ATLAS_REQUIRE(q.surface.allFinite() && q.distances.allFinite() && q.mean_distances.allFinite(), "put_query: non-finite values");
  const auto ids = shape_ids();
  for (const auto& id : q.nearest)
    ATLAS_REQUIRE(std::find(ids.begin(), ids.end(), id) != ids.end(), "put_query: no shape '" + id + "'");
  hid_t f = impl_->working();
  const Ctx& c = impl_->work_ctx;
  const std::string path = "queries/" + q.name;
  h5::remove(c, f, path);
  Id g = h5::create_group(c, f, path);
  h5::set_attr(c, g, "mesh", q.mesh);
  h5::set_attr(c, g, "landmarks", q.landmarks);
  h5::set_attr(c, g, "label", q.label);
  h5::set_attr(c, g, "predicted", q.predicted);
  h5::set_attr(c, g, "nearest_mean", q.nearest_mean);
  h5::set_attr(c, g, "geodesics_computed", static_cast<long long>(q.geodesics_computed));
  h5::set_attr(c, g, "geodesics_skipped", static_cast<long long>(q.geodesics_skipped));
  stamp(c, g, q.options_json, q.software_version, q.created);
  write_points(c, g, "surface", q.surface, "normalised (centroid 0, area 1)");
  h5::write_strings(c, g, "nearest", q.nearest);
  h5::write_f64(c, g, "distances", q.distances.data(), {static_cast<hsize_t>(q.distances.size())}, "shape (order of nearest)",
                "elastic distance");
  h5::write_strings(c, g, "mean_classes", q.mean_classes);
  h5::write_f64(c, g, "mean_distances", q.mean_distances.data(), {static_cast<hsize_t>(q.mean_distances.size())},
                "class mean (order of mean_classes)", "elastic distance");
}

std::vector<std::string> AtlasWriter::shape_ids() const {
  std::vector<std::string> ids = impl_->committed->children("shapes");
  if (impl_->work.valid())
    for (const auto& id : io::shape_ids(impl_->work_ctx, impl_->work)) ids.push_back(id);
  return ids;
}

std::optional<std::string> AtlasWriter::find_sha256(const std::string& sha) const {
  if (auto id = find_attr(*impl_->committed, "sha256", sha)) return id;
  if (impl_->work.valid()) return find_attr(impl_->work_ctx, impl_->work, "sha256", sha);
  return std::nullopt;
}

sphere::Grid AtlasWriter::grid() const { return impl_->grid; }
bool AtlasWriter::has_changes() const { return impl_->work.valid() || impl_->distances.has_value(); }

namespace {

// The top-level entries staged in `f` (the journal index of a commit), with the attributes the
// listings read without opening the image.
std::vector<journal::Entry> staged_entries(const Ctx& c, hid_t f) {
  std::vector<journal::Entry> out;
  const std::map<std::string, std::vector<const char*>> listed = {
      {"shapes", {"sha256", "name", "label"}}, {"registrations", {"fixed", "moving"}}, {"geodesics", {"a", "b"}},
      {"means", {}}, {"symmetry", {}}, {"queries", {}}};
  for (const char* group : kEntryGroups) {
    if (!h5::exists(f, group)) continue;
    Id g = h5::open_group(c, f, group);
    for (const auto& name : h5::children(c, g, std::string("/") + group)) {
      journal::Entry e;
      e.path = std::string(group) + "/" + name;
      Id child = h5::open_group(c, g, name);
      if (std::string(group) == "shapes") {
        if (!h5::has_attr(child, "complete")) continue;  // a rolled-back shape
        e.attrs["grid"] = h5::exists(child, "grid_surface") ? "1" : "0";
      }
      for (const char* a : listed.at(group)) e.attrs[a] = h5::attr_string(c, child, a, "/" + e.path);
      out.push_back(std::move(e));
    }
  }
  for (const char* single : {"standard_landmarks", "stats/pca", "version", "model", "representer", "modelinfo"})
    if (h5::exists(f, single)) out.push_back({single, {}});
  return out;
}

}  // namespace

void AtlasWriter::commit() {
  if (!has_changes()) return;
  fault_point("staged");
  std::vector<char> record;
  bool statismo = false;
  try {
    std::vector<journal::Entry> entries;
    std::vector<char> image;
    if (impl_->work.valid()) {
      entries = staged_entries(impl_->work_ctx, impl_->work);
      if (!entries.empty()) image = file_image(impl_->work_ctx, impl_->work);
    }
    std::string dist;
    if (impl_->distances) {
      const journal::DistanceDelta d = distance_delta(impl_->committed->distances(), *impl_->distances);
      if (d.reset || d.has_ids || d.has_stamp || !d.entries.empty()) dist = journal::encode_distances(d);
    }
    if (entries.empty() && dist.empty()) {  // nothing differs from the committed state
      impl_->discard();
      return;
    }
    for (const auto& e : entries) statismo = statismo || e.path == "model";
    const auto& recs = impl_->committed->scan().records;
    record = journal::encode(recs.empty() ? 1 : recs.back().seq + 1, utc_now(), entries, image, dist);
  } catch (const AtlasWriteError&) {
    impl_->discard();
    throw;
  } catch (const Error& e) {
    impl_->discard();
    throw AtlasWriteError(impl_->path, std::string("cannot commit (") + e.what() + "); the atlas is unchanged");
  }
  fault_point("flushed");
  impl_->discard();
  append_record(record);
  impl_->reopen();
  fault_point("committed");
  // the journal is folded into the HDF5 image when it outgrows it (so that, amortised, every
  // byte is copied a bounded number of times), and at once for a PCA model, whose statismo
  // layout is for other programs, which read the HDF5 image only
  const auto& sc = impl_->committed->scan();
  const std::uint64_t journal_bytes = sc.valid_end - sc.base_end;
  std::uint64_t limit = std::uint64_t(64) << 20;
  bool always = false;  // ATLAS_JOURNAL_LIMIT=0: compact at every commit (the crash tests)
  if (const char* env = std::getenv("ATLAS_JOURNAL_LIMIT")) {
    limit = std::strtoull(env, nullptr, 10);
    always = limit == 0;
  }
  if (always || statismo || journal_bytes > std::max(limit, sc.base_end)) {
    try {
      compact();
    } catch (const Error& e) {
      // the commit itself is durable; the journal stays and is folded in by a later commit
      log::warn(std::string("atlas: ") + e.what());
    }
  }
}

void AtlasWriter::append_record(const std::vector<char>& record) {
  const std::uint64_t at = impl_->committed->scan().valid_end;
  const int fd = ::open(impl_->real.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) throw AtlasWriteError(impl_->path, std::string("cannot commit: cannot open the atlas for writing: ") + storage_error(errno));
  // an interrupted commit left an incomplete record here: it was never committed
  int err = 0;
  if (impl_->committed->scan().file_size > at && ::ftruncate(fd, static_cast<off_t>(at)) != 0) err = errno;
  size_t done = 0;
  try {
    fault_point("fail_commit_write");
  } catch (const IoError&) {
    err = EIO;
  }
  const bool torn = fault_hit("torn");  // the crash tests: die with half the record written
  const size_t goal = torn ? record.size() / 2 : record.size();
  while (!err && done < goal) {
    const ssize_t n = ::pwrite(fd, record.data() + done, goal - done, static_cast<off_t>(at + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
    } else {
      done += static_cast<size_t>(n);
    }
  }
  if (torn && !err) {
    ::fdatasync(fd);
    ::kill(::getpid(), SIGKILL);
  }
  if (!err) fault_point("appended");
  if (!err && ::fdatasync(fd) != 0) err = errno;
  if (err) {
    if (::ftruncate(fd, static_cast<off_t>(at)) == 0) ::fdatasync(fd);  // what was written is not a commit
    ::close(fd);
    throw AtlasWriteError(impl_->path, std::string("cannot commit: ") + storage_error(err) +
                                           " (nothing was changed: the atlas is as it was)");
  }
  ::close(fd);
  fault_point("synced");
}

void AtlasWriter::compact() {
  if (impl_->work.valid() || impl_->distances) commit();
  const View& v = *impl_->committed;
  const auto& sc = v.scan();
  if (sc.records.empty() && sc.file_size == sc.base_end) return;
  const Ctx& c = impl_->ctx;
  std::vector<char> image;
  try {
    Id f = open_in_memory(impl_->real, sc.base_end);
    if (!f.valid()) throw AtlasWriteError(impl_->path, "cannot load the atlas into memory to compact it");
    long long next = 1;
    for (size_t i = 0; i < sc.records.size(); ++i) {
      const auto& r = sc.records[i];
      if (r.image_len == 0) continue;
      const hid_t src = v.image(i);
      for (const auto& e : r.entries) {
        h5::remove(c, f, e.path);
        const auto slash = e.path.rfind('/');
        if (slash != std::string::npos && !h5::exists(f, e.path.substr(0, slash))) h5::create_group(c, f, e.path.substr(0, slash));
        Id lcpl(H5Pcreate(H5P_LINK_CREATE));
        H5Pset_create_intermediate_group(lcpl, 1);
        if (H5Ocopy(src, e.path.c_str(), f, e.path.c_str(), H5P_DEFAULT, lcpl) < 0)
          throw AtlasWriteError(impl_->path, "cannot fold journal entry " + e.path + " into the atlas");
        if (e.path.rfind("shapes/s", 0) == 0 && e.path.size() == 14) next = std::max(next, std::atoll(e.path.c_str() + 8) + 1);
      }
    }
    if (next > 1) {
      Id shapes = h5::open_group(c, f, "shapes");
      if (h5::has_attr(shapes, "next_id")) next = std::max(next, h5::attr_int(c, shapes, "next_id", "/shapes"));
      h5::set_attr(c, shapes, "next_id", next);
    }
    for (const auto& r : sc.records)
      if (r.dist_len) {
        if (auto d = v.distances()) write_distances(c, f, *d);
        break;
      }
    touch_modified(c, f);
    image = file_image(c, f);
  } catch (const AtlasWriteError&) {
    throw;
  } catch (const Error& e) {
    throw AtlasWriteError(impl_->path, std::string("cannot compact (") + e.what() + "); the atlas is unchanged");
  }
  struct stat st {};
  const mode_t mode = ::stat(impl_->real.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0644;
  const std::string tmp = sibling(impl_->real, ".work-");
  write_image(impl_->path, tmp, image, mode, "compact the atlas");
  fault_point("compact_written");
  if (std::rename(tmp.c_str(), impl_->real.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw AtlasWriteError(impl_->path, "cannot compact (rename failed: " + err + "); the atlas is unchanged");
  }
  fault_point("compact_renamed");
  fsync_path(fs::path(impl_->real).parent_path().string(), true);
  impl_->reopen();
}

// ---- check ----------------------------------------------------------------------------------

namespace {

struct DatasetPass {
  AtlasCheck* out;
  const Ctx* c;
};

// Reads every non-string dataset in full (HDF5 verifies each chunk's checksum on the way).
herr_t visit_dataset(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto* pass = static_cast<DatasetPass*>(data);
  if (info->type != H5O_TYPE_DATASET) return 0;
  const std::string full = std::string("/") + name;
  Id ds(H5Dopen2(root, name, H5P_DEFAULT));
  if (!ds.valid()) {
    pass->out->problems.push_back(full + ": cannot open the dataset");
    return 0;
  }
  Id type(H5Dget_type(ds));
  if (H5Tget_class(type) == H5T_STRING) return 0;  // read (and checked) by the structural pass
  Id space(H5Dget_space(ds));
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  Id native(H5Tget_native_type(type, H5T_DIR_ASCEND));
  const size_t size = native.valid() ? H5Tget_size(native) : 0;
  if (n == 0) return 0;  // nothing stored, nothing to verify
  ++pass->out->datasets;
  if (h5::has_checksum(ds)) ++pass->out->checksummed;
  if (n < 0 || size == 0) {
    pass->out->problems.push_back(full + ": unreadable type or shape");
    return 0;
  }
  try {
    h5::check_size(*pass->c, ds, full, static_cast<unsigned long long>(n) * size);
  } catch (const IoError& e) {
    pass->out->problems.push_back(e.problem());
    return 0;
  }
  std::vector<char> buf(static_cast<size_t>(n) * size);
  if (n > 0 && H5Dread(ds, native, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    pass->out->problems.push_back(h5::read_failure(ds, full));
  return 0;
}

}  // namespace

namespace {
// Reads every dataset of a file in full, adding what fails to out.
void visit_datasets(hid_t f, const Ctx& c, AtlasCheck& out) {
  DatasetPass pass{&out, &c};
#if H5_VERSION_GE(1, 12, 0)
  H5Ovisit3(f, H5_INDEX_NAME, H5_ITER_INC, visit_dataset, &pass, H5O_INFO_BASIC);
#else
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_INC, visit_dataset, &pass);
#endif
}

std::string diagnose_image(const std::string& file, const std::vector<char>& bytes) {
  if (bytes.empty()) return "";
  Id f = open_image(file, bytes.data(), bytes.size(), false);
  if (!f.valid()) return "its HDF5 image does not open";
  AtlasCheck out;
  visit_datasets(f, Ctx{file}, out);
  return out.problems.empty() ? "" : out.problems.front();
}

bool finite(const Points& p) { return p.allFinite(); }
bool unit_rows(const Points& p, double tol) {
  return p.rows() == 0 || ((p.rowwise().norm().array() - 1.0).abs() < tol).all();
}

}  // namespace

AtlasCheck check_atlas(const std::string& path) {
  AtlasCheck out;
  const AtlasReader r(path, AtlasReader::TolerateDamage{});  // format, version and grid, or IoError
  const View v(path, true);
  const Ctx c{path};
  auto visit = [&](hid_t f) { visit_datasets(f, c, out); };
  visit(v.base());
  // the journal: every record's bytes against their hash, every dataset of its image read in full
  std::set<std::string> unreadable;  // entries of damaged records (not checked again below)
  for (size_t i = 0; i < v.scan().records.size(); ++i) {
    const auto& rec = v.scan().records[i];
    try {
      std::vector<char> image;
      std::string dist;
      v.read_record(i, image, dist);
      if (rec.dist_len) journal::decode_distances(dist);
      if (rec.image_len) visit(v.image(i));
    } catch (const std::exception& e) {
      std::string paths;
      for (const auto& en : rec.entries) {
        paths += (paths.empty() ? "/" : ", /") + en.path + "/";
        unreadable.insert(en.path);
      }
      out.problems.push_back((paths.empty() ? std::string("/distances") : paths) + ": " +
                             (dynamic_cast<const IoError*>(&e) ? static_cast<const IoError&>(e).problem() : std::string(e.what())));
    }
  }
  if (!v.scan().damage.empty()) out.problems.push_back(v.scan().damage + "; the commits after it are lost");
  else if (v.scan().file_size > v.scan().valid_end) out.torn_bytes = v.scan().file_size - v.scan().valid_end;
  const hid_t f = v.base();
  auto guard = [&](const std::string& what, auto&& fn) {
    if (unreadable.count(what.substr(1))) return;  // reported with its record
    try {
      fn();
    } catch (const IoError& e) {
      out.problems.push_back(what + ": " + e.problem());
    } catch (const Error& e) {
      out.problems.push_back(what + ": " + e.what());
    }
  };
  std::set<std::string> ids;
  for (const auto& id : r.shape_ids()) ids.insert(id);
  guard("/shapes", [&] {
    if (!h5::exists(f, "shapes")) return;
    Id g = h5::open_group(c, f, "shapes");
    for (const auto& name : h5::children(c, g, "/shapes"))
      if (!ids.count(name)) {
        ++out.incomplete_shapes;
        out.problems.push_back("/shapes/" + name + ": incomplete (its 'complete' flag is missing or 0; it is not listed)");
      }
  });
  for (const auto& id : ids) {
    ++out.shapes;
    guard("/shapes/" + id, [&] {
      const ShapeRecord s = r.shape(id);
      if (!s.mesh.V.allFinite()) throw Error("mesh/V has non-finite coordinates");
      if (!finite(s.landmark_points)) throw Error("landmarks/points has non-finite values");
      if (s.embedding && (!finite(*s.embedding) || !unit_rows(*s.embedding, 1e-6)))
        throw Error("embedding has rows that are not unit vectors");
      if (s.grid_surface && !finite(*s.grid_surface)) throw Error("grid_surface has non-finite values");
      if (!(s.scale > 0) || !std::isfinite(s.scale)) throw Error("grid_surface scale is not positive");
    });
  }
  guard("/standard_landmarks", [&] {
    if (auto lm = r.standard_landmarks()) {
      if (!unit_rows(lm->positions, 1e-6)) throw Error("positions are not unit vectors");
      const int n = static_cast<int>(lm->names.size());
      for (auto [a, b] : lm->mirror_pairs)
        if (a < 0 || b < 0 || a >= n || b >= n || a == b) throw Error("mirror_pairs has an index out of range");
    }
  });
  std::set<std::string> means;
  for (const auto& name : r.mean_names()) {
    means.insert(name);
    guard("/means/" + name, [&] {
      const MeanRecord m = r.mean(name);
      if (!finite(m.surface)) throw Error("surface has non-finite values");
      for (const auto& id : m.shape_ids)
        if (!ids.count(id)) throw Error("refers to a missing shape " + id);
      for (const auto& v : m.shooting)
        if (!finite(v)) throw Error("shooting has non-finite values");
      for (Eigen::Index i = 1; i < m.sum_squares.size(); ++i)
        if (m.sum_squares[i] > m.sum_squares[i - 1]) throw Error("sum_squares rises between iterates");
    });
  }
  for (const auto& id : r.symmetry_ids()) {
    guard("/symmetry/" + id, [&] {
      const SymmetryRecord m = r.symmetry(id);
      if (!ids.count(id)) throw Error("refers to a missing shape " + id);
      if (!finite(m.symmetrised)) throw Error("symmetrised has non-finite values");
      if (!(m.asymmetry >= 0) || !std::isfinite(m.asymmetry)) throw Error("asymmetry is not a finite non-negative number");
    });
  }
  for (const auto& name : r.query_names()) {
    guard("/queries/" + name, [&] {
      const QueryRecord q = r.query(name);
      for (const auto& id : q.nearest)
        if (!ids.count(id)) throw Error("refers to a missing shape " + id);
      if (!finite(q.surface)) throw Error("surface has non-finite values");
      for (Eigen::Index i = 0; i < q.distances.size(); ++i)
        if (!(q.distances[i] >= 0) || !std::isfinite(q.distances[i]) || (i > 0 && q.distances[i] < q.distances[i - 1]))
          throw Error("distances are not finite, non-negative and nearest first");
      if (!q.mean_distances.allFinite()) throw Error("mean_distances has non-finite values");
    });
  }
  for (const auto& [fixed, moving] : r.registration_keys()) {
    ++out.registrations;
    const std::string where = "/registrations/" + fixed + "__" + moving;
    guard(where, [&] {
      const RegistrationRecord g = r.registration(fixed, moving);
      const bool to_mean = g.fixed.rfind("mean:", 0) == 0;
      if (to_mean ? !means.count(g.fixed.substr(5)) : !ids.count(g.fixed)) throw Error("refers to a missing shape " + g.fixed);
      if (!ids.count(g.moving)) throw Error("refers to a missing shape " + g.moving);
      if (!finite(g.gamma) || !unit_rows(g.gamma, 1e-6)) throw Error("gamma has rows that are not unit vectors");
      const double orth = (g.rotation * g.rotation.transpose() - Rotation::Identity()).norm();
      if (!(orth < 1e-6) || !(std::abs(g.rotation.determinant() - 1) < 1e-6)) throw Error("rotation is not a rotation");
    });
  }
  for (const auto& [a, b] : r.geodesic_keys()) {
    ++out.geodesics;
    guard("/geodesics/" + a + "__" + b, [&] {
      const GeodesicRecord g = r.geodesic(a, b);
      if (!ids.count(g.a) || !ids.count(g.b)) throw Error("refers to a missing shape");
      if (!(g.length >= 0) || !std::isfinite(g.length)) throw Error("length is not a finite non-negative number");
      for (const auto& p : g.path)
        if (!finite(p)) throw Error("path has non-finite values");
    });
  }
  guard("/distances", [&] {
    if (auto d = r.distances()) {
      for (const auto& id : d->ids)
        if (!ids.count(id)) throw Error("refers to a missing shape " + id);
      for (Eigen::Index i = 0; i < d->d.rows(); ++i)
        for (Eigen::Index j = 0; j < d->d.cols(); ++j)
          if (d->computed(i, j) && !(d->d(i, j) >= 0 && std::isfinite(d->d(i, j))))
            throw Error("entry (" + std::to_string(i) + ", " + std::to_string(j) + ") is not a finite distance");
    }
  });
  guard("/stats/pca", [&] {
    if (auto m = r.pca_model()) {
      if (!finite(m->mean) || !m->basis.allFinite() || !m->variance.allFinite()) throw Error("non-finite values");
      if ((m->variance.array() < 0).any()) throw Error("negative variance");
    }
  });
  return out;
}

}  // namespace atlas::io
