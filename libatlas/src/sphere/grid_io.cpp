#include "atlas/sphere/grid_io.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/sphere/s2.h"
#include <numbers>

namespace atlas::sphere {

namespace {
// |coordinate| above this overflows squared lengths and areas (areas multiply two, their norms four: 1e30^4 is still finite)
constexpr double kMaxCoordinate = 1e30;

struct RawGrid {
  int a = -1, b = -1;
  std::vector<double> vals;
};

RawGrid read_raw(const std::string& path) {
  const std::string text = read_file(path);
  if (text.empty()) throw IoError(path, "empty file");
  std::istringstream in(text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? text.substr(3) : text);  // skip a UTF-8 BOM
  std::string line;
  int number = 0;
  int nt = -1, np = -1;
  std::vector<double> vals;
  while (std::getline(in, line)) {
    ++number;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    if (nt < 0) {
      std::string a;
      if (!(ls >> a)) continue;
      std::istringstream hs(line);
      if (!(hs >> nt >> np) || nt < 2 || np < 3 || nt > 100000 || np > 100000)
        throw IoError(path, "line " + std::to_string(number) + ": expected a grid size 'n_theta n_phi'");
      if (std::string extra; hs >> extra)
        throw IoError(path, "line " + std::to_string(number) + ": expected a grid size 'n_theta n_phi', found '" + extra +
                                "' after it");
      // the size is untrusted: every value takes at least 2 bytes ("0 "), so a declared size the
      // text cannot hold is an error before anything is allocated
      const unsigned long long declared = static_cast<unsigned long long>(nt) * np;
      if (declared * 3 * 2 > text.size() + 1)
        throw IoError(path, "line " + std::to_string(number) + ": the header declares " + std::to_string(nt) + " x " +
                                std::to_string(np) + " = " + std::to_string(declared) + " points, more than the " +
                                std::to_string(text.size()) + "-byte file can hold (truncated or wrong header)");
      vals.reserve(static_cast<size_t>(declared) * 3);
      continue;
    }
    double x;
    int count = 0;
    std::string tok;
    while (ls >> tok) {
      const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
        throw IoError(path, "line " + std::to_string(number) + ": '" + tok + "' is not a number");
      if (!std::isfinite(x)) throw IoError(path, "line " + std::to_string(number) + ": non-finite value '" + tok + "'");
      if (std::abs(x) > kMaxCoordinate)
        throw IoError(path, "line " + std::to_string(number) + ": value " + tok + " is too large (|x| > 1e30 overflows areas)");
      vals.push_back(x);
      ++count;
    }
    if (count != 0 && count != 3)
      throw IoError(path, "line " + std::to_string(number) + ": expected 3 values, found " + std::to_string(count));
  }
  if (nt < 0) throw IoError(path, "no 'n_theta n_phi' header line");
  const size_t want = static_cast<size_t>(nt) * np * 3;
  if (vals.size() != want)
    throw IoError(path, "expected " + std::to_string(want / 3) + " points for a " + std::to_string(nt) + " x " +
                            std::to_string(np) + " grid, found " + std::to_string(vals.size() / 3));
  return {nt, np, std::move(vals)};
}
}  // namespace

GridSurface read_grid_surface(const std::string& path) {
  RawGrid r = read_raw(path);
  if (r.b % 2 || r.b < 4)
    throw IoError(path, "grid " + std::to_string(r.a) + " x " + std::to_string(r.b) +
                            ": n_phi must be even and >= 4 for a ShapeAtlas grid surface");
  GridSurface s{Grid(r.a, r.b), Points(static_cast<Eigen::Index>(r.a) * r.b, 3)};
  for (int k = 0; k < r.a * r.b; ++k)
    for (int c = 0; c < 3; ++c) s.f(k, c) = r.vals[3 * static_cast<size_t>(k) + c];
  return s;
}

Vec3 PoleGrid::direction(int k) const {
  ATLAS_REQUIRE(k >= 0 && k < n_polar * n_azimuth, "PoleGrid::direction: sample index out of range");
  const int i = k / n_azimuth, j = k % n_azimuth;
  return from_spherical(std::numbers::pi * i / (n_polar - 1), 2 * std::numbers::pi * j / (n_azimuth - 1));
}

PoleGrid read_pole_grid(const std::string& path) {
  RawGrid r = read_raw(path);
  if (r.b % 2 == 0 || r.a < 3)
    throw IoError(path, "grid " + std::to_string(r.a) + " x " + std::to_string(r.b) +
                            ": a pole-including grid has an odd azimuth count (repeated seam column)");
  PoleGrid pg;
  pg.n_polar = r.a;
  pg.n_azimuth = r.b;
  pg.f.resize(r.a * r.b, 3);
  for (int k = 0; k < r.a * r.b; ++k)
    for (int c = 0; c < 3; ++c) pg.f(k, c) = r.vals[3 * static_cast<size_t>(k) + c];
  return pg;
}

Points resample_pole_grid(const PoleGrid& pg, const Grid& grid) {
  const int na = pg.n_azimuth, cols = na - 1;
  const double dt = std::numbers::pi / (pg.n_polar - 1), dp = 2 * std::numbers::pi / cols;
  Points out(grid.size(), 3);
  for (int k = 0; k < grid.size(); ++k) {
    double theta, phi;
    to_spherical(grid.points().row(k).transpose(), theta, phi);
    const double t = theta / dt, u = phi / dp;
    const int i0 = std::min(static_cast<int>(t), pg.n_polar - 2);
    int j0 = std::min(static_cast<int>(u), cols - 1);
    const double a = t - i0, b = u - j0;
    const int j1 = j0 + 1;  // column cols repeats column 0
    auto at = [&](int i, int j) { return pg.f.row(i * na + j); };
    out.row(k) = (1 - a) * ((1 - b) * at(i0, j0) + b * at(i0, j1)) + a * ((1 - b) * at(i0 + 1, j0) + b * at(i0 + 1, j1));
  }
  return out;
}

GridSurface read_any_grid_surface(const std::string& path, const Grid& target) {
  RawGrid r = read_raw(path);
  if (r.b % 2 == 0) return read_grid_surface(path);
  return {target, resample_pole_grid(read_pole_grid(path), target)};
}

void write_grid_surface(const std::string& path, const Grid& grid, const Points& f, const std::string& comment) {
  ATLAS_REQUIRE(f.rows() == grid.size(), "write_grid_surface: surface does not match the grid");
  std::string s = "# ShapeAtlas grid surface: n_theta n_phi, then x y z per node (k = i * n_phi + j)\n";
  if (!comment.empty()) s += "# " + comment + "\n";
  s += std::to_string(grid.n_theta()) + " " + std::to_string(grid.n_phi()) + "\n";
  char buf[96];
  for (Eigen::Index k = 0; k < f.rows(); ++k) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", f(k, 0), f(k, 1), f(k, 2));
    s += buf;
  }
  write_file_atomic(path, s);
}

}  // namespace atlas::sphere
