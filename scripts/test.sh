#!/usr/bin/env bash
# The whole test suite: install, build, run every test with CTest.
# Tests on real data read ../shared/data (or $ATLAS_DATA_DIR) and say SKIPPED when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure -j"$(nproc)"
