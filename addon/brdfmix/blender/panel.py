"""The brdfmix panel: one draw function shown in the 3D Viewport's sidebar (tab "brdfmix") and in
Material properties. Drawing only reads: every change goes through an operator or a property.

    Database   selector, materials with thumbnails and cluster colour tags, search
    A / B / C  interest points: one material or a weighted mix (weights shown normalised); C optional
    Triangle   with C: the weights of A and B (C gets 1 - A - B), live on a material of three points,
               and Pick in Triangle (the clickable triangle drawn over the editor, triangle_ui.py)
    Atlas      method, Auto, Build Atlas (progress + Cancel while it runs); Advanced sub-panel
    t          slider (live on the active brdfmix material), Create Material / Sequence, Export .binary / MaterialX
    Active     the active brdfmix material: t, simplex, contributing materials and weights, fit error"""

import bpy

from ..core import panel_model
from . import compat, operators, previews, props, triangle_ui


def _api():
    from . import api

    return api


class BRDFMIX_UL_materials(bpy.types.UIList):
    """The database's materials: thumbnail, name, cluster colour tag, add to A / B."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        source = data.listed_source
        icon_value = previews.icon_id(source, item.name)
        if self.layout_type == "GRID":
            layout.alignment = "CENTER"
            if icon_value:
                layout.label(text="", icon_value=icon_value)
            else:
                layout.label(text="", icon="MATERIAL")
            return
        split = layout.split(factor=0.72, align=True)
        if icon_value:
            split.label(text=item.name, icon_value=icon_value)
        else:
            split.label(text=item.name, icon="MATERIAL")
        row = split.row(align=True)
        row.label(text="", icon=panel_model.cluster_icon(item.cluster if item.cluster >= 0 else None))
        for which in ("A", "B", "C"):
            op = row.operator(operators.BRDFMIX_OT_interest_add.bl_idname, text=which, emboss=False)
            op.which, op.material = which, item.name

    def filter_items(self, context, data, propname):
        items = getattr(data, propname)
        text = data.search
        flags = [self.bitflag_filter_item if panel_model.matches(item.name, text) else 0 for item in items]
        return flags, []


def _draw_database(layout, context, s):
    source = props.current_source(s)
    row = layout.row(align=True)
    row.prop(s, "database", text="")
    row.operator(operators.BRDFMIX_OT_open_database.bl_idname, text="", icon="FILE_REFRESH")
    error = props.runtime.errors.get(source)
    if error:
        box = layout.box()
        box.label(text="Cannot open this database:", icon="ERROR")
        for line in _wrap(error, 60):
            box.label(text=line)
        return
    if s.listed_source != source:
        layout.operator(operators.BRDFMIX_OT_open_database.bl_idname, text="List Materials", icon="MATERIAL")
        return
    layout.prop(s, "search", text="", icon="VIEWZOOM")
    layout.template_list("BRDFMIX_UL_materials", "", s, "materials", s, "material_index", rows=6)
    job = previews.job(source)
    snap = job.poll() if job is not None else None
    if snap is not None and not snap.done:
        compat.progress_bar(layout, snap.fraction, "rendering thumbnails")
    if 0 <= s.material_index < len(s.materials):
        item = s.materials[s.material_index]
        icon_value = previews.icon_id(source, item.name)
        row = layout.row()
        if icon_value:
            row.template_icon(icon_value=icon_value, scale=5.0)
        col = row.column()
        col.label(text=item.name)
        cluster = "cluster " + str(item.cluster + 1) if item.cluster >= 0 else "no atlas yet"
        col.label(text=cluster, icon=panel_model.cluster_icon(item.cluster if item.cluster >= 0 else None))
        sub = col.row(align=True)
        for which in ("A", "B", "C"):
            op = sub.operator(operators.BRDFMIX_OT_interest_add.bl_idname, text=which, icon="ADD")
            op.which, op.material = which, item.name


def _draw_interest(layout, s, which):
    entries = props.interest_collection(s, which)
    box = layout.box()
    label = {"A": "A (t = 0)", "B": "B (t = 1)", "C": "C (optional: triangle A, B, C)"}[which]
    box.label(text=f"Interest point {label}", icon="PIVOT_CURSOR")
    if not entries:
        box.label(text=f"empty: {which} in the list")
        return
    shares = panel_model.shares([(e.material, e.weight) for e in entries])
    for i, (entry, share) in enumerate(zip(entries, shares)):
        row = box.row(align=True)
        row.label(text=entry.material)
        if len(entries) > 1:
            row.prop(entry, "weight", text="")
            row.label(text=f"{100.0 * share:.0f}%")
        op = row.operator(operators.BRDFMIX_OT_interest_remove.bl_idname, text="", icon="X")
        op.which, op.index = which, i


def _draw_atlas(layout, s):
    source = props.current_source(s)
    col = layout.column(align=True)
    col.row(align=True).prop(s, "method", expand=True)
    col.prop(s, "auto")
    build = props.runtime.build
    if build is not None and not build.job.poll().done:
        snap = build.job.poll()
        compat.progress_bar(layout, snap.fraction, snap.status or "building atlas")
        layout.operator(operators.BRDFMIX_OT_cancel_build.bl_idname, text="Cancel (Esc)", icon="CANCEL")
        return
    layout.operator(operators.BRDFMIX_OT_build_atlas.bl_idname, icon="OUTLINER_DATA_LIGHTPROBE")
    atlas = props.runtime.atlas(source)
    if atlas is None:
        layout.label(text="no atlas yet", icon="INFO")
        return
    col = layout.column(align=True)
    for i, line in enumerate(panel_model.atlas_lines(atlas)):
        col.label(text=line, icon="CHECKMARK" if i == 0 else "BLANK1")


def _draw_triangle(layout, context, s):
    """The triangle picker: the weights of A and B (C gets the rest), live like t, and the clickable
    triangle drawn over the editor for the active material of three points."""
    box = layout.box()
    box.label(text="Triangle A, B, C (Create Material)", icon="MESH_DATA")
    row = box.row(align=True)
    row.prop(s, "weight_a", slider=True)
    row.prop(s, "weight_b", slider=True)
    row = box.row()
    row.enabled = triangle_ui.can_pick(context)
    row.operator(triangle_ui.BRDFMIX_OT_pick_triangle.bl_idname, icon="RESTRICT_SELECT_OFF")
    try:
        w = panel_model.triangle_weights(s.weight_a, s.weight_b)[2]
        box.label(text=f"C = 1 - A - B = {w:.3f}")
    except panel_model.InterestError as exc:
        for line in _wrap(str(exc), 60):
            box.label(text=line, icon="ERROR")


def _draw_create(layout, context, s):
    if len(s.interest_c):
        _draw_triangle(layout, context, s)
    layout.row(align=True).prop(s, "route", expand=True)
    layout.prop(s, "t", slider=True)
    row = layout.row(align=True)
    row.prop(s, "fresnel", toggle=True)
    sub = row.row(align=True)
    sub.enabled = s.fresnel
    sub.prop(s, "fresnel_ior")
    sub.prop(s, "fresnel_check", toggle=True)
    task = props.runtime.space_task
    if task is not None and not task.job.poll().done:
        layout.label(
            text=f"triangulating the creation space: {task.job.poll().elapsed:.0f} s (Esc cancels)", icon="SORTTIME"
        )
    col = layout.column(align=True)
    col.prop(s, "material_name", text="Name")
    col.operator(operators.BRDFMIX_OT_create_material.bl_idname, icon="ADD")
    col = layout.column(align=True)
    row = col.row(align=True)
    row.prop(s, "steps")
    row.prop(s, "spheres", toggle=True, icon="MESH_UVSPHERE")
    col.prop(s, "sequence_name", text="")
    col.operator(operators.BRDFMIX_OT_create_sequence.bl_idname, icon="SEQUENCE")
    row = layout.row(align=True)
    row.operator(operators.BRDFMIX_OT_export_binary.bl_idname, icon="EXPORT")
    row.operator(operators.BRDFMIX_OT_export_mtlx.bl_idname, icon="EXPORT")


def _draw_active(layout, context):
    material = props.active_material(context)
    box = layout.box()
    if material is None:
        box.label(text="Active material: none", icon="MATERIAL")
        return
    info = _api().material_info(material)
    if info is None:
        box.label(text=f"'{material.name}' is not a brdfmix material", icon="MATERIAL")
        return
    box.label(text=material.name, icon="MATERIAL")
    col = box.column(align=True)
    if info["point_weights"] is not None:
        row = col.row()
        row.label(text="weights " + " / ".join(f"{w:.3f}" for w in info["point_weights"]))
        mine = props.settings(context)
        if len(info["point_weights"]) == 3 and (
            abs(info["point_weights"][0] - mine.weight_a) > 5e-4 or abs(info["point_weights"][1] - mine.weight_b) > 5e-4
        ):
            row.operator(operators.BRDFMIX_OT_take_t.bl_idname, text="", icon="EYEDROPPER")
    elif info["t"] is None:
        col.label(text="t = - (no recipe)")
    else:
        row = col.row()
        row.label(text=f"t = {info['t']:.3f}")
        if abs(info["t"] - props.settings(context).t) > 5e-4:  # the slider shows another t
            row.operator(operators.BRDFMIX_OT_take_t.bl_idname, text="", icon="EYEDROPPER")
    col.label(text=f"Simplex {panel_model.simplex_text(info['simplex'], len(info['weights']))}")
    col.label(text=f"Fit error: {panel_model.fit_error_text(info['fit_error'])}")
    for line in _wrap(panel_model.fresnel_text(info["model"]), 60):
        col.label(text=line)
    if info["recipe"] is not None:  # the check again where t (or the weights) is now
        col.operator(operators.BRDFMIX_OT_check_fresnel.bl_idname, icon="SHADING_RENDERED")
    col.label(text="Made of:")
    for line in panel_model.weight_lines(info["weights"]):
        col.label(text="   " + line)
    if props.runtime.live_error:
        for line in _wrap(props.runtime.live_error, 60):
            box.label(text=line, icon="ERROR")
    elif props.runtime.live_status:
        box.label(text=props.runtime.live_status, icon="TIME")


def _wrap(text, width):
    import textwrap

    return textwrap.wrap(str(text), width) or [""]


def draw(layout, context):
    """The one draw function of both panels."""
    s = props.settings(context)
    if s is None:
        layout.label(text="brdfmix is not registered in this scene", icon="ERROR")
        return
    _draw_database(layout, context, s)
    split = layout.column()
    _draw_interest(split, s, "A")
    _draw_interest(split, s, "B")
    _draw_interest(split, s, "C")
    _draw_atlas(layout, s)
    _draw_create(layout, context, s)
    _draw_active(layout, context)


def draw_advanced(layout, context):
    s = props.settings(context)
    if s is None:
        return
    col = layout.column()
    sub = col.column(align=True)
    sub.enabled = not s.auto
    sub.prop(s, "n_components")
    sub.prop(s, "n_neighbors")
    if s.auto:
        col.label(text="Auto chooses components and neighbours", icon="INFO")
    col.prop(s, "n_clusters", text="Clusters (0 = auto)")
    row = col.row(align=True)
    row.prop(s, "resolution_mode", expand=True)
    sub = col.row()
    sub.enabled = s.resolution_mode == "UNIFORM"
    sub.prop(s, "resolution")


class SidebarPanel:
    """Mixed into a panel of the brdfmix tab of the 3D view's sidebar."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "brdfmix"


class _MaterialTabPanel:
    """Mixed into a panel of the Properties editor's material tab."""

    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "material"


class _Main:
    """The main brdfmix panel, the same in the sidebar and the material tab."""

    bl_label = "brdfmix"

    def draw(self, context):
        draw(self.layout, context)


class _Advanced:
    """The closed-by-default sub-panel of a main panel (bl_parent_id)."""

    bl_label = "Advanced"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        draw_advanced(self.layout, context)


class BRDFMIX_PT_main(_Main, SidebarPanel, bpy.types.Panel):
    bl_idname = "BRDFMIX_PT_main"


class BRDFMIX_PT_main_advanced(_Advanced, SidebarPanel, bpy.types.Panel):
    bl_idname = "BRDFMIX_PT_main_advanced"
    bl_parent_id = "BRDFMIX_PT_main"


class BRDFMIX_PT_material(_Main, _MaterialTabPanel, bpy.types.Panel):
    bl_idname = "BRDFMIX_PT_material"
    bl_options = {"DEFAULT_CLOSED"}


class BRDFMIX_PT_material_advanced(_Advanced, _MaterialTabPanel, bpy.types.Panel):
    bl_idname = "BRDFMIX_PT_material_advanced"
    bl_parent_id = "BRDFMIX_PT_material"


classes = (
    BRDFMIX_UL_materials,
    BRDFMIX_PT_main,
    BRDFMIX_PT_main_advanced,
    BRDFMIX_PT_material,
    BRDFMIX_PT_material_advanced,
)
