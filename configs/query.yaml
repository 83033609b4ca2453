# Classification and retrieval queries on an existing atlas: new meshes are compared with the
# atlas's shapes without being added to them. For each query the 5 nearest shapes by the elastic
# distance (the exact, pruned retrieval of `atlas query`), its class by the 5-NN vote and its
# nearest class mean; `atlas run` prints one line per query and the report lists them all.
# Here: the demo atlas (run `bash scripts/demo.sh` first) and three creatures with knees half
# bent (25 degrees: between the demo's straight and bent classes) and a level tail, which this
# generates:
#   atlas synth out/demo/query --count 3 --seed 31 --subdivisions 3 --knee-bend 25 --tail-bend 0 --force
# They have no label (unknown class); give one (`label: bent`) to have the report mark the
# prediction right or wrong. Re-running computes only queries whose mesh, landmarks or options
# changed, or when the atlas's shapes or class means did. Only the query and report stages run,
# so the atlas's means and distances are used as they are. Keys: docs/config.md.
atlas: ../out/demo/study/creatures.h5
queries:
  - {glob: "../out/demo/query/creature*.off", landmarks: "../out/demo/query/{stem}.landmarks.txt"}
query: {k: 5, class_means: true}
stages: [query, report]
report: {dir: ../out/demo/query/report, title: "Queries on the demo atlas: creatures with half-bent knees", frame: 140}
