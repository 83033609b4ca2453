#!/usr/bin/env bash
# The main job on the shipped default data: install, build, then validate the shipped meshes
# (datasets/meshes, CC0 / public domain) and a generated family of synthetic creatures, and
# print a summary. Outputs go to out/demo/ and are replaced on every run (--force).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ATLAS=./build/bin/atlas
mkdir -p out/demo
echo "== validating the shipped meshes (datasets/meshes)"
"$ATLAS" validate -q datasets/meshes/*.off
echo "== generating 4 synthetic creatures with landmarks (out/demo/creatures)"
"$ATLAS" synth out/demo/creatures --count 4 --seed 7 --force
echo "== validating them with their landmark files"
"$ATLAS" validate -q out/demo/creatures/creature{0,1,2,3}.off \
  --landmarks out/demo/creatures/creature{0,1,2,3}.landmarks.txt
echo "== building an atlas of the creatures (out/demo/creatures.h5)"
"$ATLAS" init out/demo/creatures.h5 --force
for i in 0 1 2 3; do echo "creatures/creature$i.off creatures/creature$i.landmarks.txt creature"; done > out/demo/creatures.list
"$ATLAS" add out/demo/creatures.h5 --list out/demo/creatures.list
"$ATLAS" info out/demo/creatures.h5
echo "== registering creature1 onto creature0, both parameterised from their meshes by atlas add (out/demo/registration)"
"$ATLAS" register out/demo/creatures.h5 --fixed s000001 --moving s000002 --export out/demo/registration --force
echo "== parameterising a shipped mesh (out/demo/bunny.grid.txt)"
"$ATLAS" param datasets/meshes/bunny.off -o out/demo/bunny.grid.txt --sphere-mesh out/demo/bunny_sphere.off --force
echo "== a config-driven study (configs/demo.yaml): 3 classes of 5 creatures, 3 query creatures, every stage, a report"
"$ATLAS" synth out/demo/study/straight --count 5 --seed 11 --subdivisions 3 --knee-bend 0 --tail-bend 20 --force > /dev/null
"$ATLAS" synth out/demo/study/bent --count 5 --seed 12 --subdivisions 3 --knee-bend 50 --tail-bend 20 --force > /dev/null
"$ATLAS" synth out/demo/study/tail_down --count 5 --seed 13 --subdivisions 3 --knee-bend 0 --tail-bend -70 --force > /dev/null
# one more creature of each class from other seeds: the queries (classified, not added)
"$ATLAS" synth out/demo/study/queries/straight --count 1 --seed 21 --subdivisions 3 --knee-bend 0 --tail-bend 20 --force > /dev/null
"$ATLAS" synth out/demo/study/queries/bent --count 1 --seed 22 --subdivisions 3 --knee-bend 50 --tail-bend 20 --force > /dev/null
"$ATLAS" synth out/demo/study/queries/tail_down --count 1 --seed 23 --subdivisions 3 --knee-bend 0 --tail-bend -70 --force > /dev/null
rm -f out/demo/study/creatures.h5
"$ATLAS" run configs/demo.yaml
if [ -f build/python/shapeatlas/__init__.py ]; then
  echo "== the Python package (docs/python.md): the study's atlas read from Python"
  PYTHONPATH=build/python /usr/bin/python3 - << 'PY'
import numpy as np
import shapeatlas as sa
atlas = sa.Atlas("out/demo/study/creatures.h5")
info = atlas.info()
print(f"{info['shapes']} shapes in classes {info['classes']}, means {atlas.mean_names()}")
d = atlas.stored_distances()
print(f"distance matrix {d['matrix'].shape}, mean off-diagonal distance {d['matrix'][~np.eye(len(d['ids']), dtype=bool)].mean():.4f}")
pca = atlas.pca_model()
print("PCA eigenvalues", np.array2string(pca["variance"][:4], precision=6) if pca else "(no PCA model)")
PY
fi
echo "demo finished: see out/demo/ (the study's report: out/demo/study/report/index.html)"
