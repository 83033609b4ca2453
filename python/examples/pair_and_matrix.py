"""Two meshes registered and their distance, then the distance matrix of an atlas, plotted with
matplotlib when it is installed. Usage: pair_and_matrix.py A.off A.txt B.off B.txt ATLAS.h5 [OUT.png]"""
import sys

import numpy as np

import shapeatlas as sa

mesh_a, lm_a, mesh_b, lm_b, atlas_path = sys.argv[1:6]
grid = sa.Atlas(atlas_path).grid  # the atlas's grid, for both
a = sa.parameterise(mesh_a, lm_a, grid)  # its own landmark layout ...
b = sa.parameterise(mesh_b, lm_b, grid, standard=a.landmarks)  # ... which b's landmarks are sent to
reg = sa.register(a, b)
print(f"registration: E {reg.initial_energy:.5f} -> {reg.final_energy:.5f}, min Jacobian {reg.min_jacobian:.3f}")
print(f"distance {sa.shape_distance(a, b):.6f}")

d = sa.Atlas(atlas_path).distances()  # computes only the missing pairs, stores them
print(d["ids"])
print(np.array2string(d["matrix"], precision=4))
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.imshow(d["matrix"], cmap="viridis")
    plt.colorbar(label="elastic shape distance")
    plt.xticks(range(len(d["ids"])), d["ids"], rotation=90)
    plt.yticks(range(len(d["ids"])), d["ids"])
    plt.tight_layout()
    plt.savefig(sys.argv[6] if len(sys.argv) > 6 else "distances.png")
except ImportError:
    print("(matplotlib is not installed: no plot)")
