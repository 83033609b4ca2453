#!/usr/bin/env bash
# Installs every Debian package that ShapeAtlas's build, tests and demo need.
# Does nothing (and needs no network) when they are all present already.
# --browser: also Debian's chromium, for the headless test of the report's interactive pages
# (scripts/test.sh asks for it); when it cannot be installed the script says so and goes on, and
# that test reports itself skipped.
set -euo pipefail
BROWSER=0
if [ "${1:-}" = "--browser" ]; then BROWSER=1; fi

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libspectra-dev libopenmesh-dev
  libhdf5-dev hdf5-tools
  catch2 libcli11-dev nlohmann-json3-dev liblbfgspp-dev libyaml-cpp-dev zlib1g-dev
  libopenmpi-dev openmpi-bin                                  # optional: the MPI runner (docs/cluster.md)
  pybind11-dev python3-dev python3-numpy python3-pytest       # optional: the Python package (docs/python.md)
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

browser_missing=0
if [ $BROWSER -eq 1 ] && ! command -v chromium chromium-browser google-chrome > /dev/null; then browser_missing=1; fi  # the names the test looks for

if [ ${#missing[@]} -eq 0 ] && [ $browser_missing -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# the package lists: required for missing build packages; for the browser alone a failed update
# (an offline machine) only means the browser test is skipped
if [ ${#missing[@]} -gt 0 ]; then
  $SUDO apt-get update -qq
else
  $SUDO apt-get update -qq || echo "install-deps: apt-get update failed; trying with the package lists as they are"
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if [ $browser_missing -eq 1 ]; then
  echo "install-deps: installing chromium (the browser test of the report)"
  $SUDO apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core > /dev/null ||
    echo "install-deps: chromium could not be installed; the browser test will be skipped"
fi
