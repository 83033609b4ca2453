"""An atlas from a folder of meshes (NAME.off with NAME.landmarks.txt), its Karcher mean, tangent
PCA at the mean, the eigenvalues. Usage: quickstart.py FOLDER ATLAS.h5 [N_THETA N_PHI]"""
import glob
import sys

import shapeatlas as sa

folder, path = sys.argv[1], sys.argv[2]
grid = sa.Grid(*map(int, sys.argv[3:5])) if len(sys.argv) > 4 else sa.Grid()  # default 72 x 144
atlas = sa.Atlas.create(path, grid, overwrite=True)
meshes = sorted(glob.glob(folder + "/*.off"))
added = atlas.add([(m, m[:-4] + ".landmarks.txt", "", "") for m in meshes])
print(len(added["added"]), "shapes added;", len(added["failed"]), "failed")
mean = atlas.mean("all")  # Karcher mean of every shape, stored as mean:all
print("mean:", len(mean.trace) - 1, "iterations, sum of squared distances", mean.trace[-1].sum_squares)
pca = atlas.pca("all")  # tangent PCA at it, stored as the atlas's PCA model
print("eigenvalues", pca.variance)
print("explained", pca.explained)
