#!/usr/bin/env bash
# Builds the ASan+UBSan configuration and runs the mesh, landmark and command-line tests under it
# (the malformed-file corpus goes through the instrumented atlas binary).
# Usage: bash scripts/sanitize.sh [all]   ("all" runs the whole suite under the sanitizers)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DATLAS_SANITIZE=ON -DATLAS_BUILD_BENCH=OFF
if [ "${1:-}" = "all" ]; then
  cmake --build build-asan -j2
else
  cmake --build build-asan -j2 --target atlas test_mesh test_landmarks test_cli test_sphere test_atlas_io test_param test_cli_register
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in test_mesh test_landmarks test_cli test_sphere test_atlas_io test_param test_cli_register; do
  echo "== $t (ASan+UBSan)"
  ./build-asan/tests/$t
done
if [ "${1:-}" = "all" ]; then (cd build-asan && ctest -j2 --output-on-failure); fi
