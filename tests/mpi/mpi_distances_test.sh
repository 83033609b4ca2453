#!/usr/bin/env bash
# The MPI runner of `atlas distances` (docs/cluster.md), on this machine:
#  1. mpirun -n 3 --oversubscribe gives the single-process matrix bit for bit, with every rank
#     computing pairs; so do 2 ranks of 2 threads each and a job of one rank;
#  2. a worker rank killed (SIGKILL) mid-run, then the whole job stopped (SIGTERM to mpirun) in the
#     rerun: each rerun computes exactly the pairs that were not committed, and the finished
#     matrix is again the single-process one.
# Usage: mpi_distances_test.sh ATLAS MPIRUN WORKDIR
set -euo pipefail
ATLAS=$1 MPIRUN=$2 W=$3
# root in CI; shared-memory single copy needs ptrace rights that containers often lack
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
export OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=1 ATLAS_FIXED_THREADS=1
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
rm -rf "$W" && mkdir -p "$W" && cd "$W"
fail() { echo "FAILED: $*"; exit 1; }

# eight creatures on a 24 x 48 grid: 28 pairs of about 0.2 s each
"$ATLAS" synth c --count 8 --seed 3 --subdivisions 3 --n-theta 24 --n-phi 48 > /dev/null
"$ATLAS" init a.h5 --n-theta 24 --n-phi 48 > /dev/null
for i in 0 1 2 3 4 5 6 7; do echo "c/creature$i.off c/creature$i.landmarks.txt creature"; done > list.txt
"$ATLAS" add a.h5 --list list.txt > /dev/null
for f in single mpi mpi22 mpi1; do cp a.h5 $f.h5; done
TOTAL=28
# the interrupted runs use the same creatures on the 72 x 144 grid (about four times the work per
# pair), so that a stop lands mid-run: on 24 x 48 two ranks finished the pairs left before SIGTERM
# reached them, and on 48 x 96, with faster distances, the stopped job left only 4 of 28 (2026-12-24)
"$ATLAS" init k.h5 --n-theta 72 --n-phi 144 > /dev/null
"$ATLAS" add k.h5 --list list.txt > /dev/null
for f in ksingle kill; do cp k.h5 $f.h5; done

# pairs committed in an atlas: (computed entries - diagonal) / 2, from `atlas info`
committed() {
  local e
  e=$("$ATLAS" info "$1" 2> /dev/null | sed -n 's/.*distance matrix \([0-9]*\) of.*/\1/p')
  if [ -z "$e" ]; then echo 0; else echo $(((e - 8) / 2)); fi
}
same_matrix() {  # same_matrix A.json B.json: the "matrix" entries equal bitwise (JSON keeps 17 digits)
  "$PY" -c 'import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(0 if a["matrix"]==b["matrix"] else 1)' "$1" "$2"
}
field() { "$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }

OMP_NUM_THREADS=2 "$ATLAS" distances single.h5 --json > single.json  # the matrix is the same on any thread count
"$MPIRUN" -n 3 "$ATLAS" distances mpi.h5 --mpi --json > mpi.json 2> mpi.err || { cat mpi.err; fail "mpirun -n 3"; }
same_matrix single.json mpi.json || fail "the 3-rank matrix differs from the single-process one"
"$PY" -c 'import json,sys; p=json.load(open(sys.argv[1]))["pairs_per_rank"]; sys.exit(0 if len(p)==3 and sum(p)==28 and min(p)>0 else 1)' mpi.json ||
  fail "every rank should compute pairs: $(field mpi.json pairs_per_rank)"
echo "3 ranks: the matrix equals the single-process one; pairs per rank $(field mpi.json pairs_per_rank)"
# two ranks of two compute threads each (unbound, so OpenMP sees both cores)
OMP_NUM_THREADS=2 "$MPIRUN" -n 2 --bind-to none "$ATLAS" distances mpi22.h5 --mpi --json > mpi22.json 2> mpi22.err ||
  { cat mpi22.err; fail "mpirun -n 2 with 2 threads"; }
same_matrix single.json mpi22.json || fail "the 2 x 2-thread matrix differs from the single-process one"
[ "$(field mpi22.json threads_per_rank)" = 2 ] || fail "2 threads per rank expected"
# a job of one rank, on three of the shapes: the block of the whole matrix
"$MPIRUN" -n 1 "$ATLAS" distances mpi1.h5 --mpi --shapes s000001,s000002,s000003 --json > mpi1.json 2> mpi1.err ||
  { cat mpi1.err; fail "mpirun -n 1"; }
"$PY" -c 'import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(0 if [r[:3] for r in a["matrix"][:3]]==b["matrix"] else 1)' single.json mpi1.json ||
  fail "the 1-rank block differs from the single-process matrix"
echo "2 ranks x 2 threads and 1 rank: the same matrices"

OMP_NUM_THREADS=2 "$ATLAS" distances ksingle.h5 --json > ksingle.json

# wait_for FILE N PID: until N pairs are committed (or the job ended)
wait_for() {
  for _ in $(seq 1 1200); do
    [ "$(committed "$1")" -ge "$2" ] && return 0
    kill -0 "$3" 2> /dev/null || return 0
    sleep 0.05
  done
}
# rank_of JOB R: the pid of rank R among mpirun's children (from /proc: procps may not be installed)
rank_of() {
  local d p ppid key value
  for d in /proc/[0-9]*; do
    p=${d#/proc/}
    ppid=""
    while read -r key value; do [ "$key" = "PPid:" ] && { ppid=$value; break; }; done < "$d/status" 2> /dev/null || true
    [ "$ppid" = "$1" ] || continue
    if tr '\0' '\n' < "$d/environ" 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$2"; then echo "$p"; return 0; fi
  done
  return 0
}
"$MPIRUN" -n 3 "$ATLAS" distances kill.h5 --mpi --batch 1 > kill1.log 2>&1 &
JOB=$!
# rank 1 is looked for as soon as it starts (looked for after the commits, a fast job's rank had
# sometimes finished its pairs and gone), then killed once two pairs are committed
victim=""
for _ in $(seq 1 400); do
  victim=$(rank_of $JOB 1)
  [ -n "$victim" ] && break
  kill -0 $JOB 2> /dev/null || break
  sleep 0.025
done
[ -n "$victim" ] || fail "no rank 1 found among mpirun's children"
wait_for kill.h5 2 $JOB
kill -KILL "$victim" 2> /dev/null || fail "rank 1 (pid $victim) had ended before two pairs were committed"
if wait $JOB; then status=0; else status=$?; fi
c1=$(committed kill.h5)
echo "worker rank killed (pid $victim, mpirun exit $status): $c1 of $TOTAL pairs committed"
[ "$status" -ne 0 ] || fail "mpirun should fail when a rank is killed"
[ "$c1" -ge 2 ] && [ "$c1" -lt $TOTAL ] || fail "the kill should leave some pairs committed and some not ($c1)"

"$MPIRUN" -n 2 "$ATLAS" distances kill.h5 --mpi --batch 1 --json > kill2.json 2> kill2.log &
JOB=$!
wait_for kill.h5 $((c1 + 2)) $JOB
kill -TERM $JOB 2> /dev/null || true
if wait $JOB; then status=0; else status=$?; fi
c2=$(committed kill.h5)
echo "whole job stopped (mpirun exit $status): $c2 of $TOTAL pairs committed"
[ "$c2" -ge "$c1" ] || fail "committed pairs were lost ($c1 -> $c2)"
[ "$c2" -lt $TOTAL ] || fail "the stopped job should leave pairs to compute ($c2)"

"$MPIRUN" -n 3 "$ATLAS" distances kill.h5 --mpi --json > rest.json 2> rest.log || { cat rest.log; fail "the rerun"; }
computed=$(field rest.json computed)
reused=$(field rest.json reused)
echo "rerun: $computed pairs computed, $reused reused"
[ "$computed" -eq $((TOTAL - c2)) ] || fail "the rerun computed $computed pairs, expected $((TOTAL - c2))"
[ "$reused" -eq "$c2" ] || fail "the rerun reused $reused pairs, expected $c2"
same_matrix ksingle.json rest.json || fail "the resumed matrix differs from the single-process one"
echo "PASSED"
