#pragma once
/// The report of a study: a folder with index.html (opens from disk, no server, no network) and
/// PNG figures made from what the atlas holds: the distance matrix as a heat map ordered by class,
/// a 2-D MDS embedding coloured by class, leave-one-out k-NN classification, the PCA explained
/// variance, renders of each stored mean and of the leading PCA modes at -2..+2 standard
/// deviations, stored symmetry results (shape, mirror image, symmetrised shape), stored geodesics with their
/// path as strips in correspondence colours, stored queries (their nearest shapes, k-NN class and
/// nearest class mean, in a table and rendered beside their nearest shapes), and a per-shape quality
/// table sorted worst first (report/shape_quality.h: distance to the class mean, registration
/// energy and minimum Jacobian onto it, parameterisation figures). Figures whose data are absent are left out (the page says so).
/// With `interactive`, the same results as WebGL pages (report/interactive.h) in DIR/interactive.
/// Cost: one exp map per mode frame (pipeline::mode_shapes) plus rendering (linear in pixels).
#include <string>
#include <vector>

#include "atlas/report/render.h"

namespace atlas::report {

struct ReportOptions {
  Camera camera = camera_from(-1.5707963267948966, 0.3490658503988659, 160);  ///< from -y (azimuth -90 deg), 20 deg above
  int modes = 3;               ///< leading modes rendered
  int geodesics = 4;           ///< stored geodesics with a path rendered (at most)
  int queries = 8;             ///< stored queries rendered beside their nearest shapes (at most; all are in the table)
  std::vector<int> knn = {1, 3};
  std::string title = "ShapeAtlas study";
  /// also the interactive 3-D pages (report/interactive.h) in DIR/interactive, linked from
  /// index.html: the means, each rendered mode over -3..+3 sd, each rendered geodesic, the
  /// symmetry results and the distance matrix
  bool interactive = true;
  int interactive_shapes = 400;  ///< the matrix page carries each shape's surface up to this many shapes
};

struct ReportFigure {
  std::string file;      ///< relative to the report folder
  std::string caption;
  int width = 0, height = 0;
};

struct ReportSummary {
  std::string index;                  ///< path of index.html
  std::vector<ReportFigure> figures;  ///< every PNG written
};

/// Writes the report of `atlas` into `dir` (created; existing report files are replaced).
/// @throws IoError (the atlas, or a file that cannot be written).
ReportSummary write_study_report(const std::string& atlas, const std::string& dir, const ReportOptions& opts = {});

}  // namespace atlas::report
