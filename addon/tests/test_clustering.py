"""Clustering (docs/PIPELINE.md section 2) on the real MERL-100 native slices, against scikit-learn and
brute force oracles."""

import itertools

import numpy as np
import pytest
from sklearn.cluster import KMeans
from sklearn.metrics import silhouette_samples, silhouette_score
from sklearn.preprocessing import StandardScaler
from threadpoolctl import threadpool_limits

from brdfmix import _native


@pytest.fixture(scope="module")
def Z(merl_native_slices):
    """z-scored MERL-100 native slices (100 x 24300)."""
    _, X = merl_native_slices
    return _native.normalize_features(X, method="zscore")


@pytest.fixture(scope="module")
def sweep(Z):
    return _native.cluster_sweep(Z, k_min=7, n_init=10, random_state=0)


def brute_force_kmedoids_cost(D, k):
    n = D.shape[0]
    return min(D[:, list(c)].min(axis=1).sum() for c in itertools.combinations(range(n), k))


def test_zscore_equals_standard_scaler(merl_native_slices):
    _, X = merl_native_slices
    # The slices have no constant feature; append two (all zero, all 0.3) to check that case too.
    X = np.hstack([X, np.zeros((100, 1)), np.full((100, 1), 0.3)])
    Z = _native.normalize_features(X, method="zscore")
    ref = StandardScaler().fit_transform(X)  # ddof = 0; constant features -> x - mean (~0)
    assert Z.shape == X.shape
    np.testing.assert_allclose(Z, ref, rtol=0, atol=1e-9)
    assert np.all(Z[:, -2:] == 0.0)


def test_zscore_zero_variance_feature_is_zero():
    X = np.array([[1.0, 3.0, 0.2], [2.0, 3.0, 0.2], [4.0, 3.0, 0.2]])
    Z = _native.normalize_features(X, method="zscore")
    np.testing.assert_allclose(Z[:, 0], StandardScaler().fit_transform(X)[:, 0], atol=1e-15)
    assert np.all(Z[:, 1:] == 0.0)


def test_log_relative_is_log_ratio_to_median(merl_native_slices):
    _, X = merl_native_slices
    eps = 1e-3
    Y = _native.normalize_features(X, method="log_relative", eps=eps)
    ref = np.log((X + eps) / (np.median(X, axis=0) + eps))
    np.testing.assert_allclose(Y, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(_native.normalize_features(X, method="none"), X)


def test_pairwise_distances_equal_scipy(Z):
    from scipy.spatial.distance import cdist

    np.testing.assert_allclose(_native.pairwise_distances(Z), cdist(Z, Z), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("k", [2, 3, 7, 12, 50, 99])
def test_silhouette_equals_sklearn(Z, k):
    rng = np.random.default_rng(k)
    labels = rng.permutation(np.arange(100) % k)  # every cluster non-empty, singletons for k = 99
    ours = _native.silhouette_samples(Z, labels)
    np.testing.assert_allclose(ours, silhouette_samples(Z, labels), rtol=0, atol=1e-9)
    assert abs(_native.silhouette_score(Z, labels) - silhouette_score(Z, labels)) < 1e-9
    D = _native.pairwise_distances(Z)
    assert abs(_native.silhouette_score(D, labels, metric="precomputed") - silhouette_score(Z, labels)) < 1e-9


def test_silhouette_of_kmeans_labels_equals_sklearn(Z, sweep):
    for t, k in enumerate(sweep["k"][:9]):
        labels = sweep["kmeans_labels"][t]
        assert abs(sweep["kmeans_silhouette"][t] - silhouette_score(Z, labels)) < 1e-9, k
        assert abs(sweep["kmedoids_silhouette"][t] - silhouette_score(Z, sweep["kmedoids_labels"][t])) < 1e-9, k


@pytest.mark.parametrize("k", range(2, 11))
def test_kmeans_inertia_at_most_sklearn(Z, k):
    ours = _native.kmeans(Z, n_clusters=k, n_init=10, random_state=0)
    # One OpenMP thread: on a shared 2-core machine sklearn's busy-waiting threads are ~10x slower.
    with threadpool_limits(limits=1):
        ref = KMeans(n_clusters=k, n_init=10, random_state=0).fit(Z)
    assert ours["inertia"] <= ref.inertia_ * (1 + 1e-9)
    # Reported inertia is the feature-space sum for the reported labels and centres.
    C = ours["cluster_centers"]
    assert C.shape == (k, Z.shape[1])
    direct = ((Z - C[ours["labels"]]) ** 2).sum()
    assert abs(ours["inertia"] - direct) <= 1e-9 * direct
    for j in range(k):
        np.testing.assert_allclose(C[j], Z[ours["labels"] == j].mean(axis=0), atol=1e-10)
    # A Lloyd fixed point: sklearn's Lloyd started from our centres does not lower the inertia.
    with threadpool_limits(limits=1):
        again = KMeans(n_clusters=k, init=C, n_init=1, tol=0).fit(Z)
    assert again.inertia_ >= ours["inertia"] * (1 - 1e-9)


def test_kmeans_is_deterministic(Z):
    a = _native.kmeans(Z, n_clusters=7, random_state=3)
    b = _native.kmeans(Z, n_clusters=7, random_state=3)
    np.testing.assert_array_equal(a["labels"], b["labels"])
    assert a["inertia"] == b["inertia"]
    np.testing.assert_array_equal(a["cluster_centers"], b["cluster_centers"])


@pytest.mark.parametrize("start", [0, 30, 60, 88])
def test_kmedoids_matches_brute_force_on_real_subsets(Z, start):
    sub = Z[start : start + 12]
    D = _native.pairwise_distances(sub)
    r = _native.kmedoids(D, n_clusters=3, metric="precomputed")
    assert abs(r["total_cost"] - brute_force_kmedoids_cost(D, 3)) <= 1e-9 * r["total_cost"]
    med = r["medoid_indices"]
    np.testing.assert_array_equal(r["labels"], np.argmin(D[:, med], axis=1))
    # Same result from the features directly.
    r2 = _native.kmedoids(sub, n_clusters=3)
    np.testing.assert_array_equal(r2["medoid_indices"], med)


def test_sweep_returns_full_curves_and_choice(Z, sweep):
    np.testing.assert_array_equal(sweep["k"], np.arange(2, 100))
    for key in ("kmeans_silhouette", "kmedoids_silhouette", "kmeans_inertia", "kmedoids_cost"):
        assert sweep[key].shape == (98,)
        assert np.all(np.isfinite(sweep[key]))
    assert sweep["kmeans_labels"].shape == (98, 100)
    assert sweep["kmedoids_labels"].shape == (98, 100)
    for t, k in enumerate(sweep["k"]):
        assert len(np.unique(sweep["kmeans_labels"][t])) == k
        assert len(np.unique(sweep["kmedoids_labels"][t])) == k
    assert np.all(np.diff(sweep["kmeans_inertia"]) < 0)  # more clusters, less inertia
    assert sweep["k_min_applied"] is True
    ks = sweep["k"] >= 7
    best = {"kmeans": sweep["kmeans_silhouette"][ks].max(), "kmedoids": sweep["kmedoids_silhouette"][ks].max()}
    chosen = max(best, key=lambda a: (best[a], a == "kmeans"))
    assert sweep["algorithm"] == chosen
    assert sweep["silhouette"] == best[chosen]
    assert sweep["n_clusters"] >= 7
    t = sweep["n_clusters"] - 2
    assert sweep[f"{chosen}_silhouette"][t] == sweep["silhouette"]
    np.testing.assert_array_equal(sweep["labels"], sweep[f"{chosen}_labels"][t])
    # The sweep's k-means for the chosen k is kmeans(X, k) with the same seed.
    km = _native.kmeans(Z, n_clusters=int(sweep["kmeans_best_k"]), random_state=0)
    np.testing.assert_array_equal(km["labels"], sweep["kmeans_labels"][sweep["kmeans_best_k"] - 2])


def test_sweep_progress_and_cancel(Z):
    seen = []
    r = _native.cluster_sweep(Z[:20], progress=lambda f, s: seen.append((f, s)))  # None return = continue
    assert seen[0][0] == 0.0 and seen[-1][0] == 1.0
    assert all(b[0] > a[0] for a, b in zip(seen, seen[1:]))
    assert r["k"].tolist() == list(range(2, 20))
    calls = []

    def stop(f, s):
        calls.append(f)
        return len(calls) < 3

    with pytest.raises(_native.Cancelled):
        _native.cluster_sweep(Z, progress=stop)
    assert len(calls) == 3

    def boom(f, s):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        _native.cluster_sweep(Z[:10], progress=boom)


def test_sweep_few_materials_flags_k_min(Z):
    r = _native.cluster_sweep(Z[:6], k_min=7)
    assert r["k_min_applied"] is False
    assert r["k"].tolist() == [2, 3, 4, 5]
    assert r["silhouette"] == max(r["kmeans_silhouette"].max(), r["kmedoids_silhouette"].max())


def test_bad_input_raises_invalid_argument(Z):
    with pytest.raises(_native.InvalidArgument, match="at least 3 materials.*got 2"):
        _native.cluster_sweep(Z[:2])
    with pytest.raises(_native.InvalidArgument, match="n_init"):
        _native.kmeans(Z, n_clusters=3, n_init=0)
    with pytest.raises(_native.InvalidArgument, match="n_init"):
        _native.cluster_sweep(Z[:10], n_init=0)
    with pytest.raises(_native.InvalidArgument, match=r"\[1, 100\]"):
        _native.kmeans(Z, n_clusters=101)
    with pytest.raises(_native.InvalidArgument, match="n_clusters"):
        _native.kmedoids(Z, n_clusters=0)
    with pytest.raises(_native.InvalidArgument, match="2 <= number of clusters"):
        _native.silhouette_score(Z, np.zeros(100, dtype=int))
    with pytest.raises(_native.InvalidArgument, match="2 <= number of clusters"):
        _native.silhouette_samples(Z, np.arange(100))
    bad = Z[:10].copy()
    bad[4, 17] = np.nan
    for call in (
        lambda: _native.cluster_sweep(bad),
        lambda: _native.kmeans(bad, n_clusters=2),
        lambda: _native.normalize_features(bad),
        lambda: _native.pairwise_distances(bad),
    ):
        with pytest.raises(_native.InvalidArgument, match="material 4, feature 17"):
            call()
    bad[4, 17] = np.inf
    with pytest.raises(_native.InvalidArgument, match="non-finite"):
        _native.kmedoids(bad, n_clusters=2)
    with pytest.raises(_native.InvalidArgument, match="unknown feature normalization"):
        _native.normalize_features(Z[:5], method="minmax")
    with pytest.raises(_native.InvalidArgument, match="metric"):
        _native.kmedoids(Z[:5], n_clusters=2, metric="cosine")
