// What a commit costs as the atlas grows (issue 21): the time to commit one registration result
// into atlases of about 20 MB, 300 MB and 1 GB, and 1,000 distance results committed one batch at
// a time into a 150 MB atlas (total time and file growth); the cost of a compaction (one copy of
// the atlas, what every commit cost before the journal) for comparison.
//
//   commit_bench [--sizes 20,300,1000] [--matrix-mb 150] [--results 1000] [--dir DIR] [--reps 5]
//
// The atlases are built once in DIR (default bench_out/commit) from synthetic shapes (400,000
// random vertices each, stored compressed) and reused by later runs.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"

using namespace atlas;
namespace fs = std::filesystem;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double mib(std::uintmax_t b) { return static_cast<double>(b) / 1048576.0; }

io::ShapeRecord big_shape(const sphere::Grid& g, int seed) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  std::normal_distribution<double> n01;
  io::ShapeRecord s;
  s.name = "big" + std::to_string(seed);
  s.label = "bench";
  s.sha256 = "bench-" + std::to_string(seed);
  s.mesh.V.resize(400000, 3);
  for (Eigen::Index i = 0; i < s.mesh.V.size(); ++i) s.mesh.V.data()[i] = n01(rng);
  s.mesh.F.resize(0, 3);
  s.landmark_vertices = {0, 1, 2, 3};
  s.landmark_names = {"a", "b", "c", "d"};
  s.landmark_points = s.mesh.V.topRows(4);
  Points f(g.size(), 3);
  for (Eigen::Index i = 0; i < f.size(); ++i) f.data()[i] = n01(rng);
  s.grid_surface = f;
  return s;
}

// an atlas of at least `mb` MiB, everything in its HDF5 image
std::string atlas_of(const std::string& dir, int mb, const sphere::Grid& g) {
  const std::string p = dir + "/atlas_" + std::to_string(mb) + "mb.h5";
  std::error_code ec;
  if (fs::exists(p, ec) && fs::file_size(p) >= static_cast<std::uintmax_t>(mb) * 1048576u &&
      io::AtlasReader(p).summary().journal_records == 0)
    return p;
  io::AtlasWriter::create(p, g, true);
  io::AtlasWriter w(p);
  int seed = 1;
  while (fs::file_size(p) < static_cast<std::uintmax_t>(mb) * 1048576u) {
    w.add_shape(big_shape(g, seed++));
    w.commit();
  }
  w.compact();
  return p;
}

io::RegistrationRecord registration(const sphere::Grid& g, const std::string& a, const std::string& b, int seed) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  std::normal_distribution<double> n01;
  io::RegistrationRecord r;
  r.fixed = a;
  r.moving = b;
  r.gamma.resize(g.size(), 3);
  for (Eigen::Index i = 0; i < r.gamma.size(); ++i) r.gamma.data()[i] = n01(rng);
  r.gamma.rowwise().normalize();
  r.energy = Eigen::VectorXd::LinSpaced(20, 1.0, 0.1);
  r.status = "converged";
  r.options_json = "{}";
  return r;
}

std::vector<int> parse_list(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, ',')) out.push_back(std::stoi(x));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {20, 300, 1000};
  int matrix_mb = 150, results = 1000, reps = 5;
  std::string dir = "bench_out/commit";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--sizes") sizes = parse_list(v);
    else if (k == "--matrix-mb") matrix_mb = std::stoi(v);
    else if (k == "--results") results = std::stoi(v);
    else if (k == "--reps") reps = std::stoi(v);
    else if (k == "--dir") dir = v;
    else {
      std::cerr << "unknown option " << k << "\n";
      return 2;
    }
  }
  fs::create_directories(dir);
  const sphere::Grid g(72, 144);
  std::printf("commit cost against atlas size (grid 72 x 144; one registration = %.0f KiB of gamma)\n",
              g.size() * 24 / 1024.0);
  std::printf("%10s %8s %14s %14s %14s\n", "atlas MiB", "shapes", "commit min s", "commit med s", "compact s");
  std::vector<std::string> paths;
  std::vector<std::vector<std::string>> shape_ids;
  for (int mb : sizes) {
    paths.push_back(atlas_of(dir, mb, g));
    shape_ids.push_back(io::AtlasReader(paths.back()).shape_ids());
  }
  // rounds of one commit into each atlas in turn, so that every size sees the same conditions
  // (an fsync's cost depends on what else the file system is writing); round 0 is a warm-up
  std::vector<std::vector<double>> t(sizes.size());
  for (int r = 0; r <= reps; ++r)
    for (size_t k = 0; k < sizes.size(); ++k) {
      const double t0 = now();
      io::AtlasWriter w(paths[k]);
      w.put_registration(registration(g, shape_ids[k][0], shape_ids[k][1], r));
      w.commit();
      if (r > 0) t[k].push_back(now() - t0);
    }
  for (size_t k = 0; k < sizes.size(); ++k) {
    std::sort(t[k].begin(), t[k].end());
    const std::uintmax_t size = fs::file_size(paths[k]);
    const double c0 = now();
    {
      io::AtlasWriter w(paths[k]);
      w.compact();  // also leaves the atlas as it was built, for the next run
    }
    const double compact = now() - c0;
    std::printf("%10.1f %8zu %14.4f %14.4f %14.3f\n", mib(size), shape_ids[k].size(), t[k].front(), t[k][t[k].size() / 2], compact);
  }
  // a distance run: `results` pairs, committed one batch at a time
  const std::string p = atlas_of(dir, matrix_mb, g);
  const auto shapes = io::AtlasReader(p).shape_ids();
  int n = 2;
  while (n * (n - 1) / 2 < results) ++n;
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) ids.push_back(shapes[static_cast<size_t>(i) % shapes.size()] + "_" + std::to_string(i));
  std::printf("\n%d distance results into a %.0f MiB atlas (%d x %d matrix), one commit per batch\n", results,
              mib(fs::file_size(p)), n, n);
  std::printf("%8s %10s %12s %14s %16s\n", "batch", "commits", "total s", "per commit ms", "growth KiB");
  for (int batch : {1, 10}) {
    const std::string run = dir + "/distances.h5";
    fs::copy_file(p, run, fs::copy_options::overwrite_existing);
    const std::uintmax_t before = fs::file_size(run);
    io::DistanceMatrix m;
    m.ids = ids;
    m.d = Eigen::MatrixXd::Zero(n, n);
    m.computed = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>::Identity(n, n);
    m.options_json = "{\"bench\": true}";
    int done = 0, commits = 0;
    const double t0 = now();
    for (int i = 0; i < n && done < results; ++i)
      for (int j = i + 1; j < n && done < results; ++j) {
        m.d(i, j) = m.d(j, i) = 0.1 + 1e-3 * i + 1e-6 * j;
        m.computed(i, j) = m.computed(j, i) = 1;
        if (++done % batch == 0 || done == results) {
          io::AtlasWriter w(run);
          w.put_distances(m);
          w.commit();
          ++commits;
        }
      }
    const double total = now() - t0;
    const auto back = io::AtlasReader(run).distances();
    const long long stored = back ? (back->computed.cast<long long>().sum() - n) / 2 : 0;
    std::printf("%8d %10d %12.2f %14.2f %16.1f   (%lld results read back)\n", batch, commits, total, 1000 * total / commits,
                (fs::file_size(run) - before) / 1024.0, stored);
    fs::remove(run);
  }
  return 0;
}
