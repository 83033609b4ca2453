#!/usr/bin/env bash
# The invariance check of docs/parameterisation.md ("Invariance"): a mesh and four copies of it
# that differ only by a similarity (the same mesh added again, scaled by 10, moved, turned;
# scripts/similar_copies.py) go into one atlas through `atlas add`, and `atlas distances` prints
# their matrix, which must be 0 up to round-off.
# Usage: bash scripts/invariance_check.sh [MESH.off LANDMARKS.txt]
#   (default ../shared/data/tosca_hires/cat0.off with datasets/landmarks/tosca/cat.txt);
#   writes out/invariance/.
set -euo pipefail
cd "$(dirname "$0")/.."
MESH="${1:-../shared/data/tosca_hires/cat0.off}"
LM="${2:-datasets/landmarks/tosca/cat.txt}"
ATLAS=./build/bin/atlas
OUT=out/invariance
mkdir -p "$OUT"
python3 scripts/similar_copies.py "$MESH" "$OUT"
MESH=$(realpath "$MESH"); LM=$(realpath "$LM")  # a list's paths are read from its own folder
{
  echo "$MESH $LM shape original"
  for c in same x10 moved turned; do echo "$c.off $LM shape $c"; done
} > "$OUT/list.txt"
"$ATLAS" init "$OUT/copies.h5" --force > /dev/null
"$ATLAS" add "$OUT/copies.h5" --list "$OUT/list.txt" | grep -v "^  "
"$ATLAS" distances "$OUT/copies.h5" --json > "$OUT/distances.json"
python3 - "$OUT/distances.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
names = ['original', 'same', 'x10', 'moved', 'turned']
print('distances between the copies (order: ' + ', '.join(names) + ')')
for row in d['matrix']:
    print(' '.join('%9.2e' % x for x in row))
print('largest: %.2e' % max(max(r) for r in d['matrix']))
PY
