"""UI check: Blender with its interface (under Xvfb) enables brdfmix, lists the built-in database,
builds an atlas with the modal operator, creates a material, moves t, opens the sidebar's brdfmix
tab and saves a screenshot. Exit code 0 only when the panel drew, without any Python error.

    xvfb-run -a -s "-screen 0 1600x1200x24" blender --factory-startup --enable-event-simulate \\
        --python blender_tests/ui_screenshot.py -- docs/panel.png

BRDFMIX_SITE: the folder holding the brdfmix package (default: see tools/blender_site.py);
BRDFMIX_UI_SHADING: the viewport's shading (SOLID by default; docs/panel.png uses MATERIAL).
Prints 'brdfmix-ui: ...' lines; ui_tests/test_ui_screenshot.py runs it and checks its output."""

import os
import sys
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tools"))
import blender_site  # noqa: E402

blender_site.make_importable()

import addon_utils  # noqa: E402
import bpy  # noqa: E402

OUT = os.path.abspath(sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else "panel.png")
TIMEOUT = float(os.environ.get("BRDFMIX_UI_TIMEOUT", "240"))
state = {"errors": [], "draws": 0, "start": time.monotonic(), "step": 0, "since": time.monotonic()}


def log(message):
    print(f"brdfmix-ui: {message}", flush=True)


def finish(code):
    log(f"draws of the sidebar panel: {state['draws']}")
    for error in state["errors"]:
        log(f"ERROR {error}")
    log("FAILED" if code else f"OK {OUT}")
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def watch_drawing(panel):
    """Counts the sidebar panel's draws and records any exception raised while drawing (Blender
    prints it too; the test also scans the output)."""
    original = panel.draw

    def draw(layout, context):
        try:
            original(layout, context)
        except Exception:
            state["errors"].append("while drawing: " + traceback.format_exc())
            raise
        if context.area is not None and context.area.type == "VIEW_3D":
            state["draws"] += 1

    panel.draw = draw
    ul = panel.BRDFMIX_UL_materials
    original_item = ul.draw_item

    # Blender passes as many arguments as the function declares: keep the full signature.
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        try:
            return original_item(self, context, layout, data, item, icon, active_data, active_propname, index)
        except Exception:
            state["errors"].append("while drawing the list: " + traceback.format_exc())
            raise

    ul.draw_item = draw_item


def view3d():
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "UI")
            return window, area, region
    raise RuntimeError("no 3D Viewport in the startup layout")


def override():
    window, area, region = view3d()
    return {
        "window": window,
        "screen": window.screen,
        "area": area,
        "region": next(r for r in area.regions if r.type == "WINDOW"),
    }


def call(op, *args, **kwargs):
    with bpy.context.temp_override(**override()):
        return op(*args, **kwargs)


def call_drawing(op, *args, **kwargs):
    """call() of an operator that draws the window, only while no brdfmix job's thread runs: Blender 3.4
    crashes otherwise (docs/BLENDER.md, "Python threads"). -> None (try again later) while one runs."""
    from brdfmix.core import jobs

    if jobs.any_running():
        return None
    return call(op, *args, **kwargs)


def simulate(window, kind, value, x, y):
    window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    if kind != "MOUSEMOVE":
        window.event_simulate(type=kind, value=value, x=x, y=y)


def click_next_tab_spot():
    """Blender 3.4 has no API for the sidebar's tab (Region.active_panel_category is 4.x): click down
    the tab strip at the region's right edge, one spot per call, until the brdfmix panel draws."""
    window, area, region = view3d()
    if "active_panel_category" in bpy.types.Region.bl_rna.properties:
        region.active_panel_category = "brdfmix"
        return
    state["clicks"] = state.get("clicks", 0) + 1
    x, y = region.x + region.width - 12, region.y + region.height - 10 - 12 * state["clicks"]
    if y < region.y:
        raise RuntimeError("clicked down the whole tab strip without reaching the brdfmix tab")
    simulate(window, "LEFTMOUSE", "PRESS", x, y)
    simulate(window, "LEFTMOUSE", "RELEASE", x, y)


def crop_to_3d_view(path):
    """Keeps the 3D Viewport (with its sidebar) of the window screenshot, saved with full PNG
    compression (the README shows it)."""
    import numpy as np

    window, area, _ = view3d()
    shot = bpy.data.images.load(path, check_existing=False)
    w, h = shot.size
    px = np.empty(w * h * 4, np.float32)
    shot.pixels.foreach_get(px)
    px = px.reshape(h, w, 4)[area.y : area.y + area.height, area.x : area.x + area.width]  # rows bottom-up
    out = bpy.data.images.new("brdfmix panel", area.width, area.height, alpha=False)
    out.pixels.foreach_set(np.ascontiguousarray(px).reshape(-1))
    settings = bpy.context.scene.render.image_settings
    settings.file_format, settings.color_mode, settings.compression = "PNG", "RGB", 100
    out.save_render(path)
    bpy.data.images.remove(shot)
    bpy.data.images.remove(out)
    log(f"screenshot {area.width} x {area.height} (the 3D Viewport of a {w} x {h} window)")


def step():
    """One step of the scripted session per timer call; returns the delay until the next."""
    try:
        return _step()
    except Exception:  # noqa: BLE001 (recorded, the run fails)
        state["errors"].append(traceback.format_exc())
        finish(1)


def _waited(seconds):
    return time.monotonic() - state["since"] > seconds


def _next(delay=0.5):
    state["step"] += 1
    state["since"] = time.monotonic()
    return delay


def _step():
    import brdfmix
    from brdfmix.blender import previews, props

    if time.monotonic() - state["start"] > TIMEOUT:
        state["errors"].append(f"timed out at step {state['step']} after {TIMEOUT:.0f} s")
        finish(1)
    s = bpy.context.scene.brdfmix
    n = state["step"]
    if n == 0:
        log(f"Blender {bpy.app.version_string}, brdfmix from {os.path.dirname(os.path.dirname(brdfmix.__file__))}")
        if "event_simulate" not in bpy.types.Window.bl_rna.functions or not bpy.app.use_event_simulate:
            raise RuntimeError("run Blender with --enable-event-simulate (the script clicks the sidebar tab)")
        window, area, region = view3d()
        area.spaces[0].show_region_ui = True
        return _next()
    if n == 1:  # one tab-strip spot per try until the brdfmix panel draws
        if state["draws"] == 0:
            click_next_tab_spot()
            return 0.3
        log(
            f"brdfmix tab shown (after {state.get('clicks', 0)} clicks down the tab strip); "
            f"sidebar {view3d()[2].width} px wide"
        )
        return _next()
    if n == 2:
        assert call(bpy.ops.brdfmix.open_database) == {"FINISHED"}
        for which, name in (("A", "gold-polished"), ("B", "red-plastic-glossy"), ("B", "blue-acrylic-paint")):
            call(bpy.ops.brdfmix.interest_add, which=which, material=name)
        s.interest_b[0].weight = 2.0
        s.material_index = 0
        log(f"listed {len(s.materials)} materials")
        assert call(bpy.ops.brdfmix.build_atlas, "INVOKE_DEFAULT") == {"RUNNING_MODAL"}
        log("modal Build Atlas started")
        return _next(0.2)
    if n == 3:  # the modal operator runs; the UI keeps drawing
        if props.runtime.build is not None or props.runtime.atlas("builtin") is None:
            return 0.2
        log(f"atlas built: {len(set(m.cluster for m in s.materials))} cluster tags")
        s.t = 0.35
        obj = bpy.data.objects.get("Cube")
        bpy.context.view_layer.objects.active = obj
        obj.select_set(True)
        assert call(bpy.ops.brdfmix.create_material) == {"FINISHED"}
        s.t = 0.6  # the live path: the timer refits the cube's material
        return _next()
    if n == 4:  # thumbnails and the live update
        job = previews.job("builtin")
        shown = [m.name for m in s.materials][:8]  # the rows on screen and the selected one
        waiting = job is not None and not job.poll().done and any(previews.preview("builtin", n) is None for n in shown)
        if waiting or props.runtime.live.pending:
            return 0.3
        from brdfmix.blender import api

        info = api.material_info(bpy.data.objects["Cube"].active_material)
        assert abs(info["t"] - 0.6) < 1e-6, info["t"]
        log(f"thumbnails on screen ready; live t applied: {props.runtime.live_status}")
        window, area, region = view3d()
        # SOLID shows the material's viewport colour at once; MATERIAL (EEVEE) compiles its shader
        # first, which takes a minute on a loaded machine with software OpenGL (docs: MATERIAL).
        area.spaces[0].shading.type = os.environ.get("BRDFMIX_UI_SHADING", "SOLID")
        state["draws_before"] = state["draws"]
        for a in window.screen.areas:
            a.tag_redraw()
        return _next(1.0)
    if n == 5:  # let EEVEE compile and the panel draw a few times
        if call_drawing(bpy.ops.wm.redraw_timer, type="DRAW_WIN_SWAP", iterations=2) is None:
            return 0.3
        if state["draws"] <= state["draws_before"] and not _waited(30):
            return 0.5
        if not _waited(4):
            return 0.5
        return _next(0.1)
    if n == 6:
        if call_drawing(bpy.ops.wm.redraw_timer, type="DRAW_WIN_SWAP", iterations=1) is None:
            return 0.3
        os.makedirs(os.path.dirname(OUT), exist_ok=True)
        call_drawing(bpy.ops.screen.screenshot, filepath=OUT)
        if os.path.isfile(OUT):
            crop_to_3d_view(OUT)
        if state["draws"] == 0:
            state["errors"].append("the brdfmix sidebar panel never drew")
        if not os.path.isfile(OUT):
            state["errors"].append(f"no screenshot written to {OUT}")
        finish(1 if state["errors"] else 0)
    return None


def main():
    bpy.context.preferences.view.show_splash = False  # read before the window opens: no splash
    mod = addon_utils.enable("brdfmix", default_set=True)
    if mod is None:
        log("could not enable the brdfmix add-on")
        finish(1)
    from brdfmix.blender import panel, preferences

    if not preferences.state["native_ok"]:
        log(f"native module not usable: {preferences.state['native_message']}")
        finish(1)
    watch_drawing(panel)
    bpy.app.timers.register(step, first_interval=1.0)


if __name__ == "__main__":  # blender --python runs it as __main__; ui_triangle.py imports its helpers
    main()
