"""Atlas (docs/PIPELINE.md §4-§7) on the real MERL networks: blends, the masked RMSE, creation spaces,
vertex/end-point exactness, sequences, recipes, persistence, errors and the CLI."""

import json
import os

import numpy as np
import pytest

import brdfmix
from brdfmix import _native
from brdfmix.core.atlas import Atlas, parse_interest
from conftest import numpy_geometric_mask

# A small, fixed configuration keeps the test fast: h = 3 means simplices of 4 tables.
PARAMS = dict(method="mds", auto=False, n_components=3, n_neighbors=10, n_clusters=7)
A, B = "alum-bronze", "blue-acrylic"


@pytest.fixture(scope="module")
def db(merl_nbrdf_dir):
    return brdfmix.open_database(merl_nbrdf_dir)


@pytest.fixture(scope="module")
def atlas(db):
    return Atlas(**PARAMS).fit(db)


@pytest.fixture(scope="module")
def tables(db):
    names = ["alum-bronze", "blue-acrylic", "gold-paint", "nylon"]
    return names, [db.table(n) for n in names]


# --- independent numpy oracles ---------------------------------------------------------------


def numpy_rmse(a, b, mask):
    (av, am), (bv, bm) = a, b
    m = mask & am.astype(bool) & bm.astype(bool)
    per = [np.sqrt(np.mean((av[c][m].astype(np.float64) - bv[c][m].astype(np.float64)) ** 2)) for c in range(3)]
    return float(np.mean(per)), per


def numpy_blend(tabs, w):
    values = sum(wi * t[0].astype(np.float64) for wi, t in zip(w, tabs))
    valid = np.logical_and.reduce([t[1].astype(bool) for t in tabs])
    return np.where(valid[None], values, 0.0), valid


# --- blend and masked RMSE ------------------------------------------------------------------
def test_blend_matches_numpy_weighted_sum(tables):
    _, tabs = tables
    w = [0.1, 0.2, 0.3, 0.4]
    values, valid = _native.blend_tables([t[0] for t in tabs], [t[1] for t in tabs], w)
    want_v, want_m = numpy_blend(tabs, w)
    assert values.shape == (3, 90, 90, 180) and values.dtype == np.float32
    np.testing.assert_array_equal(valid.astype(bool), want_m)
    np.testing.assert_allclose(values, want_v, rtol=2e-6, atol=1e-6)


def test_blend_rejects_bad_weights(tables):
    _, tabs = tables
    v, m = [t[0] for t in tabs[:2]], [t[1] for t in tabs[:2]]
    with pytest.raises(brdfmix.InvalidArgument, match="sum to 1"):
        _native.blend_tables(v, m, [0.5, 0.6])
    with pytest.raises(brdfmix.InvalidArgument, match=">= 0"):
        _native.blend_tables(v, m, [1.5, -0.5])
    with pytest.raises(brdfmix.InvalidArgument, match="must match"):
        _native.blend_tables(v, m, [1.0])
    with pytest.raises(brdfmix.InvalidArgument, match="shape"):
        _native.blend_tables([v[0][:1]], [m[0]], [1.0])


def test_masked_rmse_matches_numpy(tables):
    _, tabs = tables
    measure = _native.MaskedRmse()
    mask = numpy_geometric_mask()
    np.testing.assert_array_equal(measure.mask.astype(bool), mask)
    assert measure.count == int(mask.sum())
    # The retro-reflection rule removes theta_d < 1.5 deg (angle(wi, wo) = 2 theta_d): bins 0 and 1.
    assert not mask[:, :2].any() and mask[0, 2, 90]
    want, per = numpy_rmse(tabs[0], tabs[2], mask)
    got = measure.rmse(tabs[0][0], tabs[0][1], tabs[2][0], tabs[2][1])
    assert got == pytest.approx(want, rel=1e-9)
    np.testing.assert_allclose(measure.per_channel(tabs[0][0], tabs[0][1], tabs[2][0], tabs[2][1]), per, rtol=1e-9)
    assert measure.rmse(tabs[1][0], tabs[1][1], tabs[1][0], tabs[1][1]) == 0.0


def test_gram_form_equals_direct_rmse(tables):
    _, tabs = tables
    measure = _native.MaskedRmse()
    G, count = measure.gram([t[0] for t in tabs], [t[1] for t in tabs])
    assert G.shape == (3, 4, 4)
    W = np.array([[0.1, 0.2, 0.3, 0.4], [0.25, 0.25, 0.25, 0.25], [0.24, 0.26, 0.25, 0.25], [1.0, 0.0, 0.0, 0.0]])
    seq = _native.MaskedRmse.consecutive_rmse(G, count, W)
    mask = numpy_geometric_mask()
    for s in range(3):
        a = _native.blend_tables([t[0] for t in tabs], [t[1] for t in tabs], W[s].tolist())
        b = _native.blend_tables([t[0] for t in tabs], [t[1] for t in tabs], W[s + 1].tolist())
        direct = measure.rmse(a[0], a[1], b[0], b[1])
        assert seq[s] == pytest.approx(direct, rel=1e-4)
        assert seq[s] == pytest.approx(numpy_rmse(a, b, mask)[0], rel=1e-4)
    with pytest.raises(brdfmix.InvalidArgument, match="sum to 1"):
        _native.MaskedRmse.consecutive_rmse(G, count, np.ones((2, 4)))


# --- interest points and the creation space -------------------------------------------------
def test_parse_interest(atlas):
    assert parse_interest("nylon", atlas.names_) == {"nylon": 1.0}
    w = parse_interest("nylon=0.25,teflon=0.75", atlas.names_)
    assert w == pytest.approx({"nylon": 0.25, "teflon": 0.75})
    assert parse_interest({"nylon": 1, "teflon": 0}, atlas.names_) == {"nylon": 1.0}
    with pytest.raises(brdfmix.InvalidArgument, match="sum to 4, not 1; for example nylon=0.25,teflon=0.75"):
        parse_interest("nylon=1,teflon=3", atlas.names_)
    with pytest.raises(brdfmix.InvalidArgument, match="did you mean 'nylon'"):
        parse_interest("nylonn", atlas.names_)
    with pytest.raises(brdfmix.InvalidArgument, match=">= 0"):
        parse_interest({"nylon": -1, "teflon": 2}, atlas.names_)
    with pytest.raises(brdfmix.InvalidArgument, match="sum to 0"):
        parse_interest({"nylon": 0}, atlas.names_)
    with pytest.raises(brdfmix.InvalidArgument, match="not a number"):
        parse_interest("nylon=x", atlas.names_)


def test_creation_space_has_clusters_and_path(atlas):
    space = atlas.creation_space(A, B)
    ia, ib = atlas.names_.index(A), atlas.names_.index(B)
    expected = set(np.flatnonzero(atlas.labels_ == atlas.labels_[ia])) | set(
        np.flatnonzero(atlas.labels_ == atlas.labels_[ib])
    )
    # Oracle path: Dijkstra of scipy on a symmetric kNN graph built here.
    from scipy.sparse.csgraph import shortest_path
    from sklearn.neighbors import kneighbors_graph

    g = kneighbors_graph(atlas.embedding_, atlas.n_neighbors_, mode="distance")
    g = g.maximum(g.T)
    dist, pred = shortest_path(g, directed=False, indices=ia, return_predecessors=True)
    path = [ib]
    while path[-1] != ia:
        path.append(pred[path[-1]])
    assert space.path[0] == ia and space.path[-1] == ib
    length = sum(np.linalg.norm(atlas.embedding_[u] - atlas.embedding_[v]) for u, v in zip(space.path, space.path[1:]))
    assert length == pytest.approx(dist[ib], rel=1e-9)
    expected |= set(space.path)
    assert set(space.indices.tolist()) == {int(i) for i in expected}


def test_weights_sum_to_one_and_reproduce_the_point(atlas):
    for t in (0.1, 0.37, 0.5, 0.83):
        point = atlas.point(A, B, t)
        names, w = atlas.locate(point, A, B)
        assert np.all(w >= 0) and w.sum() == pytest.approx(1.0, abs=1e-12)
        assert len(names) <= atlas.n_components_ + 1
        recon = sum(wi * atlas.embedding_[atlas.names_.index(n)] for n, wi in zip(names, w))
        np.testing.assert_allclose(recon, point, atol=1e-9)
        # Outside the creation space names are never used.
        assert set(names) <= set(atlas.creation_space(A, B).names)


def test_vertices_and_ends_reproduce_database_materials_exactly(atlas, db):
    values, valid, info = atlas.create(A, B, 0.0)
    want = db.table(A)
    np.testing.assert_array_equal(values, want[0])
    np.testing.assert_array_equal(valid, want[1])
    assert info["weights"] == {A: 1.0}
    values, valid, _ = atlas.create(A, B, 1.0)
    np.testing.assert_array_equal(values, db.table(B)[0])
    # Every creation-space material located at its own point is that material exactly.
    space = atlas.creation_space(A, B)
    for i in space.indices[:4]:
        names, w = atlas.locate(atlas.embedding_[i], A, B)
        assert names == [atlas.names_[i]] and list(w) == [1.0]
        v, m = atlas.blend([i], w)
        np.testing.assert_array_equal(v, db.table(atlas.names_[i])[0])


def test_created_material_is_the_barycentric_blend(atlas, db):
    values, valid, info = atlas.create(A, B, 0.4)
    names = list(info["weights"])
    want_v, want_m = numpy_blend([db.table(n) for n in names], list(info["weights"].values()))
    np.testing.assert_allclose(values, want_v, rtol=2e-6, atol=1e-6)
    np.testing.assert_array_equal(valid.astype(bool), want_m)
    assert (
        info["recipe"]["t"] == 0.4
        and info["recipe"]["database"]["content_hash"] == atlas.database_identity_["content_hash"]
    )


def test_combination_interest_point(atlas, db):
    a = {"gold-paint": 0.3, "nylon": 0.7}
    space = atlas.creation_space(a, B)
    assert {"gold-paint", "nylon"} <= set(space.names)
    # Its point lies in the creation space's hull and is located there ...
    names, w = atlas.locate(atlas.point(a, B, 0.0), a, B)
    recon = sum(wi * atlas.embedding_[atlas.names_.index(n)] for n, wi in zip(names, w))
    np.testing.assert_allclose(
        recon,
        0.3 * atlas.embedding_[atlas.names_.index("gold-paint")] + 0.7 * atlas.embedding_[atlas.names_.index("nylon")],
        atol=1e-9,
    )
    # ... and its material is the same combination of full tables (§4).
    values, valid, info = atlas.create(a, B, 0.0)
    want_v, _ = numpy_blend([db.table("gold-paint"), db.table("nylon")], [0.3, 0.7])
    np.testing.assert_allclose(values, want_v, rtol=2e-6, atol=1e-6)
    assert info["weights"] == pytest.approx(a)


def test_t_outside_the_segment(atlas):
    with pytest.raises(brdfmix.InvalidArgument, match=r"\[0, 1\]"):
        atlas.create(A, B, 1.2)
    with pytest.raises(brdfmix.InvalidArgument, match=r"\[0, 1\]"):
        atlas.point(A, B, -0.1)
    np.testing.assert_allclose(
        atlas.point(A, B, 2.0, extrapolate=True),
        2 * atlas.embedding_[atlas.names_.index(B)] - atlas.embedding_[atlas.names_.index(A)],
    )


# --- sequences ------------------------------------------------------------------------------
def test_sequence_rmse_equals_direct(atlas):
    steps = atlas.sequence(A, B, steps=6)
    assert [s["t"] for s in steps] == pytest.approx(np.linspace(0, 1, 6))
    assert steps[0]["rmse"] is None and steps[0]["weights"] == {A: 1.0} and steps[-1]["weights"] == {B: 1.0}
    measure = _native.MaskedRmse()
    mats = [atlas.sequence_material(s) for s in steps]
    for k in (1, 3, 5):
        direct = measure.rmse(mats[k - 1][0], mats[k - 1][1], mats[k][0], mats[k][1])
        assert steps[k]["rmse"] == pytest.approx(direct, rel=1e-4)
    for s in steps:
        assert sum(s["weights"].values()) == pytest.approx(1.0)


def test_adaptive_sequence_respects_the_bound(atlas):
    uniform = atlas.sequence(A, B, steps=2)
    bound = uniform[1]["rmse"] / 5
    steps = atlas.sequence(A, B, adaptive=True, max_rmse=bound)
    ts = [s["t"] for s in steps]
    assert ts[0] == 0.0 and ts[-1] == 1.0 and ts == sorted(ts)
    assert all(s["rmse"] <= bound * (1 + 1e-9) for s in steps[1:])
    assert len(steps) < 40  # bisection only where needed: no near-duplicates
    with pytest.raises(brdfmix.InvalidArgument, match="max_rmse"):
        atlas.sequence(A, B, adaptive=True)
    with pytest.raises(brdfmix.InvalidArgument, match="steps must be between 2 and 1001"):
        atlas.sequence(A, B, steps=1)


# --- persistence and recipes ------------------------------------------------------------------
def test_save_load_round_trip(atlas, db, tmp_path):
    path = tmp_path / "m.atlas.npz"
    atlas.save(path)
    assert os.listdir(tmp_path) == ["m.atlas.npz"]  # no temp file left
    loaded = Atlas.load(path, database=db)
    np.testing.assert_array_equal(loaded.embedding_, atlas.embedding_)
    np.testing.assert_array_equal(loaded.labels_, atlas.labels_)
    assert loaded.names_ == atlas.names_ and loaded.chosen_params_() == atlas.chosen_params_()
    for alg in atlas.silhouette_curves_:
        np.testing.assert_array_equal(loaded.silhouette_curves_[alg], atlas.silhouette_curves_[alg])
    _, _, i1 = atlas.create(A, B, 0.3)
    _, _, i2 = loaded.create(A, B, 0.3)
    assert i1["weights"] == i2["weights"]
    # Without a database the atlas opens nothing (it names its database by content hash only).
    assert Atlas.load(path)._database is None


def test_load_with_another_database_is_refused(atlas, nielsen_nbrdf_dir, tmp_path):
    path = tmp_path / "m.atlas.npz"
    atlas.save(path)
    other = brdfmix.open_database(nielsen_nbrdf_dir)
    with pytest.raises(brdfmix.InvalidArgument, match=r"is not this atlas' database: it was built from .*content hash"):
        Atlas.load(path, database=other)
    (tmp_path / "junk.npz").write_bytes(b"not an atlas")
    with pytest.raises(brdfmix.FormatError, match="not a brdfmix atlas"):
        Atlas.load(tmp_path / "junk.npz")


def test_recipe_recreates_the_material(atlas, db):
    values, valid, info = atlas.create({"gold-paint": 0.5, A: 0.5}, B, 0.55)
    recipe = json.loads(json.dumps(info["recipe"]))
    again = Atlas.from_recipe(recipe, db)
    v2, m2, info2 = again.recreate(recipe)
    np.testing.assert_array_equal(v2, values)
    np.testing.assert_array_equal(m2, valid)
    assert info2["weights"] == info["weights"]


# --- bad databases and parameters -------------------------------------------------------------
def _link_db(tmp_path, merl_nbrdf_dir, pairs):
    folder = tmp_path / "db"
    folder.mkdir()
    for new, old in pairs:
        for ext in (".h5", ".json"):
            os.symlink(merl_nbrdf_dir / f"{old}{ext}", folder / f"{new}{ext}")
    return brdfmix.open_database(folder)


def test_too_few_and_identical_materials(tmp_path, merl_nbrdf_dir):
    two = _link_db(tmp_path, merl_nbrdf_dir, [("x", A), ("y", B)])
    with pytest.raises(brdfmix.InvalidArgument, match="at least 3 materials"):
        Atlas(**PARAMS).fit(two)
    (tmp_path / "db" / "z.h5").symlink_to(merl_nbrdf_dir / f"{A}.h5")
    (tmp_path / "db" / "z.json").symlink_to(merl_nbrdf_dir / f"{A}.json")
    same = brdfmix.open_database(tmp_path / "db")
    with pytest.raises(brdfmix.InvalidArgument, match="identical slices"):
        Atlas(method="mds", auto=False, n_components=1, n_neighbors=1, n_clusters=2).fit(same)


def test_parameters_out_of_range(db):
    for kwargs, pattern in (
        (dict(PARAMS, n_clusters=100), "n_clusters must be between 2 and 99"),
        (dict(PARAMS, n_clusters=1), "n_clusters"),
        (dict(PARAMS, n_components=0), "n_components"),
        (dict(PARAMS, n_neighbors=100), "n_neighbors"),
        (dict(PARAMS, method="tsne"), "method must be one of"),
        (dict(PARAMS, n_clusters=None, k_min=1), "k_min must be between 2"),
    ):
        with pytest.raises(brdfmix.InvalidArgument, match=pattern):
            Atlas(**kwargs).fit(db)
    with pytest.raises(brdfmix.InvalidArgument, match="not fitted"):
        Atlas().create(A, B, 0.5)


def test_errors_name_the_python_arguments(atlas, db, tmp_path):
    """The API's messages say what to pass in the API's words (the CLI's flags are tested above)."""
    with pytest.raises(brdfmix.InvalidArgument) as err:
        atlas.create(A, B, t=1.5)
    assert "pass extrapolate=True to go beyond" in str(err.value) and "--" not in str(err.value)
    existing = tmp_path / "x.binary"
    existing.write_bytes(b"mine")
    with pytest.raises(brdfmix.InvalidArgument) as err:
        db.export(A, existing)
    assert "pass overwrite=True" in str(err.value) and "--force" not in str(err.value)
    assert existing.read_bytes() == b"mine"


# --- CLI ------------------------------------------------------------------------------------
def test_cli_atlas_create_sequence(merl_nbrdf_dir, tmp_path, capsys):
    from brdfmix.cli import main

    atlas_path = tmp_path / "merl.atlas.npz"
    assert (
        main(
            [
                "atlas",
                str(merl_nbrdf_dir),
                "--no-auto",
                "--n-components",
                "3",
                "--n-neighbors",
                "10",
                "--n-clusters",
                "7",
                "-q",
                "-o",
                str(atlas_path),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["k"] == 7 and out["method"] == "mds" and len(out["names"]) == 100 and len(out["labels"]) == 100
    assert set(out["silhouette_curves"]) == {"kmeans", "kmedoids"}
    assert len(out["silhouette_curves"]["kmeans"]["silhouette"]) == 98
    assert out["params"]["n_components"] == 3

    def run(command, *options, a=A, b=B):
        """Runs `command` on this atlas and database between a and b."""
        return main([command, str(atlas_path), "--db", str(merl_nbrdf_dir), "--a", a, "--b", b, *map(str, options)])

    binary = tmp_path / "new.binary"
    assert run("create", "--t", "0.3", "-o", binary, "--json", b=f"{B}=0.5,nylon=0.5") == 0
    out = json.loads(capsys.readouterr().out)
    assert sum(out["weights"].values()) == pytest.approx(1.0)
    values, valid = _native.read_merl(str(binary))
    assert values.shape == (3, 90, 90, 180)
    assert json.loads((tmp_path / "new.recipe.json").read_text())["t"] == 0.3
    assert run("create", "--t", "0.3", "-o", binary) == 1  # exists
    assert "exists" in capsys.readouterr().err
    assert run("create", "--t", "0.3", "-o", tmp_path / "x.binary", a="nylonn") == 1
    assert "did you mean" in capsys.readouterr().err
    # Errors name the command line's own knobs, not the Python API's arguments.
    assert run("create", "--t", "1.5", "-o", tmp_path / "far.binary") == 1
    err = capsys.readouterr().err
    assert "pass --extrapolate to go beyond" in err and "extrapolate=" not in err
    assert run("create", "--t", "0.3", "-o", binary) == 1
    err = capsys.readouterr().err
    assert "pass --force" in err and "overwrite" not in err
    assert run("sequence", "--steps", "1", "-o", tmp_path / "s1") == 1
    assert "--steps must be between 2 and 1001" in capsys.readouterr().err

    folder = tmp_path / "seq"
    assert run("sequence", "--steps", "5", "-q", "-o", folder, "--json") == 0
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 5 and len(out["steps"]) == 5
    for k in range(5):
        assert (folder / f"step_{k:03d}.binary").is_file()
    for png in ("strip.png", "rmse.png", "map.png"):
        img = _native.read_image(str(folder / png))
        assert img.shape[0] > 100 and img.shape[1] > 100 and img.std() > 0.01
    # The strip's last slice shows material b: the file written for t = 1 is b itself.
    np.testing.assert_array_equal(
        _native.read_merl(str(folder / "step_004.binary"))[0], brdfmix.open_database(merl_nbrdf_dir).table(B)[0]
    )
