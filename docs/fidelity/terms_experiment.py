#!/usr/bin/env python3
"""The optional closure terms (sheen, retro-reflection, Fresnel) on or off, in our renderer: fitted model vs
measured, the fidelity protocol's setups (3 suns + sky dome env + white world), 64 px, Smith separable (Blender 3.4), K = 3,
match_albedo, cube root. Materials: the 12-material subset of docs/FIDELITY.md plus nylon, polyethylene
and two flaky paints (the set the fit is chosen on); --holdout DIR runs every material of DIR instead
(the Nielsen hold-out, never used to choose the fit).

    python docs/fidelity/terms_experiment.py [--holdout DIR] [--materials a,b] [--variants ggx,retro] [out.json]

Variants: ggx (the default fit), sheen (FitOptions::sheen: the Ashikhmin velvet lobe), retro (FitOptions::retro), fresnel (FitOptions::fresnel_ior = 1.5),
retro_fresnel (both), fresnel@IOR (the Fresnel terms at that IOR), fresnel_renderable (the Fresnel terms
fitted within what one Principled closure per lobe renders, FitOptions::fresnel_renderable), fresnel_exportable
(renderable, and also within MaterialX's Schlick + dielectric split, FitOptions::fresnel_exportable), fresnel_max1 (the Fresnel colours
fitted with the bound 1, FitOptions::fresnel_max; with _principled, projected as below), fresnel_clip (the Fresnel fit with its
colours clipped to 1, no refit) and fresnel_principled (clipped, and the plain lobe colour raised to what a
Principled closure mix(C, 1, S) with C = 1 - c_f / max c_f adds). ggx_tdwP and fresnel_exportable_tdwP weight the
objective by clamp(sin(2 theta_d), 0.1, 1)^(-P) (FitOptions::theta_d_weight_power). The protocol is sheen_experiment.py's.

Prints one line per material and variant, then the median table of docs/FIDELITY.md. The live refit
time is the CPU time of a warm refit from cached samples (alphas and the sheen sigma kept), as "Choosing the
fit" measures it."""

import argparse
import json
import time

import numpy as np
from brdfmix.core import bridge, fidelity
from brdfmix.core.database import open_database
from brdfmix.core.native import native
from experiment_sets import FIT_CHOOSING_16, MERL

ALL_VARIANTS = {
    "ggx": {},
    "sheen": {"sheen": True},
    "retro": {"retro": True},
    "fresnel": {"fresnel_ior": 1.5},
    "retro_fresnel": {"retro": True, "fresnel_ior": 1.5},
    "fresnel_renderable": {"fresnel_ior": 1.5, "fresnel_renderable": True},
    "fresnel_exportable": {"fresnel_ior": 1.5, "fresnel_renderable": True, "fresnel_exportable": True},
    "ggx_tdw0.5": {"theta_d_weight_power": 0.5},
    "ggx_tdw1": {"theta_d_weight_power": 1.0},
    "fresnel_exportable_tdw0.5": {
        "fresnel_ior": 1.5,
        "fresnel_renderable": True,
        "fresnel_exportable": True,
        "theta_d_weight_power": 0.5,
    },
    "fresnel_exportable_tdw1": {
        "fresnel_ior": 1.5,
        "fresnel_renderable": True,
        "fresnel_exportable": True,
        "theta_d_weight_power": 1.0,
    },
    "fresnel_max1": {"fresnel_ior": 1.5, "fresnel_max": 1.0},
    "fresnel_max1_principled": {"fresnel_ior": 1.5, "fresnel_max": 1.0},
    "fresnel_clip": {"fresnel_ior": 1.5},
    "fresnel_principled": {"fresnel_ior": 1.5},
}


def clip_fresnel(fit, principled):
    """The Fresnel colours clipped to 1 (what one closure can carry); with principled, the plain lobe
    colours raised to w - c_f (w = the largest channel), the F0 part a Principled closure adds."""
    f = dict(fit)
    b = np.minimum(np.asarray(fit["fresnel"]), 1.0)
    f["fresnel"] = b
    if principled:
        f["lobes"] = np.maximum(np.asarray(fit["lobes"]), b.max(axis=2, keepdims=True) - b)
    return f


ap = argparse.ArgumentParser()
ap.add_argument("out", nargs="?")
ap.add_argument("--holdout")
ap.add_argument("--materials")
ap.add_argument("--variants", default="ggx,retro,fresnel")
args = ap.parse_args()
# fresnel@IOR: the Fresnel terms at another IOR
VARIANTS = {
    v: ALL_VARIANTS[v] if "@" not in v else {"fresnel_ior": float(v.split("@")[1])} for v in args.variants.split(",")
}
db = open_database(args.holdout or MERL)
mats = args.materials.split(",") if args.materials else (list(db.names) if args.holdout else FIT_CHOOSING_16)
mask = fidelity.comparison_mask(64)
rows = {v: [] for v in VARIANTS}
for name in mats:
    v, ok = db.table(name)
    ref = fidelity.run._our_renders(
        lambda **kw: bridge.render_reference(v, ok, **kw), 64, bridge.MARGIN, env_nodes=fidelity.ENV_NODES_REFERENCE
    )
    fs = native.make_fit_samples(v, ok, n_bins=32)
    for variant, extra in VARIANTS.items():
        t = time.process_time()
        fit = native.fit_lobes_from_samples(fs, n_lobes=3, smith_g="separable", **extra)
        t = time.process_time() - t
        live = [time.process_time()]
        native.fit_lobes_from_samples(
            fs,
            n_lobes=3,
            smith_g="separable",
            initial_alphas=list(fit["alphas"]),
            max_evaluations=0,
            sheen_sigma=float(fit.get("sheen_sigma", 0.0)),
            **extra,
        )
        live = time.process_time() - live[0]
        if variant in ("fresnel_clip", "fresnel_principled", "fresnel_max1_principled"):
            fit = clip_fresnel(fit, variant.endswith("_principled"))
        ours = fidelity.run._our_renders(lambda **kw: bridge.render_model(fit, **kw), 64, bridge.MARGIN)
        m = fidelity.metrics._flat(fidelity.summarize(ours, ref, mask))
        m.update(fit_cpu_s=t, live_cpu_ms=1e3 * live, sigma=float(fit.get("sheen_sigma", 0.0)))
        m.update(objective=float(fit["objective"]))
        rows[variant].append(m)
        print(
            name,
            variant,
            f"dE {m['delta_e_mean']:.3f} env {m['env_delta_e_mean']:.3f} sun30 {m['sun30_delta_e_mean']:.3f}"
            f" rel {m['rel_rmse']:.3f} alb {m['albedo_ring_error']:.4f} sigma {m['sigma']:.3f}"
            f" fit {t:.2f} s live {m['live_cpu_ms']:.1f} ms obj {m['objective']:.5g}",
            flush=True,
        )
med = {vr: {k: float(np.median([r[k] for r in rs])) for k in rs[0]} for vr, rs in rows.items()}
p90 = {vr: float(np.percentile([r["env_delta_e_mean"] for r in rs], 90)) for vr, rs in rows.items()}
if args.out:
    json.dump({"materials": mats, "medians": med, "rows": rows}, open(args.out, "w"), indent=1)
print(
    "| variant | dE (4 setups) | env dE | p90 env dE | sun30 dE | rel RMSE | albedo ring | fit CPU | live refit CPU |"
)
for vr, m in med.items():
    print(
        f"| {vr} | {m['delta_e_mean']:.3f} | {m['env_delta_e_mean']:.3f} | {p90[vr]:.3f} | {m['sun30_delta_e_mean']:.3f}"
        f" | {m['rel_rmse']:.3f} | {m['albedo_ring_error']:.4f} | {m['fit_cpu_s']:.2f} s | {m['live_cpu_ms']:.1f} ms |"
    )
