// Mesh I/O. OFF is parsed here (exact doubles, precise errors); OBJ/PLY/STL are parsed by
// OpenMesh's readers into a capturing importer, so the raw polygon soup reaches the validator.
#include "atlas/mesh/mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/file_util.h"

namespace atlas::mesh {
namespace {

using OpenMesh::EdgeHandle;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::Vec2f;
using OpenMesh::Vec3d;
using OpenMesh::Vec3f;
using OpenMesh::Vec3uc;
using OpenMesh::Vec4f;
using OpenMesh::Vec4uc;
using OpenMesh::VertexHandle;
using OpenMesh::IO::BaseImporter;

// Records vertices and faces exactly as the reader reports them; ignores all attributes.
class SoupImporter final : public BaseImporter {
 public:
  std::vector<std::array<double, 3>> points;
  std::vector<std::vector<int>> faces;

  VertexHandle add_vertex(const Vec3f& p) override { return add_vertex(Vec3d(p[0], p[1], p[2])); }
  VertexHandle add_vertex(const Vec3d& p) override {
    points.push_back({p[0], p[1], p[2]});
    return VertexHandle(static_cast<int>(points.size()) - 1);
  }
  VertexHandle add_vertex() override { return add_vertex(Vec3d(0, 0, 0)); }
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(const VHandles& idx) override {
    std::vector<int> f;
    f.reserve(idx.size());
    for (const auto& vh : idx) f.push_back(vh.idx());
    faces.push_back(std::move(f));
    return FaceHandle(static_cast<int>(faces.size()) - 1);
  }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_point(VertexHandle vh, const Vec3f& p) override {
    if (vh.idx() >= 0 && vh.idx() < static_cast<int>(points.size())) points[vh.idx()] = {p[0], p[1], p[2]};
  }
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_status(EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return faces.size(); }
  size_t n_edges() const override { return 0; }
};

// OpenMesh prints diagnostics on its own streams; keep the library silent while it reads.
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

// Sanity checks before OpenMesh sees the bytes, so that a corrupt header cannot make a reader
// allocate absurd amounts or loop: PLY element counts must be integers no larger than the file,
// a binary STL must have exactly the size its facet count implies.
void precheck(const std::string& path, const std::string& ext, const std::string& bytes) {
  if (ext == ".ply") {
    if (bytes.compare(0, 3, "ply") != 0) throw IoError(path, "not a PLY file (does not start with 'ply')");
    const size_t end = bytes.find("end_header");
    if (end == std::string::npos) throw IoError(path, "malformed PLY: no 'end_header' line");
    std::istringstream hs(bytes.substr(0, end));
    std::string line;
    int lineno = 0;
    while (std::getline(hs, line)) {
      ++lineno;
      std::istringstream ls(line);
      std::string kw, name, count;
      ls >> kw;
      if (kw != "element") continue;
      ls >> name >> count;
      long long n = -1;
      const auto r = std::from_chars(count.data(), count.data() + count.size(), n);
      if (r.ec != std::errc() || r.ptr != count.data() + count.size() || n < 0)
        throw IoError(path, "malformed PLY header, line " + std::to_string(lineno) + ": element '" + name +
                                "' has an invalid count '" + count + "'");
      if (static_cast<unsigned long long>(n) > bytes.size())
        throw IoError(path, "malformed PLY header, line " + std::to_string(lineno) + ": element '" + name + "' count " +
                                count + " exceeds what the file can hold (truncated?)");
    }
  } else if (ext == ".stl" && bytes.compare(0, 5, "solid") != 0) {
    if (bytes.size() < 84) throw IoError(path, "truncated binary STL (shorter than its 84-byte header)");
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (84 + 50ull * n != bytes.size())
      throw IoError(path, "malformed binary STL: " + std::to_string(n) + " facets declared, file size " +
                              std::to_string(bytes.size()) + " bytes does not match");
  }
}

TriMesh read_with_openmesh(const std::string& path, const std::string& ext) {
  const std::string bytes = read_file(path);  // existence, readability, emptiness checked first
  if (bytes.empty()) throw IoError(path, "empty file");
  if (bytes.find('\0') != std::string::npos && ext == ".obj") throw IoError(path, "not an OBJ text file (binary data)");
  precheck(path, ext, bytes);
  SoupImporter imp;
  OpenMesh::IO::Options opt;
  bool ok = false;
  {
    QuietOpenMesh quiet;
    try {
      ok = OpenMesh::IO::IOManager().read(path, imp, opt);
    } catch (const std::exception& e) {
      throw IoError(path, std::string("OpenMesh could not parse the ") + ext + " file: " + e.what());
    }
  }
  if (!ok) throw IoError(path, "OpenMesh could not parse the file as " + ext.substr(1) + " (malformed or unsupported)");
  TriMesh m;
  const int nv = static_cast<int>(imp.points.size());
  m.V.resize(nv, 3);
  for (int v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) m.V(v, k) = imp.points[v][k];
  std::vector<std::array<int, 3>> tris;
  for (size_t f = 0; f < imp.faces.size(); ++f) {
    const auto& idx = imp.faces[f];
    if (idx.size() < 3) throw IoError(path, "face " + std::to_string(f) + " has fewer than 3 vertices");
    for (int x : idx)
      if (x < 0 || x >= nv)
        throw IoError(path, "face " + std::to_string(f) + " refers to vertex " + std::to_string(x) +
                                ", out of range (the file has " + std::to_string(nv) + " vertices)");
    for (size_t k = 1; k + 1 < idx.size(); ++k) tris.push_back({idx[0], idx[k], idx[k + 1]});
  }
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) m.F(f, k) = tris[f][k];
  return m;
}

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
  if (ext == ".obj" || ext == ".ply" || ext == ".stl") return read_with_openmesh(path, ext);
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
