"""Full MERL-grid tabulation of one neural-BRDF network: brdfmix (C++ float32 kernel, parallel_for)
against a plain numpy float32 forward pass over the same grid in the same batches of 4096 rows.
brdfmix runs twice: with the kernel the CPU selects (AVX2 + FMA where available) and with
BRDFMIX_SIMD=off (the portable baseline build). All run side by side in this process, interleaved,
best of --repeat runs each; prints one line per brdfmix kernel with wall-clock times and process
CPU times (all threads): on a shared, loaded machine the CPU ratio is the steadier one, the wall
ratio also credits brdfmix's threads when cores are free.

    python native/bench/bench_nbrdf.py [--material PATH.h5] [--repeat 3]
"""

import argparse
import os
import time
from pathlib import Path

import h5py
import numpy as np

from brdfmix import _native

ROOT = Path(__file__).resolve().parents[2]
BATCH = 4096


def grid_inputs():
    """(1,458,000, 6) float32 network inputs of the MERL bins, flat order phi_d + 180 (theta_d + 90 theta_h)."""
    i = np.arange(90)
    th = (i / 90.0) ** 2 * (np.pi / 2)
    td = i / 90.0 * (np.pi / 2)
    pd = np.arange(180) / 180.0 * np.pi
    TH, TD, PD = np.meshgrid(th, td, pd, indexing="ij")
    x = np.stack(
        [np.sin(TH), np.zeros_like(TH), np.cos(TH), np.sin(TD) * np.cos(PD), np.sin(TD) * np.sin(PD), np.cos(TD)],
        axis=-1,
    )
    return x.reshape(-1, 6).astype(np.float32)


def numpy_tabulate(h5_path, X):
    """The numpy reference: read the weights, batched float32 forward, exp(x) - 1, clamp at 0."""
    with h5py.File(h5_path, "r") as f:
        w = [
            (
                np.asarray(f[f"dense_{l}/dense_{l}/kernel:0"], np.float32),
                np.asarray(f[f"dense_{l}/dense_{l}/bias:0"], np.float32),
            )
            for l in (1, 2, 3)
        ]
    out = np.empty((X.shape[0], 3), np.float32)
    for b in range(0, X.shape[0], BATCH):
        h = np.maximum(X[b : b + BATCH] @ w[0][0] + w[0][1], 0)
        h = np.maximum(h @ w[1][0] + w[1][1], 0)
        out[b : b + BATCH] = np.maximum(np.expm1(h @ w[2][0] + w[2][1]), 0)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--material", default=str(ROOT.parent / "shared/data/merl_nbrdf/alum-bronze.h5"))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    X = grid_inputs()  # computed once, outside the timing, as brdfmix precomputes its grid inputs
    modes = {"dispatched": None, "portable": "off"}  # value of BRDFMIX_SIMD
    wall = {m: [] for m in (*modes, "numpy")}
    cpu = {m: [] for m in wall}
    kernel, values = {}, {}
    for _ in range(args.repeat):  # interleaved so all see the same machine load
        for m, env in modes.items():
            if env is None:
                os.environ.pop("BRDFMIX_SIMD", None)
            else:
                os.environ["BRDFMIX_SIMD"] = env
            kernel[m] = _native.nbrdf_kernel()
            t, c = time.perf_counter(), time.process_time()
            values[m], _valid = _native.nbrdf_table(args.material)
            wall[m].append(time.perf_counter() - t)
            cpu[m].append(time.process_time() - c)
        os.environ.pop("BRDFMIX_SIMD", None)
        t, c = time.perf_counter(), time.process_time()
        ref = numpy_tabulate(args.material, X)
        wall["numpy"].append(time.perf_counter() - t)
        cpu["numpy"].append(time.process_time() - c)
    ref_t, rc = min(wall["numpy"]), min(cpu["numpy"])
    for m in modes:
        err = np.abs(values[m].reshape(3, -1).T - ref).max()
        ours, oc = min(wall[m]), min(cpu[m])
        print(
            f"nbrdf tabulation {Path(args.material).stem} ({X.shape[0]:,} samples, best of {args.repeat}), "
            f"kernel {kernel[m]}: wall brdfmix {ours:.3f} s vs numpy float32 batch {BATCH} {ref_t:.3f} s = "
            f"{ref_t / ours:.1f}x; CPU {oc:.3f} s vs {rc:.3f} s = {rc / oc:.1f}x (max |diff| {err:.2g})"
        )


if __name__ == "__main__":
    main()
