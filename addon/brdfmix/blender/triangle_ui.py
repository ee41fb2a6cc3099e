"""The clickable triangle: a modal operator that draws the triangle of the active material's three
interest points over the editor it was started from (corners labelled, the weights marked) and sets
the weights where the user clicks or drags, live through the same coalescer as t. Enter or releasing
the button keeps them; Esc or a right-click restores the weights the material had.

The geometry, the draw list and the event logic are core/triangle.py (tested without Blender); this
module only finds the region, turns events into PickSession.event calls and the draw list into GPU
batches (built-in shader names differ between 3.x and 4.0+: compat.uniform_color_shader_name)."""

import bpy

from ..core import triangle
from . import compat, lifecycle, props


def _api():
    from . import api

    return api


def three_points(material):
    """(points, weights) of a brdfmix material of three weighted interest points, else a ValueError
    that says what to do."""
    info = _api().material_info(material) if material is not None else None
    if info is None:
        raise ValueError("the active material is not a brdfmix material; create one with A, B and C set")
    if info["point_weights"] is None or len(info["point_weights"]) != 3:
        raise ValueError(
            f"'{material.name}' is not a material of three interest points; set A, B and C and press Create Material"
        )
    return info["points"], info["point_weights"]


def submit_weights(material_name, weights, context=None):
    """The live path of the triangle: the panel's two sliders follow (without their own update) and
    the weights go to the coalescer as the sliders' do (one refit at a time, the latest wins)."""
    s = props.settings(context)
    if s is not None:
        props.runtime.quiet_t = True
        try:
            s.weight_a, s.weight_b = float(weights[0]), float(weights[1])
        finally:
            props.runtime.quiet_t = False
    props.runtime.live_error = ""
    props.runtime.live.submit(material_name, ("weights", tuple(float(w) for w in weights)))
    lifecycle.add_timer(props.live_tick, first_interval=0.0)


def window_region(area):
    """The main (WINDOW) region of an area: the triangle is drawn there and pointer positions are
    relative to it, whichever region (sidebar, properties) the operator was started from."""
    if area is None:
        return None
    return next((r for r in area.regions if r.type == "WINDOW"), None)


def draw_batches(batches, texts):
    """Draws the draw list (core/triangle.draw_list) in region pixels: each batch one set of
    triangles in a uniform colour, then the labels with blf."""
    import blf
    import gpu
    from gpu_extras.batch import batch_for_shader

    shader = gpu.shader.from_builtin(compat.uniform_color_shader_name())
    # A 2-D overlay: no depth test, whatever the caller left on (an EEVEE light-probe bake leaves
    # LESS_EQUAL, under which nothing drew offscreen in 5.2); the caller's state is put back.
    depth_test, depth_mask = gpu.state.depth_test_get(), gpu.state.depth_mask_get()
    gpu.state.depth_test_set("NONE")
    gpu.state.depth_mask_set(False)
    gpu.state.blend_set("ALPHA")
    for rgba, tris in batches:
        batch = batch_for_shader(shader, "TRIS", {"pos": tris})
        shader.bind()
        shader.uniform_float("color", rgba)
        batch.draw(shader)
    gpu.state.blend_set("NONE")
    gpu.state.depth_test_set(depth_test)
    gpu.state.depth_mask_set(depth_mask)
    font = 0
    compat.blf_size(font, 13)
    blf.color(font, 1.0, 1.0, 1.0, 1.0)
    for text, x, y, align in texts:
        width = blf.dimensions(font, text)[0]
        blf.position(font, x - {"left": 0.0, "center": 0.5, "right": 1.0}[align] * width, y, 0)
        blf.draw(font, text)


class TrianglePick:
    """A picking session over one region for one material (what the operator holds)."""

    def __init__(self, material, region, context=None):
        points, weights = three_points(material)
        self.material_name = material.name
        self.region = region
        self.labels = [triangle.point_label(p) for p in points]
        self.context = context
        self.session = triangle.PickSession(self.corners(), weights, self._apply)

    def corners(self):
        return triangle.layout(self.region.width, self.region.height)

    def _apply(self, weights):
        submit_weights(self.material_name, weights, self.context)

    def event(self, kind, value, window_x, window_y):
        """A window event -> RUNNING / FINISHED / CANCELLED (core/triangle.PickSession.event)."""
        self.session.corners = self.corners()  # the region may have been resized
        return self.session.event(kind, value, window_x - self.region.x, window_y - self.region.y)

    def draw(self):
        """The draw callback: only the region it was started over draws (the handler is per space)."""
        if bpy.context.region is not None and bpy.context.region != self.region:
            return
        draw_batches(*self.session.draw_list(self.labels))


NEEDS_EDITOR = "the triangle needs an editor to click in; in scripts use api.set_material_weights"


class BRDFMIX_OT_pick_triangle(bpy.types.Operator):
    """Click or drag in the triangle A, B, C drawn over the editor to set the active material's weights
    live; Enter or release keeps them, Esc or right-click restores them"""

    bl_idname = "brdfmix.pick_triangle"
    bl_label = "Pick in Triangle"
    bl_options = {"REGISTER", "UNDO"}

    _pick = None
    _handle = None
    _space = None

    def execute(self, context):
        """Without invoke (a script, background mode) there is nothing to click."""
        self.report({"ERROR"}, NEEDS_EDITOR)
        return {"CANCELLED"}

    def invoke(self, context, event):
        if context.window is None or context.area is None:
            return self.execute(context)
        region = window_region(context.area)
        try:
            if region is None:
                raise ValueError(f"the {context.area.type} editor has no main region to draw the triangle in")
            self._pick = TrianglePick(props.active_brdfmix_material(context), region, context)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._space = compat.draw_handler_space(context.space_data)
        self._handle = self._space.draw_handler_add(self._pick.draw, (), "WINDOW", "POST_PIXEL")
        context.window_manager.modal_handler_add(self)
        region.tag_redraw()
        context.workspace.status_text_set(
            "brdfmix triangle: click / drag to set the weights; Enter keeps, Esc restores"
        )
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if props.settings(context) is None:  # the add-on was disabled meanwhile
            self._finish(context)
            return {"CANCELLED"}
        state = self._pick.event(event.type, event.value, event.mouse_x, event.mouse_y)
        self._pick.region.tag_redraw()
        if state == triangle.RUNNING:
            # Other keys and the timer pass (the live refit runs on its own timer); clicks are ours.
            return {"RUNNING_MODAL"} if event.type in ("LEFTMOUSE", "MOUSEMOVE") else {"PASS_THROUGH"}
        self._finish(context)
        w = self._pick.session.weights
        if state == triangle.FINISHED:
            self.report({"INFO"}, "weights " + " / ".join(f"{x:.3f}" for x in w))
            return {"FINISHED"}
        return {"CANCELLED"}

    def _finish(self, context):
        if self._handle is not None:
            self._space.draw_handler_remove(self._handle, "WINDOW")
            self._handle = None
        if context.workspace is not None:
            context.workspace.status_text_set(None)


def can_pick(context):
    """True when the active material is one of three weighted points (the panel's button is live)."""
    try:
        three_points(props.active_brdfmix_material(context))
    except ValueError:
        return False
    return True


classes = (BRDFMIX_OT_pick_triangle,)
