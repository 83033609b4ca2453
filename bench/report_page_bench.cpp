// How fast the report's interactive pages open: the pages of a 20-shape study on the default grid
// (72 x 144) written by report::InteractiveWriter (the distance matrix with every shape's surface,
// 3 means side by side, a mode with its 13 frames over -3..+3 sd, a geodesic of 11 surfaces, a
// symmetry result), each opened ROUNDS times in headless Chromium (SwiftShader WebGL, as in the
// browser test). Reported: the time from navigation start to the first frame (the page's own
// performance.now(), real time) and the browser's whole run (start-up and exit included), min and
// median, and the page's size on disk. The surfaces are smooth synthetic shapes: the pages' cost
// depends on the grid and the number of surfaces, not on what they look like.
// With --report DIR, the pages of an existing report instead (DIR/interactive/*.html, e.g. the
// demo's out/demo/study/report), each also checked as the browser test does: drawn, no error,
// screenshot not blank; exit status 1 when one fails.
// Usage: report_page_bench [--rounds N] [--out DIR] [--report DIR]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "atlas/report/interactive.h"
#include "atlas/sphere/grid.h"
#include "headless_browser.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

Points shape(const sphere::Grid& g, double a, double b, double bump) {
  Points f = g.points();
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    const double s = 1 + bump * std::sin(3 * f(i, 0)) * std::cos(2 * f(i, 1));
    f(i, 0) *= a * s;
    f(i, 1) *= b * s;
    f(i, 2) *= s / (a * b);
  }
  return f;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::uintmax_t page_bytes(const std::string& dir, const std::string& page) {
  // the page, the viewer, the grid and its own data file(s)
  std::uintmax_t n = fs::file_size(dir + "/" + page) + fs::file_size(dir + "/viewer/three.min.js") +
                     fs::file_size(dir + "/viewer/viewer.js") + fs::file_size(dir + "/data/grid.js");
  const std::string stem = fs::path(page).stem().string();
  if (fs::exists(dir + "/data/" + stem + ".js")) n += fs::file_size(dir + "/data/" + stem + ".js");
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 5;
  std::string out = "report_page_bench", existing;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rounds") rounds = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--out") out = argv[i + 1];
    else if (a == "--report") existing = argv[i + 1];
  }
  const std::string chromium = test::find_chromium();
  if (chromium.empty()) {
    std::fprintf(stderr, "report_page_bench: no Chromium found (install Debian's chromium or set ATLAS_CHROMIUM)\n");
    return 1;
  }
  if (!existing.empty()) {
    std::vector<std::string> pages;
    for (const auto& e : fs::directory_iterator(existing + "/interactive"))
      if (e.path().extension() == ".html") pages.push_back(e.path().filename().string());
    std::sort(pages.begin(), pages.end());
    std::printf("%zu pages of %s, %d rounds each (headless Chromium, SwiftShader)\n", pages.size(), existing.c_str(), rounds);
    std::printf("%-44s %9s %14s %14s %10s %8s\n", "page", "KiB", "frame min ms", "frame med ms", "run min s", "colours");
    fs::create_directories(out);
    int bad = 0;
    for (const auto& p : pages) {
      std::vector<double> ms, s;
      int colours = 0;
      for (int r = 0; r < rounds; ++r) {
        const test::PageCheck c = test::open_page(chromium, existing + "/interactive/" + p, out + "/profile",
                                                  {"", r == 0 ? out + "/shot.png" : "", r == 0 ? 8000 : 0});
        if (!c.loaded || c.frames < 1 || c.errors != 0 || !c.console_errors.empty() || (r == 0 && !c.shot_ok)) {
          std::printf("%-44s FAILED: frames %d, errors %d: %s %s\n", p.c_str(), c.frames, c.errors, c.status_text.c_str(),
                      c.console_errors.c_str());
          ++bad;
          break;
        }
        if (r == 0) {
          colours = test::distinct_colours(c.shot);
          continue;  // the first run (virtual time) checks; the others time
        }
        ms.push_back(c.ms);
        s.push_back(c.seconds);
      }
      if (ms.empty()) continue;
      std::printf("%-44s %9.0f %14.0f %14.0f %10.2f %8d\n", p.c_str(), page_bytes(existing + "/interactive", p) / 1024.0,
                  *std::min_element(ms.begin(), ms.end()), median(ms), *std::min_element(s.begin(), s.end()), colours);
      if (colours <= 200) ++bad;
    }
    return bad ? 1 : 0;
  }
  const sphere::Grid g(72, 144);
  const int n = 20;
  std::vector<Points> shapes;
  for (int i = 0; i < n; ++i) shapes.push_back(shape(g, 1 + 0.03 * i, 1 - 0.01 * i, 0.05 * (i % 4)));
  fs::remove_all(out);
  report::InteractiveWriter w(out + "/interactive", g);
  report::MatrixView m;
  m.d.resize(n, n);
  m.computed.setOnes(n, n);
  for (int i = 0; i < n; ++i) {
    m.ids.push_back("s" + std::to_string(i));
    m.names.push_back("shape" + std::to_string(i));
    m.labels.push_back(i < n / 2 ? "a" : "b");
    for (int j = 0; j < n; ++j) m.d(i, j) = (shapes[i] - shapes[j]).norm() / std::sqrt(g.size());
  }
  m.class_colours = {{"a", "#1f77b4"}, {"b", "#ff7f0e"}};
  m.surfaces = shapes;
  m.geodesic_pages[{0, n - 1}] = "geodesic.html";
  w.matrix("distances", "Distance matrix", "20 shapes.", m);
  w.side_by_side("means", "Means", "3 means.", {{shapes[0], shapes[n / 2], shapes[n - 1]}, {"a", "b", "all"}, {}});
  report::ViewSurfaces mode, geo;
  for (int k = -6; k <= 6; ++k) {
    mode.surfaces.push_back(shape(g, 1 + 0.05 * k, 1, 0.02));
    mode.params.push_back(0.5 * k);
  }
  w.sequence("mode_1", "Mode 1", "13 frames.", mode, "standard deviations", true, 0.0);
  for (int k = 0; k <= 10; ++k) {
    geo.surfaces.push_back((1 - k / 10.0) * shapes[0] + (k / 10.0) * shapes[n - 1]);
    geo.params.push_back(k / 10.0);
  }
  w.sequence("geodesic", "Geodesic", "11 surfaces.", geo, "t", true, 0.0);
  w.side_by_side("symmetry", "Symmetry", "3 surfaces.", {{shapes[1], shapes[2], shapes[3]}, {"shape", "mirror", "midpoint"}, {}});

  std::printf("pages of a %d-shape study, grid %d x %d, %d rounds each (headless Chromium, SwiftShader)\n", n, g.n_theta(),
              g.n_phi(), rounds);
  std::printf("%-16s %9s %14s %14s %14s %14s\n", "page", "KiB", "frame min ms", "frame med ms", "run min s", "run med s");
  int bad = 0;
  for (const auto& p : w.pages()) {
    std::vector<double> ms, s;
    for (int r = 0; r < rounds; ++r) {
      const test::PageCheck c = test::open_page(chromium, w.dir() + "/" + p.file, out + "/profile", {"", "", 0});
      if (!c.loaded || c.frames < 1 || c.errors != 0) {
        std::fprintf(stderr, "%s: not drawn (frames %d, errors %d: %s)\n", p.file.c_str(), c.frames, c.errors, c.status_text.c_str());
        ++bad;
        break;
      }
      ms.push_back(c.ms);
      s.push_back(c.seconds);
    }
    if (ms.empty()) continue;
    std::printf("%-16s %9.0f %14.0f %14.0f %14.2f %14.2f\n", p.file.c_str(), page_bytes(w.dir(), p.file) / 1024.0,
                *std::min_element(ms.begin(), ms.end()), median(ms), *std::min_element(s.begin(), s.end()), median(s));
  }
  return bad ? 1 : 0;
}
