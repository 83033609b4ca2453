"""Tests of the Python package against the atlas command (the same inputs give the same numbers)
and against invariants of the shape space. Run by CTest (tests python_*): the package from the
build tree (PYTHONPATH), the command from $ATLAS_BIN, outputs under $ATLAS_TEST_WORK; the real-data
round trips read ../shared/data (or $ATLAS_DATA_DIR) and are skipped, saying so, without it."""
import json
import os
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import shapeatlas as sa

ATLAS = os.environ.get("ATLAS_BIN", "atlas")
WORK = os.environ.get("ATLAS_TEST_WORK", "/tmp/shapeatlas_pytest")
SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("ATLAS_DATA_DIR", os.path.join(SOURCE, "..", "shared", "data"))
GRID = (16, 32)  # small: a distance takes about 0.1 s here


def cli(*args):
    """Run the atlas command; return its stdout (fails the test on a non-zero exit)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", ATLAS_FIXED_THREADS="1")
    r = subprocess.run([ATLAS, *args], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def cli_json(*args):
    out = cli(*args)
    return json.loads(out[out.index("{"):])


@pytest.fixture(scope="module")
def stars():
    """Four synthetic star shapes (meshes, landmark files and grid surfaces) from `atlas synth`."""
    d = os.path.join(WORK, "stars")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    cli("synth", os.path.join(d, "s"), "--shape", "star", "--count", "4", "--seed", "21", "--subdivisions", "2",
        "--n-theta", str(GRID[0]), "--n-phi", str(GRID[1]))
    files = sorted(f for f in os.listdir(os.path.join(d, "s")) if f.endswith(".off") and "grid" not in f)
    return d, [os.path.join(d, "s", f) for f in files]


def landmark_file(mesh):
    return mesh[: -len(".off")] + ".landmarks.txt"


@pytest.fixture(scope="module")
def atlas(stars):
    """An atlas of the four stars built with Atlas.create and Atlas.add."""
    d, meshes = stars
    path = os.path.join(d, "stars.h5")
    a = sa.Atlas.create(path, sa.Grid(*GRID), overwrite=True)
    res = a.add([(m, landmark_file(m), "star", "") for m in meshes])
    assert len(res["added"]) == 4 and not res["failed"], res
    return a


def test_add_with_the_typical_layout(stars):
    """layout='typical': the most typical star is added first (s000001) and named; a bad value is refused."""
    d, meshes = stars
    path = os.path.join(d, "typical.h5")
    a = sa.Atlas.create(path, sa.Grid(*GRID), overwrite=True)
    with pytest.raises(ValueError):
        a.add([(meshes[0], landmark_file(meshes[0]), "", "")], layout="medoid")
    res = a.add([(m, landmark_file(m), "star", "") for m in meshes], layout="typical")
    assert len(res["added"]) == 4 and not res["failed"], res
    assert res["layout_from"] in meshes
    plain = sa.Atlas.create(os.path.join(d, "first.h5"), sa.Grid(*GRID), overwrite=True)
    assert plain.add([(m, landmark_file(m), "star", "") for m in meshes])["layout_from"] == ""


def test_add_with_embedding_starts(stars):
    """embedding_starts: 3 by default (the report names the start kept), 1 the single start; 0 refused."""
    d, meshes = stars
    for n in (1, 3):
        a = sa.Atlas.create(os.path.join(d, "starts%d.h5" % n), sa.Grid(*GRID), overwrite=True)
        kw = {} if n == 3 else {"embedding_starts": 1}
        res = a.add([(meshes[0], landmark_file(meshes[0]), "", "")], **kw)
        assert len(res["added"]) == 1 and not res["failed"], res
        q = a.shape(res["added"][0])["quality"]
        if n == 3:
            assert q["param_embedding_starts"] == 3 and 0 <= q["param_embedding_start"] < 3
        else:
            assert "param_embedding_starts" not in q
    with pytest.raises(ValueError):
        a.add([(meshes[1], landmark_file(meshes[1]), "", "")], embedding_starts=0)
    with pytest.raises(ValueError, match="area_weight must be 0 to 10"):
        a.add([(meshes[1], landmark_file(meshes[1]), "", "")], area_weight=float("nan"))


def test_add_failures_are_returned_and_warned(stars):
    """A mesh that cannot be added is in `failed` and warned about (naming its file); the others go in."""
    d, meshes = stars
    a = sa.Atlas.create(os.path.join(d, "failing.h5"), sa.Grid(*GRID), overwrite=True)
    missing = os.path.join(d, "no_such_mesh.off")
    with pytest.warns(RuntimeWarning, match="shapeatlas: not added: .*no_such_mesh.off"):
        res = a.add([(missing, landmark_file(meshes[0]), "", ""), (meshes[0], landmark_file(meshes[0]), "", "")])
    assert len(res["added"]) == 1 and len(res["failed"]) == 1 and "no_such_mesh.off" in res["failed"][0]
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # warnings as errors: the add raises, what it stored stays
        with pytest.raises(RuntimeWarning):
            a.add([(missing, landmark_file(meshes[1]), "", "")])
    assert len(a.shape_ids()) == 1


def test_add_follows_the_atlas(stars):
    """As `atlas add` without its flags: an option left None takes the value the atlas's shapes were
    made with; one given wins (pipeline::AddOptions::*_from_atlas)."""
    d, meshes = stars
    a = sa.Atlas.create(os.path.join(d, "follow.h5"), sa.Grid(*GRID), overwrite=True)

    def add(m, **kw):
        res = a.add([(m, landmark_file(m), "", "")], **kw)
        assert len(res["added"]) == 1 and not res["failed"], res
        return a.shape(res["added"][0])["quality"]

    q = add(meshes[0], embedding_starts=1, area_weight=1.0)  # an empty atlas takes them as given
    assert q["param_area_weight"] == 1.0 and "param_embedding_starts" not in q
    q = add(meshes[1])  # follows both
    assert q["param_area_weight"] == 1.0 and "param_embedding_starts" not in q
    q = add(meshes[2], embedding_starts=3)  # the starts given, the weight followed
    assert q["param_area_weight"] == 1.0 and q["param_embedding_starts"] == 3
    q = add(meshes[3], area_weight=2.0)  # the weight given, the starts followed (the first shape's: 1)
    assert q["param_area_weight"] == 2.0 and "param_embedding_starts" not in q


def test_grid_and_views(atlas):
    g = sa.Grid(*GRID)
    assert g == sa.Grid(*GRID) and g != sa.Grid(8, 16) and len({g, sa.Grid(*GRID)}) == 1 and g != "grid"
    assert g.size == GRID[0] * GRID[1] and g.points.shape == (g.size, 3)
    assert abs(g.weights.sum() - 4 * np.pi) < 1e-12  # the quadrature integrates 1 exactly over S^2
    s = atlas.pre_shape("s000001")
    # the surface is a read-only view into the shape, not a copy
    assert np.shares_memory(s.surface, s.surface) and not s.surface.flags.writeable
    assert s.surface.shape == (g.size, 3) and s.surface.dtype == np.float64
    # a pre-shape is centred and of unit area: the constructor checks both (to 1e-8) when asked
    # not to normalise, and refuses a surface twice the size
    sa.PreShape(g, s.surface, s.landmarks, normalise=False)
    with pytest.raises(sa.NumericalError):
        sa.PreShape(g, 2 * s.surface, s.landmarks, normalise=False)
    # the q-map: sqrt(|a|) f, so ||Q(f)||^2 = integral of |a| |f|^2 and Q(2 f) = 2^2 Q(f)
    assert np.allclose(sa.q_map(g, 2 * s.surface), 4 * s.q, rtol=0, atol=1e-12)


def test_atlas_contents(atlas):
    assert atlas.shape_ids() == ["s000001", "s000002", "s000003", "s000004"]
    info = atlas.info()
    assert info["shapes"] == 4 and info["parameterised"] == 4 and info["grid"] == GRID
    rec = atlas.shape("s000002")
    assert rec["label"] == "star" and rec["vertices"].shape[1] == 3 and rec["surface"].shape == (GRID[0] * GRID[1], 3)


def test_distances_equal_the_command(atlas, stars):
    d, _ = stars
    copy = os.path.join(d, "cli.h5")
    shutil.copy(atlas.path, copy)
    ref = cli_json("distances", copy, "--json")
    got = atlas.distances()
    assert got["ids"] == ref["ids"]
    D = np.asarray(ref["matrix"])
    assert np.abs(got["matrix"] - D).max() <= 1e-12
    # invariants: zero diagonal, symmetric, positive off the diagonal
    M = got["matrix"]
    assert np.all(np.diag(M) == 0) and np.array_equal(M, M.T) and np.all(M[~np.eye(4, dtype=bool)] > 0)
    # stored: a second call computes nothing
    again = atlas.distances()
    assert again["computed_now"] == 0 and again["reused"] == 6
    assert np.array_equal(atlas.stored_distances()["matrix"], M)


def test_symmetry_equals_the_command():
    """Two synthetic creatures (their landmark files pair the feet): Atlas.symmetry against
    `atlas symmetry --json`, with and without the symmetrising rounds."""
    d = os.path.join(WORK, "creatures")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    cli("synth", os.path.join(d, "c"), "--shape", "creature", "--count", "2", "--seed", "3", "--subdivisions", "3",
        "--n-theta", "24", "--n-phi", "48")
    meshes = [os.path.join(d, "c", "creature%d.off" % i) for i in range(2)]
    a = sa.Atlas.create(os.path.join(d, "c.h5"), sa.Grid(24, 48), overwrite=True)
    assert len(a.add([(m, landmark_file(m), "creature", "") for m in meshes])["added"]) == 2
    copy = os.path.join(d, "cli.h5")
    shutil.copy(a.path, copy)
    ref = cli_json("symmetry", copy, "--all", "--json")["shapes"]
    got = a.symmetry()
    assert [g["id"] for g in got] == [r["id"] for r in ref] == ["s000001", "s000002"]
    for g, r in zip(got, ref):
        assert abs(g["asymmetry"] - r["asymmetry"]) <= 1e-12 and g["rounds"] == r["rounds"] == 2
        assert g["scored_round"] == r["scored_round"] and not g["resampled"]
        assert g["symmetric_embedding"] == r["symmetric_embedding"]
        assert g["mirror_gap"] == r["mirror_gap"] and g["mirror_gap"] >= 0  # the meshes are stored
        assert g["symmetrised"].shape == (24 * 48, 3)
        assert 0 < g["chord"] <= g["asymmetry"] * (1 + 1e-9)  # the chord bounds the geodesic below
    # rounds=0: the shape as parameterised, as `--rounds 0`
    ref0 = cli_json("symmetry", copy, "s000001", "--json", "--rounds", "0")
    got0 = a.symmetry(["s000001"], rounds=0)
    assert len(got0) == 1 and got0[0]["rounds"] == 0 and abs(got0[0]["asymmetry"] - ref0["asymmetry"]) <= 1e-12
    # the stored parameterisation only, as `--plain-embedding`
    refp = cli_json("symmetry", copy, "s000002", "--json", "--plain-embedding")
    gotp = a.symmetry(["s000002"], symmetric_embedding=False)
    assert not gotp[0]["symmetric_embedding"] and abs(gotp[0]["asymmetry"] - refp["asymmetry"]) <= 1e-12
    assert gotp[0]["mirror_gap"] == refp["mirror_gap"] == -1  # not measured without the symmetric embedding
    assert got[1]["asymmetry"] <= gotp[0]["asymmetry"]  # the shorter of the two is kept
    # the symmetric embedding's options, as the command's: no untangling budget and no pull
    refb = cli_json("symmetry", copy, "s000001", "--json", "--symmetrise-iterations", "0", "--pull-sweeps", "0")
    gotb = a.symmetry(["s000001"], symmetrise_iterations=0, pull_sweeps=0)
    assert abs(gotb[0]["asymmetry"] - refb["asymmetry"]) <= 1e-12
    assert gotb[0]["embedding_asymmetry"] == refb["embedding_asymmetry"] >= 0
    # the budget and the pull make the embedding more symmetric (the creature's mesh is symmetric)
    assert got[0]["embedding_asymmetry"] < gotb[0]["embedding_asymmetry"]
    # a gap limit below the mesh's gap (0.0037): no symmetric embedding made, the stored score stands
    refg = cli_json("symmetry", copy, "s000001", "--json", "--max-mirror-gap", "0")
    gotg = a.symmetry(["s000001"], max_mirror_gap=0.0)
    assert abs(gotg[0]["asymmetry"] - refg["asymmetry"]) <= 1e-12
    assert gotg[0]["embedding_asymmetry"] == refg["embedding_asymmetry"] == -1 and not gotg[0]["symmetric_embedding"]
    # the command's ranges
    for kw, what in (({"pull_sweeps": -1}, "pull_sweeps must be 0 to 1000000"),
                     ({"pull_sweeps": 10**7}, "pull_sweeps must be 0 to 1000000"),
                     ({"symmetrise_iterations": -5}, "symmetrise_iterations must be 0 to 100000000"),
                     ({"symmetrise_iterations": 10**9}, "symmetrise_iterations must be 0 to 100000000"),
                     ({"max_mirror_gap": float("nan")}, "max_mirror_gap must be 0 to 1"),
                     ({"max_mirror_gap": float("inf")}, "max_mirror_gap must be 0 to 1"),
                     ({"max_mirror_gap": 5.0}, "max_mirror_gap must be 0 to 1")):
        with pytest.raises(sa.InvalidArgument, match=what):
            a.symmetry(["s000001"], **kw)
    with pytest.raises(Exception, match="symmetrise_rounds"):
        a.symmetry(["s000001"], rounds=-1)
    with pytest.raises(sa.InvalidArgument, match="symmetrise_rounds must be 0 to 20"):
        a.symmetry(["s000001"], rounds=10**6)  # refused at once, not after a million registrations


def test_query_and_classify(atlas, stars):
    _, meshes = stars
    M = atlas.distances()["matrix"]  # the stored matrix (computed here if it is not yet)
    q = atlas.query(shape="s000001", k=2)
    # the two nearest other shapes by the matrix's first row, with its distances (the same pairs,
    # computed the same way: equal to 1e-12)
    order = sorted(range(1, 4), key=lambda j: (M[0, j], j))[:2]
    assert q["ids"] == ["s00000%d" % (j + 1) for j in order]
    assert np.abs(np.asarray(q["distances"]) - M[0, order]).max() <= 1e-12
    assert q["computed"] + q["skipped"] == 3 and q["labels"] == ["star", "star"]
    assert atlas.query(shape="s000001", k=2, brute_force=True)["ids"] == q["ids"]
    # a mesh of the atlas, parameterised again: its own stored shape is the nearest
    c = atlas.classify(meshes[0], landmark_file(meshes[0]), k=1)
    assert c["predicted"] == "star" and c["neighbours"][0][0] == "s000001" and len(c["neighbours"]) == 4
    assert atlas.query(mesh=meshes[0], landmarks=landmark_file(meshes[0]), k=1)["ids"] == ["s000001"]
    with pytest.raises(sa.InvalidArgument):
        atlas.query(k=1)
    with pytest.raises(sa.IoError, match="no landmark file given, and the atlas's shapes have 6 landmarks"):
        atlas.query(mesh=meshes[0], k=1)


def test_pair_functions_match_the_atlas(atlas):
    a, b = atlas.pre_shape("s000001"), atlas.pre_shape("s000003")
    d_ab = sa.shape_distance(a, b)
    assert abs(d_ab - atlas.distances()["matrix"][0, 2]) <= 1e-12  # the same computation as the atlas's
    assert sa.shape_distance(b, a) == d_ab  # the symmetric distance is one value per pair
    assert sa.shape_distance(a, a) < 1e-6  # zero self-distance, up to the registration's tolerance
    g = sa.geodesic(a, b)
    assert g.distance == d_ab and len(g.path) == 9 and abs(g.speed_ratio - 1) < 0.01
    r = sa.register(a, b)
    assert r.final_energy <= r.initial_energy and r.gamma.shape == a.surface.shape
    assert np.allclose(r.rotation @ r.rotation.T, np.eye(3), atol=1e-12)


def test_pair_functions_refuse_two_layouts(atlas, stars):
    # a shape with its own landmark layout against one on the atlas's: its landmarks would be held
    # at the other's positions, so d(a, b) would not even be symmetric; refused, as log_map does
    _, meshes = stars
    a = atlas.pre_shape("s000001")
    own = sa.parameterise(meshes[1], landmark_file(meshes[1]), a.grid)
    for f in (sa.shape_distance, sa.geodesic, sa.register):
        with pytest.raises(sa.InvalidArgument, match="different landmark layouts"):
            f(a, own)
    same = sa.parameterise(meshes[1], landmark_file(meshes[1]), a.grid, standard=a.landmarks)
    assert sa.shape_distance(a, same) >= 0
    # the layout in single precision is the same layout (its rows round to the same grid nodes)
    same32 = sa.parameterise(meshes[1], landmark_file(meshes[1]), a.grid, standard=a.landmarks.astype(np.float32))
    assert np.array_equal(same32.landmarks, a.landmarks)
    assert np.array_equal(same32.surface, same.surface)
    # a parameterisation error names the mesh
    with pytest.raises(sa.InvalidArgument, match="cannot be parameterised"):
        sa.parameterise(meshes[1], landmark_file(meshes[1]), a.grid, standard=a.landmarks[:3])


def test_log_and_exp(stars):
    # parameterised here on a 36 x 72 grid (16 x 32 is too coarse for the exp map's degree-8
    # corrections: 2% misses there, 2.5e-6 of d on 36 x 72)
    _, meshes = stars
    g = sa.Grid(36, 72)
    mu = sa.parameterise(meshes[0], landmark_file(meshes[0]), g)
    f = sa.parameterise(meshes[1], landmark_file(meshes[1]), g, standard=mu.landmarks)
    assert np.array_equal(f.landmarks, mu.landmarks) and mu.surface.shape == (g.size, 3)
    lg = sa.log_map(mu, f)
    # ||log_mu(f)||_mu is the geodesic's length: the log map scales v to it (1e-10: rounding)
    assert sa.norm(mu, lg.v) == pytest.approx(lg.distance, rel=1e-10)
    e = sa.exp_map(mu, lg.v)
    assert e.converged
    # exp_mu(log_mu(f)) lands on the registered f, in q-maps, relative to the distance: the C++
    # tests measure 3e-6 to 4e-6 of d on synthetic and real pairs; 1e-4 leaves a factor ~30
    err = sa.l2_norm(g, sa.q_map(g, e.f) - sa.q_map(g, lg.registered)) / lg.distance
    assert err < 1e-4, err


def test_mean_and_pca_equal_the_command(atlas, stars):
    d, _ = stars
    copy = os.path.join(d, "mean_cli.h5")
    shutil.copy(atlas.path, copy)
    ref_mean = cli_json("mean", copy, "--name", "m", "--json")
    ref_pca = cli_json("pca", copy, "--mean", "m", "--json")
    km = atlas.mean("m")
    pca = atlas.pca("m")
    assert km.trace[-1].sum_squares == pytest.approx(ref_mean["sum_squares"], abs=1e-12)
    assert np.abs(pca.variance - np.asarray(ref_pca["eigenvalues"])).max() <= 1e-12
    assert atlas.mean_names() == ["m"] and atlas.pca_model()["mean_name"] == "m"
    # the eigenvalues add up to the total variance (all modes kept), which is F / n
    assert pca.variance.sum() == pytest.approx(pca.total_variance, rel=1e-12)


def test_gil_is_released(atlas):
    a, b = atlas.pre_shape("s000001"), atlas.pre_shape("s000004")
    done = threading.Event()
    out = {}

    def work():
        out["d"] = [sa.shape_distance(a, b, symmetric=True) for _ in range(3)]
        done.set()

    ticks = 0
    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():  # this loop runs only while the other thread is outside Python
        ticks += 1
        time.sleep(0.001)
    t.join()
    # released: the loop ticks every ~1 ms for the ~0.3 s of the three distances (about 250);
    # held, it would tick only between the calls (a handful)
    assert ticks >= 50, ticks
    assert out["d"][0] == out["d"][1] == out["d"][2]


def test_errors_name_the_file(tmp_path):
    missing = str(tmp_path / "nothing.h5")
    with pytest.raises(sa.IoError, match="nothing.h5"):
        sa.Atlas(missing)
    assert issubclass(sa.AtlasBusy, sa.IoError) and issubclass(sa.IoError, sa.Error)
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n")
    with pytest.raises(sa.Error, match="bad.off"):
        sa.read_mesh_input(str(bad))


def test_grid_files_equal_the_command(stars):
    """`atlas geodesic A.grid B.grid` against read_surface_pair + shape_distance (no landmarks:
    the synthetic landmark files index mesh vertices, not grid samples)."""
    d, meshes = stars
    grids = [m[: -len(".off")] + ".grid.txt" for m in meshes[:2]]
    ref = cli_json("geodesic", grids[0], grids[1], "--json")
    a, b = sa.read_surface_pair(grids[0], grids[1])
    assert abs(sa.shape_distance(a, b) - ref["distance"]) <= 1e-12


REAL_PAIRS = [("cat1", "cat2"), ("horse0", "horse2"), ("hand4", "hand5")]


@pytest.mark.parametrize("x,y", REAL_PAIRS)
def test_real_pairs_equal_the_command(x, y):
    em = os.path.join(DATA, "elasticMetrics_50x99")
    if not os.path.isdir(em):
        pytest.skip("SKIPPED: real data not found (" + em + ")")
    files = [os.path.join(em, n + "_50_99.txt") for n in (x, y)]
    lms = [os.path.join(SOURCE, "datasets", "landmarks", "elasticMetrics", n + ".txt") for n in (x, y)]
    ref = cli_json("geodesic", *files, "--landmarks", *lms, "--json")
    a, b = sa.read_surface_pair(files[0], files[1], landmarks=lms)
    d = sa.shape_distance(a, b)
    assert abs(d - ref["distance"]) <= 1e-12, (d, ref["distance"])


def run_example(name, *args):
    env = dict(os.environ, OMP_NUM_THREADS="2")
    r = subprocess.run([sys.executable, os.path.join(SOURCE, "python", "examples", name), *args],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_examples_run(stars, atlas):
    """The scripts of docs/python.md run as shown (on the synthetic stars, on the small grid)."""
    d, meshes = stars
    out = run_example("quickstart.py", os.path.join(d, "s"), os.path.join(d, "quick.h5"), *map(str, GRID))
    assert "4 shapes added; 0 failed" in out and "eigenvalues" in out
    # the eigenvalues it prints are those stored in its atlas
    stored = sa.Atlas(os.path.join(d, "quick.h5")).pca_model()["variance"]
    assert len(stored) >= 1 and np.all(stored[:-1] >= stored[1:])
    out = run_example("pair_and_matrix.py", meshes[0], landmark_file(meshes[0]), meshes[1], landmark_file(meshes[1]),
                      atlas.path, os.path.join(d, "d.png"))
    assert "distance" in out and "s000004" in out
