# The TOSCA study: four poses each of cats, dogs and horses (TOSCA high resolution, in the
# workplace's shared data at ../../shared/data/tosca_hires; change the globs to where yours are),
# with the class landmark files shipped in datasets/landmarks/tosca (one file per class: the poses
# share their vertex numbering). Class means, tangent PCA at the mean of all twelve, the distance
# matrix with leave-one-out classification, symmetry scores and the report.
# About an hour on 2 cores at the default grid (the means dominate). Keys: docs/config.md.
atlas: ../out/tosca/tosca.h5
grid: [72, 144]
shapes:
  - {glob: "../../shared/data/tosca_hires/cat[0-3].off", landmarks: "../datasets/landmarks/tosca/cat.txt", label: cat}
  - {glob: "../../shared/data/tosca_hires/dog[0-3].off", landmarks: "../datasets/landmarks/tosca/dog.txt", label: dog}
  - {glob: "../../shared/data/tosca_hires/horse[0567].off", landmarks: "../datasets/landmarks/tosca/horse.txt", label: horse}
stages: [validate, parameterise, mean, pca, distances, classify, symmetry, report]
mean: {per_class: true, max_iterations: 8}
pca: {mean: all, modes: 5}
classify: {k: [1, 3]}
report:
  dir: ../out/tosca/report
  title: "TOSCA cats, dogs and horses"
  geodesics: [[cat0, horse0], [dog0, dog1]]
