"""brdfmix in a headless Blender script: build an atlas of the built-in database, create a material,
a 7-step transition with a row of spheres, render the row with Cycles, save the .blend and export
every step as a MERL .binary.

    blender -b --factory-startup --python docs/headless_example.py -- OUTDIR [--a NAME] [--b NAME]
            [--steps 7] [--size 128] [--samples 16] [--engine CYCLES|EEVEE] [--source builtin]
            [--blend PATH]

brdfmix is found as tools/blender_site.py says: BRDFMIX_SITE, an installed add-on, or build/blender-site/
(installed there by the README's set-up).
Prints the paths it wrote; OUTDIR gets demo.blend, strip.png, binary/STEP.binary, material.binary."""

import argparse
import os
import sys


def _make_importable():
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
    import blender_site

    blender_site.make_importable()


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="headless_example.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", help="folder for demo.blend, strip.png and the .binary files")
    parser.add_argument("--source", default="builtin", help="database: 'builtin' or a MERL / NBRDF folder")
    parser.add_argument("--a", default="gold-polished", help="interest point A (t = 0)")
    parser.add_argument("--b", default="red-fabric-velvet", help="interest point B (t = 1)")
    parser.add_argument("--steps", type=int, default=7)
    parser.add_argument("--size", type=int, default=128, help="pixels per sphere in the strip")
    parser.add_argument("--samples", type=int, default=16, help="render samples")
    parser.add_argument("--engine", default="CYCLES", choices=("CYCLES", "EEVEE"))
    parser.add_argument("--blend", default=None, help="where to save the .blend (default OUTDIR/demo.blend)")
    return parser.parse_args(argv)


def build(source="builtin", **atlas_params):
    """-> (database, fitted atlas)."""
    from brdfmix.blender import api

    database = api.open_database(source)
    atlas = api.build_atlas(database, method="mds", auto=True, **atlas_params)
    return database, atlas


def make_materials(atlas, a, b, steps):
    """One material at t = 0.5 (then moved live to t = 0.25) and the transition a -> b with spheres.
    -> (material, [step materials])"""
    from brdfmix.blender import api

    material = api.create_material(atlas, a, b, t=0.5, name="brdfmix example")
    api.set_material_t(material, 0.25)  # the live update the panel's t slider uses
    sequence = api.create_sequence(atlas, a, b, steps=steps, name="transition", spheres=True)
    return material, sequence


def write_outputs(material, sequence, outdir, size=128, samples=16, engine="CYCLES", blend=None):
    """Renders the strip, exports the .binary files and saves the .blend (default OUTDIR/demo.blend).
    -> {what: path}."""
    import bpy

    from brdfmix.blender import api

    os.makedirs(os.path.join(outdir, "binary"), exist_ok=True)
    paths = {
        "strip": api.render_strip(
            sequence, os.path.join(outdir, "strip.png"), engine=engine, size=size, samples=samples
        )
    }
    paths["material"] = api.export_binary(material, os.path.join(outdir, "material.binary"), overwrite=True)
    paths["steps"] = [
        api.export_binary(m, os.path.join(outdir, "binary", m.name.replace(" ", "_") + ".binary"), overwrite=True)
        for m in sequence
    ]
    paths["blend"] = os.path.abspath(blend or os.path.join(outdir, "demo.blend"))
    bpy.ops.wm.save_as_mainfile(filepath=paths["blend"])
    return paths


def main(argv=None):
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    args = parse_args(argv)
    _make_importable()
    from brdfmix.blender import api, render_scene

    outdir = os.path.abspath(args.outdir)
    os.makedirs(outdir, exist_ok=True)
    render_scene.remove_objects()  # factory startup's cube, light and camera
    _, atlas = build(args.source)
    print(
        f"brdfmix: atlas of {len(atlas.names_)} materials, {atlas.n_clusters_} clusters, "
        f"{atlas.n_components_}-D {atlas.method} space"
    )
    material, sequence = make_materials(atlas, args.a, args.b, args.steps)
    info = api.material_info(material)
    print(
        f"brdfmix: '{material.name}' at t = {info['t']:g}: "
        + ", ".join(f"{w:.3f} {n}" for n, w in sorted(info["weights"].items(), key=lambda kv: -kv[1]))
        + f" (fit error {info['fit_error']:.3f})"
    )
    paths = write_outputs(
        material, sequence, outdir, size=args.size, samples=args.samples, engine=args.engine, blend=args.blend
    )
    print(f"brdfmix: strip       {paths['strip']}")
    print(f"brdfmix: blend       {paths['blend']}")
    print(f"brdfmix: material    {paths['material']}")
    print(f"brdfmix: steps       {os.path.dirname(paths['steps'][0])}/ ({len(paths['steps'])} MERL .binary files)")
    return paths


if __name__ == "__main__":
    main()
