#!/usr/bin/env python3
"""A deliberately asymmetric copy of an OFF mesh: the vertices near one landmark pushed by a smooth
Gaussian bump (the mesh's connectivity and vertex order are kept, so its landmark file still
applies). Used by scripts/tosca_symmetry.sh (docs/statistics.md, "Symmetry").

Usage: deform_mesh.py IN.off LANDMARKS.txt NAME OUT.off [--push DX DY DZ] [--radius R]
  NAME: the landmark (by its name in LANDMARKS.txt) at the bump's centre.
  --push: the displacement at the centre, in fractions of the bounding-box diagonal [0.08 0 0].
  --radius: the bump's standard deviation, in fractions of the diagonal [0.08]."""
import argparse
import math


def read_off(path):
    tok = open(path).read().split()
    assert tok[0] == 'OFF', path + ': not an OFF file'
    nv, nf = int(tok[1]), int(tok[2])
    v = [[float(tok[4 + 3 * i + c]) for c in range(3)] for i in range(nv)]
    rest = tok[4 + 3 * nv:]
    return v, nf, rest


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('mesh')
    ap.add_argument('landmarks')
    ap.add_argument('name')
    ap.add_argument('out')
    ap.add_argument('--push', type=float, nargs=3, default=[0.08, 0.0, 0.0])
    ap.add_argument('--radius', type=float, default=0.08)
    a = ap.parse_args()
    v, nf, rest = read_off(a.mesh)
    centre = None
    for line in open(a.landmarks):
        if '#' in line and not line.lstrip().startswith('#'):
            idx, name = line.split('#', 1)
            if name.strip() == a.name:
                centre = v[int(idx)]
    if centre is None:
        raise SystemExit('no landmark named ' + a.name + ' in ' + a.landmarks)
    lo = [min(p[c] for p in v) for c in range(3)]
    hi = [max(p[c] for p in v) for c in range(3)]
    diag = math.sqrt(sum((hi[c] - lo[c]) ** 2 for c in range(3)))
    sigma = a.radius * diag
    push = [p * diag for p in a.push]
    out = []
    for p in v:
        d2 = sum((p[c] - centre[c]) ** 2 for c in range(3))
        w = math.exp(-d2 / (2 * sigma * sigma))
        out.append([p[c] + w * push[c] for c in range(3)])
    with open(a.out, 'w') as f:
        f.write('OFF\n%d %d 0\n' % (len(out), nf))
        for p in out:
            f.write('%.6f %.6f %.6f\n' % tuple(p))
        # faces unchanged: "3 a b c" per face
        for i in range(nf):
            f.write(' '.join(rest[4 * i:4 * i + 4]) + '\n')


if __name__ == '__main__':
    main()
