#pragma once
/// Interactive 3-D pages of a report: HTML pages that open from disk (file://, no server, no
/// network) and show surfaces on one sphere grid with WebGL, through the three.js bundle that is
/// compiled into the library (third_party/three, MIT licence, copied next to the pages with its
/// licence). A writer owns one folder:
///   DIR/viewer/three.min.js, DIR/viewer/three.LICENSE.txt, DIR/viewer/viewer.js   the viewer
///   DIR/data/grid.js       the grid's triangles (uint32) and points on S^2 (float32), base64
///   DIR/data/STEM.js       the surfaces of one page: positions quantised to 16 bits over their
///                          bounding box (error <= box size / 131070), base64
///   DIR/STEM.html          the page
/// Data files are scripts rather than binary files because browsers refuse to fetch files from a
/// file:// page; a 72 x 144 surface takes 83 KB. Every page shows its state in an element
/// #status (data-frames, data-errors, data-webgl, data-ms: ms to the first frame), which the
/// headless browser test reads. Colours: each grid node coloured by its point on S^2, so equal
/// colours mark corresponding points (as in the PNG strips); a checkbox switches to plain grey.
/// Cost: linear in the surfaces written. Errors: IoError naming the file that cannot be written.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/types.h"
#include "atlas/sphere/grid.h"

namespace atlas::report {

/// Surfaces for one page, each #N x 3 in the grid's node order (Grid::points()).
struct ViewSurfaces {
  std::vector<Points> surfaces;
  std::vector<std::string> labels;  ///< one caption per surface (side by side), or empty
  std::vector<double> params;       ///< one increasing slider value per surface (sequence), or empty
};

/// The distance matrix page: rows in display order (e.g. by class).
struct MatrixView {
  std::vector<std::string> ids, names, labels;  ///< one per row
  Eigen::MatrixXd d;                            ///< n x n
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> computed;  ///< n x n, 1 = d valid
  std::map<std::string, std::string> class_colours;                     ///< label -> "#rrggbb"
  std::map<std::pair<int, int>, std::string> geodesic_pages;            ///< (i, j) -> page file
  /// Each row's surface, written as data/shape_ID.js and loaded on a click (a pair without a
  /// geodesic page is shown side by side); empty = none written.
  std::vector<Points> surfaces;
};

struct InteractivePage {
  std::string file;   ///< relative to the writer's folder
  std::string title;
};

class InteractiveWriter {
 public:
  /// Creates DIR and writes the viewer and the grid. @throws IoError.
  InteractiveWriter(std::string dir, const sphere::Grid& grid, std::string back_link = "../index.html");

  /// Surfaces side by side, one viewport each, turning together (drag: rotate, wheel: zoom).
  InteractivePage side_by_side(const std::string& stem, const std::string& title, const std::string& caption,
                               const ViewSurfaces& s);
  /// One surface moving along `s.surfaces` with a slider over `s.params` (positions blended
  /// linearly between neighbours); `play` adds a play button. @throws InvalidArgument when params
  /// do not match the surfaces or do not increase.
  InteractivePage sequence(const std::string& stem, const std::string& title, const std::string& caption,
                           const ViewSurfaces& s, const std::string& slider_label, bool play, double start);
  /// The heat map of the matrix (256 colours of colour_map); a click on a cell opens the pair's
  /// geodesic page, or shows the two surfaces.
  InteractivePage matrix(const std::string& stem, const std::string& title, const std::string& caption,
                         const MatrixView& m);

  const std::vector<InteractivePage>& pages() const { return pages_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, back_;
  sphere::Grid grid_;
  std::vector<InteractivePage> pages_;
  void write_surfaces(const std::string& key, const ViewSurfaces& s) const;
  InteractivePage page(const std::string& stem, const std::string& title, const std::string& caption,
                       const std::vector<std::string>& data, const std::string& call);
};

/// `s` with < > & " as HTML entities (text and attribute values of the report pages).
std::string html_escape(const std::string& s);

/// Base64 (RFC 4648, with padding) of `n` bytes.
std::string base64(const void* bytes, std::size_t n);

}  // namespace atlas::report
