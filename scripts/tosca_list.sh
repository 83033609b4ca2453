#!/usr/bin/env bash
# The `atlas add --list` lines for the first N poses of each TOSCA class (mesh, the class landmark
# file of datasets/landmarks/tosca/, the class as label), shared by the TOSCA scripts.
# Usage: bash scripts/tosca_list.sh DATA_DIR [N] [CLASSES]   (default 8, "cat dog horse"); prints the list.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="$1"
N="${2:-8}"
CLASSES="${3:-cat dog horse}"
for cls in $CLASSES; do
  n=0
  for k in $(seq 0 40); do
    f="$DATA/tosca_hires/$cls$k.off"
    [ -f "$f" ] || continue
    echo "$(realpath "$f") $(realpath datasets/landmarks/tosca/$cls.txt) $cls"
    n=$((n + 1))
    [ "$n" -lt "$N" ] || break
  done
done
