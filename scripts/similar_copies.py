#!/usr/bin/env python3
"""Copies of an OFF mesh that differ from it only by a similarity, for the invariance check of
scripts/invariance_check.sh (docs/parameterisation.md, "Invariance"). The connectivity and vertex
order are kept, so the mesh's landmark file applies to every copy.

Usage: similar_copies.py IN.off OUTDIR
Writes OUTDIR/{same,x10,moved,turned}.off: the mesh itself (a comment line added, so its bytes
and hash differ and `atlas add` does not skip it), scaled by 10, moved by (1, 0.5, -0.25) times
the bounding-box diagonal, and turned by 0.7 rad about z then 0.3 rad about x."""
import math
import os
import sys


def read_off(path):
    tok = open(path).read().split()
    assert tok[0] == 'OFF', path + ': not an OFF file'
    nv, nf = int(tok[1]), int(tok[2])
    v = [[float(tok[4 + 3 * i + c]) for c in range(3)] for i in range(nv)]
    return v, nf, tok[4 + 3 * nv:]


def write_off(path, v, nf, rest, comment=None):
    with open(path, 'w') as f:
        f.write('OFF\n')
        if comment:
            f.write('# ' + comment + '\n')
        f.write('%d %d 0\n' % (len(v), nf))
        for p in v:
            f.write('%.17g %.17g %.17g\n' % tuple(p))
        it = iter(rest)
        for _ in range(nf):
            k = int(next(it))
            f.write(' '.join([str(k)] + [next(it) for _ in range(k)]) + '\n')


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    v, nf, rest = read_off(sys.argv[1])
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    lo = [min(p[c] for p in v) for c in range(3)]
    hi = [max(p[c] for p in v) for c in range(3)]
    diag = math.sqrt(sum((h - l) ** 2 for h, l in zip(hi, lo)))
    a, b = 0.7, 0.3
    rz = [[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]
    rx = [[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]]
    r = [[sum(rx[i][k] * rz[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    write_off(os.path.join(out, 'same.off'), v, nf, rest, 'the same mesh')
    write_off(os.path.join(out, 'x10.off'), [[10 * x for x in p] for p in v], nf, rest)
    t = [1.0 * diag, 0.5 * diag, -0.25 * diag]
    write_off(os.path.join(out, 'moved.off'), [[p[c] + t[c] for c in range(3)] for p in v], nf, rest)
    write_off(os.path.join(out, 'turned.off'), [[sum(r[i][k] * p[k] for k in range(3)) for i in range(3)] for p in v], nf, rest)


if __name__ == '__main__':
    main()
