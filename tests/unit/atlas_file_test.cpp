// The HDF5 atlas: bit-exact round trips of every stored kind, and one clear error for every kind
// of bad file.
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/file_util.h"
#include "atlas/core/sha256.h"
#include "atlas/core/version.h"
#include "atlas/mesh/mesh_check.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {
io::ShapeRecord make_shape(const sphere::Grid& g, int seed) {
  const auto shape = synth::star_shape({4, 0.2, static_cast<std::uint64_t>(seed)});
  const auto sm = synth::sample_mesh(shape, 2);
  io::ShapeRecord s;
  s.name = "star" + std::to_string(seed);
  s.label = seed % 2 ? "odd" : "even";
  s.source_path = "/data/star" + std::to_string(seed) + ".off";
  s.sha256 = sha256_hex("star" + std::to_string(seed));
  s.mesh = sm.mesh;
  s.landmark_vertices = sm.landmark_vertices;
  s.landmark_names = shape.landmark_names;
  s.landmark_points = shape.landmarks();
  s.embedding = sm.on_sphere;
  s.grid_surface = test::random_vectors(g.size(), seed);  // arbitrary bits: the round trip must keep them
  s.centroid = Vec3(0.1, -1.0 / 3.0, 1e-300);
  s.scale = std::sqrt(2.0);
  s.quality = {{"flips", 0.0}, {"log_area_p95", 0.987654321}};
  return s;
}

bool same(const Points& a, const Points& b) {
  return a.rows() == b.rows() && (a.array() == b.array()).all();
}

// Replace an int64 attribute (delete and create: HDF5 1.10 fails to rewrite an attribute in place in
// version 2 object headers, "can't locate open attribute").
void set_int_attr(hid_t f, const char* object, const char* name, long long value) {
  const hid_t o = H5Oopen(f, object, H5P_DEFAULT);
  REQUIRE(o >= 0);
  H5Adelete(o, name);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(o, name, H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  REQUIRE(H5Awrite(a, H5T_NATIVE_LLONG, &value) >= 0);
  H5Aclose(a);
  H5Sclose(sp);
  H5Oclose(o);
}

void corrupt_with_hdf5(const std::string& path, const std::function<void(hid_t)>& edit) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  edit(f);
  H5Fclose(f);
}
}  // namespace

TEST_CASE("SHA-256 matches the FIPS 180-4 test vectors", "[atlas_io]") {
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(sha256_hex(std::string(1000000, 'a')) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("names need not be unique: find_names lists them all, resolve_shape refuses an ambiguous one", "[atlas_io]") {
  const std::string path = test::output_dir("atlas_names") + "/a.h5";
  const sphere::Grid g(8, 16);
  io::AtlasWriter::create(path, g, true);
  {
    io::AtlasWriter w(path);
    io::ShapeRecord a = make_shape(g, 1), b = make_shape(g, 2), c = make_shape(g, 3);
    a.name = b.name = "twin";
    c.name = "s000001";  // a name that is another shape's id
    w.add_shape(a);
    w.add_shape(b);
    w.add_shape(c);
    w.commit();
  }
  const io::AtlasReader r(path);
  CHECK(r.find_names("twin") == std::vector<std::string>{"s000001", "s000002"});
  CHECK(r.find_names("nobody").empty());
  CHECK_THROWS_WITH(pipeline::resolve_shape(r, "twin"), Catch::Contains("the name 'twin' is ambiguous: shapes s000001, s000002"));
  CHECK(pipeline::resolve_shape(r, "s000001") == "s000001");  // the id wins over shape 3's name
  CHECK(pipeline::resolve_shape(r, "s000003") == "s000003");
}

TEST_CASE("every stored kind round-trips bit-exactly", "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_roundtrip");
  const std::string path = dir + "/a.h5";
  const sphere::Grid g(24, 48);
  io::AtlasWriter::create(path, g);
  const io::ShapeRecord s1 = make_shape(g, 1), s2 = make_shape(g, 2);
  io::RegistrationRecord reg;
  reg.fixed = "s000001";
  reg.moving = "s000002";
  reg.rotation = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  reg.gamma = test::random_vectors(g.size(), 5);
  reg.energy = Eigen::VectorXd::LinSpaced(7, 1.0, 0.1);
  reg.status = "converged";
  reg.options_json = R"({"max_degree": 10})";
  io::GeodesicRecord geo;
  geo.a = "s000001";
  geo.b = "s000002";
  geo.length = 0.123456789012345678;
  for (int t = 0; t <= 3; ++t) geo.path.push_back(test::random_vectors(g.size(), 10 + t));
  geo.shoot_a = test::random_vectors(g.size(), 20);
  geo.shoot_b = test::random_vectors(g.size(), 21);
  geo.options_json = R"({"steps": 3})";
  io::DistanceMatrix dm;
  dm.ids = {"s000001", "s000002"};
  dm.d.resize(2, 2);
  dm.d << 0, 0.5, 0.5000000000000001, 0;
  dm.computed.resize(2, 2);
  dm.computed << 1, 1, 0, 1;
  io::QueryRecord q;
  q.name = "new_star";
  q.mesh = "/data/new_star.off";
  q.landmarks = "/data/new_star.txt";
  q.label = "odd";
  q.surface = test::random_vectors(g.size(), 40);
  q.nearest = {"s000002", "s000001"};
  q.distances = Eigen::Vector2d(0.25, 1.0 / 3.0);
  q.predicted = "even";
  q.mean_classes = {"even"};
  q.mean_distances = Eigen::VectorXd::Constant(1, 0.2);
  q.nearest_mean = "even";
  q.geodesics_computed = 2;
  q.geodesics_skipped = 0;
  q.options_json = R"({"k": 2})";
  io::QueryRecord q2 = q;  // no class mean
  q2.name = "plain";
  q2.mean_classes.clear();
  q2.mean_distances.resize(0);
  q2.nearest_mean.clear();
  io::StandardLandmarks lm;
  lm.names = {"a", "b", "c", "d"};
  lm.positions = test::random_vectors(4, 30);
  lm.mirror_pairs = {{0, 1}, {2, 3}};
  {
    io::AtlasWriter w(path);
    CHECK(w.add_shape(s1) == "s000001");
    CHECK(w.add_shape(s2) == "s000002");
    w.put_registration(reg);
    w.put_geodesic(geo);
    w.put_distances(dm);
    w.set_standard_landmarks(lm);
    w.put_query(q);
    w.put_query(q2);
    io::QueryRecord bad = q;
    bad.nearest = {"s000009", "s000001"};
    CHECK_THROWS_AS(w.put_query(bad), InvalidArgument);
    w.commit();
  }
  const io::AtlasReader r(path);
  CHECK(r.grid() == g);
  REQUIRE(r.shape_ids() == std::vector<std::string>{"s000001", "s000002"});
  for (const auto& [id, s] : {std::pair{std::string("s000001"), s1}, {std::string("s000002"), s2}}) {
    const io::ShapeRecord b = r.shape(id);
    CHECK(b.name == s.name);
    CHECK(b.label == s.label);
    CHECK(b.source_path == s.source_path);
    CHECK(b.sha256 == s.sha256);
    CHECK(!b.added.empty());
    CHECK(same(b.mesh.V, s.mesh.V));
    CHECK((b.mesh.F.array() == s.mesh.F.array()).all());
    CHECK(b.landmark_vertices == s.landmark_vertices);
    CHECK(b.landmark_names == s.landmark_names);
    CHECK(same(b.landmark_points, s.landmark_points));
    REQUIRE(b.embedding);
    CHECK(same(*b.embedding, *s.embedding));
    REQUIRE(b.grid_surface);
    CHECK(same(*b.grid_surface, *s.grid_surface));
    CHECK((b.centroid.array() == s.centroid.array()).all());
    CHECK(b.scale == s.scale);
    CHECK(b.quality == s.quality);
    // the grid surface alone (what distances read) is the same numbers
    const std::optional<Points> alone = r.grid_surface(id);
    REQUIRE(alone);
    CHECK(same(*alone, *s.grid_surface));
  }
  CHECK_THROWS_WITH(r.grid_surface("s000009"), Catch::Contains("no shape 's000009'"));
  CHECK(r.find_sha256(s2.sha256) == std::optional<std::string>("s000002"));
  CHECK(r.find_name("star1") == std::optional<std::string>("s000001"));
  const auto rb = r.registration("s000001", "s000002");
  CHECK((rb.rotation.array() == reg.rotation.array()).all());
  CHECK(same(rb.gamma, reg.gamma));
  CHECK((rb.energy.array() == reg.energy.array()).all());
  CHECK(rb.status == reg.status);
  CHECK(rb.options_json == reg.options_json);
  CHECK(rb.software_version == kVersion);
  const auto gb = r.geodesic("s000001", "s000002");
  CHECK(gb.length == geo.length);
  REQUIRE(gb.path.size() == 4);
  for (int t = 0; t <= 3; ++t) CHECK(same(gb.path[t], geo.path[t]));
  CHECK(same(*gb.shoot_a, *geo.shoot_a));
  CHECK(same(*gb.shoot_b, *geo.shoot_b));
  const auto db = r.distances();
  REQUIRE(db);
  CHECK(db->ids == dm.ids);
  CHECK((db->d.array() == dm.d.array()).all());
  CHECK((db->computed.array() == dm.computed.array()).all());
  const auto lb = r.standard_landmarks();
  REQUIRE(lb);
  CHECK(lb->names == lm.names);
  CHECK(same(lb->positions, lm.positions));
  CHECK(lb->mirror_pairs == lm.mirror_pairs);
  const auto sum = r.summary();
  CHECK(sum.shapes == 2);
  CHECK(sum.classes.at("odd") == 1);
  CHECK(sum.registrations == 1);
  CHECK(sum.geodesics == 1);
  CHECK(sum.distances_computed == 3);
  CHECK(sum.landmarks == 4);
  CHECK(sum.queries == 2);
  REQUIRE(r.query_names() == std::vector<std::string>{"new_star", "plain"});
  for (const io::QueryRecord& x : {q, q2}) {
    const io::QueryRecord b = r.query(x.name);
    CHECK(b.mesh == x.mesh);
    CHECK(b.landmarks == x.landmarks);
    CHECK(b.label == x.label);
    CHECK(same(b.surface, x.surface));
    CHECK(b.nearest == x.nearest);
    CHECK((b.distances.array() == x.distances.array()).all());
    CHECK(b.predicted == x.predicted);
    CHECK(b.mean_classes == x.mean_classes);
    CHECK((b.mean_distances.array() == x.mean_distances.array()).all());
    CHECK(b.nearest_mean == x.nearest_mean);
    CHECK(b.geodesics_computed == 2);
    CHECK(b.options_json == x.options_json);
    CHECK(!b.created.empty());
  }
  CHECK_THROWS_AS(r.query("missing"), IoError);
}

TEST_CASE("the PCA model round-trips and is also laid out for statismo-style readers", "[atlas_io]") {
  const std::string path = test::output_dir("atlas_pca") + "/a.h5";
  const sphere::Grid g(12, 24);
  io::AtlasWriter::create(path, g);
  io::PcaModel m;
  m.mean = g.points();  // the unit sphere
  m.basis = Eigen::MatrixXd::Random(3 * g.size(), 4);
  m.variance = Eigen::Vector4d(4, 3, 2, 1);
  m.noise_variance = 1e-4;
  m.shape_ids = {"s000001", "s000002"};
  m.options_json = "{}";
  {
    io::AtlasWriter w(path);
    w.put_pca_model(m);
    w.commit();
  }
  const auto back = io::AtlasReader(path).pca_model();
  REQUIRE(back);
  CHECK(same(back->mean, m.mean));
  CHECK((back->basis.array() == m.basis.array()).all());
  CHECK((back->variance.array() == m.variance.array()).all());
  CHECK(back->noise_variance == m.noise_variance);
  CHECK(back->shape_ids == m.shape_ids);
  CHECK(io::AtlasReader(path).summary().pca_modes == 4);
  // statismo layout, read with plain HDF5 calls
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  auto dims_of = [&](const char* name) {
    const hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    const hid_t sp = H5Dget_space(ds);
    std::vector<hsize_t> d(H5Sget_simple_extent_ndims(sp));
    H5Sget_simple_extent_dims(sp, d.data(), nullptr);
    H5Sclose(sp);
    H5Dclose(ds);
    return d;
  };
  const hsize_t np = g.size() + 2;
  CHECK(dims_of("/model/mean") == std::vector<hsize_t>{3 * np});
  CHECK(dims_of("/model/pcaBasis") == std::vector<hsize_t>{3 * np, 4});
  CHECK(dims_of("/model/pcaVariance") == std::vector<hsize_t>{4});
  CHECK(dims_of("/representer/points") == std::vector<hsize_t>{3, np});
  const auto cd = dims_of("/representer/cells");
  REQUIRE(cd.size() == 2);
  CHECK(cd[0] == 3);
  int major = -1;
  const hid_t v = H5Dopen2(f, "/version/majorVersion", H5P_DEFAULT);
  H5Dread(v, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, &major);
  H5Dclose(v);
  CHECK(major == 0);
  // the representer is a closed, outward mesh of the mean (here the unit sphere)
  std::vector<float> pts(3 * np);
  std::vector<int> cells(3 * cd[1]);
  const hid_t pd = H5Dopen2(f, "/representer/points", H5P_DEFAULT);
  H5Dread(pd, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, pts.data());
  H5Dclose(pd);
  const hid_t cc = H5Dopen2(f, "/representer/cells", H5P_DEFAULT);
  H5Dread(cc, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, cells.data());
  H5Dclose(cc);
  H5Fclose(f);
  mesh::TriMesh rep;
  rep.V.resize(np, 3);
  for (hsize_t i = 0; i < np; ++i)
    for (int c = 0; c < 3; ++c) rep.V(i, c) = pts[c * np + i];
  rep.F.resize(cd[1], 3);
  for (hsize_t t = 0; t < cd[1]; ++t)
    for (int c = 0; c < 3; ++c) rep.F(t, c) = cells[c * cd[1] + t];
  const auto report = mesh::check_mesh(rep);
  INFO(report.reason);
  CHECK(report.verdict == mesh::Verdict::Usable);
}

TEST_CASE("uncommitted changes never reach the file, and duplicates are refused", "[atlas_io]") {
  const std::string path = test::output_dir("atlas_uncommitted") + "/a.h5";
  const sphere::Grid g(12, 24);
  io::AtlasWriter::create(path, g);
  const auto before = read_file(path);
  {
    io::AtlasWriter w(path);
    w.add_shape(make_shape(g, 1));
    CHECK(w.has_changes());
    CHECK(w.shape_ids().size() == 1);
  }  // destroyed without commit
  CHECK(read_file(path) == before);
  CHECK(io::AtlasReader(path).shape_ids().empty());
  io::AtlasWriter w(path);
  w.add_shape(make_shape(g, 1));
  CHECK_THROWS_WITH(w.add_shape(make_shape(g, 1)), Catch::Contains("already present"));
  io::ShapeRecord bad = make_shape(g, 3);
  bad.grid_surface = Points(5, 3);
  CHECK_THROWS_AS(w.add_shape(bad), InvalidArgument);
  // creating over it: refused while this writer holds it, and without overwrite when none does
  CHECK_THROWS_WITH(io::AtlasWriter::create(path, g, true), Catch::Contains("in use by process"));
}

TEST_CASE("create refuses an existing atlas unless told to overwrite it", "[atlas_io]") {
  const std::string path = test::output_dir("atlas_create_twice") + "/a.h5";
  io::AtlasWriter::create(path, sphere::Grid(12, 24));
  CHECK_THROWS_WITH(io::AtlasWriter::create(path, sphere::Grid(12, 24)), Catch::Contains("already exists"));
  io::AtlasWriter::create(path, sphere::Grid(8, 16), true);
  CHECK(io::AtlasReader(path).grid().n_theta() == 8);
}

TEST_CASE("bad atlas files give one clear error naming the file and the problem", "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_bad");
  const sphere::Grid g(12, 24);
  const std::string good = dir + "/good.h5";
  io::AtlasWriter::create(good, g);
  {
    io::AtlasWriter w(good);
    w.add_shape(make_shape(g, 1));
    w.compact();  // everything in the HDF5 image: these cases damage the HDF5 layer
  }
  auto copy = [&](const std::string& name) {
    const std::string p = dir + "/" + name;
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    return p;
  };
  SECTION("missing file") { CHECK_THROWS_WITH(io::AtlasReader(dir + "/none.h5"), Catch::Contains("no such atlas file")); }
  SECTION("random bytes") {
    std::mt19937 rng(3);
    std::string bytes(5000, '\0');
    for (auto& ch : bytes) ch = static_cast<char>(rng());
    write_file_atomic(dir + "/random.h5", bytes);
    CHECK_THROWS_WITH(io::AtlasReader(dir + "/random.h5"), Catch::Contains("random.h5") && Catch::Contains("not an HDF5 file"));
  }
  SECTION("truncated") {
    const std::string bytes = read_file(good);
    for (size_t cut : {size_t(100), bytes.size() / 3, bytes.size() / 2, bytes.size() - 100}) {
      write_file_atomic(dir + "/trunc.h5", bytes.substr(0, cut));
      INFO("cut at " << cut << " of " << bytes.size());
      try {
        io::AtlasReader r(dir + "/trunc.h5");
        for (const auto& id : r.shape_ids()) r.shape(id);
        FAIL("a truncated file was read without error");
      } catch (const IoError& e) {
        CHECK_THAT(e.what(), Catch::Contains("trunc.h5"));
      }
    }
  }
  SECTION("an HDF5 file that is not an atlas") {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const std::string p = dir + "/other.h5";
    H5Fclose(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    CHECK_THROWS_WITH(io::AtlasReader(p), Catch::Contains("other.h5") && Catch::Contains("not a ShapeAtlas file"));
  }
  SECTION("wrong format version") {
    const std::string p = copy("v9.h5");
    corrupt_with_hdf5(p, [](hid_t f) { set_int_attr(f, "/", "format_version_major", 9); });
    CHECK_THROWS_WITH(io::AtlasReader(p), Catch::Contains("v9.h5") && Catch::Contains("version 9." + std::to_string(io::kFormatMinor) + " is not supported"));
    CHECK_THROWS_WITH(io::AtlasWriter(p), Catch::Contains("version 9." + std::to_string(io::kFormatMinor)));
  }
  SECTION("missing dataset") {
    const std::string p = copy("missing.h5");
    corrupt_with_hdf5(p, [](hid_t f) { H5Ldelete(f, "shapes/s000001/mesh/V", H5P_DEFAULT); });
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"),
                      Catch::Contains("missing.h5") && Catch::Contains("missing dataset /shapes/s000001/mesh/V"));
    CHECK(io::AtlasReader(p).grid_surface("s000001"));  // the grid surface alone does not read the mesh
  }
  SECTION("a grid surface without its normalisation is damaged for the shape and for the surface alone") {
    const std::string p = copy("centroid.h5");
    corrupt_with_hdf5(p, [](hid_t f) { H5Adelete_by_name(f, "shapes/s000001/grid_surface", "centroid", H5P_DEFAULT); });
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"), Catch::Contains("centroid.h5") && Catch::Contains("centroid"));
    CHECK_THROWS_WITH(io::AtlasReader(p).grid_surface("s000001"), Catch::Contains("centroid.h5") && Catch::Contains("centroid"));
  }
  SECTION("an unparameterised shape has no grid surface") {
    const std::string p = copy("plain.h5");
    corrupt_with_hdf5(p, [](hid_t f) { H5Ldelete(f, "shapes/s000001/grid_surface", H5P_DEFAULT); });
    CHECK_FALSE(io::AtlasReader(p).grid_surface("s000001"));
    CHECK_FALSE(io::AtlasReader(p).shape("s000001").grid_surface);
  }
  SECTION("wrong shape and wrong type") {
    const std::string p = copy("shape.h5");
    corrupt_with_hdf5(p, [](hid_t f) {
      H5Ldelete(f, "shapes/s000001/mesh/F", H5P_DEFAULT);
      hsize_t d[2] = {4, 4};
      const hid_t sp = H5Screate_simple(2, d, nullptr);
      const hid_t ds = H5Dcreate2(f, "shapes/s000001/mesh/F", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dclose(ds);
      H5Ldelete(f, "shapes/s000001/landmarks/points", H5P_DEFAULT);
      const hid_t ds2 = H5Dcreate2(f, "shapes/s000001/landmarks/points", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dclose(ds2);
      H5Sclose(sp);
    });
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"),
                      Catch::Contains("/shapes/s000001/mesh/F has shape (4, 4)"));
    corrupt_with_hdf5(p, [](hid_t f) {
      H5Ldelete(f, "shapes/s000001/mesh/F", H5P_DEFAULT);
      hsize_t d[2] = {4, 3};
      const hid_t sp = H5Screate_simple(2, d, nullptr);
      const hid_t ds = H5Dcreate2(f, "shapes/s000001/mesh/F", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dclose(ds);
      H5Sclose(sp);
    });
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"), Catch::Contains("/shapes/s000001/mesh/F has the wrong type"));
  }
}

TEST_CASE("integrity: a flipped bit in stored data fails its checksum, and check_atlas finds every kind of damage",
          "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_integrity");
  const sphere::Grid g(12, 24);
  const std::string good = dir + "/good.h5";
  io::AtlasWriter::create(good, g);
  io::ShapeRecord s1 = make_shape(g, 1);
  {
    io::AtlasWriter w(good);
    w.add_shape(s1);
    w.add_shape(make_shape(g, 2));
    w.compact();  // everything in the HDF5 image: these cases damage the HDF5 layer
  }
  const io::AtlasCheck ok = io::check_atlas(good);
  CHECK(ok.ok());
  CHECK(ok.shapes == 2);
  CHECK(ok.datasets > 10);
  CHECK(ok.checksummed == ok.datasets);  // every non-empty dataset written now carries one
  auto copy = [&](const std::string& name) {
    const std::string p = dir + "/" + name;
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    return p;
  };
  SECTION("one bit of a coordinate") {
    // the landmark points are stored verbatim (too small to be compressed): find their bytes
    const std::string p = copy("flip.h5");
    std::string bytes = read_file(p);
    const double x = s1.landmark_points(0, 0);
    const size_t at = bytes.find(std::string(reinterpret_cast<const char*>(&x), sizeof x));
    REQUIRE(at != std::string::npos);
    bytes[at + 3] ^= 0x10;
    write_file_atomic(p, bytes);
    // the landmark points are mesh vertices: whichever dataset holds the first copy is damaged
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"),
                      Catch::Contains("/shapes/s000001/") && Catch::Contains("fails its checksum"));
    const io::AtlasCheck c = io::check_atlas(p);
    CHECK_FALSE(c.ok());
    CHECK_THAT(c.problems.front(), Catch::Contains("/shapes/s000001/") && Catch::Contains("fails its checksum"));
  }
  SECTION("an incomplete shape is not listed, and check reports it") {
    const std::string p = copy("incomplete.h5");
    corrupt_with_hdf5(p, [](hid_t f) { set_int_attr(f, "shapes/s000002", "complete", 0); });
    CHECK(io::AtlasReader(p).shape_ids() == std::vector<std::string>{"s000001"});
    const io::AtlasCheck c = io::check_atlas(p);
    CHECK(c.incomplete_shapes == 1);
    REQUIRE(!c.problems.empty());
    CHECK_THAT(c.problems.front(), Catch::Contains("/shapes/s000002: incomplete"));
  }
  SECTION("a damaged next_id never hands out an id that is taken") {
    const std::string p = copy("next_id.h5");
    corrupt_with_hdf5(p, [](hid_t f) { set_int_attr(f, "shapes", "next_id", 1); });
    io::AtlasWriter w(p);
    CHECK(w.add_shape(make_shape(g, 3)) == "s000003");
    w.commit();
    const io::AtlasReader r(p);
    CHECK(r.shape("s000001").name == "star1");  // untouched
    CHECK(r.shape("s000003").name == "star3");
  }
  SECTION("a face index out of range and a deleted dataset") {
    const std::string p = copy("index.h5");
    corrupt_with_hdf5(p, [](hid_t f) { H5Ldelete(f, "shapes/s000002/mesh/F", H5P_DEFAULT); });
    const io::AtlasCheck c = io::check_atlas(p);
    REQUIRE(c.problems.size() == 1);
    CHECK_THAT(c.problems.front(), Catch::Contains("/shapes/s000002") && Catch::Contains("missing dataset"));
  }
}

TEST_CASE("writers resolve symbolic links and create() takes the writer lock", "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_links");
  const sphere::Grid g(12, 24);
  const std::string real = dir + "/real.h5";
  io::AtlasWriter::create(real, g);
  fs::create_symlink("real.h5", dir + "/link.h5");
  {
    io::AtlasWriter w(dir + "/link.h5");
    w.add_shape(make_shape(g, 1));
    w.commit();
  }
  CHECK(fs::is_symlink(dir + "/link.h5"));
  CHECK(io::AtlasReader(real).shape_ids().size() == 1);
  io::AtlasWriter holder(real);
  CHECK_THROWS_AS(io::AtlasWriter(dir + "/link.h5"), io::AtlasBusy);
  CHECK_THROWS_AS(io::AtlasWriter::create(dir + "/link.h5", g, true), io::AtlasBusy);
}

TEST_CASE("a writer works while a reader of the same process holds the atlas open", "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_reader_open");
  const sphere::Grid g(12, 24);
  const std::string p = dir + "/a.h5";
  io::AtlasWriter::create(p, g);
  const io::AtlasReader reader(p);  // e.g. a caller that listed the shapes first
  {
    io::AtlasWriter w(p);
    w.add_shape(make_shape(g, 1));
    w.commit();
  }
  CHECK(reader.shape_ids().empty());  // the reader keeps its commit
  CHECK(io::AtlasReader(p).shape_ids().size() == 1);
}

namespace {
std::uintmax_t size_of(const std::string& p) { return fs::file_size(p); }

// every kind the reader returns, compared bit for bit
void check_same_state(const io::AtlasReader& a, const io::AtlasReader& b) {
  REQUIRE(a.shape_ids() == b.shape_ids());
  for (const auto& id : a.shape_ids()) {
    const io::ShapeRecord x = a.shape(id), y = b.shape(id);
    CHECK(x.name == y.name);
    CHECK(same(x.mesh.V, y.mesh.V));
    CHECK(same(*x.grid_surface, *y.grid_surface));
  }
  CHECK(a.registration_keys() == b.registration_keys());
  for (const auto& [f, m] : a.registration_keys()) CHECK(same(a.registration(f, m).gamma, b.registration(f, m).gamma));
  CHECK(a.geodesic_keys() == b.geodesic_keys());
  const auto da = a.distances(), db = b.distances();
  REQUIRE(da.has_value() == db.has_value());
  if (da) {
    CHECK(da->ids == db->ids);
    CHECK((da->d.array() == db->d.array()).all());
    CHECK((da->computed.array() == db->computed.array()).all());
    CHECK(da->options_json == db->options_json);
  }
  CHECK(a.mean_names() == b.mean_names());
  CHECK(a.symmetry_ids() == b.symmetry_ids());
  CHECK(a.find_sha256(sha256_hex("star2")) == b.find_sha256(sha256_hex("star2")));
}
}  // namespace

TEST_CASE("journal: a commit appends what it writes, readers apply the records, compact folds them in unchanged",
          "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_journal");
  const sphere::Grid g(12, 24);
  const std::string p = dir + "/j.h5";
  io::AtlasWriter::create(p, g, true);
  const std::uintmax_t empty = size_of(p);
  {
    io::AtlasWriter w(p);
    w.add_shape(make_shape(g, 1));
    w.commit();
    w.add_shape(make_shape(g, 2));
    w.commit();
  }
  io::DistanceMatrix dm;
  dm.ids = {"s000001", "s000002"};
  dm.d = Eigen::MatrixXd::Zero(2, 2);
  dm.computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Identity(2, 2);
  dm.options_json = "{\"x\": 1}";
  {
    io::AtlasWriter w(p);
    io::RegistrationRecord reg;
    reg.fixed = "s000001";
    reg.moving = "s000002";
    reg.gamma = test::random_vectors(g.size(), 5).rowwise().normalized();
    reg.energy = Eigen::VectorXd::LinSpaced(3, 1, 0.5);
    w.put_registration(reg);
    w.put_distances(dm);
    w.commit();
    const std::uintmax_t before = size_of(p);
    dm.d(0, 1) = dm.d(1, 0) = 0.25;
    dm.computed(0, 1) = dm.computed(1, 0) = 1;
    w.put_distances(dm);
    w.commit();
    // two changed cells: a record of a few hundred bytes, whatever the atlas holds
    CHECK(size_of(p) - before < 400);
    w.put_distances(dm);  // nothing changed: no record at all
    w.commit();
    CHECK(size_of(p) - before < 400);
    reg.energy[2] = 0.25;  // a replaced entry: the newest record wins
    w.put_registration(reg);
    w.commit();
  }
  const io::AtlasReader r(p);
  const io::AtlasSummary s = r.summary();
  CHECK(s.journal_records == 5);
  CHECK(s.journal_bytes == size_of(p) - empty);  // the HDF5 image was not rewritten
  CHECK(s.shapes == 2);
  CHECK(s.registrations == 1);
  CHECK(r.registration("s000001", "s000002").energy[2] == 0.25);
  REQUIRE(r.distances());
  CHECK(r.distances()->d(0, 1) == 0.25);
  CHECK(r.distances()->computed.cast<int>().sum() == 4);
  CHECK(io::check_atlas(p).ok());
  const std::string copy = dir + "/compacted.h5";
  fs::copy_file(p, copy, fs::copy_options::overwrite_existing);
  {
    io::AtlasWriter w(copy);
    w.compact();
  }
  const io::AtlasReader rc(copy);
  CHECK(rc.summary().journal_records == 0);
  check_same_state(r, rc);
  CHECK(io::check_atlas(copy).ok());
  // a plain HDF5 reader sees everything after compact
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(copy.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(H5Lexists(f, "shapes/s000002", H5P_DEFAULT) > 0);
  CHECK(H5Lexists(f, "registrations/s000001__s000002", H5P_DEFAULT) > 0);
  H5Fclose(f);
  // and writing goes on after compact: ids continue
  {
    io::AtlasWriter w(copy);
    CHECK(w.add_shape(make_shape(g, 3)) == "s000003");
    w.commit();
  }
  CHECK(io::AtlasReader(copy).shape_ids().size() == 3);
}

TEST_CASE("journal: a torn final record is ignored and truncated by the next writer, damage is reported", "[atlas_io]") {
  const std::string dir = test::output_dir("atlas_journal_torn");
  const sphere::Grid g(12, 24);
  const std::string good = dir + "/good.h5";
  io::AtlasWriter::create(good, g, true);
  std::uintmax_t one = 0;
  {
    io::AtlasWriter w(good);
    w.add_shape(make_shape(g, 1));
    w.commit();
    one = size_of(good);
    w.add_shape(make_shape(g, 2));
    w.commit();
  }
  const std::string bytes = read_file(good);
  const std::string p = dir + "/torn.h5";
  // every kind of prefix of the second record: a torn header, a torn index, a torn image
  for (size_t cut : {size_t(one + 1), size_t(one + 63), size_t(one + 64), size_t(one + 100), size_t(one + (bytes.size() - one) / 2),
                     bytes.size() - 1}) {
    INFO("cut at " << cut << " of " << bytes.size());
    write_file_atomic(p, bytes.substr(0, cut));
    CHECK(io::AtlasReader(p).shape_ids() == std::vector<std::string>{"s000001"});
    CHECK(io::check_atlas(p).ok());
    // not a problem, but counted: the bytes after the first record's end
    CHECK(io::check_atlas(p).torn_bytes == cut - one);
    CHECK(io::AtlasReader(p).summary().torn_bytes == cut - one);
    {
      io::AtlasWriter w(p);
      CHECK(w.add_shape(make_shape(g, 3)) == "s000002");
      w.commit();
    }
    const io::AtlasReader r(p);
    REQUIRE(r.shape_ids() == std::vector<std::string>{"s000001", "s000002"});
    CHECK(r.shape("s000002").name == "star3");
    CHECK(io::check_atlas(p).ok());
    CHECK(io::check_atlas(p).torn_bytes == 0);  // the writer removed them
    CHECK(r.summary().torn_bytes == 0);
  }
  SECTION("a flipped bit inside a complete record is damage, named, never dropped") {
    std::string b = bytes;
    const double x = make_shape(g, 1).landmark_points(0, 0);
    const size_t at = b.find(std::string(reinterpret_cast<const char*>(&x), sizeof x));
    REQUIRE(at != std::string::npos);
    b[at + 3] ^= 0x10;
    write_file_atomic(p, b);
    CHECK_THROWS_WITH(io::AtlasReader(p).shape("s000001"),
                      Catch::Contains("/shapes/s000001/") && Catch::Contains("fails its checksum"));
    const io::AtlasCheck c = io::check_atlas(p);
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.problems.front(), Catch::Contains("/shapes/s000001/") && Catch::Contains("fails its checksum"));
    // a writer refuses the file at once (no commit lands after the damage), and leaves it as it is
    CHECK_THROWS_WITH(io::AtlasWriter(p), Catch::Contains("journal record 1") && Catch::Contains("fails its checksum"));
    CHECK(read_file(p) == b);
  }
  SECTION("a damaged record header with more bytes after it: readers and writers refuse") {
    std::string b = bytes;
    b[one + 20] ^= 0x01;  // the second record's index length
    write_file_atomic(p, b);
    CHECK_THROWS_WITH(io::AtlasReader(p), Catch::Contains("torn.h5") && Catch::Contains("damaged"));
    CHECK_THROWS_WITH(io::AtlasWriter(p), Catch::Contains("damaged"));
    const io::AtlasCheck c = io::check_atlas(p);
    REQUIRE_FALSE(c.ok());
    CHECK(c.shapes == 1);  // the commits before the damage are still read and checked
  }
}
