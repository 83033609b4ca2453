// Mesh I/O: dispatch by extension, the helpers the format readers share, PLY output through
// OpenMesh. OFF is parsed in off_format.cpp, OBJ/PLY/STL in obj_/ply_/stl_format.cpp.
#include "atlas/mesh/mesh_io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <new>
#include <sstream>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"
#include "atlas/core/text_parse.h"
#include "mesh_formats.h"

namespace atlas::mesh {
namespace io_detail {

std::string_view skip_bom(std::string_view text) {
  if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.remove_prefix(3);
  return text;
}

bool LineCursor::next(TextLine& line) {
  if (pos_ >= text_.size()) return false;
  size_t end = text_.find('\n', pos_);
  if (end == std::string_view::npos) end = text_.size();
  std::string_view t = text_.substr(pos_, end - pos_);
  if (!t.empty() && t.back() == '\r') t.remove_suffix(1);
  line = {++number_, t};
  pos_ = end < text_.size() ? end + 1 : end;
  return true;
}

std::string at_line(int line) { return line > 0 ? "line " + std::to_string(line) + ": " : std::string(); }

std::string quoted(std::string_view s) { return text::quoted(s); }

bool keyword_is(std::string_view token, std::string_view lower) {
  if (token.size() != lower.size()) return false;
  for (size_t i = 0; i < token.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(token[i])) != lower[i]) return false;
  return true;
}

void throw_bad_point(const std::string& path, const double* p, int line, const std::string& what, bool nonfinite_ok) {
  for (int k = 0; k < 3; ++k) {
    const double x = p[k];
    if (!std::isfinite(x)) {
      if (nonfinite_ok) continue;
      throw IoError(path, at_line(line) + what + " has a non-finite coordinate (" +
                              (std::isnan(x) ? "nan"
                               : x > 0       ? "inf"
                                             : "-inf") +
                              ")");
    }
    if (std::fabs(x) > kMaxCoordinate) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", x);
      throw IoError(path, at_line(line) + what + " has coordinate " + buf +
                              ", too large (|x| > 1e30 would overflow products of lengths and areas)");
    }
  }
  throw IoError(path, at_line(line) + what + " has an invalid coordinate");
}

void SoupBuilder::add_vertex(const double* p, int line) {
  const long long v = vertex_count();
  if (!point_ok(p)) throw_bad_point(path_, p, line, "vertex " + std::to_string(v));
  if (v >= INT_MAX)
    throw IoError(path_, at_line(line) + "too many vertices (more than " + std::to_string(INT_MAX) + ")");
  points_.insert(points_.end(), p, p + 3);
}

void SoupBuilder::begin_face(int line) {
  face_start_.push_back(corners_.size());
  face_line_.push_back(line);
}

TriMesh SoupBuilder::finish() const {
  const long long nv = vertex_count();
  size_t ntri = 0;
  for (size_t f = 0; f < face_start_.size(); ++f) {
    const size_t b = face_start_[f], e = f + 1 < face_start_.size() ? face_start_[f + 1] : corners_.size();
    const auto where = [&] { return at_line(face_line_[f]) + "face " + std::to_string(f); };
    if (e - b < 3) throw IoError(path_, where() + " has fewer than 3 vertices");
    for (size_t k = b; k < e; ++k)
      if (corners_[k] < 0 || corners_[k] >= nv)
        throw IoError(path_, where() + " refers to vertex " + std::to_string(corners_[k] + (one_based_ ? 1 : 0)) +
                                 ", out of range (the file has " + std::to_string(nv) + " vertices" +
                                 (one_based_ ? ", numbered from 1" : "") + ")");
    ntri += e - b - 2;
  }
  TriMesh m;
  m.V.resize(nv, 3);
  for (long long v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) m.V(v, k) = points_[3 * v + k];
  m.F.resize(static_cast<Eigen::Index>(ntri), 3);
  Eigen::Index t = 0;
  for (size_t f = 0; f < face_start_.size(); ++f) {
    const size_t b = face_start_[f], e = f + 1 < face_start_.size() ? face_start_[f + 1] : corners_.size();
    for (size_t k = b + 1; k + 1 < e; ++k, ++t) {
      m.F(t, 0) = static_cast<int>(corners_[b]);
      m.F(t, 1) = static_cast<int>(corners_[k]);
      m.F(t, 2) = static_cast<int>(corners_[k + 1]);
    }
  }
  return m;
}

}  // namespace io_detail

namespace {

// OpenMesh prints diagnostics on its own streams; keep the library silent while it writes.
struct QuietOpenMesh {
  QuietOpenMesh() {
    omerr().disable();
    omlog().disable();
    omout().disable();
  }
  ~QuietOpenMesh() {
    omerr().enable();
    omlog().enable();
    omout().enable();
  }
};

struct DoubleTraits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
  VertexAttributes(OpenMesh::Attributes::Color);
};
using OmMesh = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;

std::string ply_text(const std::string& path, const TriMesh& m, const VertexColors* colors) {
  OmMesh om;
  std::vector<OmMesh::VertexHandle> vh(m.V.rows());
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    vh[v] = om.add_vertex(OmMesh::Point(m.V(v, 0), m.V(v, 1), m.V(v, 2)));
    if (colors) om.set_color(vh[v], OmMesh::Color((*colors)(v, 0), (*colors)(v, 1), (*colors)(v, 2)));
  }
  {
    QuietOpenMesh quiet;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const auto fh = om.add_face(vh[m.F(f, 0)], vh[m.F(f, 1)], vh[m.F(f, 2)]);
      if (!fh.is_valid())
        throw IoError(path, "cannot write face " + std::to_string(f) +
                                " through OpenMesh: the mesh is not an oriented manifold (run atlas validate)");
    }
  }
  OpenMesh::IO::Options opt;
  if (colors) opt += OpenMesh::IO::Options::VertexColor;
  std::ostringstream os;
  bool ok;
  {
    QuietOpenMesh quiet;
    ok = OpenMesh::IO::write_mesh(om, os, ".ply", opt, 17);
  }
  if (!ok) throw IoError(path, "OpenMesh failed to write PLY");
  return os.str();
}

void check_indices(const std::string& path, const TriMesh& m) {
  if (m.F.size() && (m.F.minCoeff() < 0 || m.F.maxCoeff() >= m.V.rows()))
    throw IoError(path, "cannot write: a face index is out of range");
}

}  // namespace

TriMesh read_mesh(const std::string& path) {
  const std::string ext = file_extension(path);
  if (ext == ".off") return parse_off(read_file(path), path);
  if (ext == ".obj" || ext == ".ply" || ext == ".stl") {
    const std::string bytes = read_file(path);  // existence and readability checked there
    if (bytes.empty()) throw IoError(path, "empty file");
    try {
      if (ext == ".obj") return io_detail::read_obj(bytes, path);
      if (ext == ".ply") return io_detail::read_ply(bytes, path);
      return io_detail::read_stl(bytes, path);
    } catch (const std::bad_alloc&) {
      throw IoError(path, "not enough memory to read the mesh");
    }
  }
  throw IoError(path, "unknown mesh format '" + ext + "' (supported: .off .obj .ply .stl)");
}

void write_mesh(const std::string& path, const TriMesh& mesh) {
  check_indices(path, mesh);
  const std::string ext = file_extension(path);
  if (ext == ".off") return write_file_atomic(path, format_off(mesh));
  if (ext == ".ply") return write_file_atomic(path, ply_text(path, mesh, nullptr));
  throw IoError(path, "cannot write format '" + ext + "' (supported: .off .ply)");
}

void write_ply_colored(const std::string& path, const TriMesh& mesh, const VertexColors& colors) {
  check_indices(path, mesh);
  if (colors.rows() != mesh.V.rows())
    throw InvalidArgument("write_ply_colored: " + std::to_string(colors.rows()) + " colours for " +
                          std::to_string(mesh.V.rows()) + " vertices");
  if (file_extension(path) != ".ply") throw IoError(path, "coloured output needs a .ply file name");
  write_file_atomic(path, ply_text(path, mesh, &colors));
}

}  // namespace atlas::mesh
