#!/usr/bin/env bash
# Correspondence evaluation on TOSCA (docs/evaluation.md): builds the benchmarks, then runs
#   build/bin/correspondence  -> out/correspondence/{table.md,curves.csv,curves.png}
#   build/bin/missing_parts   -> out/missing_parts/{report.txt,synthetic/,horse/} (path PLYs)
# Needs the shared data (../shared/data or ATLAS_DATA_DIR). Extra arguments go to correspondence
# (e.g. --poses 6 --samples 1000).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${ATLAS_DATA_DIR:-../shared/data}"
bash scripts/build.sh >/dev/null
mkdir -p out/correspondence out/missing_parts
./build/bin/correspondence --out out/correspondence "$@" "$DATA" | tee out/correspondence/table.md
./build/bin/missing_parts --out out/missing_parts "$DATA" | tee out/missing_parts/report.txt
