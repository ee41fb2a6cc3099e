#!/usr/bin/env python3
"""Where black-obsidian's error comes from (docs/FIDELITY.md "black-obsidian's rim"), in our renderer,
without Blender:

1. how many valid samples of each MERL network were clamped from a negative output to 0 (the published
   networks end in exp(x) - 1, and brdfmix clamps below 0);
2. black-obsidian's measured profile along theta_h, with the fitted model beside it;
3. where the dE00 of the 30-degree sun image lies, by theta_h band, and how bright those pixels are;
4. the same comparison with the clamped samples replaced by the fitted model's values.

The fit and the scene are the report's (K = 3, match_albedo, Smith separable, 64 px).

    python docs/fidelity/obsidian_account.py
"""

import math
from pathlib import Path

import numpy as np
from brdfmix.core import bridge, fidelity
from brdfmix.core.database import open_database
from brdfmix.core.fidelity import run as frun
from brdfmix.core.native import native
from experiment_sets import MERL

NAME = "black-obsidian"
SIZE = 64


def merl_grid_directions():
    """(wi, wo) at every MERL grid node, (90, 90, 180, 3) each: theta_h = (i/90)^2 pi/2, theta_d = j/90 pi/2,
    phi_d = k/180 pi, phi_h = 0 (Rusinkiewicz: the difference vector rotated by theta_h about y)."""
    th = (np.arange(90) / 90.0) ** 2 * (math.pi / 2)
    td = np.arange(90) / 90.0 * (math.pi / 2)
    pd = np.arange(180) / 180.0 * math.pi
    TH, TD, PD = np.meshgrid(th, td, pd, indexing="ij")
    dx, dy, dz = np.sin(TD) * np.cos(PD), np.sin(TD) * np.sin(PD), np.cos(TD)
    c, s = np.cos(TH), np.sin(TH)
    wi = np.stack([c * dx + s * dz, dy, -s * dx + c * dz], -1)
    h = np.stack([s, np.zeros_like(s), c], -1)
    wo = 2 * np.sum(wi * h, -1, keepdims=True) * h - wi
    return wi, wo


def check_directions(wi, wo):
    """The grid directions agree with the C++ conversion (either order: the BRDF is reciprocal)."""
    for i, j, k in ((5, 10, 30), (40, 60, 100), (80, 3, 179)):
        a, b = native.directions_from_half_diff(
            (i / 90) ** 2 * math.pi / 2, 0.0, j / 90 * math.pi / 2, k / 180 * math.pi
        )
        pair = (wi[i, j, k], wo[i, j, k])
        assert (
            np.allclose(a, pair[0]) and np.allclose(b, pair[1]) or np.allclose(a, pair[1]) and np.allclose(b, pair[0])
        )


def census():
    rows = []
    for path in sorted(Path(MERL).glob("*.h5")):
        _, valid, clamped = native.nbrdf_table(str(path), True)
        rows.append((clamped / max(int(valid.sum()), 1), path.stem))
    rows.sort(reverse=True)
    print(
        f"1. valid samples clamped from < 0, {len(rows)} networks: median {100 * np.median([r[0] for r in rows]):.1f}%"
    )
    for share, name in rows[:4]:
        print(f"   {name}: {100 * share:.1f}%")


def profile(v, fit, wi, wo, td=15, pd=90):
    idx = [0, 10, 16, 20, 22, 23, 24, 26, 30, 34, 36, 38, 42, 46, 52]
    m = native.evaluate_lobes(fit, wi[idx, td, pd], wo[idx, td, pd])
    print(f"2. {NAME} at theta_d = {td} deg, phi_d = {pd} deg (1/sr, R G B): measured | fitted")
    for n, i in enumerate(idx):
        th = (i / 90) ** 2 * 90
        meas = " ".join(f"{v[c, i, td, pd]:.1e}" for c in range(3))
        print(f"   theta_h {th:5.1f}: {meas} | {' '.join(f'{x:.1e}' for x in m[n])}")


def where_the_error_is(v, ok, fit):
    lights = bridge.light_setups()["sun30"]
    mask = fidelity.comparison_mask(SIZE)
    kw = dict(size=SIZE, lights=lights, margin=bridge.MARGIN, supersampling=frun.SUN_SUPERSAMPLING)
    ref = np.asarray(bridge.render_reference(v, ok, **kw))[..., :3]
    mod = np.asarray(bridge.render_model(fit, **kw))[..., :3]
    de = fidelity.metrics.image_metrics(mod, ref, mask)["delta_e"]
    scale = bridge.exposure_scale(ref[mask][None])
    n, _ = bridge.sphere_normals(SIZE, bridge.MARGIN)
    l = np.asarray(lights[0][0], float)
    h = (l / np.linalg.norm(l) + [0.0, 0.0, 1.0]) / np.linalg.norm(l / np.linalg.norm(l) + [0.0, 0.0, 1.0])
    th = np.degrees(np.arccos(np.clip(n[mask] @ h, -1.0, 1.0)))
    r, t = ref[mask] * scale, mod[mask] * scale
    print(f"3. the sun30 image: mean dE {de.mean():.2f}; by theta_h band (brightness: x the exposure's white)")
    print("   | theta_h | pixels | share of the dE sum | mean dE | measured R G B | fitted R G B |")
    for a, b in ((0, 4), (4, 12), (12, 22), (22, 30), (30, 45), (45, 90)):
        sel = (th >= a) & (th < b)
        print(
            f"   | {a}-{b} | {sel.sum()} | {100 * de[sel].sum() / de.sum():.0f}% | {de[sel].mean():.2f} |"
            f" {' '.join(f'{x:.4f}' for x in r[sel].mean(0))} | {' '.join(f'{x:.4f}' for x in t[sel].mean(0))} |"
        )


def with_clamped_samples_from_fit(v, ok, fit, wi, wo):
    clamped = ((v == 0) & (ok[None] > 0)).any(axis=0)
    filled = v.copy()
    m = native.evaluate_lobes(fit, wi[clamped], wo[clamped])
    for c in range(3):
        col = filled[c][clamped]
        zero = col == 0
        col[zero] = m[zero, c]
        filled[c][clamped] = col
    mask = fidelity.comparison_mask(SIZE)
    ours = frun._our_renders(lambda **kw: bridge.render_model(fit, **kw), SIZE, bridge.MARGIN)
    print("4. the fit against the reference (dE over the 4 setups / sun30 / env):")
    for label, table in (("as published", v), ("clamped samples replaced by the fit", filled)):
        ref = frun._our_renders(
            lambda **kw: bridge.render_reference(table, ok, **kw),
            SIZE,
            bridge.MARGIN,
            env_nodes=fidelity.ENV_NODES_REFERENCE,
        )
        s = fidelity.metrics._flat(fidelity.summarize(ours, ref, mask))
        print(f"   {label}: {s['delta_e_mean']:.2f} / {s['sun30_delta_e_mean']:.2f} / {s['env_delta_e_mean']:.2f}")


def main():
    wi, wo = merl_grid_directions()
    check_directions(wi, wo)
    census()
    v, ok = open_database(MERL).table(NAME, cache=False)
    fit = native.fit_lobes(v, ok, n_lobes=3, smith_g="separable")
    profile(v, fit, wi, wo)
    where_the_error_is(v, ok, fit)
    with_clamped_samples_from_fit(v, ok, fit, wi, wo)


if __name__ == "__main__":
    main()
