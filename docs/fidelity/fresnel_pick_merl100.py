#!/usr/bin/env python3
"""The quick render check's pick (fresnel_choice.choose_fresnel, the one fresnel_choice.fit_material
makes) on every material of MERL-100, scored by the two Blender 3.4 runs of
docs/FIDELITY.md (GGX only: fidelity.json; the exportable Fresnel fit: fidelity_fresnel_exportable.json).
The fits are those runs' (Smith separable, K = 3, W = 32, match_albedo); the script checks that by their
relative error.

    python docs/fidelity/fresnel_pick_merl100.py docs/fidelity/fresnel_pick_merl100.json"""

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from brdfmix.core import bridge, fresnel_choice
from brdfmix.core.database import open_database
from experiment_sets import MERL

HERE = Path(__file__).resolve().parent
KEY = "fit_cycles_vs_measured_"
runs = {
    vr: {r["material"]: r for r in json.load(open(HERE / f"{f}.json"))["rows"] if not r["created"]}
    for vr, f in (("ggx", "fidelity"), ("fresnel", "fidelity_fresnel_exportable"))
}
db = open_database(MERL)
rows = []
for name in db.names:
    v, ok = db.table(name)
    fits = [
        bridge.fit_material(v, ok, smith_g="separable", **extra)
        for extra in ({}, {"fresnel_ior": 1.5, "fresnel_exportable": True})
    ]
    for vr, fit in zip(runs, fits):  # the same fit as the Blender run's
        assert abs(fit["error"] - runs[vr][name]["fit_relative_error"]) < 1e-6, (name, vr)
    t = time.process_time()
    picked = fresnel_choice.choose_fresnel(v, ok, *fits)["fresnel_choice"]
    picked["cpu_s"] = time.process_time() - t
    row = {"material": name, "check": picked}
    for vr, run in runs.items():
        row[vr] = {k: run[name][KEY + k] for k in ("delta_e_mean", "env_delta_e_mean", "sun30_delta_e_mean")}
    rows.append(row)
    print(
        name,
        f"check {picked['ggx']:.3f}/{picked['fresnel']:.3f} -> {picked['picked']} ({picked['cpu_s']:.2f} s)",
        f"Cycles {row['ggx']['delta_e_mean']:.3f}/{row['fresnel']['delta_e_mean']:.3f}",
        flush=True,
    )
json.dump({"rows": rows}, open(sys.argv[1], "w"), indent=1)

rules = {
    "GGX only": lambda r: False,
    "always Fresnel": lambda r: True,
    "oracle (Cycles)": lambda r: r["fresnel"]["delta_e_mean"] < r["ggx"]["delta_e_mean"],
    "quick render check (24 px)": lambda r: r["check"]["picked"] == "fresnel",
}
print(
    "| MERL-100, Cycles | dE (4 setups) | mean dE | env dE | p90 env dE | sun30 dE | Fresnel picked | worse than GGX only (> 0.01) |"
)
print("|---|---|---|---|---|---|---|---|")
for rule, pick in rules.items():
    chosen = [r["fresnel" if pick(r) else "ggx"] for r in rows]
    worse = sum(c["delta_e_mean"] > r["ggx"]["delta_e_mean"] + 0.01 for c, r in zip(chosen, rows))
    med = {
        k: statistics.median(c[k] for c in chosen) for k in ("delta_e_mean", "env_delta_e_mean", "sun30_delta_e_mean")
    }
    p90 = np.percentile([c["env_delta_e_mean"] for c in chosen], 90)
    print(
        f"| {rule} | {med['delta_e_mean']:.3f} | {statistics.mean(c['delta_e_mean'] for c in chosen):.3f} |"
        f" {med['env_delta_e_mean']:.3f} | {p90:.3f} | {med['sun30_delta_e_mean']:.3f} |"
        f" {sum(map(pick, rows))} of {len(rows)} | {worse} |"
    )
print(
    "check CPU per material: median",
    f"{statistics.median(r['check']['cpu_s'] for r in rows):.2f} s, max {max(r['check']['cpu_s'] for r in rows):.2f} s",
)
wrong = [r for r in rows if (r["check"]["picked"] == "fresnel") != rules["oracle (Cycles)"](r)]
print(
    "differs from the oracle on:",
    ", ".join(f"{r['material']} ({r['ggx']['delta_e_mean']:.3f} / {r['fresnel']['delta_e_mean']:.3f})" for r in wrong),
)
