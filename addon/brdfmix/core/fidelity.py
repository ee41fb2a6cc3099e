"""How faithfully Blender shows a fitted material (docs/BLENDER.md "Measuring fidelity fairly"), bpy-free:
fit and bake each material, launch Blender in background on blender/render_job.py to render the LUT
materials, and compare the EXRs with brdfmix's renderer.

Protocol: the camera and framing of sphere_renderer.h; four setups: one sun at 30, 75, 120 degrees
from the view raised 20 degrees (irradiance 3), and the environment "env": the renderer's sky dome
(sphere_renderer.h, SkyDome: a smooth sky with a sun glow) as a world node tree, which Cycles samples
by importance; a uniform white world (radiance 1: its image is the directional albedo). Our renderer
also renders the earlier environment, the sky as 128 lamps ("lamp_sky"), for the fitted model only:
Cycles 3.4 samples one lamp per path, so there its noise, not the fit, dominated. A Lambert material is rendered
first as calibration. Pixels compared: those whose footprint lies wholly on the sphere with
theta_o < 80 degrees. Per material and setup: CIEDE2000 after one exposure set from the reference
(its 99th percentile maps to 1, then clamp to [0, 1]), HDR relative RMSE; albedo error is the
relative L1 difference of the white-world images. Comparisons (keys of a --json row, each followed by _delta_e_mean, _delta_e_p95, _rel_rmse,
_env_delta_e_mean, _env_rel_rmse, _albedo_error, _albedo_ring_error, _sun30/75/120_delta_e_mean):
  fit_cycles_vs_measured          (a) our LUT fit rendered by Cycles vs the measured table;
  fit_ours_vs_measured            the same fitted model in our renderer (what the fit alone costs;
                                  also _lamp_sky_delta_e_mean, _lamp_sky_rel_rmse);
  constant_cycles_vs_measured     (b) the constant-colour fit of the same lobe count, in Cycles;
  constant_ours_vs_measured       (b) in our renderer;
  principled_cycles_vs_measured   (c) the Principled-like fit (core/principled_fit.py), in Cycles;
  principled_ours_vs_measured     (c) in our renderer;
  cycles_vs_fitted_model          Cycles vs our renderer of the same baked model (the bridge itself);
  cycles_vs_eevee, eevee_vs_measured   EEVEE (materials in `eevee_materials`, env included).
The baselines (b), (c) are rendered by Cycles under the three suns and the white world; their env
numbers in the *_cycles_* keys come from Cycles only when `baselines_env` is set (the env costs
ENV_SAMPLE_FACTOR times the samples: see _setups_for_job). Albedo: albedo_error is the relative L1 of the white-world
pixels (Monte Carlo noise included); albedo_ring_error compares the directional albedo itself,
the white-world image averaged over rings of equal theta_o (for an isotropic BRDF under a uniform
world every pixel of a ring has the same value, so the ring mean removes pixel noise, not error)."""
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

from . import bridge, principled_fit
from .errors import KNOB, BrdfmixError, InvalidArgument, argument_error
from .native import native

THETA_O_MAX = 80.0
ENV_SAMPLE_FACTOR = 32
WHITE_SAMPLE_FACTOR = 16
# A sun on a sharp lobe makes a highlight smaller than a 64 px pixel: its pixel value is the box
# filter's integral, which Cycles estimates from its jittered samples and we from a fixed grid.
# Both need many points per pixel there (in the previous run, with 16 samples and a 2 x 2 grid, the
# 31 materials with alpha < 0.01 had a bridge rel RMSE of 0.26 against 0.03 for the others).
SUN_SAMPLE_FACTOR = 4
SUN_SUPERSAMPLING = 8
SUN_SETUPS = ("sun30", "sun75", "sun120")
ENV_SETUP = "env"
LAMP_SKY = "lamp_sky"
# Quadrature nodes of our renderer's dome integral (sphere_renderer.h): measured against 16384 nodes
# at 64 px, the measured tables need 4096 (rel RMSE <= 1.1%: chrome, black-obsidian, red-plastic;
# 3.8% with 1024), the smooth fitted lobes 2048.
ENV_NODES_REFERENCE = 4096
ENV_NODES_MODEL = 2048
ALBEDO_RINGS = 24
ENGINES = {"cycles": "CYCLES", "eevee": "EEVEE"}
ALBEDO_SETUP = "white"
CALIBRATION = "calibration-lambert"
CALIBRATION_ALBEDO = (0.6, 0.4, 0.2)
JOB_SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender", "render_job.py")


def _is_bpy_python(blender):
    """True when `blender` is a Python interpreter (with PyPI's bpy module) rather than Blender."""
    return os.path.basename(blender).lower().startswith("python")


def blender_version(blender="blender"):
    """(major, minor) of the Blender executable (from `blender --version`) or of the bpy module of a
    Python interpreter."""
    cmd = ([blender, "-c", "import bpy; print('Blender', bpy.app.version_string)"] if _is_bpy_python(blender)
           else [blender, "--version"])
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=blender_environment()).stdout
    except FileNotFoundError as exc:
        raise argument_error(f"Blender executable '{blender}' not found; pass {KNOB}", "blender", "PATH",
                             cls=BrdfmixError) from exc
    m = re.search(r"Blender (\d+)\.(\d+)", out)
    if not m:
        raise BrdfmixError(f"could not read the version of '{blender}' from: {out[:200]!r}")
    return int(m.group(1)), int(m.group(2))


def comparison_mask(size, margin=bridge.MARGIN):
    n, inside = bridge.sphere_normals(size, margin)
    return inside & (n[..., 2] > math.cos(math.radians(THETA_O_MAX)))


def image_metrics(test, reference, mask):
    """{delta_e: per-pixel CIEDE2000 (masked), rel_rmse} of two (h, w, >=3) linear images."""
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    s = bridge.exposure_scale(np.asarray(reference)[..., :3][mask][None])
    lab_t = native.linear_srgb_to_lab(np.clip(t * s, 0.0, 1.0))
    lab_r = native.linear_srgb_to_lab(np.clip(r * s, 0.0, 1.0))
    de = np.asarray(native.ciede2000(lab_t, lab_r))
    rel = math.sqrt(float(np.sum((t - r) ** 2)) / max(float(np.sum(r * r)), 1e-30))
    return {"delta_e": de, "rel_rmse": rel}


def albedo_error(test, reference, mask):
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    return float(np.sum(np.abs(t - r)) / max(float(np.sum(np.abs(r))), 1e-30))


def albedo_ring_error(test, reference, mask, n_rings=ALBEDO_RINGS, size=None, margin=bridge.MARGIN):
    """Relative L1 error of the directional albedo: the white-world images averaged over n_rings
    rings of equal cos(theta_o) (uniform in cos_o over the mask), pixel-count weighted."""
    size = size or np.asarray(test).shape[0]
    n, _ = bridge.sphere_normals(size, margin)
    ring = np.minimum((n[..., 2][mask] * n_rings).astype(int), n_rings - 1)
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    count = np.bincount(ring, minlength=n_rings).astype(float)
    err = ref = 0.0
    for c in range(3):
        tm = np.bincount(ring, t[:, c], n_rings)
        rm = np.bincount(ring, r[:, c], n_rings)
        err += float(np.sum(np.abs(tm - rm)))  # = sum_rings count * |mean_t - mean_r|
        ref += float(np.sum(np.abs(rm)))
    del count
    return err / max(ref, 1e-30)


def summarize(tests, references, mask):
    """Metrics over the four setups (three suns and the env): mean CIEDE2000 (mean of the per-setup
    means), its 95th percentile over all pixels of all setups, mean relative RMSE, the env's own
    numbers (and the lamp sky's when rendered), albedo error."""
    des, rels, per = [], [], {}
    for name in [n for n in SUN_SETUPS + (ENV_SETUP,) if n in tests]:
        m = image_metrics(tests[name], references[name], mask)
        des.append(m["delta_e"])
        rels.append(m["rel_rmse"])
        per[name] = {"delta_e_mean": float(np.mean(m["delta_e"])), "rel_rmse": m["rel_rmse"]}
    out = {"delta_e_mean": float(np.mean([np.mean(d) for d in des])),
           "delta_e_p95": float(np.percentile(np.concatenate(des), 95)),
           "rel_rmse": float(np.mean(rels))}
    if ENV_SETUP in per:
        out.update(env_delta_e_mean=per[ENV_SETUP]["delta_e_mean"], env_rel_rmse=per[ENV_SETUP]["rel_rmse"])
    if LAMP_SKY in tests and LAMP_SKY in references:
        m = image_metrics(tests[LAMP_SKY], references[LAMP_SKY], mask)
        out.update(lamp_sky_delta_e_mean=float(np.mean(m["delta_e"])), lamp_sky_rel_rmse=m["rel_rmse"])
    out.update(albedo_error=albedo_error(tests[ALBEDO_SETUP], references[ALBEDO_SETUP], mask),
               albedo_ring_error=albedo_ring_error(tests[ALBEDO_SETUP], references[ALBEDO_SETUP], mask),
               per_setup=per)
    return out


def _setups_for_job(eevee_env=True, baselines_env=False):
    """The Blender setups: the three suns, the env (the dome's parameters, ENV_SAMPLE_FACTOR times the
    samples in Cycles: importance-sampled world light has Monte Carlo noise, lamps have none), the
    white world (WHITE_SAMPLE_FACTOR). The baselines render the env only with baselines_env
    (materials' own engine lists decide the rest)."""
    lights = bridge.light_setups()
    out = [{"name": n, "lights": [[list(d), list(e)] for d, e in lights[n]], "world": 0.0,
            "sample_factors": {"CYCLES": SUN_SAMPLE_FACTOR}} for n in SUN_SETUPS]
    env = {"name": ENV_SETUP, "lights": [], "world": 0.0, "dome": native.sky_dome(),
           "engines": ["CYCLES", "EEVEE"] if eevee_env else ["CYCLES"],
           "sample_factors": {"CYCLES": ENV_SAMPLE_FACTOR, "EEVEE": 1}}
    if not baselines_env:
        env["skip_kinds"] = ["constant", "principled"]
    out.append(env)
    out.append({"name": ALBEDO_SETUP, "lights": [], "world": 1.0, "sample_factors": {"CYCLES": WHITE_SAMPLE_FACTOR}})
    return out


def _our_renders(render, size, margin, env_nodes=ENV_NODES_MODEL, lamp_sky=False):
    """{setup: image} for a render function (bridge.render_reference / render_model partial). The
    env is rendered without supersampling: it is smooth, and at 64 px 3x3 supersampling changes
    chrome's reference by dE 0.08 (0.02 for red-plastic) for 4x the cost."""
    lights = bridge.light_setups()
    images = {n: render(size=size, lights=lights[n], margin=margin, supersampling=SUN_SUPERSAMPLING) for n in SUN_SETUPS}
    images[ENV_SETUP] = render(size=size, environment="dome", env_samples=env_nodes, margin=margin, supersampling=1)
    images[ALBEDO_SETUP] = render(size=size, environment=1.0, env_samples=16384, env_albedo_nodes=96,
                                  margin=margin, supersampling=2)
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
        cmd = ([blender, JOB_SCRIPT, "--", path] if _is_bpy_python(blender) else
               [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", JOB_SCRIPT, "--", path])
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=blender_environment())
    finally:
        os.unlink(path)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise BrdfmixError(f"Blender failed (exit {proc.returncode}) rendering the fidelity job:\n{tail}")
    with open(os.path.join(job["out_dir"], "blender.json")) as f:
        return json.load(f)


def run_fidelity(database, materials=None, engines=("cycles", "eevee"), size=96, samples=32, n_lobes=bridge.N_LOBES,
                 n_bins=32, blender="blender", work_dir=None, keep=False, progress=None, created=None,
                 eevee_materials=None, eevee_samples=None, eevee_env=True, baselines_env=False, match_albedo=True):
    """Runs the benchmark. Returns {"rows": [one dict per material], "calibration": {...},
    "medians": {...}, "blender": {...}, "work_dir": ...} (images stay in work_dir if keep).

    created: {name: (values, valid, recipe)} of created materials benchmarked with the database ones;
    eevee_materials: names EEVEE renders (default: all; EEVEE on Mesa is ~20 s per render on 2 cores);
    eevee_samples: EEVEE's TAA samples (default `samples`)."""
    from .database import open_database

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
            fit = native.fit_lobes_from_samples(fs, n_lobes=n_lobes, smith_g=smith, match_albedo=match_albedo)
            fit_s = time.perf_counter() - t0
            const = native.fit_lobes_from_samples(fs, n_lobes=n_lobes, view_dependent=False, smith_g=smith,
                                                  match_albedo=match_albedo)
            pr = principled_fit.fit_principled(fs if n_bins == 32 else native.make_fit_samples(values, valid), smith)
            pr_model = principled_fit.lobe_model(pr, smith)
            exr, side = bridge.bake(fit, lut_dir, name, recipe=recipe, overwrite=True)
            model = bridge.read_baked(exr, side)  # what Blender gets: the baked float32 texture
            cexr, cside = bridge.bake(const, lut_dir, name + "__constant", recipe=recipe, overwrite=True)
            const_baked = bridge.read_baked(cexr, cside)
            job_materials.append({"name": name, "exr": exr, "alphas": list(map(float, fit["alphas"])),
                                  "engines": ["CYCLES", "EEVEE"] if name in eevee_set else ["CYCLES"]})
            job_materials.append({"name": name + "__constant", "exr": cexr, "alphas": list(map(float, const["alphas"])),
                                  "engines": ["CYCLES"], "kind": "constant"})
            job_materials.append({"name": name + "__principled", "engines": ["CYCLES"], "kind": "principled",
                                  "principled": {"base": list(map(float, pr["base"])), "f0": list(map(float, pr["f0"])),
                                                 "roughness": float(pr["roughness"])}})
            prepared[name] = {
                "fit": fit, "const": const, "principled": pr, "fit_seconds": fit_s, "created": name in created,
                "recipe": recipe,
                "reference": _our_renders(lambda **kw: bridge.render_reference(values, valid, **kw), size, margin,
                                          env_nodes=ENV_NODES_REFERENCE, lamp_sky=True),
                "model": _our_renders(lambda **kw: bridge.render_model(model, **kw), size, margin, lamp_sky=True),
                "constant": _our_renders(lambda **kw: bridge.render_model(const_baked, **kw), size, margin),
                "principled_ours": _our_renders(lambda **kw: bridge.render_model(pr_model, **kw), size, margin),
            }
        if progress:
            progress(0.3, f"Blender: {len(job_materials)} materials")
        esamples = samples if eevee_samples is None else eevee_samples
        job = {"size": size, "margin": margin, "engines": [ENGINES[e] for e in engines],
               "samples": {"CYCLES": samples, "EEVEE": esamples}, "materials": job_materials,
               "setups": _setups_for_job(eevee_env=eevee_env, baselines_env=baselines_env), "out_dir": out_dir}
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
            row = {"material": name, "created": p["created"], "alphas": [float(x) for x in p["fit"]["alphas"]],
                   "fit_relative_error": float(p["fit"]["error"]), "fit_seconds": round(p["fit_seconds"], 2),
                   "constant_alphas": [float(x) for x in p["const"]["alphas"]],
                   "principled_base": [float(x) for x in p["principled"]["base"]],
                   "principled_f0": [float(x) for x in p["principled"]["f0"]],
                   "principled_roughness": float(p["principled"]["roughness"])}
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
        medians_merl = {k: float(np.median([r[k] for r in rows if k in r and not r["created"]])) for k in keys
                        if any(k in r and not r["created"] for r in rows)}
        result = {"database": db.path, "materials": all_names, "created": list(created), "size": size, "samples": samples,
                  "eevee_samples": esamples, "eevee_materials": sorted(eevee_set) if "eevee" in engines else [],
                  "env_sample_factor": ENV_SAMPLE_FACTOR, "white_sample_factor": WHITE_SAMPLE_FACTOR,
                  "sun_sample_factor": SUN_SAMPLE_FACTOR, "sun_supersampling": SUN_SUPERSAMPLING,
                  "env_nodes": {"reference": ENV_NODES_REFERENCE, "model": ENV_NODES_MODEL},
                  "baselines_env_in_cycles": bool(baselines_env), "match_albedo": bool(match_albedo),
                  "n_lobes": n_lobes, "n_bins": n_bins, "smith_g": smith, "engines": engines, "blender": info["blender"],
                  "blender_seconds": round(blender_s, 1), "total_seconds": round(time.perf_counter() - t_start, 1),
                  "calibration": calibration, "rows": rows, "medians": medians, "medians_merl": medians_merl}
        result["_images"] = prepared  # for the report's pictures; not serialised
        return result
    finally:
        if own_dir and not keep:
            shutil.rmtree(work_dir, ignore_errors=True)


def _flat(summary):
    out = {k: v for k, v in summary.items() if k != "per_setup"}
    for setup, m in summary["per_setup"].items():
        if setup in SUN_SETUPS:
            out[f"{setup}_delta_e_mean"] = m["delta_e_mean"]
    return out


def public(result):
    """The JSON-serialisable part of a run_fidelity result."""
    return {k: v for k, v in result.items() if not k.startswith("_")}


def write_pictures(result, names, folder, setup="sun30"):
    """One PNG per material: measured (ours) | fit in Cycles | fit in EEVEE (if rendered) | constant fit
    in Cycles | Principled-like in Cycles, under `setup`, one exposure from the measurement.
    Returns {name: path}."""
    from .pictures import contact_sheet

    os.makedirs(folder, exist_ok=True)
    paths = {}
    for name in names:
        p = result["_images"][name]
        ref = p["reference"][setup][..., :3]
        s = bridge.exposure_scale(ref)
        ims = [ref, p["cycles"][setup][..., :3]]
        labels = ["measured", "Cycles fit"]
        if p.get("eevee") is not None and setup in p["eevee"]:
            ims.append(p["eevee"][setup][..., :3])
            labels.append("EEVEE fit")
        for key, label, ours in (("constant_cycles", "constant", "constant"),
                                 ("principled_cycles", "Principled-like", "principled_ours")):
            im = p[key].get(setup, p[ours][setup])
            ims.append(im[..., :3])
            labels.append(label)
        tm = [native.tone_map_srgb(np.ascontiguousarray(im * s, dtype=np.float32)) for im in ims]
        path = os.path.join(folder, f"{name}.png")
        contact_sheet(tm, labels, path, columns=len(tm), cell=result["size"], title=f"{name} ({setup})")
        paths[name] = path
    return paths


GOALS = [("fit_cycles_vs_measured_env_delta_e_mean", "median env (sky dome) dE00 of (a)", 0.9),
         ("fit_cycles_vs_measured_delta_e_mean", "median dE00 of (a), mean over the four lights", 1.1),
         ("fit_cycles_vs_measured_rel_rmse", "median rel RMSE of (a)", 0.10),
         ("fit_cycles_vs_measured_albedo_ring_error", "median directional-albedo error of (a) (ring means)", 0.02),
         ("fit_cycles_vs_measured_albedo_error", "median albedo error of (a) (per pixel, noise included)", 0.02),
         ("cycles_vs_eevee_delta_e_mean", "median Cycles vs EEVEE dE00 (fit)", 1.0)]


def write_report(result, path, notes=None, picture_names=None, picture_setup="sun30", header=None):
    """docs/FIDELITY.md: medians against the goals, per-material rows, pictures, shortcomings."""
    rows = result["rows"]
    folder = os.path.join(os.path.dirname(os.path.abspath(path)), "fidelity")
    worst = [r["material"] for r in sorted(rows, key=lambda r: -r["fit_cycles_vs_measured_delta_e_mean"])[:3]]
    pic_names = list(dict.fromkeys(list(picture_names or []) + worst))
    if "_images" in result:
        pics = write_pictures(result, pic_names, folder, setup=picture_setup)
    else:  # a report rewritten from the JSON of a run: the run's pictures are kept
        pics = {n: os.path.join(folder, f"{n}.png") for n in pic_names}
    med = result["medians"]
    has_eevee = bool(result.get("eevee_materials"))
    L = ["# Fidelity of the Blender bridge", ""]
    if header:
        L += [header.strip(), "", "## The run", ""]
    L += [f"Generated by `brdfmix fidelity` on {len(rows)} materials ({len(result.get('created', []))} created) of "
          f"`{result['database']}` with Blender {result['blender']}: {result['size']}x{result['size']} px, Cycles "
          f"{result['samples']} samples (suns x{result.get('sun_sample_factor', 1)}, env x{result['env_sample_factor']}, "
          f"white world x{result['white_sample_factor']}; our renderer {result.get('sun_supersampling', 2)}^2 points per "
          "pixel under the suns), "
          f"EEVEE {result['eevee_samples']} samples on {len(result.get('eevee_materials', []))} materials; "
          f"{result['n_lobes']} GGX lobes + Lambert, {result['n_bins']} cos(theta_o) bins, match_albedo "
          f"{result['match_albedo']}, Smith {result['smith_g']} (the form this Blender's GGX uses). "
          f"Blender time {result['blender_seconds']} s, total {result['total_seconds']} s (2 shared cores).", "",
          "Protocol (docs/BLENDER.md): orthographic camera with brdfmix's renderer's framing (2% margin), sun lamps "
          "of angle 0 without shadows, black world; 4 setups: one sun (irradiance 3) at 30/75/120 degrees from "
          "the view raised 20 degrees, and the env: the renderer's sky dome (a smooth sky, horizon to zenith, "
          "fading into a black ground, with a sun glow; sphere_renderer.h SkyDome) built as a world node tree, "
          "integrated in our renderer by a deterministic quadrature at every pixel "
          f"({ENV_NODES_REFERENCE} nodes for the measured table, {ENV_NODES_MODEL} for fitted lobes); a uniform "
          "white world for the directional albedo. Lamp sky: the earlier environment (127 sky directions + sun "
          "as 128 sun lamps), in our renderer only. Pixels: footprint on the sphere and theta_o < 80 degrees. "
          "dE = CIEDE2000 after one exposure from the reference (its 99th percentile -> 1, clamp), averaged "
          "over the 4 setups; p95 pools their pixels; rel RMSE is HDR and averaged over the setups; albedo "
          "error = relative L1 of the white-world images per pixel, albedo ring = the same after averaging "
          f"the images over {ALBEDO_RINGS} rings of equal theta_o (the directional albedo itself, without "
          "per-pixel Monte Carlo noise). The reference is the full measured table (NBRDF tabulated on the MERL "
          "grid) in brdfmix's renderer.", "",
          "(a) = our LUT fit rendered by Cycles; ours = the same baked model in our renderer; (b) = constant-colour "
          "fit (same lobe count) in Cycles; (c) = Principled-like fit (Lambert + one GGX lobe with Schlick Fresnel "
          "on the view angle: core/principled_fit.py, blender/principled_like.py) in Cycles; bridge = Cycles vs our "
          "renderer of the same baked model; C-E = Cycles vs EEVEE of the LUT material (env included). "
          + ("(b) and (c) were rendered by Cycles under the three suns and the white world; their env term "
             "comes from our renderer (the bridge column shows what Cycles adds: noise)."
             if not result.get("baselines_env_in_cycles") else ""), "",
          "## Medians against the goals", "", "| quantity | median | goal | met |", "|---|---|---|---|"]
    for key, label, goal in GOALS:
        if key in med:
            L.append(f"| {label} | {med[key]:.3f} | <= {goal} | {'yes' if med[key] <= goal else 'no'} |")
    rb = med["constant_cycles_vs_measured_rel_rmse"]
    L.append(f"| median rel RMSE of (a) vs 0.5 x (b) ({0.5 * rb:.3f}) | {med['fit_cycles_vs_measured_rel_rmse']:.3f} | "
             f"<= {0.5 * rb:.3f} | {'yes' if med['fit_cycles_vs_measured_rel_rmse'] <= 0.5 * rb else 'no'} |")
    def num(v, f):
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, f)

    L += ["", "| median of | dE | env dE | rel RMSE | albedo ring | albedo px | suns dE | lamp sky dE |",
          "|---|---|---|---|---|---|---|---|"]
    for prefix, label in (("fit_cycles_vs_measured", "(a) LUT fit, Cycles"), ("fit_ours_vs_measured", "LUT fit, ours"),
                          ("constant_cycles_vs_measured", "(b) constant, Cycles"),
                          ("principled_cycles_vs_measured", "(c) Principled-like, Cycles"),
                          ("cycles_vs_fitted_model", "bridge (Cycles vs ours, same model)"),
                          ("cycles_vs_eevee", "Cycles vs EEVEE"), ("eevee_vs_measured", "EEVEE fit vs measured")):
        if f"{prefix}_delta_e_mean" not in med:
            continue
        g = lambda k: med.get(f"{prefix}_{k}", float("nan"))  # noqa: E731
        suns = np.mean([g(f"{n}_delta_e_mean") for n in SUN_SETUPS])
        L.append(f"| {label} | {g('delta_e_mean'):.2f} | {g('env_delta_e_mean'):.2f} | {g('rel_rmse'):.3f} | "
                 f"{g('albedo_ring_error'):.3f} | {g('albedo_error'):.3f} | {suns:.2f} | "
                 f"{num(g('lamp_sky_delta_e_mean'), '.2f')} |")
    L += ["", "## Calibration (Lambert albedo (0.6, 0.4, 0.2), Blender vs closed form in our renderer)", "",
          "| engine | dE mean | dE p95 | rel RMSE | albedo error | albedo ring | suns dE | env dE |",
          "|---|---|---|---|---|---|---|---|"]
    for e, c in result["calibration"].items():
        suns = np.mean([c[f"{n}_delta_e_mean"] for n in SUN_SETUPS])
        L.append(f"| {e} | {c['delta_e_mean']:.3f} | {c['delta_e_p95']:.3f} | {c['rel_rmse']:.4f} | "
                 f"{c['albedo_error']:.4f} | {c['albedo_ring_error']:.4f} | {suns:.3f} | "
                 f"{num(c.get('env_delta_e_mean'), '.3f')} |")
    L += ["", "## Per material", "",
          "| material | (a) dE | (a) env dE | (a) p95 | (a) rel RMSE | (a) alb ring | ours dE | ours rel RMSE | "
          "(b) dE | (b) rel RMSE | (c) dE | (c) rel RMSE | bridge dE | C-E dE | C-E suns dE |", "|---" * 16 + "|"]


    def line(name, g):
        return (f"| {name} | {num(g('fit_cycles_vs_measured_delta_e_mean'), '.2f')} | "
                f"{num(g('fit_cycles_vs_measured_env_delta_e_mean'), '.2f')} | {num(g('fit_cycles_vs_measured_delta_e_p95'), '.2f')} | "
                f"{num(g('fit_cycles_vs_measured_rel_rmse'), '.3f')} | {num(g('fit_cycles_vs_measured_albedo_ring_error'), '.3f')} | "
                f"{num(g('fit_ours_vs_measured_delta_e_mean'), '.2f')} | {num(g('fit_ours_vs_measured_rel_rmse'), '.3f')} | "
                f"{num(g('constant_cycles_vs_measured_delta_e_mean'), '.2f')} | {num(g('constant_cycles_vs_measured_rel_rmse'), '.3f')} | "
                f"{num(g('principled_cycles_vs_measured_delta_e_mean'), '.2f')} | {num(g('principled_cycles_vs_measured_rel_rmse'), '.3f')} | "
                f"{num(g('cycles_vs_fitted_model_delta_e_mean'), '.2f')} | {num(g('cycles_vs_eevee_delta_e_mean'), '.2f')} | "
                f"{num(ce_suns(g), '.2f')} |")

    def ce_suns(g):
        v = [g(f"cycles_vs_eevee_{n}_delta_e_mean") for n in SUN_SETUPS]
        return None if any(x is None for x in v) else float(np.mean(v))

    for r in rows:
        L.append(line(r["material"] + (" (created)" if r.get("created") else ""), r.get))
    L.append(line("**median**", med.get))
    L += ["", f"## Side by side ({picture_setup}): measured | Cycles fit | " + ("EEVEE fit | " if has_eevee else "")
          + "constant (Cycles) | Principled-like (Cycles)", ""]
    for n in pic_names:
        L.append(f"![{n}](fidelity/{os.path.basename(pics[n])})")
        L.append("")
    L += ["## Where it falls short", "", shortcomings(result)]
    if notes:
        L += ["", notes.strip()]
    L.append("")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(L))
    os.replace(tmp, path)
    return path


def shortcomings(result):
    """A paragraph of facts read off the numbers: which materials fail, and whether the fit or the
    bridge (Blender vs our evaluation of the same model) is to blame."""
    rows, med = result["rows"], result["medians"]
    poor = [r["material"] for r in rows if r["fit_cycles_vs_measured_delta_e_mean"] > 2]
    worst = max(rows, key=lambda r: r["fit_cycles_vs_measured_delta_e_mean"])
    parts = [f"Median dE of the LUT fit in Cycles is {med['fit_cycles_vs_measured_delta_e_mean']:.2f} "
             f"(constant colours: {med['constant_cycles_vs_measured_delta_e_mean']:.2f}, Principled-like: "
             f"{med['principled_cycles_vs_measured_delta_e_mean']:.2f}); "
             + (f"{len(poor)} of {len(rows)} materials are poor (dE > 2): {', '.join(poor)}. " if poor
                else "no material is poor (dE > 2). ")
             + f"The worst is {worst['material']} (dE {worst['fit_cycles_vs_measured_delta_e_mean']:.2f}, "
             f"rel RMSE {worst['fit_cycles_vs_measured_rel_rmse']:.2f}); our renderer of the same fitted model "
             f"gives dE {worst['fit_ours_vs_measured_delta_e_mean']:.2f} there, so "
             + ("the closure model, not Blender, carries most of that error." if
                worst['fit_ours_vs_measured_delta_e_mean'] > 0.5 * worst['fit_cycles_vs_measured_delta_e_mean']
                else "Blender's rendering, not the fit, carries most of that error."),
             f"The bridge itself (Cycles vs our renderer of the fitted model) has median dE "
             f"{med['cycles_vs_fitted_model_delta_e_mean']:.2f} and rel RMSE {med['cycles_vs_fitted_model_rel_rmse']:.3f}: "
             f"Monte Carlo noise (the env's world light is sampled; lamps are exact), the "
             f"polygonal sphere and the float LUT."]
    if "cycles_vs_eevee_delta_e_mean" in med:
        parts.append(f"EEVEE differs from Cycles by median dE {med['cycles_vs_eevee_delta_e_mean']:.2f} "
                     f"(rel RMSE {med['cycles_vs_eevee_rel_rmse']:.3f}); EEVEE approximates GGX under lamps and "
                     f"the world with precomputed tables (split-sum/LTC) rather than evaluating the BSDF.")
    parts.append("What no view-angle table can represent (docs/BLENDER.md): back-lit grazing forward scattering, "
                 "off-specular and retro-reflective peaks, and theta_d-dependent Fresnel inside broad lobes. "
                 f"Median dE of (a) per sun: 30 deg {med['fit_cycles_vs_measured_sun30_delta_e_mean']:.2f}, "
                 f"75 deg {med['fit_cycles_vs_measured_sun75_delta_e_mean']:.2f}, "
                 f"120 deg {med['fit_cycles_vs_measured_sun120_delta_e_mean']:.2f}, "
                 f"env {med['fit_cycles_vs_measured_env_delta_e_mean']:.2f}.")
    return " ".join(parts)
