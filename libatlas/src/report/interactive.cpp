// Interactive report pages (see interactive.h).
#include "atlas/report/interactive.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/report/image.h"

namespace atlas::report {
namespace detail {
// compiled in by cmake/EmbedText.cmake (generated/viewer_assets.cpp)
std::string three_js();
std::string three_licence();
std::string viewer_js();
}  // namespace detail

namespace fs = std::filesystem;

std::string base64(const void* bytes, std::size_t n) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(bytes);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned v = (unsigned(p[i]) << 16) | (i + 1 < n ? unsigned(p[i + 1]) << 8 : 0u) | (i + 2 < n ? unsigned(p[i + 2]) : 0u);
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < n ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < n ? abc[v & 63] : '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

namespace {

// little-endian bytes of a vector of numbers (the viewer reads them as typed arrays)
template <class T>
std::string b64_le(const std::vector<T>& v) {
  static_assert(std::endian::native == std::endian::little, "the viewer's typed arrays are little-endian");
  return base64(reinterpret_cast<const unsigned char*>(v.data()), v.size() * sizeof(T));
}

std::string js_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c == '<') out += "\\u003c";  // never closes a <script>
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += static_cast<char>(c);
  }
  return out + "\"";
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// every page and data file whole or not at all (an interrupted report leaves no truncated script)
void write_file(const std::string& path, const std::string& text) { write_file_atomic(path, text); }

// file stems become file names and JS keys: keep them to a safe alphabet
std::string safe_stem(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  return out.empty() ? std::string("page") : out;
}

}  // namespace

InteractiveWriter::InteractiveWriter(std::string dir, const sphere::Grid& grid, std::string back_link)
    : dir_(std::move(dir)), back_(std::move(back_link)), grid_(grid) {
  std::error_code ec;
  fs::create_directories(dir_ + "/viewer", ec);
  if (!ec) fs::create_directories(dir_ + "/data", ec);
  if (ec) throw IoError(dir_, "cannot create the interactive report folder: " + ec.message());
  write_file(dir_ + "/viewer/three.min.js", detail::three_js());
  write_file(dir_ + "/viewer/three.LICENSE.txt", detail::three_licence());
  write_file(dir_ + "/viewer/viewer.js", detail::viewer_js());
  // the grid mesh: the nodes, then the two poles (sphere::grid_mesh_vertices)
  const Faces F = sphere::grid_triangulation(grid_);
  std::vector<std::uint32_t> faces;
  faces.reserve(static_cast<std::size_t>(F.size()));
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (int k = 0; k < 3; ++k) faces.push_back(static_cast<std::uint32_t>(F(i, k)));
  const Points& u = grid_.points();
  std::vector<float> sphere;
  for (Eigen::Index i = 0; i < u.rows(); ++i)
    for (int k = 0; k < 3; ++k) sphere.push_back(static_cast<float>(u(i, k)));
  for (float z : {1.0f, -1.0f}) sphere.insert(sphere.end(), {0.0f, 0.0f, z});
  write_file(dir_ + "/data/grid.js", "ATLAS.grid={n:" + std::to_string(u.rows() + 2) + ",faces:\"" + b64_le(faces) +
                                         "\",sphere:\"" + b64_le(sphere) + "\"};\n");
}

void InteractiveWriter::write_surfaces(const std::string& key, const ViewSurfaces& s) const {
  ATLAS_REQUIRE(!s.surfaces.empty(), "InteractiveWriter: no surfaces for " + key);
  std::vector<Points> v;
  Eigen::RowVector3d lo = Eigen::RowVector3d::Constant(1e300), hi = Eigen::RowVector3d::Constant(-1e300);
  for (const Points& f : s.surfaces) {
    ATLAS_REQUIRE(f.rows() == grid_.size(), "InteractiveWriter: a surface of " + key + " has " + std::to_string(f.rows()) +
                                                " points for a grid of " + std::to_string(grid_.size()));
    ATLAS_REQUIRE(f.allFinite(), "InteractiveWriter: a surface of " + key + " has a non-finite coordinate");
    v.push_back(sphere::grid_mesh_vertices(grid_, f));
    lo = lo.cwiseMin(v.back().colwise().minCoeff());
    hi = hi.cwiseMax(v.back().colwise().maxCoeff());
  }
  for (int c = 0; c < 3; ++c)
    if (hi[c] - lo[c] < 1e-12) hi[c] = lo[c] + 1e-12;  // a flat box still decodes
  std::vector<std::uint16_t> q;
  q.reserve(v.size() * static_cast<std::size_t>(v[0].size()));
  for (const Points& m : v)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (int c = 0; c < 3; ++c)
        q.push_back(static_cast<std::uint16_t>(std::lround(std::clamp((m(i, c) - lo[c]) / (hi[c] - lo[c]), 0.0, 1.0) * 65535.0)));
  std::ostringstream js;
  js << "ATLAS.data[" << js_string(key) << "]={frames:" << v.size() << ",lo:[" << num(lo[0]) << "," << num(lo[1]) << ","
     << num(lo[2]) << "],hi:[" << num(hi[0]) << "," << num(hi[1]) << "," << num(hi[2]) << "],labels:[";
  for (std::size_t i = 0; i < s.labels.size(); ++i) js << (i ? "," : "") << js_string(s.labels[i]);
  js << "],params:[";
  for (std::size_t i = 0; i < s.params.size(); ++i) js << (i ? "," : "") << num(s.params[i]);
  js << "],q:\"" << b64_le(q) << "\"};\n";
  write_file(dir_ + "/data/" + key + ".js", js.str());
}

InteractivePage InteractiveWriter::page(const std::string& stem, const std::string& title, const std::string& caption,
                                        const std::vector<std::string>& data, const std::string& call) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(title) << "</title>\n"
    // errors before the viewer loads, and failed loads of scripts (the capture phase sees those)
    << "<script>window.ATLAS_ERRORS=[];window.addEventListener('error',function(e){ATLAS_ERRORS.push(e.message?String(e.message):"
    << "'cannot load '+((e.target&&(e.target.src||e.target.href))||'a resource'));},true);"
    << "(function(){var f=console.error.bind(console);console.error=function(){ATLAS_ERRORS.push("
    << "Array.prototype.map.call(arguments,String).join(' '));f.apply(null,arguments);};})();"
    << "</script>\n<style>body{font-family:sans-serif;max-width:1100px;margin:1.5em auto;color:#222}"
    << "#view{width:100%}canvas{display:block}.labels{display:flex}.labels span{text-align:center;color:#444}"
    << ".controls{margin:.5em 0}.controls label{margin-right:1.5em}input[type=range]{width:320px;vertical-align:middle}"
    << "#status{color:#b00}figcaption,p.caption{color:#555;font-size:90%}</style></head><body>\n"
    << "<p><a href=\"" << html_escape(back_) << "\">&larr; report</a></p>\n<h1>" << html_escape(title) << "</h1>\n"
    << "<p class=\"caption\">" << html_escape(caption) << " Surfaces: drag to turn, wheel to zoom, right-drag to move.</p>\n"
    << "<div id=\"view\"></div>\n<div id=\"status\" data-frames=\"0\" data-errors=\"0\" data-webgl=\"0\" data-ms=\"-1\">"
    << "Loading... (needs JavaScript and WebGL; the PNG figures of the report show the same results)</div>\n"
    << "<script src=\"viewer/three.min.js\"></script>\n<script src=\"viewer/viewer.js\"></script>\n"
    << "<script src=\"data/grid.js\"></script>\n";
  for (const auto& d : data) h << "<script src=\"data/" << d << ".js\"></script>\n";
  h << "<script>" << call << "</script>\n</body></html>\n";
  InteractivePage p{safe_stem(stem) + ".html", title};
  write_file(dir_ + "/" + p.file, h.str());
  pages_.push_back(p);
  return p;
}

InteractivePage InteractiveWriter::side_by_side(const std::string& stem, const std::string& title, const std::string& caption,
                                                const ViewSurfaces& s) {
  const std::string key = safe_stem(stem);
  write_surfaces(key, s);
  return page(stem, title, caption, {key}, "ATLAS.sideBySide({data:" + js_string(key) + "});");
}

InteractivePage InteractiveWriter::sequence(const std::string& stem, const std::string& title, const std::string& caption,
                                            const ViewSurfaces& s, const std::string& slider_label, bool play, double start) {
  if (s.params.size() != s.surfaces.size() || s.surfaces.size() < 2)
    throw InvalidArgument("InteractiveWriter::sequence: " + std::to_string(s.params.size()) + " slider values for " +
                          std::to_string(s.surfaces.size()) + " surfaces (need one each, at least 2)");
  for (std::size_t i = 1; i < s.params.size(); ++i)
    if (!(s.params[i] > s.params[i - 1])) throw InvalidArgument("InteractiveWriter::sequence: slider values must increase");
  const std::string key = safe_stem(stem);
  write_surfaces(key, s);
  return page(stem, title, caption, {key},
              "ATLAS.sequence({data:" + js_string(key) + ",slider:" + js_string(slider_label) + ",play:" + (play ? "true" : "false") +
                  ",start:" + num(start) + "});");
}

InteractivePage InteractiveWriter::matrix(const std::string& stem, const std::string& title, const std::string& caption,
                                          const MatrixView& m) {
  const auto n = static_cast<Eigen::Index>(m.ids.size());
  ATLAS_REQUIRE(m.names.size() == m.ids.size() && m.labels.size() == m.ids.size() && m.d.rows() == n && m.d.cols() == n &&
                    m.computed.rows() == n && m.computed.cols() == n,
                "InteractiveWriter::matrix: sizes of ids, names, labels and the matrices differ");
  ATLAS_REQUIRE(m.surfaces.empty() || m.surfaces.size() == m.ids.size(), "InteractiveWriter::matrix: one surface per row");
  std::ostringstream js;
  js << "ATLAS.matrixData={names:[";
  for (Eigen::Index i = 0; i < n; ++i) js << (i ? "," : "") << js_string(m.names[static_cast<std::size_t>(i)]);
  js << "],labels:[";
  for (Eigen::Index i = 0; i < n; ++i) js << (i ? "," : "") << js_string(m.labels[static_cast<std::size_t>(i)]);
  js << "],d:[";
  for (Eigen::Index i = 0; i < n; ++i) {
    js << (i ? "," : "") << "[";
    for (Eigen::Index j = 0; j < n; ++j) js << (j ? "," : "") << (m.computed(i, j) && std::isfinite(m.d(i, j)) ? num(m.d(i, j)) : "null");
    js << "]";
  }
  js << "],lut:[";
  for (int k = 0; k < 256; ++k) {
    const Rgb c = colour_map(k / 255.0);
    char buf[16];
    std::snprintf(buf, sizeof buf, "\"#%02x%02x%02x\"", c[0], c[1], c[2]);
    js << (k ? "," : "") << buf;
  }
  js << "],classColours:{";
  bool first = true;
  for (const auto& [label, colour] : m.class_colours) js << (first ? "" : ",") << js_string(label) << ":" << js_string(colour), first = false;
  js << "},geodesics:{";
  first = true;
  for (const auto& [ij, file] : m.geodesic_pages)
    js << (first ? "" : ",") << "\"" << ij.first << "," << ij.second << "\":" << js_string(file), first = false;
  js << "},shapes:[";
  for (std::size_t i = 0; i < m.surfaces.size(); ++i) {
    const std::string key = "shape_" + safe_stem(m.ids[i]);
    write_surfaces(key, {{m.surfaces[i]}, {m.labels[i].empty() ? m.names[i] : m.names[i] + " (" + m.labels[i] + ")"}, {}});
    js << (i ? "," : "") << js_string(key);
  }
  js << "]};\n";
  const std::string key = safe_stem(stem);
  write_file(dir_ + "/data/" + key + ".js", js.str());
  return page(stem, title, caption, {key}, "ATLAS.matrix({});");
}

}  // namespace atlas::report
