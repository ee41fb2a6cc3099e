"""The clean-root load test, run by `tools/fresh_machine_check.sh --load-test` inside a root
without any -dev package, with the Python of a PyPI `bpy` venv:

    python clean_root_load_test.py EXTENSION.zip OUT_DIR

1. installs the extension zip the way Blender installs one: bpy.ops.extensions.package_install_files
   into the "user_default" repository, enabled on install (the operator of Blender's own extensions
   add-on, bl_pkg, which the bpy module does not enable by itself: it is enabled first);
2. checks that Blender enabled it and that brdfmix's native module loaded in this Python;
3. creates a material headless through brdfmix.blender.api on the built-in database (atlas, then
   gold-polished -> red-fabric-velvet at t = 0.3), renders it in Cycles (api.render_strip) and checks
   the picture is not flat: pixel standard deviation over the sphere > 0.02, and the sphere stands
   out from render_strip's grey backdrop (its centre differs from the backdrop by > 0.05; a sphere
   that did not render at all shows the backdrop through).

Every line it prints for the report starts with 'load-test:'; exit status 0 only if all passed. A
failure to load the native module is reported as such (with Blender's and the add-on's own reasons),
not as a traceback."""

import os
import sys
import traceback

import bpy  # first: it puts Blender's scripts/modules (addon_utils) on sys.path
import numpy as np

import addon_utils

STD_MIN = 0.02  # a flat (unlit, black or failed-shader) sphere has std ~0; a lit GGX sphere ~0.1-0.3


def say(msg):
    print(f"load-test: {msg}", flush=True)


def fail(msg):
    say(f"FAILED: {msg}")
    sys.exit(1)


def install(zip_path):
    if (
        not hasattr(bpy.ops.extensions, "package_install_files")
        or "bl_pkg" not in {m.__name__ for m in addon_utils.modules()}
        or not addon_utils.check("bl_pkg")[1]
    ):
        addon_utils.enable("bl_pkg", default_set=True)
    repos = {r.module: r for r in bpy.context.preferences.extensions.repos}
    if "user_default" not in repos:
        fail(f"this Blender has no 'user_default' extension repository (it has {sorted(repos)})")
    os.makedirs(repos["user_default"].directory, exist_ok=True)
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    say(f"bpy.ops.extensions.package_install_files(repo='user_default', enable_on_install=True) -> {result}")
    return result


def main():
    zip_path, out = os.path.abspath(sys.argv[-2]), os.path.abspath(sys.argv[-1])
    os.makedirs(out, exist_ok=True)
    say(f"Blender {bpy.app.version_string}, Python {sys.version.split()[0]}, zip {os.path.basename(zip_path)}")
    messages = []
    try:
        install(zip_path)
    except Exception as exc:  # noqa: BLE001 (reported or recorded below)  # Blender reports refusals (e.g. an incompatible Python) as RuntimeError
        messages.append(f"{type(exc).__name__}: {exc}".strip())
    module = "bl_ext.user_default.brdfmix"
    enabled = addon_utils.check(module)[1]
    say(f"extension {module} enabled: {enabled}")
    if not enabled:
        fail(f"Blender did not enable the extension: {' | '.join(messages) or 'no message'}")
    try:
        from brdfmix.core.native_status import native_status
    except Exception as exc:  # noqa: BLE001 (reported or recorded below)
        fail(f"the brdfmix package does not import: {type(exc).__name__}: {exc}")
    ok, why = native_status()
    say(f"native module: {why}")
    if not ok:
        fail("the native module does not load in this clean root (no -dev packages): the wheel is not self-contained")

    from brdfmix.blender import api

    db = api.open_database("builtin")
    atlas = api.build_atlas(db, method="mds", auto=True)
    mat = api.create_material(atlas, a="gold-polished", b="red-fabric-velvet", t=0.3, name="load test")
    png = os.path.join(out, "cycles.png")
    api.render_strip([mat], png, engine="CYCLES", size=96, samples=16)
    image = bpy.data.images.load(png)
    w, h = image.size
    px = np.empty(w * h * image.channels, np.float32)
    image.pixels.foreach_get(px)
    rgb = px.reshape(h, w, image.channels)[..., :3]
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx + 0.5 - w / 2) / (w / 2)) ** 2 + ((yy + 0.5 - h / 2) / (h / 2)) ** 2
    # The sphere (radius 1 in an ortho frame 2.2 wide) covers r < 1/1.1 of the half-width.
    sphere, background = r2 < (0.85 / 1.1) ** 2, r2 > (1.05 / 1.1) ** 2
    lum = rgb.mean(axis=2)
    centre = lum[r2 < 0.05].mean()
    std, bg = float(lum[sphere].std()), float(lum[background].mean())
    say(f"Cycles {w}x{h}: sphere pixel std {std:.4f} (> {STD_MIN}), centre {centre:.4f} vs background {bg:.4f}")
    if not std > STD_MIN:
        fail(f"the rendered sphere is flat (std {std:.4f})")
    if not abs(centre - bg) > 0.05:
        fail("the sphere's centre shows the backdrop: the material did not render")
    say("OK")


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except Exception:  # noqa: BLE001 (reported or recorded below)
        traceback.print_exc()
        fail("unexpected error (traceback above)")
