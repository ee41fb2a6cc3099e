"""Benchmark of the `auto` reduction sweep (docs/PIPELINE.md §3) on the 100 MERL native slices:
brdfmix's native sweep vs the same grids computed with scikit-learn / SciPy, measured in one run.

    python native/bench/bench_reduction.py [--raw] [--repeat 3]

The reference uses the same shortcuts as the native code (one PCA and one MDS eigen-decomposition,
the h-dimensional embedding = first h columns; one Isomap fit per k; the original-space geodesics
once per k) so the ratio compares implementations, not algorithms. LLE: sklearn exposes only
reconstruction_error_ for one n_components, so it is one fit per (h, k) cell.
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.sparse.csgraph import connected_components, shortest_path
from scipy.spatial.distance import pdist, squareform
from sklearn.decomposition import PCA
from sklearn.manifold import Isomap, LocallyLinearEmbedding
from sklearn.neighbors import kneighbors_graph

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "addon" / "tests"))
from brdfmix import _native  # noqa: E402
import conftest  # noqa: E402  (the independent numpy NBRDF decoder)

H = range(1, 11)
K = range(1, 31)
LH = LK = range(4, 11)


def merl_native_slices():
    d = conftest.SHARED_DATA / "merl_nbrdf"
    names = sorted(p.stem for p in d.glob("*.h5"))
    th, td, _ = conftest.merl_bin_angles()
    rows = [
        np.maximum(
            conftest.nbrdf_forward(conftest.load_nbrdf_weights(d / f"{n}.h5"), th[None, :], td[:, None], np.pi / 2), 0.0
        ).reshape(-1)
        for n in names
    ]
    return np.array(rows)


def zscore(X):
    sd = X.std(axis=0)
    return np.where(sd > 0, (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0), 0.0)


def knn(X, k):
    G = kneighbors_graph(X, k, mode="distance")
    return G.maximum(G.T)


def geodesics(X, k):
    g = knn(X, k)
    if connected_components(g, directed=False)[0] > 1:
        return None
    return shortest_path(g, method="D", directed=False)


def err(G, Gt):
    return np.abs(G - Gt).sum(axis=1).max() / np.abs(G).sum(axis=1).max()


def reference_sweep(X):
    out = {}
    G = {k: geodesics(X, k) for k in K}
    D = squareform(pdist(X))
    J = np.eye(len(X)) - 1.0 / len(X)
    w, V = np.linalg.eigh(-0.5 * J @ (D**2) @ J)
    w, V = w[::-1], V[:, ::-1]
    emb = {
        "pca": PCA(n_components=max(H), svd_solver="full").fit_transform(X),
        "mds": V[:, : max(H)] * np.sqrt(np.maximum(w[: max(H)], 0)),
    }
    for m in ("pca", "mds", "isomap"):
        E = np.full((len(H), len(K)), np.nan)
        for c, k in enumerate(K):
            if G[k] is None:
                continue
            if m == "isomap":
                Y = Isomap(n_neighbors=k, n_components=max(H), path_method="D", eigen_solver="dense").fit_transform(X)
            else:
                Y = emb[m]
            for r, h in enumerate(H):
                Gt = geodesics(Y[:, :h], k)
                if Gt is not None:
                    E[r, c] = err(G[k], Gt)
        out[m] = E
    E = np.empty((len(LH), len(LK)))
    for r, h in enumerate(LH):
        for c, k in enumerate(LK):
            est = LocallyLinearEmbedding(n_neighbors=k, n_components=h, eigen_solver="dense", method="standard")
            est.fit(X)
            E[r, c] = est.reconstruction_error_
    out["lle"] = E
    return out


def best(E, rows, cols):
    r, c = np.unravel_index(np.nanargmin(E), E.shape)
    return rows[r], cols[c], E[r, c]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--raw", action="store_true", help="raw slices instead of z-scored")
    ap.add_argument("--repeat", type=int, default=3, help="native repetitions (best time reported)")
    args = ap.parse_args()
    X = merl_native_slices()
    if not args.raw:
        X = zscore(X)
    print(f"data: MERL native slices {X.shape}, {'raw' if args.raw else 'z-scored'}")

    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        nat = _native.reduction_sweep(X)
        times.append(time.perf_counter() - t0)
    t_native = min(times)

    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    ref = reference_sweep(X)
    t_ref = time.perf_counter() - t0

    for m in ("pca", "mds", "isomap", "lle"):
        a, b = nat[m]["error"], ref[m]
        same_nan = bool((np.isnan(a) == np.isnan(b)).all())
        diff = np.nanmax(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))
        rows, cols = (list(LH), list(LK)) if m == "lle" else (list(H), list(K))
        h, k, e = best(b, rows, cols)
        print(
            f"{m:7s} native best h={nat[m]['best_components']:2d} k={nat[m]['best_neighbors']:2d} "
            f"err={nat[m]['best_error']:.6g} | reference best h={h:2d} k={k:2d} err={e:.6g} | "
            f"max rel cell diff {diff:.1e}, NaN pattern equal: {same_nan}, "
            f"disconnected k: {nat[m]['disconnected_neighbors']}"
        )
    print(f"native sweep (best of {args.repeat}): {t_native:.3f} s; runs {['%.3f' % t for t in times]}")
    print(f"sklearn/SciPy sweep:              {t_ref:.3f} s")
    print(f"speed-up: {t_ref / t_native:.1f}x")


if __name__ == "__main__":
    main()
