"""Three or more weighted interest points (Atlas.create_among, docs/PIPELINE.md §4-§5): the creation
space is the union of every pair's, checked against a brute-force rebuild from per-pair Dijkstra
paths; the material is the barycentric blend at sum_i w_i p_i, checked against numpy; one weight of 1
gives the database table, two points give create(a, b, t); recipes round-trip, through presets too."""

# ruff: noqa: F811  (the db / atlas fixtures are test_atlas.py's, imported: tests take them as arguments)
import json
import subprocess
import sys

import numpy as np
import pytest

from brdfmix.core import live, presets
from brdfmix.core.atlas import MAX_POINTS, Atlas, is_points_recipe
from brdfmix.core.errors import InvalidArgument

from test_atlas import atlas, db  # noqa: F401 (the fixtures: MERL-100, MDS h = 3, k = 10, 7 clusters)
from test_route import dijkstra_oracle

# Triples of the thesis' transition materials; the last has a combination as one point.
TRIPLES = [
    ["gold-paint", "nylon", "teflon"],
    ["black-soft-plastic", "light-brown-fabric", "specular-black-phenolic", "pearl-paint"],
    [{"blue-metallic-paint2": 0.5, "green-metallic-paint2": 0.5}, "pearl-paint", "alum-bronze"],
]


def brute_force_members(atlas, points):
    """The union over all pairs of: the Dijkstra path between the materials nearest each point, the
    whole clusters of those two materials and the members of both points (numpy only)."""
    Y, names = atlas.embedding_, list(atlas.names_)
    members = set()
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            anchors = []
            for spec in (points[i], points[j]):
                spec = {spec: 1.0} if isinstance(spec, str) else spec
                p = sum(w * Y[names.index(n)] for n, w in spec.items())
                anchors.append(int(np.argmin(((Y - p) ** 2).sum(1))))
                members.update(names.index(n) for n in spec)
            if anchors[0] != anchors[1]:
                members.update(dijkstra_oracle(Y, atlas.n_neighbors_, *anchors)[0])
            for anchor in anchors:
                members.update(np.flatnonzero(atlas.labels_ == atlas.labels_[anchor]).tolist())
    return sorted(members)


def coords(atlas, spec):
    interest = atlas.interest(spec)
    return sum(w * atlas.embedding_[atlas.names_.index(n)] for n, w in interest.items())


@pytest.mark.parametrize("points", TRIPLES)
def test_creation_space_is_the_union_of_the_pairs_computed_by_brute_force(atlas, points):
    space = atlas.points_space(points)
    want = brute_force_members(atlas, points)
    assert space.indices.tolist() == want
    assert space.names == [atlas.names_[i] for i in want]
    # Every pair's space is inside it, and it is more than one pair's (not one pair in disguise).
    pairs = [set(atlas.creation_space(p, q).indices.tolist()) for k, p in enumerate(points) for q in points[k + 1 :]]
    assert all(pair <= set(want) for pair in pairs) and any(len(pair) < len(want) for pair in pairs)
    # The order of the points does not change the space (the same cached object).
    assert atlas.points_space(points[::-1]) is space


@pytest.mark.parametrize("points", TRIPLES)
def test_material_is_the_barycentric_blend_at_the_weighted_point(atlas, db, points):
    raw = np.arange(1.0, len(points) + 1.0)  # 1, 2, 3(, 4): normalised to sum to 1
    values, valid, info = atlas.create_among(points, raw)
    w = raw / raw.sum()
    assert info["point_weights"] == pytest.approx(w.tolist())
    target = sum(wi * coords(atlas, p) for wi, p in zip(w, points))
    np.testing.assert_allclose(info["point"], target, atol=1e-12)
    np.testing.assert_allclose(atlas.point(points=points, weights=raw), target, atol=1e-12)
    # Barycentric: non-negative weights summing to 1 over members of the space that reproduce the point.
    vw = info["weights"]
    assert min(vw.values()) > 0 and sum(vw.values()) == pytest.approx(1.0, abs=1e-12)
    assert set(vw) <= set(atlas.points_space(points).names)
    assert len(vw) <= atlas.n_components_ + 1
    rebuilt = sum(x * atlas.embedding_[atlas.names_.index(n)] for n, x in vw.items())
    np.testing.assert_allclose(rebuilt, target, atol=1e-9)
    # The table is that blend of full tables (numpy, masks intersected).
    tables = [db.table(n) for n in vw]
    want = sum(x * t[0].astype(np.float64) for x, t in zip(vw.values(), tables))
    mask = np.logical_and.reduce([t[1].astype(bool) for t in tables])
    np.testing.assert_array_equal(valid.astype(bool), mask)
    np.testing.assert_allclose(values[:, mask], want[:, mask], rtol=1e-5, atol=1e-7)


def test_mapping_form_and_point_weights_agree(atlas):
    names = TRIPLES[0]
    a = atlas.create_among(names, [0.2, 0.3, 0.5])[2]
    b = atlas.create_among(dict(zip(names, [0.2, 0.3, 0.5])))[2]
    assert a["weights"] == b["weights"] and a["simplex"] == b["simplex"]
    np.testing.assert_array_equal(atlas.point(weights=dict(zip(names, [2, 3, 5]))), a["point"])


@pytest.mark.parametrize("k", [0, 1, 2])
def test_one_weight_of_one_is_the_database_material(atlas, db, k):
    points = TRIPLES[0]
    weights = [0.0, 0.0, 0.0]
    weights[k] = 4.0  # normalised to exactly 1
    values, valid, info = atlas.create_among(points, weights)
    want_v, want_m = db.table(points[k])
    assert info["weights"] == {points[k]: 1.0}
    np.testing.assert_array_equal(valid, want_m)
    np.testing.assert_allclose(values, want_v, rtol=0, atol=1e-7)


def test_one_weight_of_one_on_a_combination_is_its_blend(atlas, db):
    points = TRIPLES[2]
    values, valid, info = atlas.create_among(points, [1.0, 0.0, 0.0])
    assert info["weights"] == points[0]
    want = sum(0.5 * db.table(n)[0].astype(np.float64) for n in points[0])
    mask = valid.astype(bool)
    np.testing.assert_allclose(values[:, mask], want[:, mask], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("t", [0.0, 0.25, 0.4, 0.5, 0.75, 1.0])
def test_two_points_reproduce_the_segment_at_t(atlas, t):
    a, b = "alum-bronze", "blue-acrylic"
    values, valid, info = atlas.create_among([a, b], [1.0 - t, t])
    want_v, want_m, want = atlas.create(a, b, t)
    assert info["simplex"] == want["simplex"]
    assert info["weights"] == pytest.approx(want["weights"], abs=1e-12)
    np.testing.assert_array_equal(valid, want_m)
    np.testing.assert_allclose(values, want_v, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(atlas.point(points=[a, b], weights=[1.0 - t, t]), atlas.point(a, b, t), atol=1e-15)


def test_recipe_round_trip_and_old_recipes(atlas, db):
    points = TRIPLES[2]
    values, valid, info = atlas.create_among(points, [0.5, 0.25, 0.25])
    recipe = json.loads(json.dumps(info["recipe"]))
    assert is_points_recipe(recipe) and "t" not in recipe
    assert recipe["interest_points"] == {
        "points": [dict(atlas.interest(p)) for p in points],
        "weights": [0.5, 0.25, 0.25],
    }
    again = Atlas.from_recipe(recipe, db)
    v2, m2, info2 = again.recreate(recipe)
    np.testing.assert_array_equal(v2, values)
    np.testing.assert_array_equal(m2, valid)
    assert info2["weights"] == info["weights"] and info2["recipe"] == recipe
    assert live.check_recipe(recipe) is recipe
    # A two-point recipe of a, b and t (older recipes too) still recreates its material.
    old = json.loads(json.dumps(atlas.create("alum-bronze", "blue-acrylic", 0.3)[2]["recipe"]))
    assert not is_points_recipe(old)
    np.testing.assert_array_equal(again.recreate(old)[0], atlas.create("alum-bronze", "blue-acrylic", 0.3)[0])


def test_live_states_move_the_weights_and_refit_the_colours(atlas, db):
    cache = live.SampleCache(disk=False)
    points = TRIPLES[0]
    state = live.create_points_state(atlas, points, [0.6, 0.2, 0.2], n_lobes=1, n_bins=8, cache=cache)
    assert state.info()["point_weights"] == pytest.approx([0.6, 0.2, 0.2]) and state.info()["t"] is None
    moved = live.update_points_state(state.recipe, state.record, [0.1, 0.1, 0.8], atlas, cache=cache)
    assert moved.recipe["interest_points"]["weights"] == pytest.approx([0.1, 0.1, 0.8])
    assert moved.record["alphas"] == state.record["alphas"]  # colours only
    simplex, blend = live.weights_among(atlas, points, [0.1, 0.1, 0.8])
    assert moved.record["weights"] == pytest.approx(dict(blend)) and moved.record["simplex"] == [simplex]
    fresh = live.state_from_recipe(atlas, moved.recipe, n_lobes=1, n_bins=8, cache=cache)
    assert fresh.record["weights"] == moved.record["weights"]
    with pytest.raises(InvalidArgument, match="set_material_weights"):
        live.update_state(moved.recipe, moved.record, 0.5, atlas, cache=cache)
    pair = live.create_state(atlas, "alum-bronze", "blue-acrylic", 0.5, n_lobes=1, n_bins=8, cache=cache)
    with pytest.raises(InvalidArgument, match="set_material_t"):
        live.update_points_state(pair.recipe, pair.record, [0.5, 0.5], atlas, cache=cache)


def test_preset_of_weighted_points_re_derives(atlas, db, tmp_path):
    recipe = atlas.points_recipe(TRIPLES[0], [0.3, 0.3, 0.4])
    fit = {"n_lobes": 1, "n_bins": 8}
    models, weights, simplex = presets.Deriver(db).models(recipe, fit)
    p = presets.write_preset(tmp_path, "tri", models, recipe=recipe, weights=weights, simplex=simplex, fit=fit)
    loaded = presets.load_preset(p.path)
    assert loaded.recipe == recipe and loaded.summary()["interest_points"]["weights"] == [0.3, 0.3, 0.4]
    check = presets.verify(loaded, db)
    assert check.matches, check.describe()
    # A damaged points recipe is refused naming the field.
    bad = json.loads((p.path / "preset.json").read_text())
    bad["recipe"]["interest_points"]["weights"][1] = -1
    (p.path / "preset.json").write_text(json.dumps(bad))
    with pytest.raises(Exception, match=r"recipe\.interest_points\.weights\[1\]"):
        presets.load_preset(p.path)


def test_a_recipes_entry_among_points_is_create_among_and_rederives(tmp_path):
    """A recipes entry with 'points' and 'weights' becomes the points recipe of create_among (its
    blend: the same database materials and weights as an atlas fitted here says), and re-derives."""
    from brdfmix.core.database import open_database

    db = open_database("builtin")
    recipes = {"format": "brdfmix-recipes", "version": 1, "atlas": {"method": "mds", "auto": True}}
    points = ["gold-polished", {"silver-polished": 0.5, "platinum-polished": 0.5}, "copper-polished"]
    entry = {"name": "Tri", "points": points, "weights": [2, 1, 1], "category": "metals"}
    (p,) = presets.build_library(db, dict(recipes, presets=[entry]), tmp_path)
    ip = p.recipe["interest_points"]
    assert ip["weights"] == [0.5, 0.25, 0.25] and "t" not in p.recipe
    assert ip["points"] == [
        {"gold-polished": 1.0},
        {"silver-polished": 0.5, "platinum-polished": 0.5},
        {"copper-polished": 1.0},
    ]
    _, _, info = Atlas(**recipes["atlas"]).fit(db).create_among(points, [2, 1, 1])
    assert p.meta["weights"] == pytest.approx(info["weights"]) and p.meta["simplex"] == info["simplex"]
    assert presets.verify(p, db).identical
    shown = subprocess.run(
        [sys.executable, "-m", "brdfmix", "presets", "show", str(p.path)], capture_output=True, text=True
    )
    assert "points [{'gold-polished': 1.0}" in shown.stdout


@pytest.mark.parametrize(
    "points,weights,words",
    [
        (TRIPLES[0], [0.5, -0.1, 0.6], "weight 2 is -0.1; weights must be finite and >= 0"),
        (TRIPLES[0], [0.5, float("nan"), 0.5], "weight 2 is nan"),
        (TRIPLES[0], [0.5, float("inf"), 0.5], "weight 2 is inf"),
        (TRIPLES[0], [0, 0, 0], "the weights sum to 0"),
        (TRIPLES[0], [0.5, 0.5], "3 interest points but 2 weights"),
        (TRIPLES[0], [0.5, "x", 0.5], r"weight 2 \('x'\) is not a number"),
        (["nylon", "nylon"], [0.5, 0.5], "at least 2 distinct interest points, got 1"),
        (["nylon"], [1.0], "at least 2 distinct"),
        (["nylon", "nylom", "teflon"], [1, 1, 1], "unknown material 'nylom'.*did you mean 'nylon'"),
        ("nylon", [1.0], "points and weights are lists"),
        (TRIPLES[0], None, "give the interest points and their weights"),
    ],
)
def test_bad_weights_are_readable_errors(atlas, points, weights, words):
    with pytest.raises(InvalidArgument, match=words):
        atlas.create_among(points, weights)


def test_too_many_points_and_mixed_arguments_are_refused(atlas):
    names = list(atlas.names_[: MAX_POINTS + 1])
    with pytest.raises(InvalidArgument, match=f"at most {MAX_POINTS} interest points"):
        atlas.interest_points(names, [1.0] * len(names))
    with pytest.raises(InvalidArgument, match="not both"):
        atlas.point("nylon", "teflon", 0.5, weights={"nylon": 1, "teflon": 1})
    # Duplicates merge: the same material as create_among of the distinct points.
    a = atlas.create_among(["nylon", "teflon", "nylon", "gold-paint"], [0.2, 0.3, 0.2, 0.3])[2]
    b = atlas.create_among(["nylon", "teflon", "gold-paint"], [0.4, 0.3, 0.3])[2]
    assert a["weights"] == b["weights"]


def test_cli_create_with_points(atlas, db, merl_nbrdf_dir, tmp_path, capsys):
    from brdfmix.cli import main
    from brdfmix.core.native import native

    atlas_path = tmp_path / "merl.atlas.npz"
    atlas.save(atlas_path)
    out = tmp_path / "tri.binary"
    names = TRIPLES[0]
    common = [str(atlas_path), "--db", str(merl_nbrdf_dir)]
    args = ["create", *common, "--points", *names, "--weights", "2", "1", "1", "-o", str(out), "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    values, valid, info = atlas.create_among(names, [0.5, 0.25, 0.25])
    assert data["weights"] == info["weights"] and data["point_weights"] == [0.5, 0.25, 0.25]
    recipe = json.loads((tmp_path / "tri.recipe.json").read_text())
    assert recipe == json.loads(json.dumps(info["recipe"]))
    v2, m2 = native.read_merl(str(out))
    np.testing.assert_array_equal(m2.astype(bool), valid.astype(bool))
    np.testing.assert_allclose(v2[:, valid.astype(bool)], values[:, valid.astype(bool)], rtol=1e-6)
    for bad, words in (
        (["--points", *names], "--points and --weights go together"),
        (["--points", *names, "--weights", "1", "1", "1", "--t", "0.5"], "not both"),
        (["--points", *names, "--weights", "1", "1"], "3 interest points but 2 weights"),
        ([], "give --a, --b and --t"),
    ):
        assert main(["create", *common, *bad, "-o", str(tmp_path / "x.binary")]) == 1
        assert words in capsys.readouterr().err
