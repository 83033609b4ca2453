# Statistics on an existing atlas (built by `atlas add` or another config): no shapes are given,
# so only stages that read the atlas run: class means and the mean of all shapes, tangent PCA,
# the distance matrix with leave-one-out k-NN classification, and the report. Re-running after
# `atlas add` brings only what the new shapes change up to date. Keys: docs/config.md.
atlas: atlas.h5
stages: [mean, pca, distances, classify, report]
mean: {per_class: true, max_iterations: 12}
pca: {mean: all, modes: 5}
distances: {batch: 8}
classify: {k: [1, 3, 5]}
report: {dir: report, modes: 3}
