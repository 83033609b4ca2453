#!/usr/bin/env bash
# The whole test suite: install the packages, build the Release tree in build/ (the library, the
# atlas program and the test executables; the benchmarks are built by scripts/build.sh), run every
# test with CTest. Tests on real data read ../shared/data (or $ATLAS_DATA_DIR) and are reported as
# skipped when it is absent. Labels: `ctest -L fast`, `-L slow`, `-L data` (docs/testing.md).
# Debian's chromium is installed too, for the headless test of the report's interactive pages
# (skipped, and said so, when it cannot be).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --browser
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target atlas_tests
cd build
ctest --output-on-failure -j"$(nproc)"
