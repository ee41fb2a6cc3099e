"""Pick in Triangle inside Blender (headless): the operator is registered and refuses to start without
an editor; its modal code, fed events as Blender would, sets the active material's weights live
through the coalescer (the material is refitted and renders differently), keeps them on release and
restores them on Esc; the draw callback hands the core's draw list to the GPU code, and draws it into an offscreen buffer
where background Blender has a GPU (5.x: gpu.init; up to 4.x every gpu call raises there, and
ui_tests/test_ui_triangle.py checks the drawing in the 3.4 UI under Xvfb)."""

from types import SimpleNamespace

import bpy
import gpu
import numpy as np
import pytest
from test_panel import TRIANGLE, Reports, build_sync, draw_everything, lut_pixels, mesh_object, set_interest_points

from brdfmix.blender import api, props, triangle_ui
from brdfmix.core import triangle

REGION = SimpleNamespace(width=400, height=300, x=30, y=20, tag_redraw=lambda: None)


def event(kind, value, corner=None, weights=None):
    """A window event at the pixel of a corner (0, 1, 2) or of weights, as the region REGION sees it."""
    corners = triangle.layout(REGION.width, REGION.height)
    x, y = corners[corner] if corner is not None else triangle.point_at(weights, corners)
    return SimpleNamespace(type=kind, value=value, mouse_x=x + REGION.x, mouse_y=y + REGION.y)


def modal(op, ev):
    """The operator's own modal() with the state invoke() would have set up."""
    return triangle_ui.BRDFMIX_OT_pick_triangle.modal(op, bpy.context, ev)


def operator_state(material):
    return SimpleNamespace(
        _pick=triangle_ui.TrianglePick(material, REGION), _finish=lambda context: None, report=Reports()
    )


@pytest.fixture
def registered():
    import brdfmix

    brdfmix.register()
    yield
    brdfmix.unregister()


def test_registered_and_needs_an_editor(registered):
    assert hasattr(bpy.types, "BRDFMIX_OT_pick_triangle")
    assert "pick_triangle" in dir(bpy.ops.brdfmix)
    for how in ("EXEC_DEFAULT", "INVOKE_DEFAULT"):  # a script; background Blender (no window)
        with pytest.raises(RuntimeError, match="needs an editor to click in; in scripts use api.set_material_weights"):
            bpy.ops.brdfmix.pick_triangle(how)


def test_click_drag_keep_and_escape_restore_the_material(registered, tmp_path):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    assert bpy.ops.brdfmix.interest_add(which="C", material="white-fabric-felt") == {"FINISHED"}
    s = bpy.context.scene.brdfmix
    s.weight_a, s.weight_b = 0.5, 0.3
    obj = mesh_object()
    # Not a material of three points yet: the panel's button is off and the session refuses.
    assert not triangle_ui.can_pick(bpy.context)
    with pytest.raises(ValueError, match="not a brdfmix material"):
        triangle_ui.TrianglePick(obj.active_material, REGION)
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    material = obj.active_material
    assert triangle_ui.can_pick(bpy.context)
    buttons = [b for n, b in draw_everything() if n == "operator" and b.get("operator") == "brdfmix.pick_triangle"]
    assert len(buttons) == 1

    # Click on C, drag to (0.2, 0.2, 0.6), release: kept, one refit per applied value, weights live.
    op = operator_state(material)
    gold = lut_pixels(material)
    assert modal(op, event("LEFTMOUSE", "PRESS", corner=2)) == {"RUNNING_MODAL"}
    assert props.runtime.live.pending[material.name] == ("weights", (0.0, 0.0, 1.0))
    assert (s.weight_a, s.weight_b) == (0.0, 0.0)  # the sliders follow
    props.flush_live()
    assert api.material_info(material)["point_weights"] == [0.0, 0.0, 1.0]
    assert api.material_info(material)["weights"] == pytest.approx(
        atlas.create_among(TRIANGLE, [0, 0, 1])[2]["weights"]
    )
    assert modal(op, event("MOUSEMOVE", "NOTHING", weights=(0.2, 0.2, 0.6))) == {"RUNNING_MODAL"}
    assert modal(op, event("TIMER", "NOTHING", weights=(0.2, 0.2, 0.6))) == {"PASS_THROUGH"}
    assert modal(op, event("LEFTMOUSE", "RELEASE", weights=(0.2, 0.2, 0.6))) == {"FINISHED"}
    props.flush_live()
    info = api.material_info(material)
    assert info["point_weights"] == pytest.approx([0.2, 0.2, 0.6])
    assert info["weights"] == pytest.approx(atlas.create_among(TRIANGLE, [0.2, 0.2, 0.6])[2]["weights"])
    assert (s.weight_a, s.weight_b) == pytest.approx((0.2, 0.2))
    kept = lut_pixels(material)
    assert np.abs(kept - gold).max() > 1e-3 and op.report[-1][0] == "INFO"

    # A new session: click on A (gold), then Esc: the material is back at (0.2, 0.2, 0.6).
    op = operator_state(material)
    modal(op, event("LEFTMOUSE", "PRESS", corner=0))
    props.flush_live()
    assert api.material_info(material)["point_weights"] == [1.0, 0.0, 0.0]
    at_a = lut_pixels(material)
    at_a_material = api.create_material(atlas, points=TRIANGLE, weights=[1, 0, 0], name="at A")
    assert np.abs(at_a - kept).max() > 1e-3  # (a live refit keeps the lobes' roughness: colours only)
    assert modal(op, event("ESC", "PRESS", corner=0)) == {"CANCELLED"}
    props.flush_live()
    info = api.material_info(material)
    assert info["point_weights"] == pytest.approx([0.2, 0.2, 0.6]) and (s.weight_a, s.weight_b) == pytest.approx(
        (0.2, 0.2)
    )
    np.testing.assert_allclose(lut_pixels(material), kept, atol=1e-6)

    # Renders differently from the material at A.
    path = api.render_strip([material, at_a_material], str(tmp_path / "picked.png"), size=24, samples=2)
    image = bpy.data.images.load(path)
    px = np.empty(48 * 24 * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(24, 48, 4)[..., :3]
    assert np.abs(px[:, :24].mean((0, 1)) - px[:, 24:].mean((0, 1))).max() > 0.02


def test_draw_callback_draws_the_core_draw_list(registered, monkeypatch):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    material = api.create_material(atlas, points=TRIANGLE, weights=[0.5, 0.3, 0.2], name="tri")
    pick = triangle_ui.TrianglePick(material, REGION)
    drawn = []
    monkeypatch.setattr(triangle_ui, "draw_batches", lambda batches, texts: drawn.append((batches, texts)))
    pick.draw()
    corners = triangle.layout(REGION.width, REGION.height)
    assert drawn == [
        triangle.draw_list(corners, (0.5, 0.3, 0.2), ["gold-polished", "red-plastic-glossy +1", "white-fabric-felt"])
    ]


# Background Blender without gpu.init (3.4 to 5.0) has no GPU: a real draw there is not attempted, as
# 3.4 then leaves an exception set in blf and crashes at exit. ui_tests/test_ui_triangle.py draws in
# Debian's 3.4 under Xvfb instead.
@pytest.mark.skipif(not hasattr(gpu, "init"), reason="background Blender before 5.1 has no GPU")
def test_draw_callback_draws_offscreen_where_background_blender_has_a_gpu(registered):
    # 5.x initialises the GPU in background (EGL): the callback draws into an offscreen buffer with
    # the pixel matrices a POST_PIXEL handler gets, and the marker is where the weights put it.
    from mathutils import Matrix

    atlas = build_sync(method="mds", auto=False, n_components=5)
    material = api.create_material(atlas, points=TRIANGLE, weights=[0.5, 0.3, 0.2], name="tri")
    pick = triangle_ui.TrianglePick(material, REGION)
    corners = triangle.layout(REGION.width, REGION.height)
    gpu.init()
    w, h = REGION.width, REGION.height
    offscreen = gpu.types.GPUOffScreen(w, h)
    with offscreen.bind():
        fb = gpu.state.active_framebuffer_get()
        fb.clear(color=(0.0, 0.0, 0.0, 0.0))
        with gpu.matrix.push_pop(), gpu.matrix.push_pop_projection():
            gpu.matrix.load_matrix(Matrix.Identity(4))
            gpu.matrix.load_projection_matrix(
                Matrix(((2 / w, 0, 0, -1), (0, 2 / h, 0, -1), (0, 0, 1, 0), (0, 0, 0, 1)))
            )
            pick.draw()
        pixels = np.array(fb.read_color(0, 0, w, h, 4, 0, "FLOAT").to_list(), dtype=np.float32).reshape(h, w, 4)
    offscreen.free()
    x, y = (int(round(c)) for c in triangle.point_at((0.5, 0.3, 0.2), corners))
    np.testing.assert_allclose(pixels[y, x, :3], triangle.MARKER[:3], atol=0.02)  # the marker at the weights
    assert pixels[2, w // 2, 3] == 0.0  # below the read-out: nothing drawn
    cx, cy = (int(round(sum(c[k] for c in corners) / 3)) for k in (0, 1))
    assert pixels[cy + 25, cx, 3] > 0.3  # inside, away from the marker: the fill
