#!/usr/bin/env bash
# Retrieval on TOSCA cats, dogs and horses (8 poses each, the atlas of scripts/classify_tosca.sh):
# every shape is the query with itself left out (atlas query --shape ID --k K), and the pruned
# neighbours are compared with the brute-force ranking, which is the stored distance matrix
# (atlas distances: the same distance function, options and argument order, docs/statistics.md
# "Retrieval"); a few queries are also run with --brute-force, for its time. Prints the skipped
# fraction and the times; writes out/query/ (the JSON of every query, summary.json).
# Usage: bash scripts/query_tosca.sh [DATA_DIR] [K] [BRUTE_QUERIES]   (default ../shared/data, 3, 3)
# TIMING="s000007 s000016" also runs those queries pruned and --brute-force back to back
# (out/query/timing/), the fair time comparison on a loaded machine.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${1:-../shared/data}"
K="${2:-3}"
NBRUTE="${3:-3}"
ATLAS=./build/bin/atlas
OUT=out/query
A="$OUT/tosca.h5"
mkdir -p "$OUT/k$K" "$OUT/brute"
if [ ! -f "$A" ]; then
  bash scripts/tosca_list.sh "$DATA" > "$OUT/list.txt"
  "$ATLAS" init "$A.part" --force
  "$ATLAS" add "$A.part" --list "$OUT/list.txt" | grep -v "^  "
  mv "$A.part" "$A"
fi
echo "load before the queries: $(cat /proc/loadavg)"
ids=$("$ATLAS" info "$A" --json | python3 -c 'import json,sys; print(" ".join(s["id"] for s in json.load(sys.stdin)["shape_list"] if s["parameterised"]))')
for id in $ids; do
  f="$OUT/k$K/$id.json"
  if [ ! -s "$f" ]; then "$ATLAS" query "$A" --shape "$id" --k "$K" --json > "$f.part" 2> /dev/null; mv "$f.part" "$f"; fi
done
echo "load after the queries: $(cat /proc/loadavg)"
n=0
for id in $ids; do
  [ "$n" -lt "$NBRUTE" ] || break
  f="$OUT/brute/$id.json"
  if [ ! -s "$f" ]; then "$ATLAS" query "$A" --shape "$id" --k "$K" --json --brute-force > "$f.part" 2> /dev/null; mv "$f.part" "$f"; fi
  n=$((n + 1))
done
# the brute force: every pair (reused when stored already)
if [ ! -s "$OUT/matrix.json" ]; then
  "$ATLAS" distances "$A" --json > "$OUT/matrix.json.part" 2> /dev/null
  mv "$OUT/matrix.json.part" "$OUT/matrix.json"
fi
echo "load at the end: $(cat /proc/loadavg)"
python3 scripts/query_compare.py "$OUT" "$K"
if [ -n "${TIMING:-}" ]; then
  mkdir -p "$OUT/timing"
  for id in $TIMING; do
    echo "== $id, load $(cat /proc/loadavg)"
    "$ATLAS" query "$A" --shape "$id" --k "$K" 2> /dev/null | tail -1
    "$ATLAS" query "$A" --shape "$id" --k "$K" --brute-force 2> /dev/null | tail -1
  done
fi
