#pragma once
// Subcommand registration for the atlas program. Each subcommand parses its options, calls the
// library and maps exceptions to an exit status; no algorithms live here.
#include <cerrno>
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "atlas/param/parameterise_shape.h"
#include "atlas/sphere/grid.h"

namespace atlas::app {

// A command line that cannot be run as given (missing or conflicting options): exit status 2,
// like CLI11's own parse errors.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A finite number in [lo, hi]. CLI::Range lets NaN through (every comparison with NaN is false).
inline CLI::Validator finite_range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || end != s.c_str() + s.size()) return "'" + s + "' is not a number";
        if (!std::isfinite(v)) return "'" + s + "' is not a finite number";
        if (v < lo || v > hi) return "value " + s + " not in range [" + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]";
        return "";
      },
      "FINITE in [" + CLI::detail::to_string(lo) + " - " + CLI::detail::to_string(hi) + "]");
}

// A whole number in [lo, hi]: CLI11's Range says "Value abc not in range" for text as well
inline CLI::Validator int_range(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        const size_t digits = !s.empty() && (s[0] == '+' || s[0] == '-') ? 1 : 0;  // one sign at most
        if (s.size() <= digits || s.find_first_not_of("0123456789", digits) != std::string::npos)
          return "'" + s + "' is not a whole number";
        errno = 0;
        const long long v = std::strtoll(s.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi)
          return "value " + s + " not in range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        return "";
      },
      "INT in [" + std::to_string(lo) + " - " + std::to_string(hi) + "]");
}

// A comma-separated list option ("--k 1,3", also repeatable: "--k 1 --k 3"), every element
// checked by `element`; given, the list replaces out's default. CLI11's own delimiter drops empty
// elements without a word ("3,,6" would read as 3,6 and "3," as 3), so the splitting is done here
// and an empty element is a usage error (exit 2, docs/cli.md).
template <class T>
CLI::Option* add_list_option(CLI::App* sub, const std::string& name, std::vector<T>& out, const std::string& help,
                             const CLI::Validator& element = CLI::Validator()) {
  auto parse = [&out, name, element](const std::vector<std::string>& raw) {
    std::vector<T> values;
    for (const std::string& text : raw)
      for (size_t start = 0;;) {
        const size_t comma = text.find(',', start);
        std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (item.empty()) throw CLI::ValidationError(name, "an empty element in '" + text + "' (a comma-separated list)");
        if (const std::string why = element(item); !why.empty()) throw CLI::ValidationError(name, why);
        T v{};
        if (!CLI::detail::lexical_cast(item, v)) throw CLI::ConversionError(item, name);
        values.push_back(std::move(v));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    out = std::move(values);
  };
  const std::string what = element.get_description().empty() ? std::string("TEXT") : element.get_description();
  return sub->add_option_function<std::vector<std::string>>(name, parse, help)->type_name(what + ",...");
}

// A seed: decimal digits only, within 64 bits (CLI11 would wrap "-1" to 2^64 - 1 and saturate a
// number that does not fit).
inline CLI::Validator seed_value() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
          return "'" + s + "' is not a seed (a whole number from 0 to 18446744073709551615)";
        errno = 0;
        std::strtoull(s.c_str(), nullptr, 10);
        if (errno == ERANGE) return "seed " + s + " does not fit in 64 bits (at most 18446744073709551615)";
        return "";
      },
      "UINT64");
}

// An even whole number (the grid's columns: every node has its antipode on the grid).
inline CLI::Validator even_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const long long v = std::strtoll(s.c_str(), nullptr, 10);
        return v % 2 == 0 ? "" : "value " + s + " is odd (the grid needs an even number of columns)";
      },
      "EVEN");
}

// register and geodesic take two grid-surface files or an atlas: the options of one mode are
// usage errors in the other, never silently ignored
inline void check_pair_mode(bool atlas_mode, const std::string& b, const std::vector<std::string>& landmarks,
                            const std::vector<int>& grid, const std::string& fixed, const std::string& moving) {
  if (atlas_mode) {
    if (fixed.empty() || moving.empty()) throw UsageError("atlas mode needs --fixed ID and --moving ID");
    if (!b.empty()) throw UsageError("atlas mode takes the shapes by --fixed and --moving, not a second file (" + b + ")");
    if (!landmarks.empty()) throw UsageError("--landmarks is for two grid-surface files; an atlas's shapes carry their landmarks");
    if (!grid.empty()) throw UsageError("--grid is for two grid-surface files; an atlas has its grid");
    return;
  }
  if (!fixed.empty() || !moving.empty()) throw UsageError("--fixed and --moving are for an atlas (.h5); with two files, A and B are the shapes");
  if (grid.size() == 2 && (grid[1] % 2 != 0 || grid[1] < 4))
    throw UsageError("--grid N_THETA N_PHI: N_PHI must be even and at least 4 (got " + std::to_string(grid[1]) + ")");
  if (grid.size() == 2 && grid[0] > sphere::Grid::kMaxNTheta)
    throw UsageError("--grid N_THETA N_PHI: N_THETA must be at most " + std::to_string(sphere::Grid::kMaxNTheta) + " (got " +
                     std::to_string(grid[0]) + ")");
}

// The grid options shared by the commands that create grid surfaces (--n-theta, --n-phi).
inline void add_grid_options(CLI::App* sub, int& n_theta, int& n_phi) {
  sub->add_option("--n-theta", n_theta, "Grid rings")->default_val(sphere::Grid::kDefaultNTheta)->check(int_range(2, 4096));
  sub->add_option("--n-phi", n_phi, "Grid columns (even)")
      ->default_val(sphere::Grid::kDefaultNPhi)
      ->check(int_range(4, 8192))
      ->check(even_number());
}
// --max-hole for the commands that run the safe repair before using a mesh.
inline void add_max_hole_option(CLI::App* sub, int& max_hole) {
  sub->add_option("--max-hole", max_hole, "Largest hole (edges) closed by the safe repair")->default_val(100)->check(int_range(0, 1000000));
}
// --area-weight for the commands that parameterise meshes: theta of the embedding energy (2 keeps
// areas best; about 0.5 gives better correspondence between articulated poses, docs/evaluation.md).
inline void add_area_weight_option(CLI::App* sub, double& area_weight) {
  sub->add_option("--area-weight", area_weight, "Exponent of the area term against the angle term")
      ->default_val(2.0)
      ->check(finite_range(0.0, 10.0));
}

// --embedding-starts N: starts of the spherical embedding, the lowest-energy one kept
// (param::ParamOptions::embedding_starts)
inline void add_embedding_starts_option(CLI::App* sub, int& starts) {
  sub->add_option("--embedding-starts", starts,
                  "Starts of the spherical embedding (roundings of its canonical pose); the one of lowest energy is kept")
      ->default_val(param::ParamOptions{}.embedding_starts)
      ->check(int_range(1, param::EmbedOptions::kMaxStart + 1));
}

// --force for the commands that write files: without it an existing output file is an error
// (checked before any work); an atlas is never overwritten by another kind of output.
inline void add_force_option(CLI::App* sub, bool& force) {
  sub->add_flag("--force", force, "Replace existing output files (never an atlas)");
}

// A subcommand's run function returns the process exit status.
using Runner = std::function<int()>;

Runner add_validate(CLI::App& app);
Runner add_synth(CLI::App& app);
Runner add_init(CLI::App& app);
Runner add_add(CLI::App& app);
Runner add_info(CLI::App& app);
Runner add_check(CLI::App& app);
Runner add_compact(CLI::App& app);
Runner add_run(CLI::App& app);
Runner add_distances(CLI::App& app);
Runner add_classify(CLI::App& app);
Runner add_query(CLI::App& app);
Runner add_mean(CLI::App& app);
Runner add_pca(CLI::App& app);
Runner add_sample(CLI::App& app);
Runner add_export(CLI::App& app);
Runner add_register(CLI::App& app);
Runner add_geodesic(CLI::App& app);
Runner add_param(CLI::App& app);
Runner add_symmetry(CLI::App& app);
Runner add_landmarks(CLI::App& app);

}  // namespace atlas::app
