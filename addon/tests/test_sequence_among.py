"""Sequences among weighted interest points (Atlas.sequence_among): every step is exactly
create_among at its weights (the brute force, one call per step), the RMSE between steps is the
masked RMSE measured directly on the two full tables, adaptive spacing keeps the bound, the errors
name the caller's argument (the CLI's flags), and `brdfmix sequence --points` writes the steps."""

# ruff: noqa: F811  (the db / atlas fixtures are test_atlas.py's, imported: tests take them as arguments)
import json

import numpy as np
import pytest

from brdfmix._native import MaskedRmse
from brdfmix.core.errors import InvalidArgument

from test_atlas import atlas, db  # noqa: F401 (the fixtures: MERL-100, MDS h = 3, k = 10, 7 clusters)
from test_points import TRIPLES


@pytest.mark.parametrize("points", TRIPLES[:1] + TRIPLES[2:])
def test_each_step_is_create_among_at_its_weights(atlas, points):
    f, g = [2.0, 1.0, 1.0], [0.0, 1.0, 3.0]  # normalised: (0.5, 0.25, 0.25) -> (0, 0.25, 0.75)
    steps = atlas.sequence_among(points, f, g, steps=6)
    fn, gn = np.array(f) / sum(f), np.array(g) / sum(g)
    assert [s["t"] for s in steps] == pytest.approx(np.linspace(0, 1, 6))
    measure = MaskedRmse()
    previous = None
    for s in steps:
        want_w = (1 - s["t"]) * fn + s["t"] * gn
        np.testing.assert_allclose(s["point_weights"], want_w, atol=1e-12)
        values, valid, info = atlas.create_among(points, want_w)
        assert s["weights"] == pytest.approx(info["weights"], abs=1e-12) and s["simplex"] == info["simplex"]
        got_v, got_m = atlas.sequence_material(s)
        np.testing.assert_array_equal(got_m, valid)
        np.testing.assert_allclose(got_v, values, rtol=1e-6, atol=1e-7)
        if previous is None:
            assert s["rmse"] is None
        else:
            assert s["rmse"] == pytest.approx(measure.rmse(previous[0], previous[1], values, valid), rel=1e-4)
        previous = (values, valid)
    assert steps[0]["point_weights"] == [0.5, 0.25, 0.25] and steps[-1]["point_weights"] == [0.0, 0.25, 0.75]


def test_a_corner_to_a_corner_is_the_edge_and_its_ends_the_materials(atlas, db):
    points = TRIPLES[0]
    steps = atlas.sequence_among(points, [1, 0, 0], [0, 1, 0], steps=5)
    assert steps[0]["weights"] == {points[0]: 1.0} and steps[-1]["weights"] == {points[1]: 1.0}
    # Two points: the same steps as the segment's sequence (create_among of two is create at t = w_b).
    two = atlas.sequence_among(points[:2], [1, 0], [0, 1], steps=5)
    seg = atlas.sequence(points[0], points[1], steps=5)
    for s2, ss in zip(two, seg):
        assert s2["weights"] == pytest.approx(ss["weights"], abs=1e-12) and s2["simplex"] == ss["simplex"]


def test_adaptive_spacing_keeps_the_bound(atlas):
    points = TRIPLES[0]
    coarse = atlas.sequence_among(points, [1, 0, 0], [0, 0.5, 0.5], steps=2)
    bound = coarse[1]["rmse"] / 4
    steps = atlas.sequence_among(points, [1, 0, 0], [0, 0.5, 0.5], adaptive=True, max_rmse=bound)
    ts = [s["t"] for s in steps]
    assert ts[0] == 0.0 and ts[-1] == 1.0 and ts == sorted(ts) and 3 <= len(steps) < 40
    assert all(s["rmse"] <= bound * (1 + 1e-9) for s in steps[1:])
    for s in steps[1:-1]:  # bisected steps are create_among too
        want = atlas.create_among(points, s["point_weights"])[2]
        assert s["weights"] == pytest.approx(want["weights"], abs=1e-12)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(from_weights=[1, 1], to_weights=[1, 1, 1]), "from_weights: 3 interest points but 2 weights"),
        (dict(from_weights=[1, 1, 1], to_weights=[0, 0, 0]), "to_weights: the weights sum to 0"),
        (dict(from_weights=[1, -1, 1], to_weights=[1, 1, 1]), "from_weights: weight 2 is -1.0"),
        (dict(from_weights=[1, 1, 1], to_weights=[1, 1, 1], steps=1), "steps must be between 2 and 1001"),
        (dict(from_weights=[1, 1, 1], to_weights=[1, 1, 1], adaptive=True), "need max_rmse > 0"),
    ],
)
def test_bad_arguments_name_the_argument(atlas, kwargs, words):
    with pytest.raises(InvalidArgument, match=words):
        atlas.sequence_among(TRIPLES[0], **kwargs)
    with pytest.raises(InvalidArgument, match="unknown material 'nylom'"):
        atlas.sequence_among(["gold-paint", "nylom", "teflon"], [1, 1, 1], [1, 1, 1])


def test_cli_sequence_among_points(atlas, db, merl_nbrdf_dir, tmp_path, capsys):
    from brdfmix.cli import main
    from brdfmix.core.native import native

    atlas_path = tmp_path / "merl.atlas.npz"
    atlas.save(atlas_path)
    names = TRIPLES[0]
    common = ["sequence", str(atlas_path), "--db", str(merl_nbrdf_dir), "-q"]
    out = tmp_path / "seq"
    args = [*common, "--points", *names, "--from-weights", "1", "0", "0", "--to-weights", "0", "1", "1"]
    assert main([*args, "--steps", "4", "-o", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    want = atlas.sequence_among(names, [1, 0, 0], [0, 1, 1], steps=4)
    assert data["count"] == 4 and [s["weights"] for s in data["steps"]] == [s["weights"] for s in want]
    for k, s in enumerate(want):
        values, valid, _ = atlas.create_among(names, s["point_weights"])
        v2, m2 = native.read_merl(str(out / f"step_{k:03d}.binary"))
        ok = valid.astype(bool)
        np.testing.assert_array_equal(m2.astype(bool), ok)
        np.testing.assert_allclose(v2[:, ok], values[:, ok], rtol=1e-6)
    summary = json.loads((out / "sequence.json").read_text())
    assert summary["points"] == names and summary["to_weights"] == [0.0, 0.5, 0.5]
    assert summary["recipe"]["interest_points"]["weights"] == [1.0, 0.0, 0.0]
    assert sorted(p.name for p in out.iterdir() if p.suffix == ".png") == ["map.png", "rmse.png", "strip.png"]
    for bad, words in (
        (
            ["--points", *names, "--from-weights", "1", "1", "1"],
            "--points, --from-weights and --to-weights go together",
        ),
        ([*args[len(common) :], "--a", "nylon"], "not both"),
        ([*args[len(common) :], "--route", "path"], "--route applies to --a/--b"),
        (
            ["--points", *names, "--from-weights", "1", "1", "--to-weights", "1", "1", "1"],
            "--from-weights: 3 interest points but 2 weights",
        ),
        ([*args[len(common) :], "--adaptive"], "adaptive sequences need --max-rmse > 0"),
        ([], "give --a and --b"),
    ):
        assert main([*common, *bad, "-o", str(tmp_path / "bad")]) == 1
        assert words in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
