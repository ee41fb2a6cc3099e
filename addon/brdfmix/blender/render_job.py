"""Renders baked LUT materials in background Blender for the fidelity benchmark (core/fidelity/run.py):

    blender -b --factory-startup --python-exit-code 1 --python render_job.py -- JOB.json

JOB.json: {"size": N, "margin": m, "engines": ["CYCLES", "EEVEE"], "samples": {"CYCLES": s, "EEVEE": s},
"materials": [{"name", "exr", "alphas", optional "engines"} or {"name", "principled": {"base", "f0", "roughness"},
optional "engines"}] (optional "kind" of either: a setup's "skip_kinds" leaves it out), "setups": [{"name", "lights": [[dir, rgb], ...], "world": w, optional "dome": {sky dome parameters} (the world
is then render_scene's dome node tree), optional "engines": [...],
"sample_factor": k or "sample_factors": {engine: k}, "skip_kinds": [...]}],
"out_dir": DIR}. Writes DIR/<material>__<engine>__<setup>.exr (linear float RGBA, top row first in the
file) and DIR/blender.json (Blender version, engine ids, seconds per render). Lights are in the camera
frame of brdfmix's renderer; the scene is render_scene.build_scene's (sun lamps of angle 0, no shadows:
the sphere is convex)."""
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(os.path.dirname(HERE)))  # the folder holding the brdfmix package

import bpy  # noqa: E402

from brdfmix.blender import compat, node_group, principled_like, render_scene  # noqa: E402


def run(job):
    out_dir = job["out_dir"]
    os.makedirs(out_dir, exist_ok=True)
    timings = []
    render_scene.reset_scene()
    materials = []
    for m in job["materials"]:
        if "principled" in m:
            p = m["principled"]
            material = principled_like.new_material(m["name"], p["base"], p["f0"], p["roughness"],
                                                    distribution=m.get("distribution", "GGX"))
        else:
            image = node_group.load_lut_image(m["exr"], name=m["name"] + " lut")
            group = node_group.build_node_group(m["name"], image, m["alphas"], distribution=m.get("distribution", "GGX"))
            material = node_group.new_material(m["name"], group)
        materials.append((m["name"], material, m.get("engines"), m.get("kind")))
    for engine in job["engines"]:
        for setup in job["setups"]:
            if engine not in setup.get("engines", job["engines"]):
                continue
            scene = render_scene.build_scene(materials[0][1], size=job["size"], lights=setup["lights"],
                                             world_strength=setup.get("world", 0.0), engine=engine,
                                             dome=setup.get("dome"),
                                             samples=job["samples"][engine] * setup.get("sample_factors", {}).get(engine, setup.get("sample_factor", 1)), margin=job["margin"], shadows=False)
            sphere = next(o for o in scene.objects if o.type == "MESH")
            for name, material, engines, kind in materials:
                if engines is not None and engine not in engines:
                    continue
                if kind is not None and kind in setup.get("skip_kinds", ()):
                    continue
                sphere.data.materials[0] = material
                path = os.path.join(out_dir, f"{name}__{engine}__{setup['name']}.exr")
                scene.render.filepath = path
                t0 = time.perf_counter()
                bpy.ops.render.render(write_still=True)
                timings.append({"material": name, "engine": engine, "setup": setup["name"],
                                "seconds": time.perf_counter() - t0})
    info = {"blender": bpy.app.version_string, "version": list(bpy.app.version[:2]),
            "eevee_engine": compat.eevee_engine_id(), "renders": timings}
    with open(os.path.join(out_dir, "blender.json"), "w") as f:
        json.dump(info, f, indent=1)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 1:
        raise SystemExit("usage: blender -b --factory-startup --python render_job.py -- JOB.json")
    with open(argv[0]) as f:
        run(json.load(f))


if __name__ == "__main__":
    main()
