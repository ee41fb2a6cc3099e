"""Peer timing of the clustering sweep (docs/PIPELINE.md section 2) on the MERL-100 native slices.

Ours: brdfmix._native.cluster_sweep (k = 2..N-1, k-means n_init=10 and PAM, silhouette per k).
Peer: the same sweep with scikit-learn - KMeans(n_init=10) + silhouette_score per k, and a simple
vectorised numpy PAM (BUILD + SWAP) on sklearn's pairwise distances + silhouette_score(precomputed).

    python native/bench/bench_clustering.py [--k-max 99] [--repeat 3]

Needs ../shared/data/merl_nbrdf (decoded with the independent numpy oracle of addon/tests/conftest.py).
scikit-learn runs with one OpenMP thread (threadpoolctl): on a shared machine its default threads
busy-wait and run several times slower; ours uses its own worker threads (parallel.h).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "addon" / "tests"))

import conftest  # noqa: E402  (independent NBRDF decoder)
from brdfmix import _native  # noqa: E402


def merl_native_slices():
    d = conftest.SHARED_DATA / "merl_nbrdf"
    names = sorted(p.stem for p in d.glob("*.h5"))
    if len(names) != 100:
        raise SystemExit(f"expected 100 MERL networks in {d}, found {len(names)}")
    th, td, _ = conftest.merl_bin_angles()
    rows = []
    for name in names:
        w = conftest.load_nbrdf_weights(d / f"{name}.h5")
        rows.append(np.maximum(conftest.nbrdf_forward(w, th[None, :], td[:, None], np.pi / 2), 0.0).reshape(-1))
    return np.array(rows)


def numpy_pam(D, k):
    """PAM: BUILD, then the best single swap while it lowers the cost (vectorised over candidates)."""
    n = D.shape[0]
    med = [int(np.argmin(D.sum(axis=0)))]
    near = D[:, med[0]].copy()
    while len(med) < k:
        gain = np.maximum(near[:, None] - D, 0).sum(axis=0)
        gain[med] = -1
        h = int(np.argmax(gain))
        med.append(h)
        near = np.minimum(near, D[:, h])
    cost = D[:, med].min(axis=1).sum()
    while True:
        best = (0.0, None, None)
        Dm = D[:, med]
        for s in range(k):
            others = np.delete(Dm, s, axis=1)
            rest = others.min(axis=1) if k > 1 else np.full(n, np.inf)
            c = np.minimum(D, rest[:, None]).sum(axis=0)
            c[med] = np.inf
            h = int(np.argmin(c))
            if c[h] - cost < best[0]:
                best = (c[h] - cost, s, h)
        if best[1] is None or not best[0] < -1e-12 * cost:
            break
        med[best[1]] = best[2]
        cost = D[:, med].min(axis=1).sum()
    return np.argmin(D[:, med], axis=1), cost


def sklearn_sweep(Z, k_max):
    from sklearn.cluster import KMeans
    from sklearn.metrics import pairwise_distances, silhouette_score

    D = pairwise_distances(Z)
    km, pam = [], []
    for k in range(2, k_max + 1):
        labels = KMeans(n_clusters=k, n_init=10, random_state=0).fit(Z).labels_
        km.append(silhouette_score(Z, labels))
        labels, _ = numpy_pam(D, k)
        pam.append(silhouette_score(D, labels, metric="precomputed"))
    return np.array(km), np.array(pam)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--k-max", type=int, default=99, help="largest k of the peer sweep (ours always sweeps 2..N-1)")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    X = merl_native_slices()
    Z = _native.normalize_features(X, method="zscore")
    print(f"MERL-100 native slices: {Z.shape[0]} x {Z.shape[1]}, z-scored")

    walls, cpus = [], []
    for _ in range(a.repeat):
        w, c = time.perf_counter(), time.process_time()
        r = _native.cluster_sweep(Z, k_min=7, n_init=10, random_state=0)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    ours = min(walls)
    print(
        f"ours  full sweep k=2..99 (both algorithms): best wall {ours:.3f} s "
        f"(all: {', '.join(f'{t:.3f}' for t in walls)}), CPU {min(cpus):.3f} s"
    )
    print(f"      chosen: {r['algorithm']} k={r['n_clusters']} silhouette={r['silhouette']:.4f}")
    print("   k  kmeans_sil  kmedoids_sil")
    for t in range(9):
        print(f"  {r['k'][t]:2d}  {r['kmeans_silhouette'][t]:.4f}      {r['kmedoids_silhouette'][t]:.4f}")

    with threadpool_limits(limits=1):
        w = time.perf_counter()
        km, pam = sklearn_sweep(Z, a.k_max)
        peer = time.perf_counter() - w
    ks = np.arange(2, a.k_max + 1)
    print(f"peer  sklearn KMeans + numpy PAM + silhouette_score, k=2..{a.k_max}: {peer:.2f} s")
    if a.k_max < 99:
        peer_full = peer * 4850 / ks.sum()  # KMeans cost grows ~linearly in k
        print(f"      (extrapolated to k=2..99 by sum of k: {peer_full:.1f} s)")
    else:
        peer_full = peer
    print(f"ratio peer / ours: {peer_full / ours:.0f}x")
    sel = ks >= 7
    print(
        f"peer  best k>=7: kmeans k={ks[sel][np.argmax(km[sel])]} ({km[sel].max():.4f}), "
        f"PAM k={ks[sel][np.argmax(pam[sel])]} ({pam[sel].max():.4f})"
    )
    print("   k  sk_kmeans_sil  np_pam_sil")
    for t in range(min(9, len(ks))):
        print(f"  {ks[t]:2d}  {km[t]:.4f}         {pam[t]:.4f}")


if __name__ == "__main__":
    main()
