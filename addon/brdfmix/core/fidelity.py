"""How faithfully Blender shows a fitted material (BLENDER.md "Measuring fidelity fairly"), bpy-free:
fit and bake each material, launch Blender in background on blender/render_job.py to render the LUT
materials, and compare the EXRs with brdfmix's renderer.

Protocol: the camera and framing of sphere_renderer.h; four directional setups (one sun at 30, 75,
120 degrees from the view raised 20 degrees, irradiance 3; the renderer's sky as 128 sun lamps); a
uniform white world (radiance 1: its image is the directional albedo). A Lambert material is rendered
first as calibration. Pixels compared: those whose footprint lies wholly on the sphere with
theta_o < 80 degrees. Per material and setup: CIEDE2000 after one exposure set from the reference
(its 99th percentile maps to 1, then clamp to [0, 1]), HDR relative RMSE; albedo error is the
relative L1 difference of the white-world images. Comparisons:
  fit      our LUT fit rendered by Cycles vs the measured table rendered by our renderer;
  constant the constant-colour fit of the same lobe count (view_dependent=False) vs the measured table
           (rendered by our renderer: see `constant_in_blender`);
  engines  Cycles vs EEVEE of the same LUT material;
  bridge   Cycles vs our renderer's evaluation of the fitted model (the bridge itself)."""
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

from . import bridge
from .errors import BrdfmixError, InvalidArgument
from .native import native

THETA_O_MAX = 80.0
SKY_SAMPLE_FACTOR = 16
ENGINES = {"cycles": "CYCLES", "eevee": "EEVEE"}
ALBEDO_SETUP = "white"
CALIBRATION = "calibration-lambert"
CALIBRATION_ALBEDO = (0.6, 0.4, 0.2)
JOB_SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender", "render_job.py")


def blender_version(blender="blender"):
    """(major, minor) of the Blender executable (from `blender --version`)."""
    try:
        out = subprocess.run([blender, "--version"], capture_output=True, text=True, timeout=120,
                             env=blender_environment()).stdout
    except FileNotFoundError as exc:
        raise BrdfmixError(f"Blender executable '{blender}' not found; pass --blender PATH") from exc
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


def summarize(tests, references, mask):
    """Metrics over the four light setups: mean CIEDE2000 (mean of the per-setup means), its 95th
    percentile over all pixels of all setups, mean relative RMSE, the sky's own numbers, albedo error."""
    des, rels, per = [], [], {}
    for name in [n for n in bridge.light_setups() if n in tests]:
        m = image_metrics(tests[name], references[name], mask)
        des.append(m["delta_e"])
        rels.append(m["rel_rmse"])
        per[name] = {"delta_e_mean": float(np.mean(m["delta_e"])), "rel_rmse": m["rel_rmse"]}
    return {"delta_e_mean": float(np.mean([np.mean(d) for d in des])),
            "delta_e_p95": float(np.percentile(np.concatenate(des), 95)),
            "rel_rmse": float(np.mean(rels)),
            **({"sky_delta_e_mean": per["sky"]["delta_e_mean"], "sky_rel_rmse": per["sky"]["rel_rmse"]}
               if "sky" in per else {}),
            "albedo_error": albedo_error(tests[ALBEDO_SETUP], references[ALBEDO_SETUP], mask),
            "per_setup": per}


def _setups_for_job():
    """The sky's 128 lamps: Cycles (3.4) samples one lamp per path, so its noise needs SKY_SAMPLE_FACTOR
    times the samples; EEVEE takes over a minute per sky render on 2 cores, so it renders the suns and
    the white world only."""
    out = [{"name": n, "lights": [[list(d), list(e)] for d, e in lights], "world": 0.0}
           for n, lights in bridge.light_setups().items()]
    for o in out:
        if o["name"] == "sky":
            o["engines"] = ["CYCLES"]
            o["sample_factor"] = SKY_SAMPLE_FACTOR
    out.append({"name": ALBEDO_SETUP, "lights": [], "world": 1.0})
    return out


def _our_renders(render, size, margin):
    """{setup: image} for a render function (bridge.render_reference / render_model partial)."""
    images = {n: render(size=size, lights=lights, margin=margin, supersampling=2)
              for n, lights in bridge.light_setups().items()}
    images[ALBEDO_SETUP] = render(size=size, environment=1.0, env_samples=16384, env_albedo_nodes=96,
                                  margin=margin, supersampling=2)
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
        proc = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", JOB_SCRIPT,
                               "--", path], capture_output=True, text=True, timeout=timeout,
                              env=blender_environment())
    finally:
        os.unlink(path)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise BrdfmixError(f"Blender failed (exit {proc.returncode}) rendering the fidelity job:\n{tail}")
    with open(os.path.join(job["out_dir"], "blender.json")) as f:
        return json.load(f)


def run_fidelity(database, materials=None, engines=("cycles", "eevee"), size=96, samples=32, n_lobes=2, n_bins=32,
                 blender="blender", work_dir=None, keep=False, progress=None):
    """Runs the benchmark. Returns {"rows": [one dict per material], "calibration": {...},
    "medians": {...}, "blender": {...}, "work_dir": ...} (images stay in work_dir if keep)."""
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
        for i, name in enumerate(names):
            if progress:
                progress(i / max(len(names), 1) * 0.5, f"fit {name}")
            values, valid = db.table(name)
            t0 = time.perf_counter()
            fit = bridge.fit_material(values, valid, n_lobes=n_lobes, n_bins=n_bins, smith_g=smith)
            fit_s = time.perf_counter() - t0
            const = bridge.fit_material(values, valid, n_lobes=n_lobes, n_bins=n_bins, view_dependent=False,
                                        smith_g=smith)
            exr, side = bridge.bake(fit, lut_dir, name, recipe={"material": name, "database": db.path}, overwrite=True)
            model = bridge.read_baked(exr, side)  # what Blender gets: the baked float32 texture
            job_materials.append({"name": name, "exr": exr, "alphas": list(map(float, fit["alphas"]))})
            prepared[name] = {
                "fit": fit, "const": const, "fit_seconds": fit_s,
                "reference": _our_renders(lambda **kw: bridge.render_reference(values, valid, **kw), size, margin),
                "model": _our_renders(lambda **kw: bridge.render_model(model, **kw), size, margin),
                "constant": _our_renders(lambda **kw: bridge.render_model(const, **kw), size, margin),
            }
        if progress:
            progress(0.5, f"Blender: {len(job_materials)} materials x {len(engines)} engines x 5 setups")
        job = {"size": size, "margin": margin, "engines": [ENGINES[e] for e in engines],
               "samples": {"CYCLES": samples, "EEVEE": samples}, "materials": job_materials,
               "setups": _setups_for_job(), "out_dir": out_dir}
        t0 = time.perf_counter()
        info = run_blender(job, blender)
        blender_s = time.perf_counter() - t0

        def blender_images(name, engine):
            return {s["name"]: native.read_image(os.path.join(out_dir, f"{name}__{ENGINES[engine]}__{s['name']}.exr"))
                    for s in job["setups"] if ENGINES[engine] in s.get("engines", job["engines"])}

        mask = comparison_mask(size, margin)
        cal_ref = _our_renders(lambda **kw: bridge.render_model(cal, **kw), size, margin)
        calibration = {e: _flat(summarize(blender_images(CALIBRATION, e), cal_ref, mask)) for e in engines}
        rows = []
        for name in names:
            p = prepared[name]
            cyc = blender_images(name, "cycles")
            a = summarize(cyc, p["reference"], mask)
            b = summarize(p["constant"], p["reference"], mask)
            bridge_m = summarize(cyc, p["model"], mask)
            ours = summarize(p["model"], p["reference"], mask)
            row = {"material": name, "alphas": [float(x) for x in p["fit"]["alphas"]],
                   "fit_relative_error": float(p["fit"]["error"]), "fit_seconds": round(p["fit_seconds"], 2)}
            row.update({f"fit_cycles_vs_measured_{k}": v for k, v in _flat(a).items()})
            row.update({f"fit_ours_vs_measured_{k}": v for k, v in _flat(ours).items()})
            row.update({f"constant_ours_vs_measured_{k}": v for k, v in _flat(b).items()})
            row.update({f"cycles_vs_fitted_model_{k}": v for k, v in _flat(bridge_m).items()})
            if "eevee" in engines:
                eev = blender_images(name, "eevee")
                row.update({f"cycles_vs_eevee_{k}": v for k, v in _flat(summarize(eev, cyc, mask)).items()})
                row.update({f"eevee_vs_measured_{k}": v for k, v in _flat(summarize(eev, p["reference"], mask)).items()})
            rows.append(row)
            p["cycles"] = cyc
            p["eevee"] = blender_images(name, "eevee") if "eevee" in engines else None
        keys = [k for k in rows[0] if k not in ("material", "alphas")] if rows else []
        medians = {k: float(np.median([r[k] for r in rows])) for k in keys}
        result = {"database": db.path, "materials": names, "size": size, "samples": samples, "n_lobes": n_lobes,
                  "n_bins": n_bins, "smith_g": smith, "engines": engines, "blender": info["blender"],
                  "blender_seconds": round(blender_s, 1), "total_seconds": round(time.perf_counter() - t_start, 1),
                  "calibration": calibration, "rows": rows, "medians": medians}
        result["_images"] = prepared  # for the report's pictures; not serialised
        return result
    finally:
        if own_dir and not keep:
            shutil.rmtree(work_dir, ignore_errors=True)


def _flat(summary):
    out = {k: v for k, v in summary.items() if k != "per_setup"}
    for setup, m in summary["per_setup"].items():
        if setup != "sky":
            out[f"{setup}_delta_e_mean"] = m["delta_e_mean"]
    return out


def public(result):
    """The JSON-serialisable part of a run_fidelity result."""
    return {k: v for k, v in result.items() if not k.startswith("_")}


def write_pictures(result, names, folder, setup="sun75"):
    """One PNG per material: measured (ours) | fit in Cycles | fit in EEVEE | constant fit (ours),
    under `setup`, one exposure from the measurement. Returns {name: path}."""
    from .pictures import contact_sheet

    os.makedirs(folder, exist_ok=True)
    paths = {}
    for name in names:
        p = result["_images"][name]
        ref = p["reference"][setup][..., :3]
        s = bridge.exposure_scale(ref)
        ims = [ref, p["cycles"][setup][..., :3]]
        labels = ["measured", "Cycles fit"]
        if p.get("eevee") is not None:
            ims.append(p["eevee"][setup][..., :3])
            labels.append("EEVEE fit")
        ims.append(p["constant"][setup][..., :3])
        labels.append("constant")
        tm = [native.tone_map_srgb(np.ascontiguousarray(im * s, dtype=np.float32)) for im in ims]
        path = os.path.join(folder, f"{name}.png")
        contact_sheet(tm, labels, path, columns=len(tm), cell=result["size"], title=f"{name} ({setup})")
        paths[name] = path
    return paths


def write_report(result, path, notes=None):
    """docs/FIDELITY.md: per-material rows, medians, pictures of the worst three, shortcomings."""
    rows = result["rows"]
    folder = os.path.join(os.path.dirname(os.path.abspath(path)), "fidelity")
    worst = [r["material"] for r in sorted(rows, key=lambda r: -r["fit_cycles_vs_measured_delta_e_mean"])[:3]]
    pics = write_pictures(result, worst, folder)
    med = result["medians"]
    has_eevee = "eevee" in result["engines"]
    L = ["# Fidelity of the Blender bridge", "",
         f"Generated by `brdfmix fidelity` on {len(rows)} materials of `{result['database']}` "
         f"with Blender {result['blender']}: {result['size']}x{result['size']} px, {result['samples']} samples, "
         f"{result['n_lobes']} GGX lobes + Lambert, {result['n_bins']} cos(theta_o) bins, Smith "
         f"{result['smith_g']} (the form this Blender's GGX uses). Subset: {', '.join(result['materials'])}. "
         f"Blender time {result['blender_seconds']} s, total {result['total_seconds']} s (2 cores).", "",
         "Protocol (BLENDER.md): orthographic camera with brdfmix's renderer's framing (2% margin), sun lamps "
         "of angle 0 without shadows, black world; 4 setups: one sun (irradiance 3) at 30/75/120 degrees from "
         "the view raised 20 degrees, and the renderer's sky (127 directions + sun) as 128 sun lamps; a uniform "
         "white world for the directional albedo. Pixels: footprint on the sphere and theta_o < 80 degrees. "
         "dE = CIEDE2000 after one exposure from the reference (its 99th percentile -> 1, clamp), averaged "
         "over the 4 setups; p95 pools their pixels; rel RMSE is HDR and averaged over the setups; albedo "
         "error = relative L1 of the white-world images. The reference is the full measured table "
         "(NBRDF tabulated on the MERL grid) in brdfmix's renderer.", "",
         "## Calibration (Lambert albedo (0.6, 0.4, 0.2), Blender vs closed form in our renderer)", "",
         "| engine | dE mean | dE p95 | rel RMSE | albedo error |", "|---|---|---|---|---|"]
    for e, c in result["calibration"].items():
        L.append(f"| {e} | {c['delta_e_mean']:.3f} | {c['delta_e_p95']:.3f} | {c['rel_rmse']:.4f} | {c['albedo_error']:.4f} |")
    L += ["", "## Per material", "",
          "(a) = LUT fit rendered by Cycles vs measured; (b) = constant-colour fit (our renderer) vs measured; "
          "bridge = Cycles vs our renderer of the same fitted model" + ("; (c) = Cycles vs EEVEE" if has_eevee else "") + ".", "",
          "| material | (a) dE | (a) p95 | (a) rel RMSE | (a) albedo err | (b) dE | (b) rel RMSE | (b) albedo err | bridge dE |"
          + (" (c) dE | (c) rel RMSE |" if has_eevee else ""),
          "|---" * (9 + (2 if has_eevee else 0)) + "|"]

    def line(name, g):
        s = (f"| {name} | {g('fit_cycles_vs_measured_delta_e_mean'):.2f} | {g('fit_cycles_vs_measured_delta_e_p95'):.2f} | "
             f"{g('fit_cycles_vs_measured_rel_rmse'):.3f} | {g('fit_cycles_vs_measured_albedo_error'):.3f} | "
             f"{g('constant_ours_vs_measured_delta_e_mean'):.2f} | {g('constant_ours_vs_measured_rel_rmse'):.3f} | "
             f"{g('constant_ours_vs_measured_albedo_error'):.3f} | {g('cycles_vs_fitted_model_delta_e_mean'):.2f} |")
        if has_eevee:
            s += f" {g('cycles_vs_eevee_delta_e_mean'):.2f} | {g('cycles_vs_eevee_rel_rmse'):.3f} |"
        return s

    for r in rows:
        L.append(line(r["material"], r.__getitem__))
    L.append(line("**median**", med.__getitem__))
    L += ["", "## Worst three (sun at 75 deg): measured | Cycles fit | " + ("EEVEE fit | " if has_eevee else "") + "constant fit", ""]
    for n in worst:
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
             f"(constant colours: {med['constant_ours_vs_measured_delta_e_mean']:.2f}); "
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
             f"Monte Carlo noise at {result['samples']} samples (worst with 128 sky lamps, where Cycles picks one lamp "
             f"per sample), the polygonal sphere and the float LUT."]
    if "eevee" in result["engines"]:
        parts.append(f"EEVEE differs from Cycles by median dE {med['cycles_vs_eevee_delta_e_mean']:.2f} "
                     f"(rel RMSE {med['cycles_vs_eevee_rel_rmse']:.3f}); EEVEE approximates GGX under lamps and "
                     f"the world with precomputed tables (split-sum/LTC) rather than evaluating the BSDF.")
    parts.append("What no view-angle table can represent (BLENDER.md): back-lit grazing forward scattering, "
                 "off-specular and retro-reflective peaks, and theta_d-dependent Fresnel inside broad lobes. "
                 f"Median dE of (a) per sun: 30 deg {med['fit_cycles_vs_measured_sun30_delta_e_mean']:.2f}, "
                 f"75 deg {med['fit_cycles_vs_measured_sun75_delta_e_mean']:.2f}, "
                 f"120 deg {med['fit_cycles_vs_measured_sun120_delta_e_mean']:.2f}, "
                 f"sky {med['fit_cycles_vs_measured_sky_delta_e_mean']:.2f}.")
    return " ".join(parts)
