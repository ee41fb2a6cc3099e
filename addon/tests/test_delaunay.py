"""_native.Delaunay against SciPy's Delaunay (Qhull) and brute-force oracles, on random points in
general position and on real data (PCA of the z-scored MERL slices).

The Delaunay triangulation is unique for points in general position (no d+2 points on a common
sphere), so CGAL and Qhull must produce the same simplices there, not just the same count. With
co-spherical points (e.g. grid points) both are valid but may split the co-spherical cells
differently, so such inputs are not compared simplex by simplex."""

import itertools

import numpy as np
import pytest
import scipy.spatial as sp

from brdfmix import _native

N_BY_DIM = {2: 200, 3: 150, 4: 80, 5: 45, 6: 30}


def qhull(points):
    # SciPy's defaults ("Qbb Qc Qz Q12", plus "Qx" above 4-D), spelled out.
    opts = "Qbb Qc Qz Q12" + (" Qx" if points.shape[1] > 4 else "")
    return sp.Delaunay(points, qhull_options=opts)


def simplex_set(simplices):
    return {tuple(sorted(int(v) for v in row)) for row in simplices}


def inside_queries(points, m, rng):
    """Random convex combinations of 1..d+1 random points: inside the hull."""
    n, d = points.shape
    idx = rng.integers(0, n, size=(m, d + 1))
    w = rng.random((m, d + 1)) + 1e-3
    w[rng.random((m, d + 1)) < 0.3] = 0.0
    w[:, 0] += 1e-3
    w /= w.sum(1, keepdims=True)
    return np.einsum("mk,mkd->md", w, points[idx])


def qhull_barycentric(tri, simplex, x):
    T = tri.transform[simplex]
    b = np.einsum("ij,j->i", T[:-1], x - T[-1])
    return np.append(b, 1 - b.sum())


def check_location_agreement(points, queries):
    """Our simplices == Qhull's; every query located in a simplex with the same vertex set as
    Qhull's find_simplex when the query is interior (not within 1e-9 of a facet)."""
    tri = qhull(points)
    ours = _native.Delaunay(points)
    assert simplex_set(ours.simplices) == simplex_set(tri.simplices)
    sid, verts, bary, dist = ours.locate_many(queries)
    assert sid.shape == (len(queries),) and verts.shape == (len(queries), points.shape[1] + 1)
    assert np.all(dist == 0.0)
    np.testing.assert_array_equal(verts, ours.simplices[sid])
    assert bary.min() >= 0.0
    np.testing.assert_allclose(bary.sum(1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("mk,mkd->md", bary, points[verts]), queries, atol=1e-10, rtol=0)
    found = tri.find_simplex(queries)
    # Qhull returns -1 for some queries on the hull boundary (some weights are zero, so queries
    # can lie on hull faces); those must really be on the boundary.
    hull = sp.ConvexHull(points)
    missed = queries[found < 0]
    if len(missed):
        excess = (missed @ hull.equations[:, :-1].T + hull.equations[:, -1]).max(1)
        assert np.all(np.abs(excess) < 1e-9 * np.abs(points).max())
    assert np.mean(found >= 0) > 0.95
    interior = 0
    for q in np.flatnonzero(found >= 0):
        theirs = qhull_barycentric(tri, found[q], queries[q])
        if theirs.min() > 1e-9:
            interior += 1
            assert set(verts[q]) == set(tri.simplices[found[q]]), q
            np.testing.assert_allclose(np.sort(bary[q]), np.sort(theirs), atol=1e-9)
    assert interior > 0.5 * len(queries)
    return ours, tri


@pytest.mark.parametrize("d", sorted(N_BY_DIM))
def test_simplices_and_location_match_qhull_in_general_position(d):
    rng = np.random.default_rng(100 + d)
    points = rng.standard_normal((N_BY_DIM[d], d))
    ours, _ = check_location_agreement(points, inside_queries(points, 10_000, rng))
    assert ours.dimension == d and ours.ambient_dimension == d
    assert ours.n_simplices == len(ours.simplices)
    assert ours.duplicates == []


@pytest.mark.parametrize("d", [2, 3, 4])
def test_inside_outside_agrees_with_the_convex_hull(d):
    rng = np.random.default_rng(200 + d)
    points = rng.standard_normal((40, d))
    ours = _native.Delaunay(points)
    hull = sp.ConvexHull(points)
    queries = rng.uniform(-2.5, 2.5, size=(2000, d))
    excess = (queries @ hull.equations[:, :-1].T + hull.equations[:, -1]).max(1)
    n_out = 0
    for q, e in zip(queries, excess):
        if abs(e) < 1e-9:
            continue
        if e > 0:
            n_out += 1
            with pytest.raises(_native.GeometryError, match="project_outside=True"):
                ours.locate(q)
        else:
            sid, verts, bary, dist = ours.locate(q)
            assert sid >= 0 and dist == 0.0
            np.testing.assert_allclose(bary @ points[verts], q, atol=1e-10)
    assert 100 < n_out < 1900


def nearest_hull_point(points, x):
    """Exact nearest point of conv(points) to x, from Qhull's hull facets: every face of every
    facet is tried (affine projection with non-negative coefficients)."""
    hull = sp.ConvexHull(points)
    best = (np.inf, None)
    for facet in hull.simplices:
        for k in range(1, len(facet) + 1):
            for sub in itertools.combinations(facet, k):
                V = points[list(sub)]
                if k == 1:
                    coef, p = np.ones(1), V[0]
                else:
                    D = (V[1:] - V[0]).T
                    beta = np.linalg.lstsq(D, x - V[0], rcond=None)[0]
                    coef, p = np.append(1 - beta.sum(), beta), V[0] + D @ beta
                if coef.min() >= -1e-12 and np.linalg.norm(p - x) < best[0]:
                    best = (np.linalg.norm(p - x), p)
    return best


@pytest.mark.parametrize("d", [2, 3])
def test_projection_onto_the_hull_matches_exhaustive_faces(d):
    rng = np.random.default_rng(300 + d)
    points = rng.standard_normal((15, d))
    ours = _native.Delaunay(points)
    directions = rng.standard_normal((60, d))
    queries = 4.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    sid, verts, bary, dist = ours.locate_many(queries, project_outside=True)
    for q in range(len(queries)):
        oracle_dist, oracle_p = nearest_hull_point(points, queries[q])
        assert dist[q] == pytest.approx(oracle_dist, abs=1e-10)
        np.testing.assert_allclose(bary[q] @ points[verts[q]], oracle_p, atol=1e-9)
    with pytest.raises(_native.GeometryError, match="query row 0: query is outside the hull"):
        ours.locate_many(queries)


def test_lower_dimensional_points_use_their_affine_hull():
    rng = np.random.default_rng(7)
    flat = rng.standard_normal((30, 2))
    frame = np.linalg.qr(rng.standard_normal((4, 4)))[0]
    points = flat @ frame[:, :2].T + np.array([1.0, -2.0, 0.5, 3.0])
    ours = _native.Delaunay(points)
    assert ours.dimension == 2 and ours.ambient_dimension == 4
    assert simplex_set(ours.simplices) == simplex_set(qhull(flat).simplices)
    q = inside_queries(points, 200, rng)
    sid, verts, bary, _ = ours.locate_many(q)
    np.testing.assert_allclose(np.einsum("mk,mkd->md", bary, points[verts]), q, atol=1e-10)
    lifted = q[0] + 0.2 * frame[:, 3]
    with pytest.raises(_native.GeometryError, match="affine hull"):
        ours.locate(lifted)
    _, _, _, dist = ours.locate(lifted, project_outside=True)
    assert dist == pytest.approx(0.2, abs=1e-10)


def test_errors_and_duplicates():
    with pytest.raises(
        _native.GeometryError, match="needs at least 2 distinct points.*3 point\\(s\\) of which 1 distinct"
    ):
        _native.Delaunay(np.ones((3, 5)))
    with pytest.raises(_native.InvalidArgument, match="non-finite"):
        _native.Delaunay(np.array([[0.0, 1.0], [np.inf, 0.0], [1.0, 1.0]]))
    rng = np.random.default_rng(3)
    base = rng.standard_normal((12, 3))
    points = np.vstack([base, base[[5, 2, 5]]])
    ours = _native.Delaunay(points)
    assert ours.duplicates == [(12, 5), (13, 2), (14, 5)]
    assert simplex_set(ours.simplices) == simplex_set(qhull(base).simplices)
    with pytest.raises(_native.InvalidArgument, match="coordinates"):
        ours.locate(np.zeros(4))


def test_merl_pca_space_location_agrees_with_qhull(merl_native_slices):
    """Real creation space: the first 7 principal components of the z-scored MERL slices of 20
    materials (PCA computed here with numpy)."""
    names, X = merl_native_slices
    X = X[::5][:20]
    assert X.shape[0] == 20
    std = X.std(0)
    Z = (X - X.mean(0)) / np.where(std > 0, std, 1.0)
    U, s, _ = np.linalg.svd(Z - Z.mean(0), full_matrices=False)
    scores = U[:, :7] * s[:7]
    rng = np.random.default_rng(11)
    ours, tri = check_location_agreement(scores, inside_queries(scores, 10_000, rng))
    assert ours.dimension == 7
    # A query far outside: error, and the projection lands on the hull (Qhull: on a facet plane).
    far = 3.0 * scores.max(0)
    with pytest.raises(_native.GeometryError, match="outside the hull of the creation space"):
        ours.locate(far)
    sid, verts, bary, dist = ours.locate(far, project_outside=True)
    p = bary @ scores[verts]
    assert dist == pytest.approx(np.linalg.norm(p - far), rel=1e-9)
    hull = sp.ConvexHull(scores)
    excess = (hull.equations[:, :-1] @ p + hull.equations[:, -1]).max()
    assert abs(excess) < 1e-8 * np.abs(scores).max()
    # Nearest: no random hull point is closer.
    samples = inside_queries(scores, 20_000, rng)
    assert dist <= np.linalg.norm(samples - far, axis=1).min() + 1e-12
