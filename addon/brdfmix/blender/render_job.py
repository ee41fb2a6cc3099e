"""Renders baked LUT materials in background Blender for the fidelity benchmark (core/fidelity/run.py):

    blender -b --factory-startup --python-exit-code 1 --python render_job.py -- JOB.json

JOB.json: {"size": N, "margin": m, "engines": ["CYCLES", "EEVEE"], "samples": {"CYCLES": s, "EEVEE": s},
"materials": [{"name", "exr", "alphas", optional "sheen_sigma", optional "fresnel_ior", optional "engines"} or {"name", "principled": {"base", "f0", "roughness"},
optional "engines"} or {"name", "osl": SHADER.osl, "include_dirs": [...], optional "files": {parameter: path}}
(compiled with Cycles' own OSL compiler and rendered through a Script node with Cycles' OSL shading system;
Cycles only)] (optional "kind" of either: a setup's "skip_kinds" leaves it out), "setups": [{"name", "lights": [[dir, rgb], ...], "world": w, optional "dome": {sky dome parameters} (the world
is then render_scene's dome node tree), optional "engines": [...],
"sample_factor": k or "sample_factors": {engine: k}, "skip_kinds": [...], "eevee_options": {...} (overrides the job's)}],
"out_dir": DIR, optional "eevee_options": render_scene.build_scene's}. Writes DIR/<material>__<engine>__<setup>.exr (linear float RGBA, top row first in the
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


def _cycles_osl():
    """Cycles' Python modules for OSL (the compiler, oslquery), or RuntimeError saying why not."""
    import glob

    if not bpy.app.build_options.cycles_osl:
        raise RuntimeError(
            f"Blender {bpy.app.version_string} is built without OSL: render OSL shaders with PyPI's bpy "
            f"(4.5+), whose Cycles has it"
        )
    # oslquery lives in Blender's bundled site-packages, which PyPI's bpy module does not put on sys.path
    for folder in glob.glob(
        os.path.join(bpy.utils.resource_path("LOCAL"), "python", "lib", "python3*", "site-packages")
    ):
        if folder not in sys.path:
            sys.path.append(folder)
    import _cycles
    import cycles.osl

    return _cycles, cycles.osl


def osl_material(name, osl_path, include_dirs=(), files=None):
    """A material whose surface is an OSL shader (a Script node): `osl_path` is compiled by Cycles' OSL
    compiler, which takes no include path, so the headers of `include_dirs` are copied beside a copy of
    the source first. files: {string parameter: value} set on the node (e.g. absolute texture paths)."""
    import shutil

    _cycles, cycles_osl = _cycles_osl()
    work = os.path.join(os.path.dirname(os.path.abspath(osl_path)), "osl-build")
    os.makedirs(work, exist_ok=True)
    for folder in include_dirs:
        for header in os.listdir(folder):
            shutil.copy(os.path.join(folder, header), work)
    source = os.path.join(work, os.path.basename(osl_path))
    shutil.copy(osl_path, source)
    compiled = os.path.splitext(source)[0] + ".oso"
    if not _cycles.osl_compile(source, compiled):
        raise RuntimeError(
            f"Cycles' OSL compiler (OSL {_cycles.osl_version_string.replace(' ', '')}) rejected "
            f"'{osl_path}' (its errors are printed above)"
        )
    material, script = node_group.surface_material(name, "ShaderNodeScript")
    script.mode = "EXTERNAL"
    script.filepath = compiled
    messages = []
    cycles_osl.update_script_node(script, lambda kind, text: messages.append(f"{kind}: {text}"))
    if not script.outputs:
        raise RuntimeError(f"the Script node read no outputs from '{compiled}': {messages}")
    for parameter, value in (files or {}).items():
        script.inputs[parameter].default_value = value
    node_group.link_surface(material, script)
    return material


def run(job):
    out_dir = job["out_dir"]
    os.makedirs(out_dir, exist_ok=True)
    timings = []
    render_scene.reset_scene()
    materials = []
    for m in job["materials"]:
        if "osl" in m:
            material = osl_material(m["name"], m["osl"], m.get("include_dirs", ()), m.get("files", {}))
        elif "principled" in m:
            p = m["principled"]
            material = principled_like.new_material(
                m["name"], p["base"], p["f0"], p["roughness"], distribution=m.get("distribution", "GGX")
            )
        else:
            image = node_group.load_lut_image(m["exr"], name=m["name"] + " lut")
            group = node_group.build_node_group(
                m["name"],
                image,
                m["alphas"],
                distribution=m.get("distribution", "GGX"),
                sheen_sigma=m.get("sheen_sigma", 0.0),
                fresnel_ior=m.get("fresnel_ior", 0.0),
            )
            material = node_group.new_material(m["name"], group)
        materials.append((m["name"], material, m.get("engines"), m.get("kind")))
    for engine in job["engines"]:
        for setup in job["setups"]:
            if engine not in setup.get("engines", job["engines"]):
                continue
            options = setup.get("eevee_options", job.get("eevee_options"))
            scene = render_scene.build_scene(
                materials[0][1],
                size=job["size"],
                lights=setup["lights"],
                world_strength=setup.get("world", 0.0),
                engine=engine,
                dome=setup.get("dome"),
                samples=job["samples"][engine]
                * setup.get("sample_factors", {}).get(engine, setup.get("sample_factor", 1)),
                margin=job["margin"],
                shadows=False,
                eevee_options=options,
            )
            if any("osl" in m for m in job["materials"]):
                scene.cycles.shading_system = True  # OSL (CPU): Script nodes need it; Blender's nodes run on it too
            sphere = next(o for o in scene.objects if o.type == "MESH")
            for name, material, engines, kind in materials:
                if engines is not None and engine not in engines:
                    continue
                if kind is not None and kind in setup.get("skip_kinds", ()):
                    continue
                if sphere.data.materials[0] != material:  # a new Python wrapper each read: compare, not `is`
                    sphere.data.materials[0] = material
                    if engine == "EEVEE" and "volume_probe" in (options or {}):
                        render_scene.bake_light_probes()  # the volume sees the sphere: bake it with this material
                path = os.path.join(out_dir, f"{name}__{engine}__{setup['name']}.exr")
                scene.render.filepath = path
                t0 = time.perf_counter()
                bpy.ops.render.render(write_still=True)
                timings.append(
                    {"material": name, "engine": engine, "setup": setup["name"], "seconds": time.perf_counter() - t0}
                )
    info = {
        "blender": bpy.app.version_string,
        "version": list(bpy.app.version[:2]),
        "eevee_engine": compat.eevee_engine_id(),
        "renders": timings,
    }
    with open(os.path.join(out_dir, "blender.json"), "w") as f:
        json.dump(info, f, indent=1)


def main():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    if len(argv) != 1:
        raise SystemExit("usage: blender -b --factory-startup --python render_job.py -- JOB.json")
    with open(argv[0]) as f:
        run(json.load(f))


if __name__ == "__main__":
    main()
