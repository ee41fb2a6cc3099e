#!/usr/bin/env python3
"""Cycles vs EEVEE under the fidelity protocol's env (the sky dome world), for EEVEE settings that
Blender offers: each variant renders the same baked LUT materials through the harness's Blender
child (blender/render_job.py, render_scene.build_scene's eevee_options) and is compared with one
Cycles render per material (ENV_SAMPLE_FACTOR x the samples), pixels and dE00 as in the report.
A Lambert material (the calibration's) is compared with the closed form in our renderer as well.

    python docs/fidelity/eevee_experiment.py [--blender build/venv-bpy-4.5/bin/python] [--json out.json]

Prints one line per variant: median and per-material env dE00 (Cycles vs EEVEE), the Lambert's env dE00
against the closed form, and the seconds per EEVEE render."""

import argparse
import json
import os
import shutil
import tempfile
import time

import numpy as np
from brdfmix.core import bridge, fidelity
from brdfmix.core.database import open_database
from brdfmix.core.fidelity import run as frun
from brdfmix.core.native import native
from experiment_sets import MERL

# matte, glossy dielectrics, metals and a metallic paint: all in the full run's EEVEE subset
MATERIALS = [
    "white-fabric",
    "pink-felt",
    "red-plastic",
    "specular-red-phenolic",
    "chrome",
    "alum-bronze",
    "gold-metallic-paint3",
]
TRACE_ALL = {
    "use_raytracing": True,
    "ray_tracing_method": "SCREEN",
    "ray_tracing_options.trace_max_roughness": 1.0,
    "ray_tracing_options.resolution_scale": "1",
    "ray_tracing_options.use_denoise": False,
}
SUN = {"sun_threshold": 2.0, "sun_angle": 0.1745}  # fidelity.EEVEE_NEXT_OPTIONS' sun extraction


def volume(resolution, **probe):
    """An irradiance volume of resolution^3 samples in the cube of half side 1.2 around the unit sphere."""
    return {"resolution": resolution, "half_size": 1.2, "probe": probe}


# name -> eevee_options, per EEVEE generation (Legacy up to 4.1, EEVEE Next from 4.2)
VARIANTS = {
    "legacy": {
        "default": {},
        "cubemap 2048": {"scene": {"gi_cubemap_resolution": "2048"}},
        "filter quality 8 (max, default 3)": {"scene": {"gi_filter_quality": 8.0}},
        "cubemap 2048 + filter quality 8": {"scene": {"gi_cubemap_resolution": "2048", "gi_filter_quality": 8.0}},
        "irradiance volume 4^3, 1 bounce": {"scene": {"gi_diffuse_bounces": 1}, "volume_probe": volume(4)},
        "irradiance volume 8^3, 1 bounce": {"scene": {"gi_diffuse_bounces": 1}, "volume_probe": volume(8)},
        "irradiance volume 4^3, 2 bounces": {"scene": {"gi_diffuse_bounces": 2}, "volume_probe": volume(4)},
    },
    "next": {
        "default": {},
        "world probe 2048": {"world": {"probe_resolution": "2048"}},
        "sun extraction: threshold 2": {"world": {"sun_threshold": 2.0}},
        "sun extraction: threshold 2 + angle 10 deg": {"world": SUN},
        "ray tracing: max roughness 1": {"scene": TRACE_ALL},
        "ray tracing + sun extraction": {"scene": TRACE_ALL, "world": SUN},
        "volume probe 4^3": {"volume_probe": volume(4)},
        "volume probe 4^3, capture world": {"volume_probe": volume(4, capture_world=True)},
    },
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--blender", default="blender")
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--samples", type=int, default=16, help="Cycles samples (x ENV_SAMPLE_FACTOR for the env)")
    ap.add_argument("--eevee-samples", type=int, default=32)
    ap.add_argument("--materials", default=",".join(MATERIALS))
    ap.add_argument("--variants", default=None, help="variant names separated by ; (default: all)")
    ap.add_argument("--json", default=None)
    ap.add_argument(
        "--renders",
        default=None,
        help="a folder kept from an earlier run (--keep): measure its EXRs of these variants, render nothing",
    )
    ap.add_argument("--keep", default=None, help="copy the renders to this folder")
    args = ap.parse_args()
    version = fidelity.blender_version(args.blender)
    smith = bridge.smith_for_blender(version)
    variants = VARIANTS["next" if version >= (4, 2) else "legacy"]
    if args.variants:
        variants = {k: variants[k] for k in args.variants.split(";")}
    db = open_database(MERL)
    names = args.materials.split(",")
    work = tempfile.mkdtemp(prefix="brdfmix-eevee-")
    mats = []
    cal = bridge.lambert_model(fidelity.CALIBRATION_ALBEDO)
    exr, _ = bridge.bake(cal, work, fidelity.CALIBRATION, overwrite=True)
    mats.append({"name": fidelity.CALIBRATION, "exr": exr, "alphas": list(map(float, cal["alphas"]))})
    for name in names:
        values, valid = db.table(name)
        fs = native.make_fit_samples(values, valid, n_bins=32)
        fit = native.fit_lobes_from_samples(fs, n_lobes=bridge.N_LOBES, smith_g=smith, match_albedo=True)
        exr, _ = bridge.bake(fit, work, name, overwrite=True)
        mats.append({"name": name, "exr": exr, "alphas": list(map(float, fit["alphas"]))})
    env = next(s for s in frun._setups_for_job() if s["name"] == fidelity.ENV_SETUP)
    mask = fidelity.comparison_mask(args.size)
    cal_ref = bridge.render_model(
        cal, size=args.size, environment="dome", env_samples=frun.ENV_NODES_MODEL, margin=bridge.MARGIN
    )

    # One Blender process renders every variant (one env setup each): EEVEE compiles a material's
    # shaders once per process (tens of seconds each on software GL), not once per variant.
    setups = [dict(env, name="cycles", engines=["CYCLES"])]
    setups += [
        dict(env, name=f"eevee{i}", engines=["EEVEE"], eevee_options=options)
        for i, options in enumerate(variants.values())
    ]
    job = {
        "size": args.size,
        "margin": bridge.MARGIN,
        "engines": ["CYCLES", "EEVEE"],
        "samples": {"CYCLES": args.samples, "EEVEE": args.eevee_samples},
        "materials": mats,
        "setups": setups,
        "out_dir": args.renders or os.path.join(work, "renders"),
    }

    def read(job, engine, setup):
        return {
            m["name"]: native.read_image(os.path.join(job["out_dir"], f"{m['name']}__{engine}__{setup}.exr"))
            for m in mats
        }

    t0 = time.perf_counter()
    try:
        info = {"renders": []} if args.renders else frun.run_blender(job, args.blender)
        if args.keep:
            shutil.copytree(job["out_dir"], args.keep, dirs_exist_ok=True)
        cycles = read(job, "CYCLES", "cycles")
        eevee_images = [read(job, "EEVEE", f"eevee{i}") for i in range(len(variants))]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"Blender {version}: {time.perf_counter() - t0:.0f} s", flush=True)

    results = {}
    for i, (vname, options) in enumerate(variants.items()):
        eevee = eevee_images[i]
        secs = [r["seconds"] for r in info["renders"] if r["setup"] == f"eevee{i}"]
        row = {m: float(np.mean(fidelity.image_metrics(eevee[m], cycles[m], mask)["delta_e"])) for m in names}
        lam = float(np.mean(fidelity.image_metrics(eevee[fidelity.CALIBRATION], cal_ref, mask)["delta_e"]))
        lam_c = float(np.mean(fidelity.image_metrics(cycles[fidelity.CALIBRATION], cal_ref, mask)["delta_e"]))
        results[vname] = {
            "options": options,
            "per_material": row,
            "median": float(np.median(list(row.values()))),
            "lambert_vs_closed_form": lam,
            "lambert_cycles_vs_closed_form": lam_c,
            "seconds_per_render": float(np.median(secs)) if secs else float("nan"),
        }
        r = results[vname]
        print(
            f"{vname}: median {r['median']:.2f}  Lambert {lam:.2f} (Cycles {lam_c:.2f})  "
            f"{r['seconds_per_render']:.1f} s/render  " + "  ".join(f"{m} {v:.2f}" for m, v in row.items()),
            flush=True,
        )
    print()
    print("| variant | median C-E env dE | " + " | ".join(names) + " | Lambert vs closed form | s / render |")
    print("|---" * (len(names) + 4) + "|")
    for vname, r in results.items():
        cells = " | ".join(f"{r['per_material'][m]:.2f}" for m in names)
        print(
            f"| {vname} | {r['median']:.2f} | {cells} | {r['lambert_vs_closed_form']:.2f} | "
            f"{r['seconds_per_render']:.1f} |"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"blender": list(version), "materials": names, "variants": results}, f, indent=1)


if __name__ == "__main__":
    main()
