#!/usr/bin/env python3
"""Choosing, per material, between the GGX-only fit and the exportable Fresnel fit (docs/FIDELITY.md
"Choosing the Fresnel term per material"). terms_experiment.py's protocol (our renderer, 3 suns + sky
dome + white world, 64 px, Smith separable, K = 3, match_albedo, cube root): both fits are rendered at
64 px against the measured table (the truth the oracle picks by), and each candidate rule scores the
two fits from what a bake has:

  objective       the fit's own cube-root objective on its samples (FitResult::objective);
  td30            the same sum restricted to the samples with theta_d < 30 degrees (the 30-degree sun
                  sees theta_d = 15);
  tdw1            the same sum with the weights clamp(sin(2 theta_d), 0.1, 1)^(-1) (about uniform in theta_d);
  heldout         the same sum on another sample grid (29 colour nodes, 41 x 19 half vectors), which
                  the fit never saw;
  render<N>       the quick render check fresnel_choice.choose_fresnel makes: both fits and the table rendered
                  by our renderer at N px under the 4 setups, mean dE.

    python docs/fidelity/fresnel_pick_experiment.py [--holdout DIR] [--materials a,b] [--sizes 24,32] out.json

Writes the per-material scores and metrics; fresnel_pick_table.py turns them into the tables."""

import argparse
import json
import time

import numpy as np
from brdfmix.core import bridge, fidelity, fresnel_choice
from brdfmix.core.database import open_database
from brdfmix.core.native import native
from experiment_sets import FIT_CHOOSING_16, MERL

# The regressions of the exportable Fresnel fit on MERL-100 (docs/FIDELITY.md) not in the 16.
REGRESSIONS = ["tungsten-carbide", "green-fabric", "black-soft-plastic"]
SMITH = "separable"  # Blender 3.4, as terms_experiment.py


def sample_objective(model, samples, weight_power=0.0, max_theta_d=None):
    """sum w m (cbrt(f_model cos_i) - cbrt(f_meas cos_i))^2 over the valid samples, RGB summed: the fit's
    objective, with m = clamp(sin(2 theta_d), 0.1, 1)^(-weight_power) and only theta_d < max_theta_d."""
    wi, wo = np.asarray(samples.wi), np.asarray(samples.wo)
    cos_i = np.clip(wi[:, 2:3], 0.0, None)
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    theta_d = np.arccos(np.clip(np.sum(wi * h, axis=1), -1.0, 1.0))
    w = np.asarray(samples.weight) * (np.asarray(samples.valid) > 0)
    if weight_power:
        w = w * np.clip(np.sin(2 * theta_d), 0.1, 1.0) ** (-weight_power)
    if max_theta_d is not None:
        w = w * (theta_d < np.radians(max_theta_d))
    f = np.asarray(native.evaluate_lobes(model, wi, wo))
    r = (np.cbrt(f * cos_i) - np.cbrt(np.asarray(samples.values, dtype=float) * cos_i)) ** 2
    return float(np.sum(w * r.sum(axis=1)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--holdout")
    ap.add_argument("--materials")
    ap.add_argument("--sizes", default="24,32")
    args = ap.parse_args()
    db = open_database(args.holdout or MERL)
    mats = (
        args.materials.split(",")
        if args.materials
        else (list(db.names) if args.holdout else FIT_CHOOSING_16 + REGRESSIONS)
    )
    sizes = [int(s) for s in args.sizes.split(",")]
    mask = fidelity.comparison_mask(64)
    variants = {"ggx": {}, "fresnel": bridge.fresnel_options(1.5, fresnel_exportable=True)}
    rows = []
    for name in mats:
        v, ok = db.table(name)
        ref = fidelity.run._our_renders(
            lambda **kw: bridge.render_reference(v, ok, **kw), 64, bridge.MARGIN, env_nodes=fidelity.ENV_NODES_REFERENCE
        )
        fs = native.make_fit_samples(v, ok, n_bins=32)
        held = native.make_fit_samples(v, ok, n_bins=29, n_theta_h=41, n_phi_h=19)
        fits = {
            vr: native.fit_lobes_from_samples(fs, n_lobes=3, smith_g=SMITH, **extra) for vr, extra in variants.items()
        }
        row = {"material": name}
        for vr, fit in fits.items():
            ours = fidelity.run._our_renders(lambda **kw: bridge.render_model(fit, **kw), 64, bridge.MARGIN)
            m = fidelity.metrics._flat(fidelity.summarize(ours, ref, mask))
            row[vr] = {k: m[k] for k in ("delta_e_mean", "env_delta_e_mean", "sun30_delta_e_mean")}
            row[vr]["objective"] = float(fit["objective"])
            row[vr]["objective_py"] = sample_objective(fit, fs)
            row[vr]["td30"] = sample_objective(fit, fs, max_theta_d=30.0)
            row[vr]["tdw1"] = sample_objective(fit, fs, weight_power=1.0)
            row[vr]["heldout"] = sample_objective(fit, held)
        for size in sizes:
            t = time.process_time()
            scores = fresnel_choice.render_scores(v, ok, [fits["ggx"], fits["fresnel"]], size=size)
            t = time.process_time() - t
            row[f"render{size}"] = {"ggx": scores[0], "fresnel": scores[1], "cpu_s": t}
        rows.append(row)
        print(
            name,
            " ".join(f"{vr} dE {row[vr]['delta_e_mean']:.3f}" for vr in variants),
            " ".join(f"{k} {row['ggx'][k] / row['fresnel'][k]:.3f}" for k in ("objective", "td30", "tdw1", "heldout")),
            " ".join(
                f"r{s} {row[f'render{s}']['ggx']:.3f}/{row[f'render{s}']['fresnel']:.3f} {row[f'render{s}']['cpu_s']:.2f}s"
                for s in sizes
            ),
            flush=True,
        )
    json.dump({"materials": mats, "rows": rows}, open(args.out, "w"), indent=1)


if __name__ == "__main__":
    main()
