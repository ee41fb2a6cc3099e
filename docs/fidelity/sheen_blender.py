#!/usr/bin/env python3
"""The sheen lobe in Blender (Cycles): the fidelity harness (run_fidelity) on a few materials with the
LUT fit without and with the sheen lobe; prints, per material, (a) Cycles vs measured and the bridge
(Cycles vs our renderer of the same baked model) for both.

    python docs/fidelity/sheen_blender.py [--blender build/venv-bpy-4.5/bin/python] [--materials a,b] [out.json]
"""

import argparse
import json
import time

import numpy as np
from brdfmix.core import fidelity
from experiment_sets import MERL

ap = argparse.ArgumentParser()
ap.add_argument("out", nargs="?")
ap.add_argument("--blender", default="blender")
ap.add_argument("--materials", default="nylon,polyethylene,pink-felt,black-obsidian")
args = ap.parse_args()
mats = args.materials.split(",")
result = {}
for sheen in (False, True):
    t = time.perf_counter()
    r = fidelity.run_fidelity(
        MERL,
        materials=mats,
        engines=("cycles",),
        size=64,
        samples=16,
        blender=args.blender,
        sheen=sheen,
    )
    result["sheen" if sheen else "ggx"] = {"rows": r["rows"], "seconds": time.perf_counter() - t}
keys = [
    "fit_cycles_vs_measured_delta_e_mean",
    "fit_cycles_vs_measured_env_delta_e_mean",
    "cycles_vs_fitted_model_delta_e_mean",
]
print("| material | dE GGX | dE sheen | env dE GGX | env dE sheen | bridge dE GGX | bridge dE sheen |")
for i, m in enumerate(mats):
    g, s = result["ggx"]["rows"][i], result["sheen"]["rows"][i]
    print(f"| {m} | " + " | ".join(f"{g[k]:.2f} | {s[k]:.2f}" for k in keys) + " |")
for v in result:
    med = [float(np.median([row[k] for row in result[v]["rows"]])) for k in keys]
    print(v, "medians", " ".join(f"{x:.3f}" for x in med), f"{result[v]['seconds']:.0f} s")
if args.out:
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1, default=float)
