"""The fidelity run: fit and bake each material, render the LUT materials in Blender (a background
child on blender/render_job.py) and the references in brdfmix's renderer, and compare them with
the metrics (bpy-free)."""

import json
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

from .. import bridge, limits, principled_fit
from ..errors import KNOB, BrdfmixError, InvalidArgument, argument_error
from ..native import native
from .metrics import ALBEDO_SETUP, ENV_SETUP, LAMP_SKY, SUN_SETUPS, _flat, comparison_mask, summarize

ENV_SAMPLE_FACTOR = 32
WHITE_SAMPLE_FACTOR = 16
# A sun on a sharp lobe makes a highlight smaller than a 64 px pixel: its pixel value is the box
# filter's integral, which Cycles estimates from its jittered samples and we from a fixed grid.
# Both need many points per pixel there (in the previous run, with 16 samples and a 2 x 2 grid, the
# 31 materials with alpha < 0.01 had a bridge rel RMSE of 0.26 against 0.03 for the others).
SUN_SAMPLE_FACTOR = 4
SUN_SUPERSAMPLING = 8
# Quadrature nodes of our renderer's dome integral (sphere_renderer.h): measured against 16384 nodes
# at 64 px, the measured tables need 4096 (rel RMSE <= 1.1%: chrome, black-obsidian, red-plastic;
# 3.8% with 1024), the smooth fitted lobes 2048.
ENV_NODES_REFERENCE = 4096
ENV_NODES_MODEL = 2048
ENGINES = {"cycles": "CYCLES", "eevee": "EEVEE"}
# EEVEE Next (4.2+) turns the part of a world brighter than sun_threshold into a sun lamp of angle
# sun_angle, lit exactly instead of through the world probe. Its default threshold (10) lies above the
# dome's glow (peak radiance 8.6); at 2, with the glow's width (10 deg), Cycles vs EEVEE under the env
# went from 2.72 to 2.16 (median of 4 materials; Lambert 5.20 -> 3.85) at no cost in render time
# (docs/FIDELITY.md, "What EEVEE's settings buy"). EEVEE Legacy has no such setting.
EEVEE_NEXT_OPTIONS = {"world": {"sun_threshold": 2.0, "sun_angle": 0.1745}}
CALIBRATION = "calibration-lambert"
CALIBRATION_ALBEDO = (0.6, 0.4, 0.2)
JOB_SCRIPT = os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "blender", "render_job.py"
)


def _is_bpy_python(blender):
    """True when `blender` is a Python interpreter (with PyPI's bpy module) rather than Blender."""
    return os.path.basename(blender).lower().startswith("python")


def blender_version(blender="blender"):
    """(major, minor) of the Blender executable (from `blender --version`) or of the bpy module of a
    Python interpreter."""
    cmd = (
        [blender, "-c", "import bpy; print('Blender', bpy.app.version_string)"]
        if _is_bpy_python(blender)
        else [blender, "--version"]
    )
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=blender_environment()).stdout
    except FileNotFoundError as exc:
        raise argument_error(
            f"Blender executable '{blender}' not found; pass {KNOB}", "blender", "PATH", cls=BrdfmixError
        ) from exc
    m = re.search(r"Blender (\d+)\.(\d+)", out)
    if not m:
        raise BrdfmixError(f"could not read the version of '{blender}' from: {out[:200]!r}")
    return int(m.group(1)), int(m.group(2))


def _setups_for_job(eevee_env=True, baselines_env=False):
    """The Blender setups: the three suns, the env (the dome's parameters, ENV_SAMPLE_FACTOR times the
    samples in Cycles: importance-sampled world light has Monte Carlo noise, lamps have none), the
    white world (WHITE_SAMPLE_FACTOR). The baselines render the env only with baselines_env
    (materials' own engine lists decide the rest)."""
    lights = bridge.light_setups()
    out = [
        {
            "name": n,
            "lights": [[list(d), list(e)] for d, e in lights[n]],
            "world": 0.0,
            "sample_factors": {"CYCLES": SUN_SAMPLE_FACTOR},
        }
        for n in SUN_SETUPS
    ]
    env = {
        "name": ENV_SETUP,
        "lights": [],
        "world": 0.0,
        "dome": native.sky_dome(),
        "engines": ["CYCLES", "EEVEE"] if eevee_env else ["CYCLES"],
        "sample_factors": {"CYCLES": ENV_SAMPLE_FACTOR, "EEVEE": 1},
    }
    if not baselines_env:
        env["skip_kinds"] = ["constant", "principled"]
    out.append(env)
    out.append({"name": ALBEDO_SETUP, "lights": [], "world": 1.0, "sample_factors": {"CYCLES": WHITE_SAMPLE_FACTOR}})
    return out


def _our_renders(
    render,
    size,
    margin,
    env_nodes=ENV_NODES_MODEL,
    lamp_sky=False,
    sun_supersampling=SUN_SUPERSAMPLING,
    albedo=True,
):
    """{setup: image} for a render function (bridge.render_reference / render_model partial). The
    env is rendered without supersampling: it is smooth, and at 64 px 3x3 supersampling changes
    chrome's reference by dE 0.08 (0.02 for red-plastic) for 4x the cost. albedo=False leaves out the
    white world (fresnel_choice's quick render check needs only the four dE setups)."""
    lights = bridge.light_setups()
    images = {
        n: render(size=size, lights=lights[n], margin=margin, supersampling=sun_supersampling) for n in SUN_SETUPS
    }
    images[ENV_SETUP] = render(size=size, environment="dome", env_samples=env_nodes, margin=margin, supersampling=1)
    if albedo:
        images[ALBEDO_SETUP] = render(
            size=size, environment=1.0, env_samples=16384, env_albedo_nodes=96, margin=margin, supersampling=2
        )
    if lamp_sky:
        images[LAMP_SKY] = render(size=size, lights=lights["sky"], margin=margin, supersampling=2)
    return images


def blender_environment():
    """The environment for a Blender child: without this Python's PYTHONPATH/PYTHONHOME and without
    its bin folder on PATH, from which Blender's embedded Python would otherwise take its prefix
    (and lose its own site-packages, numpy among them)."""
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONEXECUTABLE")}
    ours = {os.path.realpath(os.path.join(p, "bin")) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    keep = [p for p in env.get("PATH", "").split(os.pathsep) if os.path.realpath(p) not in ours]
    env["PATH"] = os.pathsep.join(keep)
    return env


def run_blender(job, blender="blender", timeout=3600):
    fd, path = tempfile.mkstemp(suffix=".json", prefix="brdfmix-job-")
    with os.fdopen(fd, "w") as f:
        json.dump(job, f)
    try:
        cmd = (
            [blender, JOB_SCRIPT, "--", path]
            if _is_bpy_python(blender)
            else [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", JOB_SCRIPT, "--", path]
        )
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=blender_environment())
    finally:
        os.unlink(path)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise BrdfmixError(f"Blender failed (exit {proc.returncode}) rendering the fidelity job:\n{tail}")
    with open(os.path.join(job["out_dir"], "blender.json")) as f:
        return json.load(f)


def run_fidelity(
    database,
    materials=None,
    engines=("cycles", "eevee"),
    size=96,
    samples=32,
    n_lobes=bridge.N_LOBES,
    n_bins=32,
    blender="blender",
    work_dir=None,
    keep=False,
    progress=None,
    created=None,
    eevee_materials=None,
    eevee_samples=None,
    eevee_env=True,
    baselines_env=False,
    match_albedo=True,
    sheen=False,
    fresnel_ior=0.0,
    fresnel_exportable=False,
):
    """Runs the benchmark. Returns {"rows": [one dict per material], "calibration": {...},
    "medians": {...}, "blender": {...}, "work_dir": ...} (images stay in work_dir if keep).

    created: {name: (values, valid, recipe)} of created materials benchmarked with the database ones;
    eevee_materials: names EEVEE renders (default: all; EEVEE on Mesa is ~20 s per render on 2 cores);
    eevee_samples: EEVEE's TAA samples (default `samples`); sheen: the LUT fit (a) gets the Ashikhmin velvet
    lobe (FitOptions::sheen); fresnel_ior > 0: it gets Blender-renderable Fresnel terms of this IOR
    (bridge.fresnel_options), rendered by the node group's Principled + Mix Shader per lobe; with
    fresnel_exportable also within MaterialX's split (FitOptions::fresnel_exportable: the fit the add-on's
    live Fresnel option and export-mtlx use)."""
    from ..database import open_database

    size = limits.integer("size", size, *limits.RENDER_SIZE)
    samples = limits.integer("samples", samples, *limits.RENDER_SAMPLES)
    if eevee_samples is not None:
        eevee_samples = limits.integer("eevee_samples", eevee_samples, *limits.RENDER_SAMPLES)
    n_lobes = limits.integer("n_lobes", n_lobes, *limits.LOBES)
    n_bins = limits.integer("n_bins", n_bins, *limits.LUT_BINS)
    engines = [e.lower() for e in engines]
    for e in engines:
        if e not in ENGINES:
            raise InvalidArgument(f"unknown engine '{e}'; use cycles and/or eevee")
    if "cycles" not in engines:
        raise InvalidArgument("the fidelity benchmark compares Cycles with the reference: include 'cycles'")
    db = open_database(database) if isinstance(database, str) else database
    names = list(materials) if materials else list(db.names)
    for n in names:
        db.material(n)  # unknown names raise InvalidArgument naming the closest one
    created = dict(created or {})
    for n in created:
        if n in names:
            raise InvalidArgument(f"created material '{n}' has the name of a database material; rename it")
    all_names = names + list(created)
    eevee_set = set(all_names if eevee_materials is None else eevee_materials)
    version = blender_version(blender)
    smith = bridge.smith_for_blender(version)
    margin = bridge.MARGIN
    own_dir = work_dir is None
    work_dir = work_dir or tempfile.mkdtemp(prefix="brdfmix-fidelity-")
    lut_dir = os.path.join(work_dir, "luts")
    out_dir = os.path.join(work_dir, "renders")
    t_start = time.perf_counter()
    try:
        job_materials, prepared = [], {}
        cal = bridge.lambert_model(CALIBRATION_ALBEDO)
        exr, _ = bridge.bake(cal, lut_dir, CALIBRATION, overwrite=True)
        job_materials.append({"name": CALIBRATION, "exr": exr, "alphas": list(map(float, cal["alphas"]))})
        for i, name in enumerate(all_names):
            if progress:
                progress(i / max(len(all_names), 1) * 0.3, f"fit {name}")
            if name in created:
                values, valid, recipe = created[name]
            else:
                values, valid = db.table(name)
                recipe = {"material": name, "database": db.path}
            t0 = time.perf_counter()
            fs = native.make_fit_samples(values, valid, n_bins=n_bins)
            fit = native.fit_lobes_from_samples(
                fs,
                n_lobes=n_lobes,
                smith_g=smith,
                match_albedo=match_albedo,
                sheen=bool(sheen),
                **bridge.fresnel_options(fresnel_ior, fresnel_exportable=bool(fresnel_exportable)),
            )
            fit_s = time.perf_counter() - t0
            const = native.fit_lobes_from_samples(
                fs, n_lobes=n_lobes, view_dependent=False, smith_g=smith, match_albedo=match_albedo
            )
            pr = principled_fit.fit_principled(fs if n_bins == 32 else native.make_fit_samples(values, valid), smith)
            pr_model = principled_fit.lobe_model(pr, smith)
            exr, side = bridge.bake(fit, lut_dir, name, recipe=recipe, overwrite=True)
            model = bridge.read_baked(exr, side)  # what Blender gets: the baked float32 texture
            cexr, cside = bridge.bake(const, lut_dir, name + "__constant", recipe=recipe, overwrite=True)
            const_baked = bridge.read_baked(cexr, cside)
            job_materials.append(
                {
                    "name": name,
                    "exr": exr,
                    "alphas": list(map(float, fit["alphas"])),
                    "sheen_sigma": float(fit.get("sheen_sigma", 0.0)),
                    "fresnel_ior": float(fit.get("fresnel_ior", 0.0)),
                    "engines": ["CYCLES", "EEVEE"] if name in eevee_set else ["CYCLES"],
                }
            )
            job_materials.append(
                {
                    "name": name + "__constant",
                    "exr": cexr,
                    "alphas": list(map(float, const["alphas"])),
                    "engines": ["CYCLES"],
                    "kind": "constant",
                }
            )
            job_materials.append(
                {
                    "name": name + "__principled",
                    "engines": ["CYCLES"],
                    "kind": "principled",
                    "principled": {
                        "base": list(map(float, pr["base"])),
                        "f0": list(map(float, pr["f0"])),
                        "roughness": float(pr["roughness"]),
                    },
                }
            )
            prepared[name] = {
                "fit": fit,
                "const": const,
                "principled": pr,
                "fit_seconds": fit_s,
                "created": name in created,
                "recipe": recipe,
                "reference": _our_renders(
                    lambda **kw: bridge.render_reference(values, valid, **kw),
                    size,
                    margin,
                    env_nodes=ENV_NODES_REFERENCE,
                    lamp_sky=True,
                ),
                "model": _our_renders(lambda **kw: bridge.render_model(model, **kw), size, margin, lamp_sky=True),
                "constant": _our_renders(lambda **kw: bridge.render_model(const_baked, **kw), size, margin),
                "principled_ours": _our_renders(lambda **kw: bridge.render_model(pr_model, **kw), size, margin),
            }
        if progress:
            progress(0.3, f"Blender: {len(job_materials)} materials")
        esamples = samples if eevee_samples is None else eevee_samples
        job = {
            "size": size,
            "margin": margin,
            "engines": [ENGINES[e] for e in engines],
            "samples": {"CYCLES": samples, "EEVEE": esamples},
            "materials": job_materials,
            "setups": _setups_for_job(eevee_env=eevee_env, baselines_env=baselines_env),
            "out_dir": out_dir,
            "eevee_options": EEVEE_NEXT_OPTIONS if version >= (4, 2) else None,
        }
        t0 = time.perf_counter()
        info = run_blender(job, blender)
        blender_s = time.perf_counter() - t0

        def blender_images(name, engine, kind=None):
            out = {}
            for s in job["setups"]:
                if ENGINES[engine] not in s.get("engines", job["engines"]) or kind in s.get("skip_kinds", ()):
                    continue
                out[s["name"]] = native.read_image(os.path.join(out_dir, f"{name}__{ENGINES[engine]}__{s['name']}.exr"))
            return out

        mask = comparison_mask(size, margin)
        cal_ref = _our_renders(lambda **kw: bridge.render_model(cal, **kw), size, margin)
        calibration = {e: _flat(summarize(blender_images(CALIBRATION, e), cal_ref, mask)) for e in engines}
        rows = []
        for name in all_names:
            p = prepared[name]
            ref = p["reference"]
            cyc = blender_images(name, "cycles")
            row = {
                "material": name,
                "created": p["created"],
                "alphas": [float(x) for x in p["fit"]["alphas"]],
                "sheen_sigma": float(p["fit"].get("sheen_sigma", 0.0)),
                "fresnel_ior": float(p["fit"].get("fresnel_ior", 0.0)),
                "fit_relative_error": float(p["fit"]["error"]),
                "fit_seconds": round(p["fit_seconds"], 2),
                "constant_alphas": [float(x) for x in p["const"]["alphas"]],
                "principled_base": [float(x) for x in p["principled"]["base"]],
                "principled_f0": [float(x) for x in p["principled"]["f0"]],
                "principled_roughness": float(p["principled"]["roughness"]),
            }
            if p["created"]:
                row["recipe"] = p["recipe"]

            def put(prefix, tests, against):
                row.update({f"{prefix}_{k}": v for k, v in _flat(summarize(tests, against, mask)).items()})

            put("fit_cycles_vs_measured", cyc, ref)
            put("fit_ours_vs_measured", p["model"], ref)
            ccyc = blender_images(name + "__constant", "cycles", "constant")
            pcyc = blender_images(name + "__principled", "cycles", "principled")
            # Without a Cycles env render, a baseline's env numbers come from our renderer (bridge:
            # Cycles = ours up to noise); said in the report.
            put("constant_cycles_vs_measured", {ENV_SETUP: p["constant"][ENV_SETUP], **ccyc}, ref)
            put("constant_ours_vs_measured", p["constant"], ref)
            put("principled_cycles_vs_measured", {ENV_SETUP: p["principled_ours"][ENV_SETUP], **pcyc}, ref)
            put("principled_ours_vs_measured", p["principled_ours"], ref)
            put("cycles_vs_fitted_model", cyc, p["model"])
            if "eevee" in engines and name in eevee_set:
                eev = blender_images(name, "eevee")
                put("cycles_vs_eevee", eev, cyc)
                put("eevee_vs_measured", eev, ref)
                p["eevee"] = eev
            else:
                p["eevee"] = None
            rows.append(row)
            p["cycles"] = cyc
            p["constant_cycles"] = ccyc
            p["principled_cycles"] = pcyc
        keys = sorted({k for r in rows for k, v in r.items() if isinstance(v, float) and not isinstance(v, bool)})
        medians = {k: float(np.median([r[k] for r in rows if k in r])) for k in keys}
        medians_merl = {
            k: float(np.median([r[k] for r in rows if k in r and not r["created"]]))
            for k in keys
            if any(k in r and not r["created"] for r in rows)
        }
        result = {
            "database": db.path,
            "materials": all_names,
            "created": list(created),
            "size": size,
            "samples": samples,
            "eevee_samples": esamples,
            "eevee_materials": sorted(eevee_set) if "eevee" in engines else [],
            "env_sample_factor": ENV_SAMPLE_FACTOR,
            "white_sample_factor": WHITE_SAMPLE_FACTOR,
            "sun_sample_factor": SUN_SAMPLE_FACTOR,
            "sun_supersampling": SUN_SUPERSAMPLING,
            "env_nodes": {"reference": ENV_NODES_REFERENCE, "model": ENV_NODES_MODEL},
            "baselines_env_in_cycles": bool(baselines_env),
            "match_albedo": bool(match_albedo),
            "fresnel_ior": float(fresnel_ior or 0.0),
            "fresnel_exportable": bool(fresnel_ior) and bool(fresnel_exportable),
            "n_lobes": n_lobes,
            "n_bins": n_bins,
            "smith_g": smith,
            "engines": engines,
            "blender": info["blender"],
            "blender_seconds": round(blender_s, 1),
            "total_seconds": round(time.perf_counter() - t_start, 1),
            "calibration": calibration,
            "rows": rows,
            "medians": medians,
            "medians_merl": medians_merl,
        }
        result["_images"] = prepared  # for the report's pictures; not serialised
        return result
    finally:
        if own_dir and not keep:
            shutil.rmtree(work_dir, ignore_errors=True)


def public(result):
    """The JSON-serialisable part of a run_fidelity result."""
    return {k: v for k, v in result.items() if not k.startswith("_")}
