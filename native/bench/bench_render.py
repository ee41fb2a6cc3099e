"""Benchmark of the native reference sphere renderer against a vectorised numpy implementation of
the same rendering (256 x 256, 3 directional lights, a real MERL material tabulated from its NBRDF
network, trilinear lookup). Also times the constant-environment render.

    python native/bench/bench_render.py [--material NAME] [--repeat N]
"""

import argparse
import os
import time
from pathlib import Path

import h5py
import numpy as np

from brdfmix import _native

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("BRDFMIX_SHARED_DATA", ROOT.parent / "shared" / "data")) / "merl_nbrdf"
LIGHTS = [
    ((0.3, 0.5, 0.81), (2.0, 1.5, 0.75)),
    ((-0.8, 0.2, 0.4), (0.5, 1.0, 2.0)),
    ((0.1, -0.6, 0.7), (1.0, 1.0, 1.0)),
]
MARGIN = 0.02


def tabulate(name):
    with h5py.File(DATA / f"{name}.h5", "r") as f:
        layers = [
            (
                np.array(f[f"dense_{i}/dense_{i}/kernel:0"], np.float64),
                np.array(f[f"dense_{i}/dense_{i}/bias:0"], np.float64),
            )
            for i in (1, 2, 3)
        ]
    i = np.arange(90)
    th, td, pd = (i / 90) ** 2 * (np.pi / 2), i / 90 * (np.pi / 2), np.arange(180) / 180 * np.pi
    table = np.empty((3, 90, 90, 180), np.float32)
    for a in range(90):
        t, d, p = np.broadcast_arrays(th[a], td[:, None], pd[None, :])
        x = np.stack(
            [np.sin(t), np.zeros_like(t), np.cos(t), np.sin(d) * np.cos(p), np.sin(d) * np.sin(p), np.cos(d)], axis=-1
        )
        for k, (w, b) in enumerate(layers):
            x = x @ w + b
            if k < 2:
                x = np.maximum(x, 0)
        table[:, a] = np.moveaxis(np.maximum(np.exp(x) - 1, 0), -1, 0)
    return table, np.ones((90, 90, 180), np.uint8)


def render_numpy(table, valid, width, height, lights):
    """The same render, vectorised over pixels: frame from world y, half/difference angles, trilinear."""
    ps = 2 * (1 + MARGIN) / min(width, height)
    x = (np.arange(width) + 0.5 - width / 2) * ps
    y = (height / 2 - np.arange(height) - 0.5) * ps
    X, Y = np.meshgrid(x, y)
    r2 = X**2 + Y**2
    inside = r2 < 1
    n = np.stack([X[inside], Y[inside], np.sqrt(1 - r2[inside])], axis=1)
    t = np.array([0.0, 1.0, 0.0]) - n[:, 1:2] * n
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(n, t)
    wo = np.stack([t[:, 2], b[:, 2], n[:, 2]], axis=1)
    flat = table.reshape(3, -1)
    vflat = valid.reshape(-1).astype(bool)
    out = np.zeros((len(n), 3))
    for d, e in lights:
        d = np.asarray(d, np.float64) / np.linalg.norm(d)
        wi = np.stack([t @ d, b @ d, n @ d], axis=1)
        up = wi[:, 2] > 0
        wi_u, wo_u = wi[up], wo[up]
        h = wi_u + wo_u
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        theta_h = np.arccos(np.clip(h[:, 2], -1, 1))
        theta_d = np.arccos(np.clip(np.sum(wi_u * h, axis=1), -1, 1))
        bh = np.stack([-h[:, 1], h[:, 0], np.zeros(len(h))], axis=1)
        bl = np.linalg.norm(bh, axis=1, keepdims=True)
        bh = np.where(bl > 0, bh / np.where(bl > 0, bl, 1), np.array([0.0, 1.0, 0.0]))
        th_ = np.cross(bh, h)
        phi_d = np.arctan2(np.sum(wi_u * bh, axis=1), np.sum(wi_u * th_, axis=1))
        xs = np.clip(np.sqrt(theta_h / (np.pi / 2)) * 90, 0, 89)
        ys = np.clip(theta_d / (np.pi / 2) * 90, 0, 89)
        zs = np.mod(phi_d, np.pi) / np.pi * 180
        i0 = np.minimum(xs.astype(int), 88)
        j0 = np.minimum(ys.astype(int), 88)
        k0 = np.minimum(zs.astype(int), 179)
        fx, fy, fz = xs - i0, ys - j0, zs - k0
        acc = np.zeros((len(h), 3))
        wsum = np.zeros(len(h))
        for a in (0, 1):
            for bb in (0, 1):
                for c in (0, 1):
                    w = (fx if a else 1 - fx) * (fy if bb else 1 - fy) * (fz if c else 1 - fz)
                    s = (k0 + c) % 180 + 180 * ((j0 + bb) + 90 * (i0 + a))
                    w = np.where(vflat[s], w, 0.0)
                    wsum += w
                    acc += w[:, None] * flat[:, s].T
        ok = wsum > 0
        f = np.where(ok[:, None], acc / np.where(ok, wsum, 1)[:, None], 0.0)
        out[up] += f * wi_u[:, 2:3] * np.asarray(e)
    img = np.zeros((height, width, 4), np.float32)
    img[inside, :3] = out
    img[inside, 3] = 1
    return img


def best_of(fn, repeat):
    """Best wall time and the CPU time (all threads) of that run: the machine may be shared."""
    best, cpu, result = np.inf, np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return (best, cpu), result


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--material", default="alum-bronze")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--size", type=int, default=256)
    args = p.parse_args()
    table, valid = tabulate(args.material)
    w = h = args.size
    t_native, img = best_of(lambda: _native.render_sphere(table, valid, w, h, lights=LIGHTS), args.repeat)
    t_numpy, ref = best_of(lambda: render_numpy(table, valid, w, h, LIGHTS), max(1, args.repeat // 2))
    m = ref[..., 3] > 0
    rel = np.abs(img[m, :3] - ref[m, :3]).max() / ref[m, :3].max()
    print(f"{args.material} {w}x{h}, {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.1f}")
    print("  (wall ms / cpu ms summed over threads)")

    def row(label, t):
        print(f"  {label:<58s} {t[0] * 1e3:9.1f} / {t[1] * 1e3:9.1f}")

    row("native render_sphere, 3 lights (incl. 17.5 MB table copy)", t_native)
    row("numpy vectorised, 3 lights", t_numpy)
    print(f"  ratio numpy / native (wall): {t_numpy[0] / t_native[0]:.1f}x; max |diff| / max value = {rel:.2e}")
    t_sky, _ = best_of(lambda: _native.render_sphere(table, valid, w, h, environment="sky"), 2)
    row("native, sky environment (128 lights)", t_sky)
    for n in (256, 1024):
        t_env, (_, info) = best_of(
            lambda: _native.render_sphere(table, valid, w, h, environment=1.0, env_samples=n, return_info=True), 1
        )
        row(f"native, constant env, env_samples={n} ({info['env_samples_used']} nodes)", t_env)
    for n in (1024, 16384):
        t_env, _ = best_of(
            lambda: _native.render_sphere(table, valid, w, h, environment=1.0, env_samples=n, env_albedo_nodes=256), 2
        )
        row(f"native, constant env, env_samples={n}, env_albedo_nodes=256", t_env)
    for n in (2048, 4096):  # the fidelity benchmark's env: 64 x 64, no supersampling
        t_dome, (_, info) = best_of(
            lambda: _native.render_sphere(table, valid, 64, 64, environment="dome", env_samples=n, return_info=True), 2
        )
        row(f"native, sky dome 64 x 64, env_samples={n} ({info['env_samples_used']} nodes)", t_dome)


if __name__ == "__main__":
    main()
