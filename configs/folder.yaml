# Building an atlas from a folder of meshes: every mesh of meshes/ with the landmark file of the
# same stem in landmarks/ (meshes/NAME.off + landmarks/NAME.txt), one class, and only the stages
# that put the shapes into the atlas and check them. Copy this file next to your folders and run
#   atlas run folder.yaml
# then `atlas info atlas.h5`, or add the statistics stages (configs/statistics.yaml). Keys: docs/config.md.
atlas: atlas.h5
grid: [72, 144]
shapes:
  - {glob: "meshes/*.off", landmarks: "landmarks/{stem}.txt", label: ""}
stages: [validate, parameterise]
