"""The 'path' route of atlas.sequence / create (docs/PIPELINE.md §6): the kNN shortest path of §4
through the intermediate database materials, piecewise linear, t by arc length. Checked against a
brute-force Dijkstra on a numpy kNN graph, against the segment route, and through the CLI."""

# ruff: noqa: F811  (the db / atlas fixtures are test_atlas.py's, imported: tests take them as arguments)
import heapq
import json

import numpy as np
import pytest

from brdfmix import _native
from brdfmix.core.atlas import Atlas
from brdfmix.core.errors import InvalidArgument

from test_atlas import atlas, db  # noqa: F401 (the fixtures: MERL-100, MDS h = 3, k = 10, 7 clusters)

# The thesis' three transitions (tools/reproduce_thesis.py) and the pair of test_atlas.py.
PAIRS = [
    ("alum-bronze", "blue-acrylic"),
    ("black-soft-plastic", "maroon-plastic"),
    ("light-brown-fabric", "specular-black-phenolic"),
    ({"blue-metallic-paint2": 0.5, "green-metallic-paint2": 0.5}, "pearl-paint"),
]


def dijkstra_oracle(Y, k, source, target):
    """Shortest path on the symmetric kNN graph (k nearest others, Euclidean weights), brute force."""
    n = len(Y)
    D = np.sqrt(((Y[:, None, :] - Y[None, :, :]) ** 2).sum(-1))
    adj = [set() for _ in range(n)]
    for i in range(n):
        others = sorted((j for j in range(n) if j != i), key=lambda j: (D[i, j], j))[:k]
        for j in others:
            adj[i].add(j)
            adj[j].add(i)
    dist, prev = {source: 0.0}, {}
    heap = [(0.0, source)]
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        for j in adj[i]:
            nd = d + D[i, j]
            if nd < dist.get(j, np.inf):
                dist[j], prev[j] = nd, i
                heapq.heappush(heap, (nd, j))
    path = [target]
    while path[-1] != source:
        path.append(prev[path[-1]])
    return path[::-1], dist[target]


def coords(atlas, spec):
    interest = atlas.interest(spec)
    return sum(w * atlas.embedding_[atlas.names_.index(n)] for n, w in interest.items())


@pytest.mark.parametrize("a,b", PAIRS)
def test_path_route_is_the_dijkstra_path_with_the_interest_points_at_its_ends(atlas, a, b):
    space = atlas.creation_space(a, b)
    Y = atlas.embedding_
    nodes, _ = dijkstra_oracle(Y, atlas.n_neighbors_, *space.anchors)
    assert space.path == nodes
    route = atlas.route(a, b, "path")
    want = np.vstack([coords(atlas, a)] + [Y[i] for i in nodes[1:-1]] + [coords(atlas, b)])
    np.testing.assert_allclose(route["points"], want, rtol=0, atol=1e-12)
    assert route["materials"] == [-1] + nodes[1:-1] + [-1]
    # t of the corners: arc length along the polyline, 0 at a and 1 at b.
    seg = np.linalg.norm(np.diff(want, axis=0), axis=1)
    np.testing.assert_allclose(route["t"], np.concatenate([[0], np.cumsum(seg)]) / seg.sum(), atol=1e-12)
    assert len(nodes) > 2, "the thesis' transitions all pass through at least one intermediate material"


@pytest.mark.parametrize("a,b", PAIRS)
def test_path_route_passes_through_the_intermediate_materials(atlas, db, a, b):
    route = atlas.route(a, b, "path")
    for t, i, corner in zip(route["t"][1:-1], route["materials"][1:-1], route["points"][1:-1]):
        np.testing.assert_array_equal(atlas.point(a, b, t, route="path"), corner)
        values, valid, info = atlas.create(a, b, t, route="path")
        assert info["weights"] == {atlas.names_[i]: 1.0}
        np.testing.assert_array_equal(values, db.table(atlas.names_[i])[0])


@pytest.mark.parametrize("a,b", PAIRS)
def test_path_route_is_continuous_uniform_in_arc_length_and_inside_the_space(atlas, a, b):
    route = atlas.route(a, b, "path")
    W = route["points"]
    length = np.linalg.norm(np.diff(W, axis=0), axis=1).sum()
    ts = np.linspace(0, 1, 201)
    pts = np.array([atlas.point(a, b, t, route="path") for t in ts])
    np.testing.assert_allclose(pts[0], coords(atlas, a), atol=1e-12)
    np.testing.assert_allclose(pts[-1], coords(atlas, b), atol=1e-12)
    # Continuous, and t is the arc length: each chord is at most (and, within one piece, exactly) L dt.
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert chords.max() <= length / 200 * (1 + 1e-9)
    within = [
        k
        for k in range(200)
        if np.searchsorted(route["t"], ts[k], "right") == np.searchsorted(route["t"], ts[k + 1], "left")
    ]
    np.testing.assert_allclose(chords[within], length / 200, rtol=1e-9)
    # Either side of a corner the route is at the corner.
    for tc, corner in zip(route["t"][1:-1], W[1:-1]):
        for dt in (-1e-9, 1e-9):
            assert np.linalg.norm(atlas.point(a, b, tc + dt, route="path") - corner) <= 2e-9 * length
    # Every step lies in the creation space: located without projection, its weights reproduce it.
    space = atlas.creation_space(a, b)
    steps = atlas.sequence(a, b, steps=41, route="path")
    assert [s["t"] for s in steps] == pytest.approx(np.linspace(0, 1, 41).tolist())
    assert list(steps[0]["weights"]) == list(atlas.interest(a)) and list(steps[-1]["weights"]) == list(
        atlas.interest(b)
    )
    members = set(space.names)
    for s in steps:
        assert set(s["weights"]) <= members
        p = sum(w * atlas.embedding_[atlas.names_.index(n)] for n, w in s["weights"].items())
        np.testing.assert_allclose(p, atlas.point(a, b, s["t"], route="path"), atol=1e-9)
        _, _, _, dist = space.locate(atlas.point(a, b, s["t"], route="path"))
        assert dist == 0.0
        k = int(np.searchsorted(route["t"], s["t"], "right")) - 1
        assert s["piece"] == min(k, len(W) - 2)
    assert [s["piece"] for s in steps] == sorted(s["piece"] for s in steps)
    assert steps[-1]["piece"] == len(W) - 2 and steps[0]["piece"] == 0


def test_path_equals_segment_when_the_shortest_path_is_the_direct_edge(atlas):
    Y = atlas.embedding_
    # A material and its nearest neighbour: the direct edge is their shortest path.
    i = atlas.names_.index("alum-bronze")
    j = int(np.argsort(((Y - Y[i]) ** 2).sum(1))[1])
    a, b = atlas.names_[i], atlas.names_[j]
    assert dijkstra_oracle(Y, atlas.n_neighbors_, i, j)[0] == [i, j]
    assert atlas.route(a, b, "path")["t"].tolist() == [0.0, 1.0]
    assert atlas.sequence(a, b, steps=17, route="path") == atlas.sequence(a, b, steps=17)
    adaptive = dict(adaptive=True, max_rmse=0.5)
    assert atlas.sequence(a, b, route="path", **adaptive) == atlas.sequence(a, b, **adaptive)


def test_adaptive_spacing_on_the_path_route(atlas):
    a, b = PAIRS[1]
    coarse = atlas.sequence(a, b, steps=3, route="path")
    bound, min_dt = max(s["rmse"] for s in coarse[1:]) / 4, 1e-3
    steps = atlas.sequence(a, b, adaptive=True, max_rmse=bound, min_dt=min_dt, route="path")
    ts = [s["t"] for s in steps]
    assert ts[0] == 0.0 and ts[-1] == 1.0 and ts == sorted(ts)
    assert all(s["rmse"] <= bound * (1 + 1e-9) for s in steps[1:])
    assert len(steps) < 60  # bisection only where needed
    # The intermediate materials are steps of their own: the corners of the route.
    route = atlas.route(a, b, "path")
    for tc, i in zip(route["t"][1:-1], route["materials"][1:-1]):
        assert [s["weights"] for s in steps if s["t"] == tc] == [{atlas.names_[i]: 1.0}]
    # Each step is the path route's material at its t, and its RMSE is the direct masked RMSE.
    for s in steps:
        assert s["weights"] == atlas.create(a, b, s["t"], route="path")[2]["weights"]
    measure = _native.MaskedRmse()
    for prev, s in list(zip(steps, steps[1:]))[:: max(1, len(steps) // 4)]:
        m0, m1 = atlas.sequence_material(prev), atlas.sequence_material(s)
        assert s["rmse"] == pytest.approx(measure.rmse(m0[0], m0[1], m1[0], m1[1]), rel=1e-4)
    # The path route has its own steps: it does not reproduce the segment's.
    segment = atlas.sequence(a, b, adaptive=True, max_rmse=bound, min_dt=min_dt)
    assert [s["weights"] for s in steps] != [s["weights"] for s in segment]


def test_recipe_stores_the_route_and_recreates_the_step(atlas, db):
    a, b = PAIRS[0]
    values, valid, info = atlas.create(a, b, 0.4, route="path")
    assert info["recipe"]["route"] == "path" and info["route"] == "path"
    again = Atlas.from_recipe(json.loads(json.dumps(info["recipe"])), db)
    v2, m2, info2 = again.recreate(info["recipe"])
    np.testing.assert_array_equal(v2, values)
    assert info2["weights"] == info["weights"]
    seg = atlas.create(a, b, 0.4)
    assert "route" not in seg[2]["recipe"]  # the segment's recipe is unchanged (older recipes read as segment)
    assert seg[2]["weights"] != info["weights"]


@pytest.mark.parametrize("bad", ["graph", "", None, 1])
def test_invalid_route_names_the_argument(atlas, bad):
    for call in (
        lambda: atlas.sequence(*PAIRS[0], steps=3, route=bad),
        lambda: atlas.create(*PAIRS[0], 0.5, route=bad),
        lambda: atlas.point(*PAIRS[0], 0.5, route=bad),
    ):
        with pytest.raises(InvalidArgument, match=r"route must be one of 'segment', 'path'"):
            call()


def test_cli_route_flag(atlas, merl_nbrdf_dir, tmp_path, capsys):
    from brdfmix.cli import main

    atlas_path = tmp_path / "merl.atlas.npz"
    atlas.save(atlas_path)
    a, b = PAIRS[1]
    common = [str(atlas_path), "--db", str(merl_nbrdf_dir), "--a", a, "--b", b]
    folder = tmp_path / "seq"
    assert main(["sequence", *common, "--steps", "9", "--route", "path", "-q", "-o", str(folder), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["route"] == "path" and out["count"] == 9
    want = atlas.sequence(a, b, steps=9, route="path")
    assert [s["weights"] for s in out["steps"]] == [s["weights"] for s in want]
    summary = json.loads((folder / "sequence.json").read_text())
    assert summary["recipe"]["route"] == "path"
    assert summary["breakpoints"] == pytest.approx(atlas.route(a, b, "path")["t"].tolist())
    img = _native.read_image(str(folder / "map.png"))
    assert img.shape[0] > 100 and img.std() > 0.01
    # The route is drawn in blue (clusters may be blue too): the path map has many more blue pixels.
    seg_folder = tmp_path / "seg"
    assert main(["sequence", *common, "--steps", "3", "-q", "-o", str(seg_folder)]) == 0
    capsys.readouterr()

    def blue(im):
        return int(((im[..., 2] > 0.7) & (im[..., 0] < 0.3) & (im[..., 1] < 0.5)).sum())

    assert blue(img) > blue(_native.read_image(str(seg_folder / "map.png"))) + 100

    binary = tmp_path / "p.binary"
    assert main(["create", *common, "--t", "0.25", "--route", "path", "-o", str(binary), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["route"] == "path" and out["weights"] == atlas.create(a, b, 0.25, route="path")[2]["weights"]
    assert json.loads((tmp_path / "p.recipe.json").read_text())["route"] == "path"

    assert main(["sequence", *common, "--route", "graph", "-q", "-o", str(tmp_path / "bad")]) == 1
    err = capsys.readouterr().err
    assert "--route must be one of" in err and not (tmp_path / "bad").exists()


def test_a_path_recipe_rederives_its_step_in_live_and_presets(atlas, db):
    from brdfmix.core import live
    from brdfmix.core.presets.derive import Deriver

    a, b = PAIRS[1]
    t = float(atlas.route(a, b, "path")["t"][1]) / 2  # on the first piece, off the segment
    recipe = atlas.create(a, b, t, route="path")[2]["recipe"]
    want = atlas.create(a, b, t, route="path")[2]["weights"]
    assert want != atlas.create(a, b, t)[2]["weights"]
    _, weights, _ = Deriver(db).models(recipe, smith_variants=("height_correlated",))
    assert weights == pytest.approx(want)
    state = live.create_state(atlas, a, b, 0.9, route="path")
    moved = live.update_state(state.recipe, state.record, t, atlas)  # the recipe's route
    assert moved.record["weights"] == pytest.approx(want) and moved.recipe["route"] == "path"
    back = live.update_state(state.recipe, state.record, t, atlas, route="segment")
    assert back.record["weights"] == pytest.approx(atlas.create(a, b, t)[2]["weights"]) and "route" not in back.recipe
