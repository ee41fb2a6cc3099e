"""Atlas benchmarks, measured side by side in one run (the machine is shared and noisy):

  1. one new material from a located point (<= h+1 full tables already in memory): brdfmix's
     blend_tables vs a plain numpy weighted sum of the same arrays (both memory-bandwidth bound),
     and vs a plain copy of one table (the bandwidth floor: read + write of 17.5 MB);
  2. a 51-step sequence with the masked RMSE between consecutive steps (Gram form over the few
     vertex tables involved) vs blending every step and computing the RMSE directly.

Usage: python native/bench/bench_atlas.py [--repeat N] [--n-components H]"""

import argparse
import time
from pathlib import Path

import numpy as np

import brdfmix
from brdfmix.core.atlas import Atlas
from brdfmix.core.native import native
from timing import median_time  # this folder (the script's own)

ROOT = Path(__file__).resolve().parents[2]


def numpy_blend(values, valid, w):
    out = w[0] * values[0]
    for wk, v in zip(w[1:], values[1:]):
        out += wk * v
    mask = np.logical_and.reduce(valid)
    out[:, ~mask] = 0
    return out, mask


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--n-components", type=int, default=7, help="h of the reduced space (simplices of h+1 tables)")
    args = ap.parse_args()
    db = brdfmix.open_database(ROOT.parent / "shared" / "data" / "merl_nbrdf")
    t = time.perf_counter()
    atlas = Atlas(
        method="mds", auto=False, n_components=args.n_components, n_neighbors=10, n_clusters=7, max_cached_tables=64
    ).fit(db)
    print(f"atlas fit (mds, h = {args.n_components}, 7 clusters): {time.perf_counter() - t:.2f} s")
    a, b = "alum-bronze", {"blue-acrylic": 0.4, "gold-paint": 0.3, "nylon": 0.3}  # a combination: full simplices
    space = atlas.creation_space(a, b)
    simplex, idx, w, _ = atlas._weights_at(space, 0.37)
    print(f"point t = 0.37 lies in simplex {simplex} with {len(idx)} vertices; creation space {len(space.indices)}")
    tables = [atlas._table(int(i)) for i in idx]
    values = [tb[0] for tb in tables]
    valid = [tb[1] for tb in tables]
    w = [float(x) for x in w]
    mb = (len(values) + 1) * (values[0].nbytes + valid[0].nbytes) / 1e6

    t_native = median_time(lambda: native.blend_tables(values, valid, w), args.repeat)
    t_numpy = median_time(lambda: numpy_blend(values, valid, w), args.repeat)
    t_copy = median_time(lambda: values[0].copy(), args.repeat)
    got, _ = native.blend_tables(values, valid, w)
    want, _ = numpy_blend(values, valid, w)
    err = float(np.max(np.abs(got - want)) / np.max(np.abs(want)))
    print(f"\n1. one material from {len(values)} tables ({mb:.0f} MB moved):")
    print(f"   brdfmix blend_tables   {t_native * 1e3:8.1f} ms  ({mb / 1e3 / t_native:.1f} GB/s)")
    print(
        f"   numpy weighted sum     {t_numpy * 1e3:8.1f} ms  ({mb / 1e3 / t_numpy:.1f} GB/s)   numpy / brdfmix = "
        f"{t_numpy / t_native:.2f}"
    )
    print(f"   copy of one table      {t_copy * 1e3:8.1f} ms  ({2 * values[0].nbytes / 1e9 / t_copy:.1f} GB/s)")
    print(f"   max relative difference brdfmix vs numpy: {err:.2e}")

    def gram_sequence():
        return atlas.sequence(a, b, steps=51)

    measure = native.MaskedRmse()

    def direct_sequence():
        steps = atlas.sequence(a, b, steps=51)  # same locations; RMSE recomputed from full blends
        prev = None
        out = []
        for s in steps:
            cur = atlas.sequence_material(s)
            if prev is not None:
                out.append(measure.rmse(prev[0], prev[1], cur[0], cur[1]))
            prev = cur
        return steps, out

    atlas.sequence(a, b, steps=51)  # warm the table cache
    reps = max(1, args.repeat // 3)
    t_gram = median_time(gram_sequence, reps)
    t0 = time.perf_counter()
    steps, direct = direct_sequence()
    t_direct = time.perf_counter() - t0 - t_gram  # the sequence() inside it is the Gram version
    gram = [s["rmse"] for s in steps[1:]]
    rel = max(abs(g - d) / d for g, d in zip(gram, direct) if d > 0)
    print(
        f"\n2. 51-step sequence {a} -> {b}: {len({s['simplex'] for s in steps})} simplices, "
        f"{len({n for s in steps for n in s['weights']})} distinct tables"
    )
    print(f"   Gram-form RMSE (locate + Gram)     {t_gram:8.3f} s")
    print(f"   direct (blend 51 + 50 RMSE)        {t_direct:8.3f} s   direct / Gram = {t_direct / t_gram:.1f}")
    print(
        f"   max relative difference Gram vs direct RMSE: {rel:.2e}; RMSE max {max(gram):.4g}, "
        f"mean {np.mean(gram):.4g} (1/sr)"
    )


if __name__ == "__main__":
    main()
