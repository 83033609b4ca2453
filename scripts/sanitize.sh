#!/usr/bin/env bash
# The AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) and the fast tests under
# it: every unit test, the malformed-file corpus and the command-line tests through the
# instrumented atlas program. Usage: bash scripts/sanitize.sh [all]   ("all": every test)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
# -O1 with line tables: quick to build, readable reports; assertions (Eigen's bounds checks) stay on
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
      -DATLAS_SANITIZE=ON -DATLAS_BUILD_BENCH=OFF -DATLAS_INSTALL=OFF
cmake --build build-asan -j"$(nproc)" --target atlas_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp"  # HDF5's own leaks on damaged files
cd build-asan
if [ "${1:-}" = "all" ]; then
  ctest --output-on-failure -j"$(nproc)"
else
  ctest --output-on-failure -j"$(nproc)" -L fast
fi
