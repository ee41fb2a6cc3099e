#!/usr/bin/env python3
"""The Fresnel render check on live blends (docs/FIDELITY.md "... on a live blend"): for 7 steps of the
thesis' three transitions (tools/reproduce_thesis.py) and of chrome -> red-plastic on the MERL-100 atlas
(MDS, auto), the live path's two fits of the blend (GGX only, and the exportable Fresnel fit; Smith
separable, K = 3, 32 nodes, as Blender 3.4's panel) are scored by the 64 px protocol of
fresnel_pick_experiment.py (our renderer, 3 suns + sky dome, the blended table's reference at
ENV_NODES_REFERENCE), and the check's pick (live.fit_blend(fresnel_check=True): 24 px, against the blend of
the members' cached references) is compared with the oracle (the lower of the two at 64 px).

    python docs/fidelity/fresnel_check_blends.py docs/fidelity/fresnel_check_blends.json

Prints the table FIDELITY.md quotes and writes the per-blend scores."""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import brdfmix  # noqa: E402
from brdfmix.core import bridge, fidelity, live  # noqa: E402
from brdfmix.core.atlas import Atlas  # noqa: E402
from reproduce_thesis import TRANSITIONS  # noqa: E402

MERL = ROOT.parent / "shared" / "data" / "merl_nbrdf"
FIT = dict(n_lobes=3, n_bins=32, smith_g="separable")
IOR = 1.5
STEPS = 7


def protocol_scores(values, valid, models):
    """{setup: mean dE} per model at 64 px (the protocol fresnel_pick_experiment.py scores by)."""
    mask = fidelity.comparison_mask(64)
    ref = fidelity.run._our_renders(
        lambda **kw: bridge.render_reference(values, valid, **kw),
        64,
        bridge.MARGIN,
        env_nodes=fidelity.ENV_NODES_REFERENCE,
        albedo=False,
    )
    out = []
    for model in models:
        ours = fidelity.run._our_renders(lambda **kw: bridge.render_model(model, **kw), 64, bridge.MARGIN, albedo=False)
        out.append({s: float(np.mean(fidelity.image_metrics(ours[s], ref[s], mask)["delta_e"])) for s in ref})
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    args = ap.parse_args()
    db = brdfmix.open_database(str(MERL))
    atlas = Atlas(method="mds", auto=True).fit(db)
    cache = live.SampleCache(disk=False)
    routes = [(tr["key"], tr["a"], tr["b"]) for tr in TRANSITIONS] + [("chrome_plastic", "chrome", "red-plastic")]
    rows = []
    for key, a, b in routes:
        for t in np.linspace(0.0, 1.0, STEPS):
            _, weights = live.weights_at(atlas, a, b, float(t))
            ggx = live.fit_blend(atlas, weights, cache=cache, **FIT)
            fresnel = live.fit_blend(atlas, weights, cache=cache, fresnel_ior=IOR, **FIT)
            start = time.perf_counter()
            checked = live.check_blend_fresnel(atlas, weights, ggx, fresnel, cache)
            check_seconds = time.perf_counter() - start
            values, valid = atlas.blend([list(atlas.names_).index(n) for n in weights], list(weights.values()))
            s_ggx, s_fresnel = protocol_scores(values, valid, [ggx, fresnel])
            rows.append(
                {
                    "route": key,
                    "t": float(t),
                    "weights": dict(weights),
                    "check": checked["fresnel_choice"],
                    "check_seconds": check_seconds,
                    "ggx": s_ggx,
                    "fresnel": s_fresnel,
                }
            )
            print(
                f"{key:16s} t={t:.3f} check={checked['fresnel_choice']['picked']:7s} "
                f"ggx={np.mean(list(s_ggx.values())):.3f} fresnel={np.mean(list(s_fresnel.values())):.3f}",
                flush=True,
            )
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump({"fit": FIT, "ior": IOR, "rows": rows}, f, indent=1)
    print_table(rows)


def print_table(rows):
    def mean4(s):
        return float(np.mean(list(s.values())))

    rules = {
        "GGX only": lambda r: r["ggx"],
        "always Fresnel": lambda r: r["fresnel"],
        "oracle (64 px)": lambda r: r["fresnel"] if mean4(r["fresnel"]) < mean4(r["ggx"]) else r["ggx"],
        "render check (24 px)": lambda r: r["fresnel"] if r["check"]["picked"] == "fresnel" else r["ggx"],
    }
    print(
        f"\n{len(rows)} blends; check CPU median {np.median([r['check_seconds'] for r in rows]):.2f} s, "
        f"max {max(r['check_seconds'] for r in rows):.2f} s"
    )
    print("| rule | median dE | mean dE | env | sun30 | Fresnel picked | worse than GGX only (by > 0.01) |")
    print("|---|---|---|---|---|---|---|")
    for name, rule in rules.items():
        chosen = [rule(r) for r in rows]
        picked = sum(c is r["fresnel"] for c, r in zip(chosen, rows))
        worse = sum(mean4(c) > mean4(r["ggx"]) + 0.01 for c, r in zip(chosen, rows))
        print(
            f"| {name} | {np.median([mean4(c) for c in chosen]):.3f} | {np.mean([mean4(c) for c in chosen]):.3f} | "
            f"{np.median([c['env'] for c in chosen]):.3f} | {np.median([c['sun30'] for c in chosen]):.3f} | "
            f"{picked} / {len(rows)} | {worse} |"
        )
    oracle = [mean4(r["fresnel"]) < mean4(r["ggx"]) for r in rows]
    agree = sum((r["check"]["picked"] == "fresnel") == o for r, o in zip(rows, oracle))
    miss = [
        abs(mean4(r["fresnel"]) - mean4(r["ggx"]))
        for r, o in zip(rows, oracle)
        if (r["check"]["picked"] == "fresnel") != o
    ]
    print(
        f"check agrees with the oracle on {agree} of {len(rows)}; where not, the two fits differ by at most "
        f"{max(miss, default=0.0):.4f} dE"
    )


if __name__ == "__main__":
    main()
