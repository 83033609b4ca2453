"""ShapeAtlas for Python: elastic shape analysis of genus-0 surfaces (docs/python.md).

Kurtek, Srivastava, Klassen & Laga, "Landmark-Guided Elastic Shape Analysis of
Spherically-Parameterized Surfaces" (Eurographics 2013). Surfaces are maps f: S^2 -> R^3 sampled on
a Grid, float64 arrays of shape (N, 3); shapes are PreShapes (centred, unit area, landmarks at
standard positions).

    import shapeatlas as sa
    a = sa.parameterise("cat0.off", "cat0.txt", sa.Grid(36, 72))
    b = sa.parameterise("cat1.off", "cat1.txt", sa.Grid(36, 72), standard=a.landmarks)
    sa.shape_distance(a, b)

    atlas = sa.Atlas.create("cats.h5", sa.Grid(36, 72))
    atlas.add([("cat0.off", "cat0.txt", "cat", ""), ("cat1.off", "cat1.txt", "cat", "")])
    atlas.distances()["matrix"]

The computations are the C++ library's (the same calls the `atlas` commands make); long calls
release the GIL. Errors raise shapeatlas.Error (IoError, NumericalError, InvalidArgument,
AtlasBusy), whose message names the file and the problem.
"""
import sys as _sys

try:
    import numpy as _numpy  # noqa: F401  (the native module's arrays are NumPy arrays)
except ImportError as _e:  # say so, instead of the native module's bare "initialization failed"
    raise ImportError(
        "shapeatlas needs NumPy in this interpreter (" + _sys.executable + "): the package is built for "
        "Debian's /usr/bin/python3 with python3-numpy (docs/python.md); run it with that interpreter "
        "or install numpy for this one") from _e

from ._core import (  # noqa: F401
    Atlas,
    AtlasBusy,
    Error,
    ExpMap,
    Geodesic,
    Grid,
    InvalidArgument,
    IoError,
    KarcherIteration,
    KarcherMean,
    LogMap,
    NumericalError,
    PreShape,
    Registration,
    TangentPca,
    exp_map,
    geodesic,
    inner,
    karcher_mean,
    l2_norm,
    log_map,
    norm,
    parameterise,
    q_map,
    read_mesh,
    read_mesh_input,
    read_surface_pair,
    register,
    shape_distance,
    tangent_pca,
)
from ._core import __version__  # noqa: F401
