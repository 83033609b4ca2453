#!/usr/bin/env bash
# Correspondence evaluation on TOSCA (docs/evaluation.md): builds the benchmarks, then runs
#   build/bin/correspondence  -> out/correspondence/{table.md,curves.csv,curves.png}   (first 4 poses)
#   build/bin/correspondence --from 4 -> out/correspondence_heldout/...  (the next 4: poses the
#                                 preset was not chosen on)
#   build/bin/correspondence --classes david --poses 7 -> out/correspondence_david/...  (the human,
#                                 all 21 pairs of its 7 poses)
#   build/bin/missing_parts   -> out/missing_parts/{report.txt,synthetic/,horse/} (path PLYs)
# Needs the shared data (../shared/data or ATLAS_DATA_DIR). Extra arguments go to correspondence
# (e.g. --poses 6 --samples 1000).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${ATLAS_DATA_DIR:-../shared/data}"
bash scripts/build.sh >/dev/null
mkdir -p out/correspondence out/correspondence_heldout out/correspondence_david out/missing_parts
./build/bin/correspondence --out out/correspondence "$@" "$DATA" | tee out/correspondence/table.md
./build/bin/correspondence --from 4 --out out/correspondence_heldout "$@" "$DATA" | tee out/correspondence_heldout/table.md
./build/bin/correspondence --classes david --poses 7 --out out/correspondence_david "$@" "$DATA" | tee out/correspondence_david/table.md
./build/bin/missing_parts --out out/missing_parts "$DATA" | tee out/missing_parts/report.txt
