// Landmark files: parsing, snapping, validation, collections.
#include "atlas/core/error.h"
#include "atlas/landmarks/landmark_set.h"
#include "atlas/synth/shapes.h"
#include "test_support.h"

using namespace atlas;
using namespace atlas::landmarks;

namespace {
const mesh::TriMesh& octa() {
  static const mesh::TriMesh m = [] {
    mesh::TriMesh o;
    o.V.resize(6, 3);
    o.V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
    o.F.resize(8, 3);
    o.F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
    return o;
  }();
  return m;
}
}  // namespace

TEST_CASE("indices and points with names, comments, CRLF", "[landmarks]") {
  const std::string text = "# header\r\n4   # nose\r\n\r\n0.9 0.1 -0.05 # left paw\r\n 2\r\n";
  const auto set = resolve_landmarks(parse_landmarks(text, "lm.txt"), octa(), "lm.txt");
  REQUIRE(set.size() == 3);
  CHECK(set.items[0].vertex == 4);
  CHECK(set.items[0].name == "nose");
  CHECK(set.items[1].vertex == 0);
  CHECK(set.items[1].snapped);
  CHECK(set.items[1].snap_distance == Approx(std::sqrt(0.01 + 0.01 + 0.0025)));
  CHECK(set.items[1].name == "left paw");
  CHECK(set.items[2].name.empty());
}

TEST_CASE("bad landmark files give one clear error naming the file and line", "[landmarks]") {
  auto resolve = [](const std::string& t) { return resolve_landmarks(parse_landmarks(t, "lm.txt"), octa(), "lm.txt"); };
  CHECK_THROWS_WITH(resolve("0\n1\n9000\n"), Catch::Contains("lm.txt") && Catch::Contains("line 3") &&
                                                 Catch::Contains("9000 out of range"));
  CHECK_THROWS_WITH(resolve("0\n1\n1\n"), Catch::Contains("already used on line 2"));
  CHECK_THROWS_WITH(resolve("0\n1\n"), Catch::Contains("at least 3"));
  CHECK_THROWS_WITH(resolve("0\n1 2\n3\n"), Catch::Contains("line 2"));
  CHECK_THROWS_WITH(resolve("0\nabc\n3\n"), Catch::Contains("not a vertex index"));
  CHECK_THROWS_WITH(resolve("0\n1\n-2\n"), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(resolve("0\n1\n1 nan 0\n"), Catch::Contains("non-finite"));
  // a point snapping onto an already used vertex is a duplicate too
  CHECK_THROWS_AS(resolve("0\n1\n0.99 0 0\n"), IoError);
}

TEST_CASE("a collection needs the same count and names", "[landmarks]") {
  auto mk = [](const std::string& t, const std::string& src) {
    return resolve_landmarks(parse_landmarks(t, src), octa(), src);
  };
  const auto a = mk("0 # a\n1 # b\n2 # c\n", "a.txt");
  const auto b = mk("3 # a\n4 # b\n5 # c\n", "b.txt");
  const auto c = mk("3 # a\n4 # x\n5 # c\n", "c.txt");
  const auto d = mk("3 # a\n4 # b\n5 # c\n0 # d\n", "d.txt");
  CHECK_NOTHROW(check_collection({a, b}));
  CHECK_THROWS_WITH(check_collection({a, c}), Catch::Contains("c.txt") && Catch::Contains("'x'"));
  CHECK_THROWS_WITH(check_collection({a, d}), Catch::Contains("d.txt") && Catch::Contains("4 landmarks"));
}

TEST_CASE("landmark files round trip", "[landmarks]") {
  const std::string dir = test::output_dir("landmarks");
  const auto set = resolve_landmarks(parse_landmarks("0 # a\n5 # b\n2 # c d\n", "x"), octa(), "x");
  write_landmarks(dir + "/l.txt", set);
  const auto back = read_landmarks(dir + "/l.txt", octa());
  CHECK(back.vertices() == set.vertices());
  CHECK(back.names() == set.names());
}

TEST_CASE("left/right pairs by name: resolved, validated, written back, compared across a collection", "[landmarks]") {
  const std::string text = "4 # head\n0 # left\npair left right\n1 # right\n5 # tail\n";
  const auto set = resolve_landmarks(parse_landmarks(text, "lm.txt"), octa(), "lm.txt");
  REQUIRE(set.mirror_pairs.size() == 1);
  CHECK(set.mirror_pairs[0] == std::pair{1, 2});
  const std::string dir = test::output_dir("landmark_pairs");
  write_landmarks(dir + "/out.txt", set);
  const auto back = read_landmarks(dir + "/out.txt", octa());
  CHECK(back.mirror_pairs == set.mirror_pairs);
  CHECK(back.names() == set.names());
  auto resolve = [](const std::string& t) { return resolve_landmarks(parse_landmarks(t, "lm.txt"), octa(), "lm.txt"); };
  CHECK_THROWS_WITH(resolve("0 # a\n1 # b\n2 # c\npair a x\n"), Catch::Contains("line 4") && Catch::Contains("'x', which is not a landmark name"));
  CHECK_THROWS_WITH(resolve("0 # a\n1 # b\n2 # c\npair a a\n"), Catch::Contains("its own mirror pair"));
  CHECK_THROWS_WITH(resolve("0 # a\n1 # b\n2 # c\npair a b\npair b c\n"), Catch::Contains("line 5") && Catch::Contains("already in a pair"));
  CHECK_THROWS_WITH(resolve("0 # a\n1 # b\n2 # c\npair a\n"), Catch::Contains("line 4") && Catch::Contains("pair NAME_A NAME_B"));
  CHECK_THROWS_WITH(resolve("0 # a\n1 # a\n2 # c\npair a c\n"), Catch::Contains("line 2: landmark name 'a' is already used on line 1"));
  // a collection needs the same pairs
  auto other = resolve("4 # head\n0 # left\n1 # right\n5 # tail\n");
  other.source = "other.txt";
  CHECK_THROWS_WITH(check_collection({set, other}), Catch::Contains("other.txt") && Catch::Contains("left/right pairs"));
}
