#include "atlas/sphere/grid_io.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"

namespace atlas::sphere {

GridSurface read_grid_surface(const std::string& path) {
  const std::string text = read_file(path);
  if (text.empty()) throw IoError(path, "empty file");
  std::istringstream in(text);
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
      if (!(hs >> nt >> np) || nt < 2 || np < 4 || np % 2)
        throw IoError(path, "line " + std::to_string(number) +
                                ": expected 'n_theta n_phi' with n_theta >= 2 and an even n_phi >= 4");
      vals.reserve(static_cast<size_t>(nt) * np * 3);
      continue;
    }
    double x;
    int count = 0;
    std::string tok;
    while (ls >> tok) {
      const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
        throw IoError(path, "line " + std::to_string(number) + ": '" + tok + "' is not a number");
      if (!std::isfinite(x)) throw IoError(path, "line " + std::to_string(number) + ": non-finite value");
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
  GridSurface s{Grid(nt, np), Points(nt * np, 3)};
  for (int k = 0; k < nt * np; ++k)
    for (int c = 0; c < 3; ++c) s.f(k, c) = vals[3 * static_cast<size_t>(k) + c];
  return s;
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
