"""_native.DelaunayLP (Delaunay point location by an exact LP over the lifted points, no
triangulation) against two independent oracles: SciPy's Delaunay (Qhull) on random points in general
position, and the full CGAL triangulation (_native.Delaunay) on the real MERL-100 creation spaces and
along 51-step sequences. On a face shared by several simplices only the vertices with non-zero
weight are unique, so such steps compare those; every other step compares whole vertex sets and
weights (to 1e-9)."""

import numpy as np
import pytest
import scipy.spatial as sp

import brdfmix
from brdfmix import _native
from brdfmix.core import atlas as atlas_module

PAIRS = [
    ("light-brown-fabric", "specular-black-phenolic"),
    ("gold-metallic-paint", "blue-fabric"),
    ("white-marble", "red-phenolic"),
]


def support(verts, bary, tol=1e-9):
    keep = bary > tol
    order = np.argsort(verts[keep])
    return verts[keep][order], bary[keep][order]


def assert_same(verts, bary, want_verts, want_bary, where):
    if want_bary.min() > 1e-9:
        assert sorted(verts.tolist()) == sorted(want_verts.tolist()), where
        got = dict(zip(verts.tolist(), bary.tolist()))
        for v, w in zip(want_verts.tolist(), want_bary.tolist()):
            assert abs(got[v] - w) <= 1e-9, where
        return True
    (a, wa), (b, wb) = support(verts, bary), support(want_verts, want_bary)
    np.testing.assert_array_equal(a, b, err_msg=where)
    np.testing.assert_allclose(wa, wb, atol=1e-9, rtol=0, err_msg=where)
    return False


def qhull_location(tri, x):
    s = int(tri.find_simplex(x))
    T = tri.transform[s]
    b = T[:-1] @ (x - T[-1])
    return tri.simplices[s], np.append(b, 1 - b.sum())


@pytest.mark.parametrize("n,d,seed", [(60, 2, 1), (50, 3, 2), (40, 4, 3), (30, 5, 4), (25, 6, 5)])
def test_random_points_locate_as_qhull(n, d, seed):
    rng = np.random.default_rng(seed)
    points = rng.standard_normal((n, d))
    tri = sp.Delaunay(points, qhull_options="Qbb Qc Qz Q12" + (" Qx" if d > 4 else ""))
    lp = _native.DelaunayLP(points)
    w = rng.dirichlet(np.ones(d + 1), size=80)
    queries = np.einsum("mk,mkd->md", w, points[rng.integers(0, n, size=(80, d + 1))])
    verts, bary, dist = lp.locate_many(queries)
    assert np.all(dist == 0.0)
    compared = 0
    for i, x in enumerate(queries):
        want_v, want_b = qhull_location(tri, x)
        compared += assert_same(verts[i], bary[i], want_v, want_b, f"query {i}")
        one_v, one_b, _ = lp.locate(x)
        np.testing.assert_array_equal(one_v, verts[i])
        np.testing.assert_allclose(one_b, bary[i], atol=1e-12)
    np.testing.assert_allclose(np.einsum("mk,mkd->md", bary, points[verts]), queries, atol=1e-10, rtol=0)
    assert compared > 60


@pytest.mark.parametrize("n,d,seed", [(24, 7, 6), (18, 10, 7)])
def test_random_sequences_match_the_triangulation(n, d, seed):
    rng = np.random.default_rng(seed)
    points = rng.standard_normal((n, d))
    full, lp = _native.Delaunay(points), _native.DelaunayLP(points)
    a, b = points[0], points[1:].mean(0)
    Q = np.array([(1 - t) * a + t * b for t in np.linspace(0, 1, 51)])
    _, want_v, want_b, _ = full.locate_many(Q)
    verts, bary, _ = lp.locate_many(Q)
    interior = sum(assert_same(verts[i], bary[i], want_v[i], want_b[i], f"step {i}") for i in range(51))
    assert interior >= 45


def test_outside_points_project_onto_the_hull_as_the_triangulation():
    rng = np.random.default_rng(8)
    points = rng.standard_normal((25, 4))
    full, lp = _native.Delaunay(points), _native.DelaunayLP(points)
    with pytest.raises(brdfmix.GeometryError):
        lp.locate(np.full(4, 6.0))
    for x in rng.standard_normal((30, 4)) * 3:
        _, want_v, want_b, want_d = full.locate(x, True)
        verts, bary, dist = lp.locate(x, True)
        assert dist == pytest.approx(want_d, abs=1e-9)
        assert_same(np.asarray(verts), np.asarray(bary), np.asarray(want_v), np.asarray(want_b), f"{x}")


@pytest.fixture(scope="module")
def merl_atlas(merl_nbrdf_dir):
    return brdfmix.Atlas(auto=True).fit(brdfmix.open_database(str(merl_nbrdf_dir)))


@pytest.mark.parametrize("pair", PAIRS)
def test_merl_creation_spaces_match_the_triangulation_along_51_steps(merl_atlas, pair):
    space = merl_atlas.creation_space(*pair)
    points = np.ascontiguousarray(merl_atlas.embedding_[space.indices])
    full = _native.Delaunay(points)
    lp = _native.DelaunayLP(points)
    # The 51 steps between the interest points. Between two members the segment is typically a hull
    # edge (every step on a face shared by many simplices): the non-zero vertices and weights agree.
    Q = np.array([(1 - t) * space.p + t * space.q for t in np.linspace(0, 1, 51)])
    _, want_v, want_b, want_d = full.locate_many(Q, True)
    verts, bary, dist = lp.locate_many(Q, True)
    np.testing.assert_allclose(dist, want_d, atol=1e-9)
    for i in range(51):
        assert_same(verts[i], bary[i], want_v[i], want_b[i], f"{pair} step {i}")
    # 51 steps between two interior points of the space (random convex combinations of members):
    # interior steps compare whole vertex sets and weights.
    rng = np.random.default_rng(len(space.indices))
    a, b = (rng.dirichlet(np.ones(len(points))) @ points for _ in range(2))
    Q = np.array([(1 - t) * a + t * b for t in np.linspace(0, 1, 51)])
    _, want_v, want_b, _ = full.locate_many(Q)
    verts, bary, _ = lp.locate_many(Q)
    interior = sum(assert_same(verts[i], bary[i], want_v[i], want_b[i], f"{pair} inner step {i}") for i in range(51))
    assert interior >= 45
    # The atlas's own locate (LP or triangulation, whichever the size picks) against the oracle's.
    oracle = atlas_module.CreationSpace.__new__(atlas_module.CreationSpace)
    oracle.__dict__.update(space.__dict__)
    atlas_module._set_locator(oracle, points, "triangulation")
    for t in np.linspace(0, 1, 11):
        x = (1 - t) * a + t * b
        _, v1, b1, _ = space.locate(x)
        _, v2, b2, _ = oracle.locate(x)
        assert_same(v1, b1, v2, b2, f"{pair} t={t}")


def test_merl_pair_of_the_benchmark_is_located_by_lp(merl_atlas):
    space = merl_atlas.creation_space(*PAIRS[0])
    assert len(space.indices) == 40 and merl_atlas.n_components_ == 10
    assert space.locate_method == "lp" and space.delaunay is None
    _, verts, _, _ = space.locate(space.p + 0.5 * (space.q - space.p))
    again = space.locate(space.p + 0.5 * (space.q - space.p))
    assert again[0] == space.locate(space.p + 0.5 * (space.q - space.p))[0]
    np.testing.assert_array_equal(again[1], verts)
