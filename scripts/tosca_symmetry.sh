#!/usr/bin/env bash
# Symmetry scores of TOSCA shapes (docs/statistics.md, "Symmetry"): for each of cat, dog and horse,
# an atlas of pose 0, the next pose and of a deliberately asymmetric copy of pose 0 (its front-left foot
# pushed outward by a smooth bump, scripts/deform_mesh.py), scored with atlas symmetry --all.
# Usage: bash scripts/tosca_symmetry.sh [DATA_DIR] [PUSH]   (default ../shared/data, 0.12 of the
# bounding-box diagonal); writes out/symmetry/.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-../shared/data}"
PUSH="${2:-0.12}"
ATLAS=./build/bin/atlas
OUT=out/symmetry
mkdir -p "$OUT"
for cls in cat dog horse; do
  LM=datasets/landmarks/tosca/$cls.txt
  k1=1  # the next pose there is (TOSCA's horses skip some numbers)
  while [ ! -f "$DATA/tosca_hires/$cls$k1.off" ]; do k1=$((k1 + 1)); done
  python3 scripts/deform_mesh.py "$DATA/tosca_hires/${cls}0.off" "$LM" front_left_foot "$OUT/${cls}0_deformed.off" \
    --push "$PUSH" 0 0 --radius 0.08
  "$ATLAS" init "$OUT/$cls.h5" --force > /dev/null
  "$ATLAS" add "$OUT/$cls.h5" "$DATA/tosca_hires/${cls}0.off" "$DATA/tosca_hires/$cls$k1.off" "$OUT/${cls}0_deformed.off" \
    --landmarks "$LM" "$LM" "$LM" | grep -v "^  "
  "$ATLAS" symmetry "$OUT/$cls.h5" --all --store --json > "$OUT/$cls.json"
  "$ATLAS" symmetry "$OUT/$cls.h5" s000001 --export "$OUT/${cls}_export" --force > /dev/null
  python3 - "$OUT/$cls.json" <<'PY'
import json, sys
for s in json.load(open(sys.argv[1]))['shapes']:
    print('%-16s asymmetry %.4f  chord %.4f  %.1f s' % (s['name'], s['asymmetry'], s['chord'], s['seconds']))
PY
done
