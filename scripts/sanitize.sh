#!/usr/bin/env bash
# The AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) and the fast tests under
# it: every unit test, the malformed-file corpus and the command-line tests through the
# instrumented atlas program. Usage: bash scripts/sanitize.sh [all]   ("all": every test)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
# -O1 with line tables: quick to build, readable reports; assertions (Eigen's bounds checks) stay on;
# without MPI and the Python module (their runtimes' own allocations would read as leaks)
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
      -DATLAS_SANITIZE=ON -DATLAS_BUILD_BENCH=OFF -DATLAS_INSTALL=OFF \
      -DATLAS_WITH_MPI=OFF -DATLAS_WITH_PYTHON=OFF
if [ "${1:-}" = "all" ]; then target=atlas_tests; else target=atlas_fast_tests; fi
cmake --build build-asan -j"$(nproc)" --target "$target"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp"  # HDF5's own leaks on damaged files
cd build-asan
if [ "${1:-}" = "all" ]; then
  ctest --output-on-failure -j"$(nproc)"
else
  # Left out of the instrumented fast run (CI's time budget): the checks that a result is bitwise
  # the same on 1 and 2 threads (they rerun code the other tests instrument, 75-80 s each under
  # ASan), the exp map's long convergence check (120 s; the exp map runs instrumented in the
  # PCA, mode and sampling tests), and the command-line runs of classify, query and distances
  # (40-75 s each: dozens of distances through code the unit tests instrument; their own parts,
  # retrieval, k-NN and the distance matrix, run instrumented in test_retrieval, test_stats and
  # the --plan/--merge test). `bash scripts/sanitize.sh all` runs everything.
  ctest --output-on-failure -j"$(nproc)" -L fast \
        -E "bitwise the same (path )?on 1 and 2 threads|^exp: zero is mu|^atlas classify --loo|^atlas query: pruned|^query_in_atlas|^atlas distances: symmetric"
fi
