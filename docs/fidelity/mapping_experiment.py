#!/usr/bin/env python3
"""Objective mapping comparison (cube root / log / linear) in our renderer: fitted model vs measured,
the fidelity protocol's setups (3 suns + sky dome env + lamp sky + white world), 12 materials, 64 px.

    python docs/fidelity/mapping_experiment.py [out.json]

Prints one line per material and mapping, then the median table of docs/FIDELITY.md."""

import json
import sys
import time

import numpy as np
from brdfmix.core import bridge, fidelity
from brdfmix.core.native import native
from brdfmix.core.database import open_database
from experiment_sets import FIT_CHOOSING_12, MERL

db = open_database(MERL)
mask = fidelity.comparison_mask(64)
rows = {m: [] for m in ("cbrt", "log", "linear")}
for name in FIT_CHOOSING_12:
    v, ok = db.table(name)
    ref = fidelity.run._our_renders(
        lambda **kw: bridge.render_reference(v, ok, **kw),
        64,
        bridge.MARGIN,
        env_nodes=fidelity.ENV_NODES_REFERENCE,
        lamp_sky=True,
    )
    fs = native.make_fit_samples(v, ok, n_bins=32)
    for mapping in rows:
        t = time.process_time()
        fit = native.fit_lobes_from_samples(fs, n_lobes=3, smith_g="separable", match_albedo=True, mapping=mapping)
        t = time.process_time() - t
        ours = fidelity.run._our_renders(lambda **kw: bridge.render_model(fit, **kw), 64, bridge.MARGIN, lamp_sky=True)
        m = fidelity.metrics._flat(fidelity.summarize(ours, ref, mask))
        m["fit_cpu_s"] = t
        rows[mapping].append(m)
        print(
            name,
            mapping,
            f"dE {m['delta_e_mean']:.3f} env {m['env_delta_e_mean']:.3f} lamp {m['lamp_sky_delta_e_mean']:.3f} rel {m['rel_rmse']:.3f} alb {m['albedo_ring_error']:.4f}",
            flush=True,
        )
med = {mp: {k: float(np.median([r[k] for r in rs])) for k in rs[0]} for mp, rs in rows.items()}
if len(sys.argv) > 1:
    json.dump({"materials": FIT_CHOOSING_12, "medians": med, "rows": rows}, open(sys.argv[1], "w"), indent=1)
for mp, m in med.items():
    print(
        f"| {mp} | {m['delta_e_mean']:.3f} | {m['env_delta_e_mean']:.3f} | {m['lamp_sky_delta_e_mean']:.3f} | {m['rel_rmse']:.3f} | {m['albedo_ring_error']:.4f} | {m['delta_e_p95']:.2f} | {m['fit_cpu_s']:.2f} s |"
    )
