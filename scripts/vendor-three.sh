#!/usr/bin/env bash
# Rebuilds third_party/three/three.min.js, the WebGL library of the interactive report pages, from
# the npm registry (needs the network; CI and the build never run this: the bundle is committed).
# three.js ships ES modules only, and browsers refuse ES modules from file:// pages, so the classes
# the viewer uses (third_party/three/entry.js) are bundled by esbuild into one classic script
# that defines the global THREE. Versions are pinned; the bundle is reproducible byte for byte.
set -euo pipefail
cd "$(dirname "$0")/.."
THREE_VERSION=0.187.0
ESBUILD_VERSION=0.28.2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp third_party/three/entry.js "$work/"
(cd "$work" && npm init -y > /dev/null && npm install --no-audit --no-fund "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION" > /dev/null &&
  npx esbuild entry.js --bundle --format=iife --global-name=THREE --minify --legal-comments=none --charset=ascii \
    --outfile=three.min.js)
cp "$work/three.min.js" third_party/three/three.min.js
cp "$work/node_modules/three/LICENSE" third_party/three/LICENSE
sha256sum third_party/three/three.min.js
