#!/usr/bin/env bash
# Leave-one-out classification of TOSCA cats, dogs and horses (8 poses each, the class landmarks
# of datasets/landmarks/tosca/, one 8-landmark layout for all three classes) by the elastic
# distance and by the q-map baseline without registration (docs/statistics.md).
# Usage: bash scripts/classify_tosca.sh [DATA_DIR]   (default ../shared/data); writes out/classify/.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-../shared/data}"
ATLAS=./build/bin/atlas
OUT=out/classify
mkdir -p "$OUT"
bash scripts/tosca_list.sh "$DATA" > "$OUT/list.txt"
"$ATLAS" init "$OUT/tosca.h5" --force
time "$ATLAS" add "$OUT/tosca.h5" --list "$OUT/list.txt" | grep -v "^  "
time "$ATLAS" classify "$OUT/tosca.h5" --loo --k 1,3 --baseline
"$ATLAS" classify "$OUT/tosca.h5" --loo --k 1,3 --baseline --json > "$OUT/classify.json"
echo "wrote $OUT/classify.json"
