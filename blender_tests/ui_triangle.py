"""UI check of Pick in Triangle: Blender with its interface (under Xvfb) creates a material of three
interest points, starts the modal operator over the 3D Viewport, and clicks, drags and releases in
the drawn triangle with simulated events; then a second session clicks and presses Esc. Checks that
the triangle draws (its draw callback runs without error, and a screenshot shows the marker's colour
at the marker), that the weights follow the pointer and are kept on release and restored on Esc.

    xvfb-run -a -s "-screen 0 1600x1200x24" blender --factory-startup --enable-event-simulate \\
        --python blender_tests/ui_triangle.py -- /tmp/triangle.png

Prints 'brdfmix-ui: ...' lines; ui_tests/test_ui_triangle.py runs it and checks its output."""

import os
import sys
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import ui_screenshot  # noqa: E402  (its helpers; it makes brdfmix importable)
from ui_screenshot import call, call_drawing, log, simulate, view3d  # noqa: E402

import addon_utils  # noqa: E402
import bpy  # noqa: E402

OUT = ui_screenshot.OUT
TIMEOUT = float(os.environ.get("BRDFMIX_UI_TIMEOUT", "240"))
POINTS = ("gold-polished", "red-plastic-glossy", "white-fabric-felt")
state = {"errors": [], "draws": 0, "start": time.monotonic(), "step": 0}


def finish(code):
    log(f"triangle draws: {state['draws']}")
    for error in state["errors"]:
        log(f"ERROR {error}")
    log("FAILED" if code else f"OK {OUT}")
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def watch_drawing(triangle_ui):
    original = triangle_ui.TrianglePick.draw

    def draw(self):
        try:
            original(self)
        except Exception:
            state["errors"].append("while drawing the triangle: " + traceback.format_exc())
            raise
        state["draws"] += 1

    triangle_ui.TrianglePick.draw = draw


def window_pixel(weights):
    """Window coordinates of the weights' point in the triangle drawn over the viewport."""
    from brdfmix.core import triangle

    _, area, _ = view3d()
    region = next(r for r in area.regions if r.type == "WINDOW")
    x, y = triangle.point_at(weights, triangle.layout(region.width, region.height))
    return int(round(region.x + x)), int(round(region.y + y))


def material_weights():
    from brdfmix.blender import api

    return api.material_info(bpy.data.objects["Cube"].active_material)["point_weights"]


def pixel_at(path, x, y):
    shot = bpy.data.images.load(path, check_existing=False)
    w, _ = shot.size
    rgba = tuple(shot.pixels[(y * w + x) * 4 : (y * w + x) * 4 + 4])
    bpy.data.images.remove(shot)
    return rgba


def step():
    try:
        return _step()
    except Exception:  # noqa: BLE001 (recorded, the run fails)
        state["errors"].append(traceback.format_exc())
        finish(1)


def _next(delay=0.5):
    state["step"] += 1
    return delay


def _settled():
    from brdfmix.blender import props

    return not props.runtime.live.pending and not props.runtime.live.busy


def _step():
    from brdfmix.blender import props
    from brdfmix.core import jobs

    if time.monotonic() - state["start"] > TIMEOUT:
        state["errors"].append(f"timed out at step {state['step']} after {TIMEOUT:.0f} s")
        finish(1)
    s = bpy.context.scene.brdfmix
    window, _, _ = view3d()
    n = state["step"]
    if n == 0:
        log(f"Blender {bpy.app.version_string}")
        if "event_simulate" not in bpy.types.Window.bl_rna.functions or not bpy.app.use_event_simulate:
            raise RuntimeError("run Blender with --enable-event-simulate (the script clicks in the triangle)")
        assert call(bpy.ops.brdfmix.open_database) == {"FINISHED"}
        s.method, s.auto, s.n_components = "mds", False, 5
        assert call(bpy.ops.brdfmix.build_atlas) == {"FINISHED"}
        for which, name in zip("ABC", POINTS):
            call(bpy.ops.brdfmix.interest_add, which=which, material=name)
        s.weight_a, s.weight_b = 0.5, 0.3
        obj = bpy.data.objects["Cube"]
        bpy.context.view_layer.objects.active = obj
        obj.select_set(True)
        assert call(bpy.ops.brdfmix.create_material) == {"FINISHED"}
        log(f"material of three points: weights {material_weights()}")
        assert call(bpy.ops.brdfmix.pick_triangle, "INVOKE_DEFAULT") == {"RUNNING_MODAL"}
        log("Pick in Triangle started")
        for a in window.screen.areas:
            a.tag_redraw()
        return _next(0.5)
    if n == 1:  # the triangle draws; a screenshot shows the marker at (0.5, 0.3, 0.2)
        if state["draws"] == 0 or jobs.any_running():
            call_drawing(bpy.ops.wm.redraw_timer, type="DRAW_WIN_SWAP", iterations=1)
            return 0.3
        call_drawing(bpy.ops.screen.screenshot, filepath=OUT)
        x, y = window_pixel((0.5, 0.3, 0.2))
        log(f"marker pixel rgba {tuple(round(c, 3) for c in pixel_at(OUT, x, y))}")
        x, y = window_pixel((0.0, 0.0, 1.0))
        simulate(window, "LEFTMOUSE", "PRESS", x, y)  # click on C
        return _next(0.3)
    if n == 2:
        x, y = window_pixel((0.2, 0.2, 0.6))
        simulate(window, "MOUSEMOVE", "NOTHING", x, y)  # drag ...
        simulate(window, "LEFTMOUSE", "RELEASE", x, y)  # ... and release: kept
        return _next(0.3)
    if n == 3:
        if not _settled():
            return 0.2
        log(f"after click, drag and release: weights {[round(w, 2) for w in material_weights()]}")
        log(f"sliders {round(s.weight_a, 2)} {round(s.weight_b, 2)}")
        assert call(bpy.ops.brdfmix.pick_triangle, "INVOKE_DEFAULT") == {"RUNNING_MODAL"}
        x, y = window_pixel((1.0, 0.0, 0.0))
        simulate(window, "LEFTMOUSE", "PRESS", x, y)  # click on A ...
        return _next(0.5)
    if n == 4:
        if not _settled():
            return 0.2
        log(f"while pressed on A: weights {[round(w, 2) for w in material_weights()]}")
        simulate(window, "ESC", "PRESS", *window_pixel((1.0, 0.0, 0.0)))  # ... and Esc: restored
        return _next(0.5)
    if n == 5:
        if not _settled():
            return 0.2
        log(f"after Esc: weights {[round(w, 2) for w in material_weights()]}")
        log(f"live status: {props.runtime.live_status or props.runtime.live_error}")
        finish(1 if state["errors"] else 0)
    return None


def main():
    bpy.context.preferences.view.show_splash = False
    if addon_utils.enable("brdfmix", default_set=True) is None:
        log("could not enable the brdfmix add-on")
        finish(1)
    from brdfmix.blender import triangle_ui

    watch_drawing(triangle_ui)
    bpy.app.timers.register(step, first_interval=1.0)


main()
