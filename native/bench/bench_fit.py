"""Latency of fit + LUT bake for interactive material creation.

Usage: python native/bench/bench_fit.py [--repeats 20]

Measures (median of --repeats, wall and process CPU time, load average printed because the
machine is shared):
  * precomputed: FitSamples of database materials are ready; a new barycentric combination is
    combined (combine_fit_samples), fitted warm-started from the previous fit's alphas, and baked
    (EXR + JSON). This is the interactive path.
  * cold: the same from the same samples without a warm start.
  * table: from a full (3, 90, 90, 180) table (make_fit_samples + cold fit + bake).
"""

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "addon" / "tests"))
from brdfmix import _native  # noqa: E402
from conftest import SHARED_DATA, load_nbrdf_weights, merl_bin_angles, nbrdf_forward  # noqa: E402

MEMBERS = ["gold-metallic-paint", "blue-acrylic", "white-fabric"]


def table(name):
    w = load_nbrdf_weights(SHARED_DATA / "merl_nbrdf" / f"{name}.h5")
    th, td, pd = merl_bin_angles()
    v = np.empty((3, 90, 90, 180), np.float32)
    for i in range(90):
        v[:, i] = np.moveaxis(np.maximum(nbrdf_forward(w, th[i], td[:, None], pd[None, :]), 0.0), -1, 0)
    return v, np.ones((90, 90, 180), np.uint8)


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, (time.perf_counter() - w) * 1e3, (time.process_time() - c) * 1e3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--n-lobes", type=int, default=3)
    ap.add_argument("--alpha-tolerance", type=float, default=1e-3)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}, {os.cpu_count()} cpus")
    tables = {n: table(n) for n in MEMBERS}
    samples = {n: _native.make_fit_samples(*tables[n]) for n in MEMBERS}
    rng = np.random.default_rng(1)
    tmp = tempfile.mkdtemp()
    exr, js = os.path.join(tmp, "lut.exr"), os.path.join(tmp, "lut.json")
    recipe = json.dumps({"members": MEMBERS})

    # Interactive path: a slider moves the barycentric weights a little each step.
    wts = np.array([0.4, 0.3, 0.3])
    prev = _native.fit_lobes_from_samples(
        _native.combine_fit_samples([samples[n] for n in MEMBERS], list(wts)), n_lobes=args.n_lobes
    )
    warm, cold, evals_w, evals_c, keep = [], [], [], [], []
    for _ in range(args.repeats):
        wts = np.clip(wts + rng.normal(0, 0.02, 3), 0.01, None)
        wts /= wts.sum()

        def interactive():
            s = _native.combine_fit_samples([samples[n] for n in MEMBERS], list(wts))
            r = _native.fit_lobes_from_samples(
                s,
                n_lobes=args.n_lobes,
                initial_alphas=list(prev["alphas"]),
                alpha_tolerance=args.alpha_tolerance,
                objective_tolerance=1e-6,
            )
            _native.bake_lut(r, exr, js, recipe)
            return r

        r, wall, cpu = timed(interactive)
        warm.append((wall, cpu))
        evals_w.append(r["evaluations"])

        def colours_only():
            s = _native.combine_fit_samples([samples[n] for n in MEMBERS], list(wts))
            rk = _native.fit_lobes_from_samples(
                s, n_lobes=args.n_lobes, initial_alphas=list(prev["alphas"]), max_evaluations=0
            )
            _native.bake_lut(rk, exr, js, recipe)
            return rk

        rk, wall, cpu = timed(colours_only)
        keep.append((wall, cpu))
        assert rk["objective"] <= r["objective"] * 1.05

        def from_scratch():
            s = _native.combine_fit_samples([samples[n] for n in MEMBERS], list(wts))
            rc = _native.fit_lobes_from_samples(s, n_lobes=args.n_lobes)
            _native.bake_lut(rc, exr, js, recipe)
            return rc

        rc, wall, cpu = timed(from_scratch)
        cold.append((wall, cpu))
        evals_c.append(rc["evaluations"])
        print(
            f"  warm obj {r['objective']:.6f} ({r['evaluations']} evals)  cold obj {rc['objective']:.6f} "
            f"({rc['evaluations']} evals)"
        )
        prev = r

    full = []
    mixed = sum(w * tables[n][0].astype(np.float64) for w, n in zip(wts, MEMBERS)).astype(np.float32)
    for _ in range(max(3, args.repeats // 5)):

        def from_table():
            r = _native.fit_lobes(mixed, tables[MEMBERS[0]][1], n_lobes=args.n_lobes)
            _native.bake_lut(r, exr, js, recipe)

        full.append(timed(from_table)[1:])

    def report(label, xs, ev=None):
        wall = statistics.median(x[0] for x in xs)
        cpu = statistics.median(x[1] for x in xs)
        extra = f", median {statistics.median(ev):.0f} objective evaluations" if ev else ""
        print(f"{label}: median wall {wall:.1f} ms, CPU {cpu:.1f} ms over {len(xs)} runs{extra}")

    print(f"K = {args.n_lobes}, W = 32, samples per material = {samples[MEMBERS[0]].n_samples}")
    report("fit+bake, precomputed FitSamples, warm start", warm, evals_w)
    report("fit+bake, precomputed FitSamples, previous alphas kept (colours only)", keep)
    report("fit+bake, precomputed FitSamples, cold", cold, evals_c)
    report("fit+bake from a full table (sampling + cold fit)", full)
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
