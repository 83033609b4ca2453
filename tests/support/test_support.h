#pragma once
// Shared helpers for the tests: data locations, temporary folders, matrix comparison.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/threads.h"
#include "atlas/core/types.h"

namespace atlas::test {

/// The real-data folder: $ATLAS_DATA_DIR when set (a folder that does not exist means "no data":
/// the data tests then skip), else ../shared/data beside the repository; "" if absent.
inline std::string shared_data_dir() {
  if (const char* env = std::getenv("ATLAS_DATA_DIR"); env && *env) return std::filesystem::is_directory(env) ? env : "";
  if (std::filesystem::is_directory(ATLAS_TEST_SHARED_DATA)) return ATLAS_TEST_SHARED_DATA;
  return "";
}

/// Skip the current test with a visible message when the real data are absent.
#define ATLAS_REQUIRE_DATA(dir)                                                                   \
  const std::string dir = ::atlas::test::shared_data_dir();                                       \
  if (dir.empty()) {                                                                              \
    WARN("SKIPPED: real data not found (set ATLAS_DATA_DIR or provide ../shared/data)");          \
    return;                                                                                       \
  }

inline std::string source_dir() { return ATLAS_TEST_SOURCE_DIR; }

/// A fresh folder under the build tree for this test's outputs.
inline std::string output_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(ATLAS_TEST_OUTPUT_DIR) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// n seeded standard-normal 3-vectors (mt19937_64, std::normal_distribution), one per row.
inline Points random_vectors(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd;
  Points p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) = Vec3(nd(rng), nd(rng), nd(rng));
  return p;
}

/// The same directions normalised: n seeded points uniform on S^2.
inline Points random_unit_points(int n, unsigned seed) {
  Points p = random_vectors(n, seed);
  for (int i = 0; i < n; ++i) p.row(i).normalize();
  return p;
}

/// fn() run with exactly `threads` OpenMP threads (the thread budget off, whatever the load), the
/// caller's settings restored after: for the tests that results are bitwise the same on 1 and 2.
template <class F>
auto with_threads(int threads, F&& fn) {
  const int before = omp_get_max_threads();
  atlas::set_adaptive_threads(false);
  omp_set_num_threads(threads);
  struct Restore {
    int n;
    ~Restore() {
      omp_set_num_threads(n);
      atlas::set_adaptive_threads(true);
    }
  } restore{before};
  return fn();
}

inline double max_abs_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace atlas::test
