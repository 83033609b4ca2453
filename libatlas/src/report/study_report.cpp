// The study report: index.html and PNG figures from an atlas (see study_report.h).
#include "atlas/report/study_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/core/error.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/statistics_workflow.h"
#include "atlas/pipeline/symmetry_workflow.h"
#include "atlas/report/interactive.h"
#include "atlas/report/shape_quality.h"
#include "atlas/sphere/grid.h"
#include "atlas/stats/classify.h"

namespace atlas::report {
namespace fs = std::filesystem;

namespace {

std::string hex(Rgb c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

std::string fmt(double v, int digits = 4) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

mesh::TriMesh grid_mesh(const sphere::Grid& g, const Points& f) {
  mesh::TriMesh m;
  m.V = sphere::grid_mesh_vertices(g, f);
  m.F = sphere::grid_triangulation(g);
  return m;
}

void fill_disc(Image& img, double cx, double cy, double r, Rgb c) {
  for (int y = static_cast<int>(cy - r); y <= static_cast<int>(cy + r) + 1; ++y)
    for (int x = static_cast<int>(cx - r); x <= static_cast<int>(cx + r) + 1; ++x)
      if ((x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy) <= r * r) img.pixel(x, y, c);
}

// the file stem of a geodesic's figure and page
std::string geodesic_page(const std::string& a, const std::string& b) { return "geodesic_" + a + "__" + b; }

struct Writer {
  std::string dir;
  ReportSummary out;
  void save(const Image& img, const std::string& file, const std::string& caption) {
    img.write_png(dir + "/" + file);
    out.figures.push_back({file, caption, img.width(), img.height()});
  }
};

}  // namespace

ReportSummary write_study_report(const std::string& atlas, const std::string& dir, const ReportOptions& opts) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir, "cannot create the report folder: " + ec.message());
  const io::AtlasReader r(atlas);
  const sphere::Grid g = r.grid();
  Writer w{dir, {}};
  std::ostringstream body;
  std::unique_ptr<InteractiveWriter> live;  // the interactive pages, in dir/interactive
  std::optional<MatrixView> matrix_view;
  std::map<std::string, int> matrix_rows;
  if (opts.interactive) live = std::make_unique<InteractiveWriter>(dir + "/interactive", g);
  auto live_link = [&](const InteractivePage& p) {
    body << "<p class=\"live\"><a href=\"interactive/" << p.file << "\">&#9654; " << html_escape(p.title)
         << " in 3-D</a></p>\n";
  };

  // shapes ordered by class
  const std::vector<std::string> all = r.shape_ids();
  std::vector<io::ShapeRecord> shapes;
  for (const auto& id : all) shapes.push_back(r.shape(id));
  std::vector<std::string> classes;
  for (const auto& s : shapes)
    if (std::find(classes.begin(), classes.end(), s.label) == classes.end()) classes.push_back(s.label);
  std::sort(classes.begin(), classes.end());
  auto class_of = [&](const std::string& label) {
    return static_cast<int>(std::find(classes.begin(), classes.end(), label) - classes.begin());
  };
  std::map<std::string, const io::ShapeRecord*> by_id;
  for (const auto& s : shapes) by_id[s.id] = &s;
  auto display = [&](const std::string& id) {  // "name (label)": names repeat across classes
    if (!by_id.count(id)) return id;
    const io::ShapeRecord& s = *by_id[id];
    return s.label.empty() ? s.name : s.name + " (" + s.label + ")";
  };

  body << "<h2>Collection</h2><p>" << shapes.size() << " shapes in " << classes.size() << " classes, grid " << g.n_theta()
       << " &times; " << g.n_phi() << ". Class colours: ";
  for (size_t k = 0; k < classes.size(); ++k)
    body << "<span style=\"color:" << hex(class_colour(static_cast<int>(k))) << "\">&#9632; "
         << html_escape(classes[k].empty() ? "(none)" : classes[k]) << "</span> ";
  body << "</p>\n";

  // distances: heat map, MDS, classification
  body << "<h2>Distances</h2>\n";
  const auto dm = r.distances();
  std::vector<int> order;  // rows of dm in class order, parameterised shapes only
  if (dm) {
    for (size_t i = 0; i < dm->ids.size(); ++i)
      if (by_id.count(dm->ids[i])) order.push_back(static_cast<int>(i));
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return class_of(by_id[dm->ids[static_cast<size_t>(a)]]->label) < class_of(by_id[dm->ids[static_cast<size_t>(b)]]->label);
    });
  }
  const int n = static_cast<int>(order.size());
  if (n >= 2) {
    double dmax = 0;
    for (int a : order)
      for (int b : order)
        if (dm->computed(a, b)) dmax = std::max(dmax, dm->d(a, b));
    const int cell = std::clamp(480 / n, 2, 24), margin = 10;
    Image img(n * cell + 2 * margin, n * cell + 2 * margin);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const int a = order[static_cast<size_t>(i)], b = order[static_cast<size_t>(j)];
        const Rgb c = dm->computed(a, b) ? colour_map(dmax > 0 ? dm->d(a, b) / dmax : 0) : Rgb{230, 230, 230};
        img.fill_rect(margin + j * cell, margin + i * cell, margin + (j + 1) * cell, margin + (i + 1) * cell, c);
      }
    for (int i = 0; i < n; ++i) {  // class bands along the edges and class boundaries
      const Rgb c = class_colour(class_of(by_id[dm->ids[static_cast<size_t>(order[static_cast<size_t>(i)])]]->label));
      img.fill_rect(margin + i * cell, margin - 6, margin + (i + 1) * cell, margin - 2, c);
      img.fill_rect(margin - 6, margin + i * cell, margin - 2, margin + (i + 1) * cell, c);
      if (i > 0 && c != class_colour(class_of(by_id[dm->ids[static_cast<size_t>(order[static_cast<size_t>(i - 1)])]]->label))) {
        img.line(margin + i * cell, margin, margin + i * cell, margin + n * cell, {255, 255, 255});
        img.line(margin, margin + i * cell, margin + n * cell, margin + i * cell, {255, 255, 255});
      }
    }
    w.save(img, "distances.png", "Elastic distances, ordered by class (dark: near, yellow: far; grey: not computed); max " + fmt(dmax));
    body << "<figure><img src=\"distances.png\"><figcaption>" << html_escape(w.out.figures.back().caption)
         << "</figcaption></figure>\n";
    if (live) {
      matrix_view = MatrixView{};
      MatrixView& mv = *matrix_view;
      mv.d.resize(n, n);
      mv.computed.resize(n, n);
      std::map<std::string, int> row_of;
      for (int i = 0; i < n; ++i) {
        const io::ShapeRecord& s = *by_id[dm->ids[static_cast<size_t>(order[static_cast<size_t>(i)])]];
        mv.ids.push_back(s.id);
        mv.names.push_back(s.name);
        mv.labels.push_back(s.label);
        mv.class_colours[s.label] = hex(class_colour(class_of(s.label)));
        row_of[s.id] = i;
        for (int j = 0; j < n; ++j) {
          const int a = order[static_cast<size_t>(i)], b = order[static_cast<size_t>(j)];
          mv.computed(i, j) = dm->computed(a, b);
          mv.d(i, j) = dm->d(a, b);
        }
      }
      if (n <= opts.interactive_shapes) {
        bool all = true;
        for (const auto& id : mv.ids) all = all && by_id[id]->grid_surface.has_value();
        if (all)
          for (const auto& id : mv.ids) mv.surfaces.push_back(*by_id[id]->grid_surface);
      }
      matrix_rows = row_of;
      live_link({"distances.html", "Distance matrix"});  // written at the end, when the geodesic pages are known
    }
    // complete block of computed distances: MDS and leave-one-out k-NN
    bool complete = true;
    Eigen::MatrixXd D(n, n);
    std::vector<std::string> labels;
    for (int i = 0; i < n; ++i) {
      labels.push_back(by_id[dm->ids[static_cast<size_t>(order[static_cast<size_t>(i)])]]->label);
      for (int j = 0; j < n; ++j) {
        const int a = order[static_cast<size_t>(i)], b = order[static_cast<size_t>(j)];
        complete = complete && dm->computed(a, b);
        D(i, j) = dm->d(a, b);
      }
    }
    if (complete && n >= 3) {
      const Eigen::MatrixXd X = stats::classical_mds(0.5 * (D + D.transpose()), 2);
      const int size = 420, m = 30;
      Image img2(size, size);
      img2.line(m - 10, size - m + 10, size - m + 10, size - m + 10, {160, 160, 160});
      img2.line(m - 10, size - m + 10, m - 10, m - 10, {160, 160, 160});
      const Eigen::Vector2d lo = X.colwise().minCoeff().transpose(), hi = X.colwise().maxCoeff().transpose();
      const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-12});
      for (int i = 0; i < n; ++i) {
        const double x = m + (X(i, 0) - lo.x()) / span * (size - 2 * m), y = size - m - (X(i, 1) - lo.y()) / span * (size - 2 * m);
        fill_disc(img2, x, y, 6, {40, 40, 40});
        fill_disc(img2, x, y, 5, class_colour(class_of(labels[static_cast<size_t>(i)])));
      }
      w.save(img2, "mds.png", "Classical MDS of the distance matrix in 2-D, coloured by class");
      body << "<figure><img src=\"mds.png\"><figcaption>" << html_escape(w.out.figures.back().caption) << "</figcaption></figure>\n";
      if (classes.size() >= 2) {
        body << "<h3>Leave-one-out k-NN classification</h3>\n<table><tr><th>k</th><th>accuracy</th>";
        for (const auto& c : classes) body << "<th>" << html_escape(c) << "</th>";
        body << "</tr>\n";
        for (int k : opts.knn) {
          if (k >= n) continue;
          const stats::LooResult res = stats::knn_leave_one_out(0.5 * (D + D.transpose()), labels, k);
          body << "<tr><td>" << k << "</td><td>" << fmt(100 * res.accuracy, 3) << "%</td>";
          for (Eigen::Index c = 0; c < res.class_accuracy.size(); ++c) body << "<td>" << fmt(100 * res.class_accuracy[c], 3) << "%</td>";
          body << "</tr>\n";
        }
        body << "</table>\n";
      }
    } else {
      body << "<p>MDS and classification need every pair of at least 3 shapes computed.</p>\n";
    }
  } else {
    body << "<p>No distance matrix in the atlas (stage <code>distances</code>).</p>\n";
  }

  // means and PCA
  body << "<h2>Means</h2>\n";
  const auto means = r.mean_names();
  std::map<std::string, io::MeanRecord> mean_records;
  if (!means.empty()) {
    std::vector<mesh::TriMesh> meshes;
    std::string names;
    ViewSurfaces view;
    for (const auto& name : means) {
      mean_records[name] = r.mean(name);
      meshes.push_back(grid_mesh(g, mean_records[name].surface));
      names += (names.empty() ? "" : ", ") + name;
      view.surfaces.push_back(mean_records[name].surface);
      view.labels.push_back(name + " (" + std::to_string(mean_records[name].shape_ids.size()) + " shapes)");
    }
    w.save(render_strip(meshes, opts.camera), "means.png", "Karcher means, left to right: " + names);
    body << "<figure><img src=\"means.png\"><figcaption>" << html_escape(w.out.figures.back().caption) << "</figcaption></figure>\n";
    if (live) live_link(live->side_by_side("means", "Karcher means", "The stored Karcher means: " + names + ".", view));
  } else {
    body << "<p>No mean in the atlas (stage <code>mean</code>).</p>\n";
  }
  body << "<h2>Principal modes</h2>\n";
  if (const auto pca = r.pca_model()) {
    const Eigen::Index k = pca->variance.size();
    const double total = pca->variance.sum();
    const int W = 60 + 40 * static_cast<int>(k), H = 260, base = H - 30;
    Image img(std::max(W, 200), H);
    img.line(30, base, img.width() - 10, base, {120, 120, 120});
    double cum = 0, prev_y = base;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double f = total > 0 ? pca->variance[j] / total : 0;
      const int x0 = 40 + 40 * static_cast<int>(j);
      img.fill_rect(x0, base - static_cast<int>(f * (base - 20)), x0 + 28, base, {31, 119, 180});
      cum += f;
      const double y = base - cum * (base - 20);
      if (j > 0) img.line(x0 - 26, prev_y, x0 + 14, y, {214, 39, 40}, 2);
      prev_y = y;
    }
    std::string fractions;
    for (Eigen::Index j = 0; j < k; ++j) fractions += (j ? ", " : "") + fmt(100 * pca->variance[j] / std::max(total, 1e-300), 3) + "%";
    w.save(img, "pca_variance.png", "Variance of the " + std::to_string(k) + " kept modes (bars; red: cumulative) as a share of the kept total: " + fractions);
    body << "<figure><img src=\"pca_variance.png\"><figcaption>" << html_escape(w.out.figures.back().caption)
         << " (model at mean '" << html_escape(pca->mean_name) << "')</figcaption></figure>\n";
    // the slider's frames: -3..+3 sd in steps of 0.5; the PNG strip shows -2, -1, 0, +1, +2 of them
    std::vector<double> ts;
    for (int i = -6; i <= 6; ++i) ts.push_back(0.5 * i);
    for (int j = 0; j < std::min<int>(opts.modes, static_cast<int>(k)); ++j) {
      const std::vector<Points> frames = pipeline::mode_shapes(atlas, j, live ? ts : std::vector<double>{-2, -1, 0, 1, 2});
      std::vector<mesh::TriMesh> meshes;
      for (size_t i = 0; i < frames.size(); ++i)
        if (!live || (std::abs(ts[i]) <= 2 && ts[i] == std::round(ts[i]))) meshes.push_back(grid_mesh(g, frames[i]));  // t = -2..2
      const std::string file = "mode_" + std::to_string(j + 1) + ".png";
      w.save(render_strip(meshes, opts.camera), file, "Mode " + std::to_string(j + 1) + " at -2, -1, 0, +1, +2 standard deviations");
      body << "<figure><img src=\"" << file << "\"><figcaption>" << html_escape(w.out.figures.back().caption) << "</figcaption></figure>\n";
      if (live)
        live_link(live->sequence("mode_" + std::to_string(j + 1), "Mode " + std::to_string(j + 1),
                                 "exp_mu(t sqrt(lambda) e) along mode " + std::to_string(j + 1) + " of the model at mean '" +
                                     pca->mean_name + "', t from -3 to +3 standard deviations (" +
                                     fmt(100 * pca->variance[j] / std::max(total, 1e-300), 3) + "% of the kept variance).",
                                 {frames, {}, ts}, "standard deviations", true, 0.0));
    }
  } else {
    body << "<p>No PCA model in the atlas (stage <code>pca</code>).</p>\n";
  }

  // symmetry
  body << "<h2>Symmetry</h2>\n";
  const auto sym = r.symmetry_ids();
  if (!sym.empty()) {
    std::vector<std::pair<double, std::string>> ranked;
    for (const auto& id : sym) ranked.emplace_back(r.symmetry(id).asymmetry, id);
    std::sort(ranked.rbegin(), ranked.rend());
    body << "<table><tr><th>shape</th><th>label</th><th>asymmetry</th></tr>\n";
    for (const auto& [a, id] : ranked)
      body << "<tr><td>" << html_escape(by_id.count(id) ? by_id[id]->name : id) << "</td><td>"
           << html_escape(by_id.count(id) ? by_id[id]->label : "") << "</td><td>" << fmt(a) << "</td></tr>\n";
    body << "</table>\n";
    for (size_t i = 0; i < std::min<size_t>(3, ranked.size()); ++i) {
      const std::string& id = ranked[i].second;
      if (!by_id.count(id) || !by_id[id]->grid_surface) continue;
      const io::SymmetryRecord s = r.symmetry(id);
      const std::string file = "symmetry_" + id + ".png";
      std::vector<mesh::TriMesh> strip = {grid_mesh(g, *by_id[id]->grid_surface)};
      std::string what = "Shape " + display(id) + " (asymmetry " + fmt(s.asymmetry) + "), ";
      std::optional<Points> mirror;
      try {  // the mirror image, as the analysis made it (it can need the landmark warp, which can fail)
        const auto f = pipeline::load_pre_shape(r, id, std::make_shared<const sphere::Grid>(g));
        mirror = shape_space::mirror_image(f, pipeline::atlas_mirror_pairs(atlas)).surface();
        strip.push_back(grid_mesh(g, *mirror));
        what += "its mirror image ";
      } catch (const Error&) {
      }
      strip.push_back(grid_mesh(g, s.symmetrised));
      w.save(render_strip(strip, opts.camera), file,
             what + "and its symmetrised shape, the midpoint of the geodesic between them");
      body << "<figure><img src=\"" << file << "\"><figcaption>" << html_escape(w.out.figures.back().caption) << "</figcaption></figure>\n";
      if (live) {
        ViewSurfaces view{{*by_id[id]->grid_surface}, {"shape " + display(id)}, {}};
        if (mirror) view.surfaces.push_back(*mirror), view.labels.push_back("mirror image");
        view.surfaces.push_back(s.symmetrised);
        view.labels.push_back("symmetrised (midpoint)");
        live_link(live->side_by_side("symmetry_" + id, "Symmetry of " + display(id),
                                     what + "and its symmetrised shape, the midpoint of the geodesic between them.", view));
      }
    }
  } else {
    body << "<p>No symmetry analysis in the atlas (stage <code>symmetry</code>).</p>\n";
  }

  // geodesics with a stored path: strips in correspondence colours
  body << "<h2>Geodesics</h2>\n";
  int shown = 0;
  for (const auto& [a, b] : r.geodesic_keys()) {
    if (shown >= opts.geodesics) break;
    const io::GeodesicRecord geo = r.geodesic(a, b);
    if (geo.path.size() < 2) continue;
    // each grid node coloured by where it lies on S^2: the same colour is the same point of the
    // parameterisation on every surface of the path (the correspondence the geodesic uses)
    std::vector<Rgb> node_colours;
    const Points& u = g.points();
    for (Eigen::Index i = 0; i < u.rows(); ++i)
      node_colours.push_back({static_cast<std::uint8_t>(127.5 + 127.5 * u(i, 0)), static_cast<std::uint8_t>(127.5 + 127.5 * u(i, 1)),
                              static_cast<std::uint8_t>(127.5 + 127.5 * u(i, 2))});
    node_colours.push_back({127, 127, 255});  // north pole
    node_colours.push_back({127, 127, 0});    // south pole
    std::vector<mesh::TriMesh> meshes;
    const size_t frames = std::min<size_t>(7, geo.path.size());
    for (size_t k = 0; k < frames; ++k) meshes.push_back(grid_mesh(g, geo.path[k * (geo.path.size() - 1) / (frames - 1)]));
    const std::vector<std::vector<Rgb>> colours(meshes.size(), node_colours);
    const std::string name_a = display(a), name_b = display(b);
    const std::string file = geodesic_page(a, b) + ".png";
    w.save(render_strip(meshes, opts.camera, colours), file,
           "Geodesic from " + name_a + " to " + name_b + " (length " + fmt(geo.length) + "), " + std::to_string(frames) +
               " of its " + std::to_string(geo.path.size()) + " surfaces; colours mark corresponding points");
    body << "<figure><img src=\"" << file << "\"><figcaption>" << html_escape(w.out.figures.back().caption) << "</figcaption></figure>\n";
    if (live) {
      ViewSurfaces view{geo.path, {}, {}};
      for (size_t k = 0; k < geo.path.size(); ++k) view.params.push_back(static_cast<double>(k) / static_cast<double>(geo.path.size() - 1));
      if (matrix_view && matrix_rows.count(a) && matrix_rows.count(b))
        matrix_view->geodesic_pages[{matrix_rows[a], matrix_rows[b]}] = geodesic_page(a, b) + ".html";
      live_link(live->sequence(geodesic_page(a, b), "Geodesic from " + name_a + " to " + name_b,
                               "The geodesic (length " + fmt(geo.length) + ") through its " + std::to_string(geo.path.size()) +
                                   " stored surfaces, t from 0 (" + name_a + ") to 1 (" + name_b +
                                   "); colours mark corresponding points.",
                               view, "t", true, 0.0));
    }
    ++shown;
  }
  if (!shown) body << "<p>No geodesic with a stored path in the atlas.</p>\n";
  if (matrix_view)
    live->matrix("distances", "Distance matrix",
                 "Elastic distances ordered by class, as in the heat map of the report; outlined cells open the geodesic of "
                 "their pair, other cells show the pair's two shapes.",
                 *matrix_view);

  // queries (the study's query stage): a table, and each query rendered beside its nearest shapes
  body << "<h2>Queries</h2>\n";
  const auto query_names = r.query_names();
  if (!query_names.empty()) {
    body << "<table><tr><th>query</th><th>mesh</th><th>known class</th><th>k-NN class</th><th>nearest class mean</th>"
         << "<th>nearest shapes (distance)</th></tr>\n";
    auto verdict = [](const std::string& known, const std::string& got) {
      if (known.empty() || got.empty()) return std::string();
      return std::string(got == known ? " style=\"background:#cdebc5\"" : " style=\"background:#f4c7c3\"");
    };
    std::vector<size_t> strips;  // figures shown below the table
    for (const auto& name : query_names) {
      const io::QueryRecord q = r.query(name);
      std::string nearest;
      std::vector<mesh::TriMesh> strip = {grid_mesh(g, q.surface)};
      std::string caption = "Query " + name + (q.label.empty() ? "" : " (known class " + q.label + ")") + " and its nearest shapes:";
      for (size_t i = 0; i < q.nearest.size(); ++i) {
        const auto it = by_id.find(q.nearest[i]);
        const std::string who = it != by_id.end() ? it->second->name + (it->second->label.empty() ? "" : " (" + it->second->label + ")")
                                                  : q.nearest[i];
        const std::string d = fmt(q.distances[static_cast<Eigen::Index>(i)]);
        nearest += (i ? ", " : "") + html_escape(who) + " " + d;
        caption += (i ? ", " : " ") + who + " " + d;
        if (it != by_id.end() && it->second->grid_surface) strip.push_back(grid_mesh(g, *it->second->grid_surface));
      }
      const fs::path mesh_path(q.mesh);  // the file and its folder: enough to tell the queries apart
      body << "<tr><td>" << html_escape(name) << "</td><td>"
           << html_escape((mesh_path.parent_path().filename() / mesh_path.filename()).string()) << "</td><td>"
           << html_escape(q.label.empty() ? "-" : q.label) << "</td><td" << verdict(q.label, q.predicted) << ">"
           << html_escape(q.predicted.empty() ? "-" : q.predicted) << "</td><td" << verdict(q.label, q.nearest_mean) << ">"
           << html_escape(q.nearest_mean.empty() ? "-" : q.nearest_mean) << "</td><td style=\"text-align:left\">" << nearest
           << "</td></tr>\n";
      if (static_cast<int>(strips.size()) < opts.queries) {
        w.save(render_strip(strip, opts.camera), "query_" + name + ".png", caption + " (distances d(shape, query))");
        strips.push_back(w.out.figures.size() - 1);
      }
    }
    body << "</table>\n";
    for (size_t i : strips)
      body << "<figure><img src=\"" << w.out.figures[i].file << "\"><figcaption>" << html_escape(w.out.figures[i].caption)
           << "</figcaption></figure>\n";
  } else {
    body << "<p>No query in the atlas (stage <code>query</code>).</p>\n";
  }

  // per-shape quality, worst first (report/shape_quality.h)
  body << "<h2>Shapes, worst first</h2>\n<p>Shapes whose registration onto their class mean has a minimum Jacobian "
       << "(smallest cell area ratio of its re-parameterisation) below " << fmt(kLowJacobian)
       << " come first (marked), then by distance to the class mean.</p>\n";
  const std::vector<ShapeQuality> rows = shape_quality(r);
  std::set<std::string> keys;
  for (const auto& q : rows)
    for (const auto& [k, v] : q.figures) keys.insert(k);
  auto number = [](double v) { return std::isnan(v) ? std::string("-") : fmt(v); };
  body << "<table><tr><th>id</th><th>name</th><th>label</th><th>distance to its class mean</th>"
       << "<th>registration energy onto it</th><th>minimum Jacobian of that registration</th>";
  for (const auto& k : keys) body << "<th>" << html_escape(k) << "</th>";
  body << "</tr>\n";
  for (const auto& q : rows) {
    body << "<tr><td>" << q.id << "</td><td>" << html_escape(q.name) << "</td><td>" << html_escape(q.label) << "</td><td>"
         << number(q.to_mean) << "</td><td>" << number(q.energy) << "</td><td"
         << (q.low_jacobian() ? " style=\"background:#f4c7c3\"" : "") << ">" << number(q.min_jacobian) << "</td>";
    for (const auto& k : keys) body << "<td>" << (q.figures.count(k) ? fmt(q.figures.at(k)) : "-") << "</td>";
    body << "</tr>\n";
  }
  body << "</table>\n";

  w.out.index = dir + "/index.html";
  std::ofstream html(w.out.index);
  if (!html) throw IoError(w.out.index, "cannot write the report page");
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(opts.title) << "</title>\n"
       << "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
       << "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
       << "figure{margin:1em 0}figcaption{color:#555;font-size:90%}img{max-width:100%}</style></head><body>\n"
       << "<h1>" << html_escape(opts.title) << "</h1>\n<p>Atlas <code>" << html_escape(atlas) << "</code>, written by "
       << "<code>atlas run</code>.</p>\n"
       << body.str() << "</body></html>\n";
  if (!html) throw IoError(w.out.index, "cannot write the report page");
  return w.out;
}

}  // namespace atlas::report
