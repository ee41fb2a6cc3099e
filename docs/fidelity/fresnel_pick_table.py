#!/usr/bin/env python3
"""The tables of docs/FIDELITY.md "Choosing the Fresnel term per material" from fresnel_pick_experiment.py's
JSON: for each rule, the 64 px metrics of the fit it picks (median dE over the 4 setups, env dE, p90 of
env dE, sun30 dE), how many materials get the Fresnel fit, the mean excess over the oracle (the
per-material better of the two by the 64 px dE) and the rule's CPU time at the median.

    python docs/fidelity/fresnel_pick_table.py docs/fidelity/fresnel_pick_subset.json docs/fidelity/fresnel_pick_nielsen.json"""

import json
import sys

import numpy as np

SCORES = ("objective", "td30", "tdw1", "heldout")
KEYS = ("delta_e_mean", "env_delta_e_mean", "sun30_delta_e_mean")


def rules(row):
    """{rule: True if it picks the Fresnel fit} for one material."""
    out = {"GGX only": False, "always Fresnel": True}
    out["oracle"] = row["fresnel"]["delta_e_mean"] < row["ggx"]["delta_e_mean"]
    for s in SCORES:
        out[s] = row["fresnel"][s] < row["ggx"][s]
    for k in sorted(k for k in row if k.startswith("render")):
        out[k] = row[k]["fresnel"] < row[k]["ggx"]
    return out


def table(path):
    rows = json.load(open(path))["rows"]
    picks = [rules(r) for r in rows]
    print(f"{path}: {len(rows)} materials")
    print(
        "| rule | dE (4 setups) | mean dE | env dE | p90 env dE | sun30 dE | Fresnel picked"
        " | worse than GGX only (> 0.01) | mean excess over oracle | rule CPU |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for rule in picks[0]:
        chosen = [r["fresnel" if p[rule] else "ggx"] for r, p in zip(rows, picks)]
        best = [min(r["ggx"]["delta_e_mean"], r["fresnel"]["delta_e_mean"]) for r in rows]
        excess = np.mean([c["delta_e_mean"] - b for c, b in zip(chosen, best)])
        med = {k: np.median([c[k] for c in chosen]) for k in KEYS}
        p90 = np.percentile([c["env_delta_e_mean"] for c in chosen], 90)
        worse = sum(c["delta_e_mean"] > r["ggx"]["delta_e_mean"] + 0.01 for c, r in zip(chosen, rows))
        cpu = f"{np.median([r[rule]['cpu_s'] for r in rows]):.2f} s" if rule.startswith("render") else ""
        print(
            f"| {rule} | {med['delta_e_mean']:.3f} | {np.mean([c['delta_e_mean'] for c in chosen]):.3f} |"
            f" {med['env_delta_e_mean']:.3f} | {p90:.3f} | {med['sun30_delta_e_mean']:.3f} |"
            f" {sum(p[rule] for p in picks)} of {len(rows)} | {worse} | {excess:.4f} | {cpu} |"
        )
    wrong = [
        f"{r['material']} ({r['ggx']['delta_e_mean']:.3f} / {r['fresnel']['delta_e_mean']:.3f})"
        for r, p in zip(rows, picks)
        if "render24" in p and p["render24"] != p["oracle"]
    ]
    print("render24 differs from the oracle on:", ", ".join(wrong) or "none")


for p in sys.argv[1:]:
    table(p)
