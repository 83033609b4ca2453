#!/usr/bin/env python3
"""Regenerates the committed test meshes in malformed/ and valid/ (python3, standard library only).
Each malformed file has one defect; tests/e2e/cli_validate_test.cpp states the expected reason."""
import math, os, random

HERE = os.path.dirname(os.path.abspath(__file__))
TET_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # outward


def off(V, F, header_extra=""):
    s = "OFF\n%s%d %d 0\n" % (header_extra, len(V), len(F))
    s += "".join("%s %s %s\n" % tuple(v) for v in V)
    s += "".join("%d %s\n" % (len(f), " ".join(str(i) for i in f)) for f in F)
    return s


def write(folder, name, text, mode="w"):
    with open(os.path.join(HERE, folder, name), mode) as fh:
        fh.write(text)


def torus(n=8, m=6, R=1.0, r=0.35):
    V = [((R + r * math.cos(2 * math.pi * j / m)) * math.cos(2 * math.pi * i / n),
          (R + r * math.cos(2 * math.pi * j / m)) * math.sin(2 * math.pi * i / n),
          r * math.sin(2 * math.pi * j / m)) for i in range(n) for j in range(m)]
    F = []
    for i in range(n):
        for j in range(m):
            a, b = i * m + j, ((i + 1) % n) * m + j
            c, d = ((i + 1) % n) * m + (j + 1) % m, i * m + (j + 1) % m
            F += [(a, b, c), (a, c, d)]
    return V, F


def main():
    # open surface: a disk with a 120-edge rim (larger than the 100-edge hole limit)
    n = 120
    V = [(0, 0, 0)] + [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n), 0) for k in range(n)]
    F = [(0, 1 + k, 1 + (k + 1) % n) for k in range(n)]
    write("malformed", "open_surface.off", off(V, F))
    write("malformed", "torus.off", off(*torus()))
    V2 = TET_V + [(x + 3, y, z) for x, y, z in TET_V]
    F2 = TET_F + [(a + 4, b + 4, c + 4) for a, b, c in TET_F]
    write("malformed", "two_components.off", off(V2, F2))
    # a fin: a third face on edge (0, 1)
    write("malformed", "nonmanifold_edge.off", off(TET_V + [(0.5, -1, 0.2)], TET_F + [(0, 1, 4)]))
    # two tetrahedra sharing vertex 0 only
    V3 = TET_V + [(-1, 0, 0), (0, -1, 0), (0, 0, -1)]
    F3 = TET_F + [(0, 4, 5), (0, 5, 6), (0, 6, 4), (4, 6, 5)]
    write("malformed", "nonmanifold_vertex.off", off(V3, F3))
    Vn = [list(v) for v in TET_V]
    Vn[2][1] = "nan"
    write("malformed", "nan_coordinate.off", off(Vn, TET_F))
    write("malformed", "index_out_of_range.off", off(TET_V, TET_F[:3] + [(1, 2, 9000)]))
    full = off(TET_V, TET_F).splitlines(True)
    write("malformed", "truncated.off", "".join(full[:7]))
    write("malformed", "empty.off", "")
    rng = random.Random(7)
    write("malformed", "binary_garbage.off", bytes(rng.randrange(256) for _ in range(600)), "wb")
    write("malformed", "not_a_mesh.off", "hello, this is not a mesh\n")
    write("malformed", "negative_counts.off", "OFF\n-4 4 0\n")
    write("malformed", "degenerate_faces.off", off(TET_V + [(0.5, 0.5, 0.0)], [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3), (1, 4, 2)]))
    # vertex 4 duplicates vertex 3 and one face uses the copy: a crack (repairable)
    write("malformed", "duplicate_vertices.off", off(TET_V + [(0, 0, 1)], [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 4)]))
    # one face listed the wrong way round (repairable)
    write("malformed", "inconsistent_orientation.off", off(TET_V, TET_F[:3] + [(1, 3, 2)]))
    write("malformed", "garbage.ply", "ply\nformat ascii 1.0\nelement vertex banana\nend_header\n1 2 3\n")
    write("malformed", "unknown_format.xyz", "0 0 0\n1 0 0\n")
    # valid: an octahedron with comments before the header, CRLF line ends and a quad-free body
    OV = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    OF = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    text = "# an octahedron\n# written with CRLF line ends\n" + off(OV, OF).replace("OFF\n", "OFF # header comment\n")
    write("valid", "octahedron_crlf_comments.off", text.replace("\n", "\r\n"), "w")
    # a cube as quads (fan-triangulated on read)
    CV = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    CF = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    write("valid", "cube_quads.off", off(CV, CF))
    obj = "".join("v %g %g %g\n" % v for v in OV) + "".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in OF)
    write("valid", "octahedron.obj", "# octahedron\n" + obj)
    stl = "solid octa\n"
    for f in OF:
        stl += " facet normal 0 0 0\n  outer loop\n" + "".join("   vertex %g %g %g\n" % OV[i] for i in f)
        stl += "  endloop\n endfacet\n"
    write("valid", "octahedron.stl", stl + "endsolid octa\n")
    ply = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
    ply += "element face 8\nproperty list uchar int vertex_indices\nend_header\n"
    ply += "".join("%g %g %g\n" % v for v in OV) + "".join("3 %d %d %d\n" % f for f in OF)
    write("valid", "octahedron.ply", ply)


if __name__ == "__main__":
    main()
