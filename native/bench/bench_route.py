"""Segment vs graph path (docs/PIPELINE.md §6) on the thesis' three transitions (tools/reproduce_thesis.py
TRANSITIONS), for MDS, Isomap and LLE with the parameters docs/REPRODUCTION.md chose (MDS h = 10,
k = 30; Isomap 4 / 23; LLE 4 / 10; k-means, 7 clusters; random_state 0). For each route, 51 uniform
steps of t (the thesis' step of 0.02):
  - the largest masked RMSE between neighbouring steps (1/sr, thesis Eq. 2.3 mask);
  - each step's Euclidean distance, in the reduced space, to the nearest database material: mean, max
    (and the same relative to the median nearest-neighbour distance between materials, so the methods'
    scales compare);
  - the route's pieces and its length relative to the segment;
  - the steps an adaptive sequence needs for every neighbouring RMSE <= --bound (default 0.25 1/sr,
    min_dt 1e-3; on the path it starts from the corners) and the largest RMSE it is left with.
Prints a Markdown table. Usage: PYTHONPATH=addon python native/bench/bench_route.py [--steps 51]"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from reproduce_thesis import K_MIN, RANDOM_STATE, TRANSITIONS  # noqa: E402

import brdfmix  # noqa: E402
from brdfmix.core.atlas import Atlas  # noqa: E402

MERL = ROOT.parent / "shared" / "data" / "merl_nbrdf"
CHOSEN = {"mds": (10, 30), "isomap": (4, 23), "lle": (4, 10)}  # docs/REPRODUCTION.md "Chosen parameters"


def nearest_distance(Y, points):
    d = np.sqrt(((points[:, None, :] - Y[None, :, :]) ** 2).sum(-1))
    return d.min(1)


def measure(atlas, a, b, route, steps, bound):
    seq = atlas.sequence(a, b, steps=steps, route=route)
    pts = np.array([atlas.point(a, b, s["t"], route=route) for s in seq])
    near = nearest_distance(atlas.embedding_, pts)
    W = atlas.route(a, b, route)["points"]
    adaptive = atlas.sequence(a, b, adaptive=True, max_rmse=bound, route=route)
    return {
        "adaptive_steps": len(adaptive),
        "adaptive_max": max(s["rmse"] for s in adaptive[1:]),
        "max_rmse": max(s["rmse"] for s in seq[1:]),
        "near_mean": float(near.mean()),
        "near_max": float(near.max()),
        "pieces": len(W) - 1,
        "length": float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum()),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=51)
    ap.add_argument("--bound", type=float, default=0.25)
    ap.add_argument("--data", default=str(MERL))
    args = ap.parse_args()
    db = brdfmix.open_database(args.data)
    print(
        "| method | transition | route | pieces | length / segment | max RMSE between steps (1/sr) | "
        f"distance to nearest material: mean | max | mean / median NN spacing | adaptive steps (RMSE <= {args.bound:g}) "
        "| adaptive max RMSE |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for method, (h, k) in CHOSEN.items():
        atlas = Atlas(
            method=method,
            auto=False,
            n_components=h,
            n_neighbors=k,
            n_clusters=7,
            k_min=K_MIN,
            random_state=RANDOM_STATE,
        ).fit(db)
        Y = atlas.embedding_
        D = np.sqrt(((Y[:, None] - Y[None]) ** 2).sum(-1)) + np.diag(np.full(len(Y), np.inf))
        spacing = float(np.median(D.min(1)))
        for tr in TRANSITIONS:
            seg = measure(atlas, tr["a"], tr["b"], "segment", args.steps, args.bound)
            for route in ("segment", "path"):
                r = seg if route == "segment" else measure(atlas, tr["a"], tr["b"], "path", args.steps, args.bound)
                print(
                    f"| {method.upper()} | {tr['key']} | {route} | {r['pieces']} | {r['length'] / seg['length']:.2f} | "
                    f"{r['max_rmse']:.3f} | {r['near_mean']:.4f} | {r['near_max']:.4f} | "
                    f"{r['near_mean'] / spacing:.2f} | {r['adaptive_steps']} | {r['adaptive_max']:.3f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
