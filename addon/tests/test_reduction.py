"""Dimensionality reduction, kNN graphs and shortest paths (docs/PIPELINE.md §3 and the graph of §4) on
real data: the 100 MERL native image slices, checked against scikit-learn and SciPy."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, shortest_path
from scipy.spatial.distance import pdist, squareform
from sklearn.decomposition import PCA
from sklearn.manifold import Isomap, LocallyLinearEmbedding
from sklearn.neighbors import kneighbors_graph

from brdfmix import _native


def zscore(X):
    """Per-feature z-score across materials (docs/PIPELINE.md §2); zero-spread features become 0."""
    sd = X.std(axis=0)
    return np.where(sd > 0, (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0), 0.0)


@pytest.fixture(scope="module")
def Z(merl_native_slices):
    return zscore(merl_native_slices[1])


@pytest.fixture(scope="module")
def raw(merl_native_slices):
    return merl_native_slices[1]


def embedding_distance_error(A, B):
    """Max |pairwise distance difference| relative to the largest distance (sign/rotation-free)."""
    a, b = pdist(A), pdist(B)
    return np.abs(a - b).max() / a.max()


def sklearn_knn_graph(X, k):
    """kneighbors_graph symmetrised: i ~ j if either is among the other's k nearest."""
    G = kneighbors_graph(X, k, mode="distance")
    return G.maximum(G.T).tocsr()


def test_real_data_shape(merl_native_slices):
    names, X = merl_native_slices
    assert X.shape == (100, 24300) and len(names) == 100


@pytest.mark.parametrize("data", ["Z", "raw"])
def test_pca_matches_sklearn_and_classical_mds(data, request):
    X = request.getfixturevalue(data)
    Y, var = _native.pca(X, 10)
    ref = PCA(n_components=10, svd_solver="full").fit(X)
    S = ref.transform(X)
    scale = np.abs(S).max()
    for c in range(10):
        s = np.sign(S[:, c] @ Y[:, c])
        assert np.abs(Y[:, c] - s * S[:, c]).max() < 1e-6 * scale, c
    np.testing.assert_allclose(var, ref.explained_variance_, rtol=1e-9)
    # PCA scores are the classical MDS configuration of the Euclidean distances (docs/PIPELINE.md §3).
    D = squareform(pdist(X))
    M = _native.classical_mds(D, 10, dissimilarity="precomputed")
    for c in range(10):
        s = np.sign(M[:, c] @ Y[:, c])
        assert np.abs(Y[:, c] - s * M[:, c]).max() < 1e-6 * scale, c
    assert np.abs(_native.classical_mds(X, 10) - Y).max() < 1e-6 * scale


def test_pca_sign_convention(Z):
    Y, _ = _native.pca(Z, 5)
    idx = np.abs(Y).argmax(axis=0)
    assert (Y[idx, np.arange(5)] > 0).all()


@pytest.mark.parametrize("data", ["Z", "raw"])
@pytest.mark.parametrize("h,k", [(2, 8), (6, 29), (10, 15)])
def test_isomap_matches_sklearn(data, h, k, request):
    X = request.getfixturevalue(data)
    ref = Isomap(
        n_neighbors=k, n_components=h, path_method="D", neighbors_algorithm="brute", eigen_solver="dense"
    ).fit_transform(X)
    Y = _native.isomap(X, h, k)
    assert embedding_distance_error(ref, Y) < 1e-6


@pytest.mark.parametrize("data", ["Z", "raw"])
@pytest.mark.parametrize("h,k", [(4, 10), (2, 6), (7, 12)])
def test_lle_matches_sklearn(data, h, k, request):
    X = request.getfixturevalue(data)
    est = LocallyLinearEmbedding(
        n_neighbors=k, n_components=h, reg=1e-3, eigen_solver="dense", neighbors_algorithm="brute", method="standard"
    )
    ref = est.fit_transform(X)
    Y, err = _native.lle(X, h, k, reg=1e-3)
    # Both are unit eigenvectors of the same M: distances agree, and so does each column up to sign
    # when the eigenvalues are simple (they are on this data).
    assert embedding_distance_error(ref, Y) < 1e-6
    for c in range(h):
        s = np.sign(ref[:, c] @ Y[:, c])
        assert np.abs(Y[:, c] - s * ref[:, c]).max() < 1e-6
    assert err == pytest.approx(est.reconstruction_error_, rel=1e-6)


@pytest.mark.parametrize("k", [1, 3, 10, 30])
def test_knn_graph_matches_sklearn_symmetrised(Z, k):
    indptr, indices, weights = _native.knn_graph(Z, k)
    ours = sp.csr_matrix((weights, indices, indptr), shape=(100, 100))
    ref = sklearn_knn_graph(Z, k)
    assert (ours != 0).toarray().tolist() == (ref != 0).toarray().tolist()
    np.testing.assert_allclose(ours.toarray(), ref.toarray(), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(_native.knn_graph(Z, k, dense=True), ref.toarray(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("k", [3, 7, 30])
def test_dijkstra_and_apsp_match_scipy(Z, k):
    ref_graph = sklearn_knn_graph(Z, k)
    ref = shortest_path(ref_graph, method="D", directed=False)
    ncomp = connected_components(ref_graph, directed=False)[0]
    if ncomp > 1:
        with pytest.raises(_native.GeometryError, match=f"k={k} .* {ncomp} connected components"):
            _native.all_pairs_shortest_paths(Z, k)
        return
    G = _native.all_pairs_shortest_paths(Z, k)
    np.testing.assert_allclose(G, ref, rtol=1e-9, atol=1e-9)
    indptr, indices, weights = _native.knn_graph(Z, k)
    dist, pred = _native.dijkstra(indptr, indices, weights, 17)
    np.testing.assert_allclose(dist, ref[17], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        _native.graph_all_pairs_shortest_paths(indptr, indices, weights), ref, rtol=1e-9, atol=1e-9
    )
    path, length = _native.shortest_path(Z, k, 3, 88)
    assert path[0] == 3 and path[-1] == 88
    dense = ref_graph.toarray()
    assert all(dense[a, b] > 0 for a, b in zip(path[:-1], path[1:]))
    assert sum(dense[a, b] for a, b in zip(path[:-1], path[1:])) == pytest.approx(length, rel=1e-12)
    assert length == pytest.approx(ref[3, 88], rel=1e-9)


def test_disconnected_graph_raises(Z):
    # On MERL the k=1 graph falls apart into pairs; the error names k and the component count.
    ncomp = connected_components(sklearn_knn_graph(Z, 1), directed=False)[0]
    assert ncomp > 1
    with pytest.raises(_native.GeometryError, match=f"k=1 .* {ncomp} connected components"):
        _native.all_pairs_shortest_paths(Z, 1)
    with pytest.raises(_native.GeometryError, match="k=1"):
        _native.isomap(Z, 2, 1)
    with pytest.raises(_native.GeometryError, match="original space"):
        _native.reduction_error(Z, _native.pca(Z, 3)[0], 1)
    n, labels = _native.connected_components(Z, 1)
    ref_n, ref_labels = connected_components(sklearn_knn_graph(Z, 1), directed=False)
    assert n == ref_n
    # Same partition (labels may be numbered differently).
    assert len(set(zip(labels.tolist(), ref_labels.tolist()))) == n


def scipy_reduction_error(X, Y, k):
    G = shortest_path(sklearn_knn_graph(X, k), method="D", directed=False)
    Gt = shortest_path(sklearn_knn_graph(Y, k), method="D", directed=False)
    return np.abs(G - Gt).sum(axis=1).max() / np.abs(G).sum(axis=1).max()


def test_reduction_error_matches_scipy_oracle(Z):
    assert _native.reduction_error(Z, Z, 10) == 0.0
    for h, k in [(3, 10), (7, 30)]:
        Y = PCA(n_components=h, svd_solver="full").fit_transform(Z)
        assert _native.reduction_error(Z, Y, k) == pytest.approx(scipy_reduction_error(Z, Y, k), rel=1e-9)


def test_reduction_sweep_on_merl(Z):
    calls = []
    r = _native.reduction_sweep(Z, progress=lambda f, s: calls.append(f))
    assert set(r) == {"pca", "mds", "isomap", "lle"}
    assert calls[0] == 0.0 and calls[-1] == 1.0 and calls == sorted(calls)
    for m in ("pca", "mds", "isomap"):
        g = r[m]
        assert g["components"] == list(range(1, 11)) and g["neighbors"] == list(range(1, 31))
        assert g["error"].shape == (10, 30)
        # Disconnected k's (original space) are NaN columns, and exactly the k's SciPy finds disconnected.
        ref_disc = [k for k in range(1, 31) if connected_components(sklearn_knn_graph(Z, k), directed=False)[0] > 1]
        assert g["disconnected_neighbors"] == ref_disc
        for k in ref_disc:
            assert np.isnan(g["error"][:, k - 1]).all()
        assert g["best_error"] == np.nanmin(g["error"])
        assert g["error"][g["best_components"] - 1, g["best_neighbors"] - 1] == g["best_error"]
    # Spot-check cells against the SciPy/sklearn oracle.
    for h, k in [(7, 30), (2, 5), (10, 12)]:
        Yp = PCA(n_components=h, svd_solver="full").fit_transform(Z)
        assert r["pca"]["error"][h - 1, k - 1] == pytest.approx(scipy_reduction_error(Z, Yp, k), rel=1e-8)
        assert r["mds"]["error"][h - 1, k - 1] == pytest.approx(scipy_reduction_error(Z, Yp, k), rel=1e-8)
        Yi = Isomap(
            n_neighbors=k, n_components=h, path_method="D", neighbors_algorithm="brute", eigen_solver="dense"
        ).fit_transform(Z)
        assert r["isomap"]["error"][h - 1, k - 1] == pytest.approx(scipy_reduction_error(Z, Yi, k), rel=1e-6)
    lg = r["lle"]
    assert lg["components"] == list(range(4, 11)) and lg["neighbors"] == list(range(4, 11))
    for h, k in [(4, 10), (6, 5)]:
        est = LocallyLinearEmbedding(n_neighbors=k, n_components=h, eigen_solver="dense", neighbors_algorithm="brute")
        est.fit(Z)
        assert lg["error"][h - 4, k - 4] == pytest.approx(est.reconstruction_error_, rel=1e-6)
    assert lg["best_error"] == lg["error"].min()


def test_reduction_sweep_shortest_path_methods_agree_on_merl(Z):
    # Dijkstra and Floyd-Warshall are both exact: grids equal to 1e-12 relative (path lengths summed
    # in another order differ in the last bits), same NaN cells and choices; "auto" at N = 100 is
    # Floyd-Warshall bit for bit (docs/REPRODUCTION.md was computed with it).
    kw = {"methods": ["mds", "isomap"], "components": (1, 10), "neighbors": (1, 30)}
    fw = _native.reduction_sweep(Z, apsp="floyd_warshall", **kw)
    dj = _native.reduction_sweep(Z, apsp="dijkstra", **kw)
    auto = _native.reduction_sweep(Z, **kw)
    for m in kw["methods"]:
        f, d = fw[m]["error"], dj[m]["error"]
        assert np.array_equal(np.isnan(f), np.isnan(d)) and np.isnan(f).any()
        np.testing.assert_allclose(d, f, rtol=1e-12, atol=0)
        assert (dj[m]["best_components"], dj[m]["best_neighbors"]) == (
            fw[m]["best_components"],
            fw[m]["best_neighbors"],
        )
        assert np.array_equal(auto[m]["error"], f, equal_nan=True)
    for h, k in [(10, 30), (3, 8)]:
        Yp = PCA(n_components=h, svd_solver="full").fit_transform(Z)
        assert dj["mds"]["error"][h - 1, k - 1] == pytest.approx(scipy_reduction_error(Z, Yp, k), rel=1e-8)
    with pytest.raises(_native.InvalidArgument, match="bellman"):
        _native.reduction_sweep(Z, methods=["pca"], apsp="bellman")


@pytest.fixture(scope="module")
def slice_rows(merl_native_slices):
    """810 real points beyond the automatic switch to Dijkstra (700 nodes): the 90 theta_d rows (270
    values each) of the first 9 MERL native slices. Their k = 9 graph is disconnected, k = 10 not."""
    return np.ascontiguousarray(merl_native_slices[1][:9].reshape(810, 270))


def csr(X, k):
    indptr, indices, weights = _native.knn_graph(X, k)
    return sp.csr_matrix((weights, indices, indptr), shape=(len(X), len(X)))


def test_apsp_and_sweep_beyond_the_switch_match_scipy(slice_rows):
    X = slice_rows
    ref = shortest_path(csr(X, 10), method="D", directed=False)
    G = _native.all_pairs_shortest_paths(X, 10)
    np.testing.assert_allclose(G, ref, rtol=1e-12, atol=0)
    assert connected_components(csr(X, 9), directed=False)[0] > 1
    # The sweep at N = 810 ("auto" is Dijkstra) against its Floyd-Warshall and the SciPy oracle.
    kw = {"methods": ["mds"], "components": (2, 3), "neighbors": (9, 10)}
    auto = _native.reduction_sweep(X, **kw)["mds"]
    fw = _native.reduction_sweep(X, apsp="floyd_warshall", **kw)["mds"]
    assert auto["disconnected_neighbors"] == fw["disconnected_neighbors"] == [9]
    assert np.isnan(auto["error"][:, 0]).all()
    np.testing.assert_allclose(auto["error"], fw["error"], rtol=1e-12, atol=0)
    for h in (2, 3):
        Y = PCA(n_components=h, svd_solver="full").fit_transform(X)
        Gt = shortest_path(csr(Y, 10), method="D", directed=False)
        want = np.abs(ref - Gt).sum(axis=1).max() / np.abs(ref).sum(axis=1).max()
        assert auto["error"][h - 2, 1] == pytest.approx(want, rel=1e-8)


def test_reduction_sweep_cancels(Z):
    with pytest.raises(_native.Cancelled):
        _native.reduction_sweep(Z, methods=["pca"], progress=lambda f, s: f < 0.3)


def test_progress_exception_propagates(Z):
    def boom(f, s):
        raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        _native.reduction_sweep(Z, methods=["pca"], progress=boom)


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda Z: _native.pca(Z, 100), "n_components = 100"),
        (lambda Z: _native.pca(Z, 0), "n_components = 0"),
        (lambda Z: _native.isomap(Z, 2, 100), "n_neighbors = 100"),
        (lambda Z: _native.lle(Z, 2, 0), "n_neighbors = 0"),
        (lambda Z: _native.knn_graph(Z, 0), r"\[1, 99\]"),
        (lambda Z: _native.pca(Z[:2], 1), "at least 3"),
        (lambda Z: _native.reduction_sweep(Z, neighbors=(1, 100)), "neighbors range"),
        (lambda Z: _native.reduction_sweep(Z, methods=["umap"]), "umap"),
        (lambda Z: _native.classical_mds(Z, 2, dissimilarity="cosine"), "dissimilarity"),
        (lambda Z: _native.classical_mds(Z[:, :50], 2, dissimilarity="precomputed"), "square"),
        (lambda Z: _native.shortest_path(Z, 5, 0, 100), "target = 100"),
    ],
)
def test_bad_input_is_a_clear_error(Z, call, match):
    with pytest.raises(_native.InvalidArgument, match=match):
        call(Z)


def test_nan_features_are_rejected(Z):
    X = Z.copy()
    X[12, 345] = np.nan
    for f in (
        lambda: _native.pca(X, 2),
        lambda: _native.isomap(X, 2, 10),
        lambda: _native.lle(X, 2, 10),
        lambda: _native.reduction_sweep(X),
    ):
        with pytest.raises(_native.InvalidArgument, match="row 12, column 345"):
            f()
