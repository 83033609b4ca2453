#!/usr/bin/env python3
"""Choose the TOSCA class landmarks of datasets/landmarks/tosca/ on the first pose by a fixed rule.

nose = min y, tail tip = max y, each foot = the lowest vertex (min z) of its quadrant (x > 0 is
called left, y below the body centre is front), each ear = the highest vertex (max z) of the head
(y within a quarter of the body length of the nose) on its side. The human (david, standing along
z, arms along x, toes towards -y): head top = max z, nose = min y of the head (|x| below 6% of the
height, within 12% of the height of the top), each hand = extreme x (x > 0 left), each foot =
the lowest vertex of its side. TOSCA poses share vertex ids, so the same ids are
the landmarks of every pose. Usage: scripts/tosca_landmarks.py [DATA_DIR] (default ../shared/data).
"""
import os
import sys


def read_off(path):
    lines = open(path).read().split('\n')
    nv = int(lines[1].split()[0])
    return [tuple(map(float, lines[2 + k].split()[:3])) for k in range(nv)]


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..', '..', 'shared', 'data')
    out_dir = os.path.join(os.path.dirname(__file__), '..', 'datasets', 'landmarks', 'tosca')
    os.makedirs(out_dir, exist_ok=True)
    for c in ['cat', 'dog', 'horse']:
        V = read_off(os.path.join(data, 'tosca_hires', c + '0.off'))
        n = len(V)
        ys = [v[1] for v in V]
        yc = 0.5 * (min(ys) + max(ys))

        def foot(left, front):
            cand = [i for i in range(n) if (V[i][0] > 0) == left and (V[i][1] < yc) == front]
            return min(cand, key=lambda i: V[i][2])

        nose = min(range(n), key=lambda i: V[i][1])
        head = [i for i in range(n) if V[i][1] < V[nose][1] + 0.25 * (max(ys) - min(ys))]

        def ear(left):
            return max((i for i in head if (V[i][0] > 0) == left), key=lambda i: V[i][2])

        lm = [('nose', nose), ('tail_tip', max(range(n), key=lambda i: V[i][1])),
              ('front_left_foot', foot(True, True)), ('front_right_foot', foot(False, True)),
              ('hind_left_foot', foot(True, False)), ('hind_right_foot', foot(False, False)),
              ('left_ear', ear(True)), ('right_ear', ear(False))]
        with open(os.path.join(out_dir, c + '.txt'), 'w') as f:
            f.write('# TOSCA %s class: landmarks chosen on %s0 by a fixed rule (nose = min y, tail tip = max y,\n' % (c, c))
            f.write('# each foot = lowest z in its quadrant: x > 0 "left", y < body centre "front"; each ear = highest z\n')
            f.write('# of the head, y within a quarter of the body length of the nose, on its side), carried to the\n')
            f.write('# other poses by the TOSCA ground truth (vertex k of one pose is vertex k of every other).\n')
            f.write('# Made by scripts/tosca_landmarks.py; vertex ids are 0-based into tosca_hires/%sN.off.\n' % c)
            for name, i in lm:
                f.write('%d  # %s\n' % (i, name))
            # left/right mirror pairs (symmetry analysis, docs/statistics.md "Symmetry")
            f.write('pair front_left_foot front_right_foot\n')
            f.write('pair hind_left_foot hind_right_foot\n')
            f.write('pair left_ear right_ear\n')
    V = read_off(os.path.join(data, 'tosca_hires', 'david0.off'))
    n = len(V)
    zs = [v[2] for v in V]
    height = max(zs) - min(zs)
    top = max(range(n), key=lambda i: V[i][2])
    head = [i for i in range(n) if abs(V[i][0]) < 0.06 * height and V[i][2] > V[top][2] - 0.12 * height]
    lm = [('head_top', top), ('nose', min(head, key=lambda i: V[i][1])),
          ('left_hand', max(range(n), key=lambda i: V[i][0])), ('right_hand', min(range(n), key=lambda i: V[i][0])),
          ('left_foot', min((i for i in range(n) if V[i][0] > 0), key=lambda i: V[i][2])),
          ('right_foot', min((i for i in range(n) if V[i][0] < 0), key=lambda i: V[i][2]))]
    with open(os.path.join(out_dir, 'david.txt'), 'w') as f:
        f.write('# TOSCA david class: landmarks chosen on david0 by a fixed rule (head top = max z; nose = min y of\n')
        f.write('# the head, |x| < 6% and z within 12% of the height of the top; each hand = extreme x, x > 0 "left";\n')
        f.write('# each foot = lowest z of its side), carried to the other poses by the TOSCA ground truth.\n')
        f.write('# Made by scripts/tosca_landmarks.py; vertex ids are 0-based into tosca_hires/davidN.off.\n')
        for name, i in lm:
            f.write('%d  # %s\n' % (i, name))
        f.write('pair left_hand right_hand\n')
        f.write('pair left_foot right_foot\n')


if __name__ == '__main__':
    main()
