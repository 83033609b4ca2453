#!/usr/bin/env bash
# Scaling of `atlas distances --mpi` (docs/cluster.md): N creatures on the default grid, the
# whole matrix from scratch with 1, 2 (and more, given as arguments) ranks of one thread each,
# next to the single-process command on 1 and 2 threads. Prints a table; efficiency =
# T(1 rank) / (P T(P ranks)). Usage: bench/mpi_scaling.sh [N=8] [RANKS...=1 2]
set -euo pipefail
cd "$(dirname "$0")/.."
ATLAS=$PWD/build/bin/atlas
N=${1:-8}
shift || true
RANKS=("$@")
[ ${#RANKS[@]} -gt 0 ] || RANKS=(1 2)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
export ATLAS_FIXED_THREADS=1
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
"$ATLAS" synth "$W/c" --count "$N" --seed 5 > /dev/null
"$ATLAS" init "$W/a.h5" > /dev/null
for ((i = 0; i < N; ++i)); do echo "c/creature$i.off c/creature$i.landmarks.txt creature"; done > "$W/list.txt"
"$ATLAS" add "$W/a.h5" --list "$W/list.txt" > /dev/null
pairs=$((N * (N - 1) / 2))
secs() { "${PY:-/usr/bin/python3}" -c 'import json,sys; print("%.2f" % json.load(open(sys.argv[1]))["seconds"])' "$1"; }
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg); $N shapes, $pairs pairs, grid 72 x 144"
printf "| run | wall s | s per pair | speed-up | efficiency |\n|---|---:|---:|---:|---:|\n"
for t in 1 2; do
  cp "$W/a.h5" "$W/t.h5"
  OMP_NUM_THREADS=$t "$ATLAS" distances "$W/t.h5" --json > "$W/t$t.json"
  s=$(secs "$W/t$t.json")
  printf "| one process, %d thread(s) | %s | %.3f | | |\n" "$t" "$s" "$(echo "$s / $pairs" | bc -l)"
done
base=""
for p in "${RANKS[@]}"; do
  cp "$W/a.h5" "$W/m.h5"
  OMP_NUM_THREADS=1 mpirun -n "$p" --oversubscribe "$ATLAS" distances "$W/m.h5" --mpi --json > "$W/m$p.json" 2> /dev/null
  s=$(secs "$W/m$p.json")
  [ -n "$base" ] || base=$(echo "$s * $p" | bc -l)
  "${PY:-/usr/bin/python3}" -c 'import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(0 if a["matrix"]==b["matrix"] else 1)' "$W/t1.json" "$W/m$p.json" ||
    echo "(the $p-rank matrix differs from the single-process one)"
  printf "| MPI, %d rank(s) x 1 thread | %s | %.3f | %.2f | %.0f%% |\n" "$p" "$s" "$(echo "$s / $pairs" | bc -l)" \
    "$(echo "$base / $s" | bc -l)" "$(echo "100 * $base / ($p * $s)" | bc -l)"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
