"""The panel's operators: thin wrappers over api.py that report every error with what to do.

Build Atlas runs its build in a worker thread (tasks.AtlasBuildTask); the modal operator polls it on
a window-manager timer, shows the progress bar and status text, and cancels on Esc. `execute`
(scripts, background mode) builds synchronously. Create Material / Create Sequence prepare a
creation space that is not cached yet the same way (tasks.CreationSpaceTask)."""

import os

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from ..core import panel_model
from ..core.jobs import FINISHED, RUNNING
from . import props
from .tasks import AtlasBuildTask, CreationSpaceTask, describe, publish_atlas

WHICH_ITEMS = [
    ("A", "A", "Interest point A (t = 0)"),
    ("B", "B", "Interest point B (t = 1)"),
    ("C", "C", "Interest point C (the triangle A, B, C of Create Material)"),
]


def _api():
    from . import api

    return api


def open_database_or_report(report, source, cache_dir):
    try:
        return props.runtime.database(source, cache_dir)
    except Exception as exc:  # noqa: BLE001 (reported)
        report(
            {"ERROR"},
            f"cannot open database '{source}': {describe(exc)} "
            f"(the folders are listed in Preferences > Add-ons > brdfmix)",
        )
        return None


# --------------------------------------------------------------------------------------------------
# Build Atlas
# --------------------------------------------------------------------------------------------------
def _prepare_build(op, context):
    s = props.settings(context)
    source = op.source or props.current_source(s)
    build = props.runtime.build
    if build is not None and not build.job.poll().done:
        op.report({"WARNING"}, "an atlas is already being built; wait for it or press Esc to cancel it")
        return None
    cache = props.cache_dir(context)
    if open_database_or_report(op.report, source, cache) is None:
        return None
    return AtlasBuildTask(source, props.atlas_params(s), cache, context.scene.name)


class BRDFMIX_OT_build_atlas(bpy.types.Operator):
    """Cluster the database and build its reduced space (runs in the background; Esc cancels)"""

    bl_idname = "brdfmix.build_atlas"
    bl_label = "Build Atlas"
    bl_options = {"REGISTER"}  # no UNDO: the atlas lives in the session, not in the .blend

    source: StringProperty(
        name="Database",
        default="",
        options={"SKIP_SAVE"},
        description="Database source ('builtin' or a folder); empty = the panel's selection",
    )

    _timer = None

    def execute(self, context):
        """Synchronous build (scripts, background mode)."""
        task = _prepare_build(self, context)
        if task is None:
            return {"CANCELLED"}
        try:
            atlas = _api().build_atlas(props.runtime.database(task.source, task.cache_dir), **task.params)
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"atlas build failed: {describe(exc)}")
            return {"CANCELLED"}
        publish_atlas(task.source, atlas, task.scene_name, task.cache_dir)
        self.report({"INFO"}, f"atlas of '{props.source_label(task.source)}': {panel_model.atlas_summary(atlas)}")
        return {"FINISHED"}

    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        task = _prepare_build(self, context)
        if task is None:
            return {"CANCELLED"}
        task.start(context)
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        task = props.runtime.build
        if task is None:  # the add-on was disabled meanwhile
            self._finish(context)
            return {"CANCELLED"}
        if event.type == "ESC" and event.value == "PRESS":
            task.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}  # the UI stays usable while the worker runs
        result = task.tick(context, self.report)
        if "RUNNING_MODAL" not in result:
            self._finish(context)
        return result

    def _finish(self, context):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None


class BRDFMIX_OT_cancel_build(bpy.types.Operator):
    """Stop the atlas build that is running (nothing changes)"""

    bl_idname = "brdfmix.cancel_build"
    bl_label = "Cancel Build"
    bl_options = {"REGISTER", "INTERNAL"}

    def execute(self, context):
        build = props.runtime.build
        if build is None or build.job.poll().done:
            self.report({"WARNING"}, "no atlas build is running")
            return {"CANCELLED"}
        build.cancel()
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------------
# Database list and interest points
# --------------------------------------------------------------------------------------------------
class BRDFMIX_OT_open_database(bpy.types.Operator):
    """List the database's materials (and render their thumbnails in the background)"""

    bl_idname = "brdfmix.open_database"
    bl_label = "Open Database"
    bl_options = {"REGISTER"}

    source: StringProperty(
        name="Database", default="", options={"SKIP_SAVE"}, description="Database source; empty = the panel's selection"
    )

    def execute(self, context):
        s = props.settings(context)
        source = self.source or props.current_source(s)
        cache = props.cache_dir(context)
        if open_database_or_report(self.report, source, cache) is None:
            return {"CANCELLED"}
        props.fill_material_list(s, source, cache)
        self.report({"INFO"}, f"{len(s.materials)} materials in '{props.source_label(source)}'")
        return {"FINISHED"}


class BRDFMIX_OT_interest_add(bpy.types.Operator):
    """Add a material to an interest point (default: the material selected in the list)"""

    bl_idname = "brdfmix.interest_add"
    bl_label = "Add to Interest Point"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    which: EnumProperty(name="Interest point", items=WHICH_ITEMS)
    material: StringProperty(name="Material", default="", options={"SKIP_SAVE"})

    def execute(self, context):
        s = props.settings(context)
        name = self.material
        if not name:
            if not 0 <= s.material_index < len(s.materials):
                self.report({"ERROR"}, "no material selected: pick one in the list first")
                return {"CANCELLED"}
            name = s.materials[s.material_index].name
        entries = props.interest_collection(s, self.which)
        if any(e.material == name for e in entries):
            self.report({"WARNING"}, f"'{name}' is already in {self.which}; change its weight instead")
            return {"CANCELLED"}
        entry = entries.add()
        entry.material, entry.weight = name, 1.0
        return {"FINISHED"}


class BRDFMIX_OT_interest_remove(bpy.types.Operator):
    """Remove a material from an interest point"""

    bl_idname = "brdfmix.interest_remove"
    bl_label = "Remove from Interest Point"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    which: EnumProperty(name="Interest point", items=WHICH_ITEMS)
    index: IntProperty(name="Entry", default=0)

    def execute(self, context):
        s = props.settings(context)
        entries = props.interest_collection(s, self.which)
        if not 0 <= self.index < len(entries):
            self.report({"ERROR"}, f"interest point {self.which} has no entry {self.index + 1} (it has {len(entries)})")
            return {"CANCELLED"}
        entries.remove(self.index)
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------------
# Materials
# --------------------------------------------------------------------------------------------------
def _atlas_or_report(op, context):
    s = props.settings(context)
    source = props.current_source(s)
    atlas = props.runtime.atlas(source)
    if atlas is None:
        op.report({"ERROR"}, f"no atlas of '{props.source_label(source)}' yet: press Build Atlas first")
    return s, atlas


def _interest_points_or_report(op, s, triangle=False):
    try:
        points = (props.interest(s, "A"), props.interest(s, "B"))
        if triangle and len(s.interest_c):
            points += (props.interest(s, "C"),)
        return points
    except panel_model.InterestError as exc:
        op.report({"ERROR"}, str(exc))
        return None


def _atlas_and_interest_points_or_report(op, context, triangle=False):
    """(settings, atlas, (A, B)) for the operators that create between A and B, (A, B, C) with
    `triangle` when C has materials; points is None (and the reason reported) when there is no atlas
    or an interest point is unusable."""
    s, atlas = _atlas_or_report(op, context)
    points = _interest_points_or_report(op, s, triangle) if atlas is not None else None
    return s, atlas, points


def assign_to_active_object(context, material):
    """Puts `material` in the active object's active slot (adds a slot when it has none)."""
    obj = getattr(context, "object", None)
    if obj is None or obj.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"} or obj.data is None:
        return None
    if not obj.material_slots:
        obj.data.materials.append(material)
    else:
        obj.material_slots[obj.active_material_index].material = material
    return obj


class _CreatesBetweenInterestPoints:
    """invoke() for the operators that create materials between A and B: when the creation space is
    not cached yet it is prepared by a CreationSpaceTask while the UI stays usable (a modal operator
    polled by a timer), then execute() runs. Scripts and background mode call execute() directly."""

    _timer = None
    _task = None
    triangle = False  # Create Material: the triangle A, B, C when C has materials

    def invoke(self, context, event):
        _, atlas, points = _atlas_and_interest_points_or_report(self, context, self.triangle)
        if points is None:
            return {"CANCELLED"}
        try:
            cached = atlas.has_points_space(points)
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report(
                {"ERROR"},
                f"could not use interest points {'A, B and C' if len(points) > 2 else 'A and B'}: {describe(exc)}",
            )
            return {"CANCELLED"}
        if cached or context.window is None:
            return self.execute(context)
        running = props.runtime.space_task
        if running is not None and not running.job.poll().done:
            self.report({"WARNING"}, "a creation space is being prepared; wait for it or press Esc to cancel it")
            return {"CANCELLED"}
        self._task = CreationSpaceTask(atlas, *points).start(context)
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._task.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        state = self._task.tick(context, self.report)
        if state == RUNNING:
            return {"RUNNING_MODAL"}
        context.window_manager.event_timer_remove(self._timer)
        self._timer = None
        return self.execute(context) if state == FINISHED else {"CANCELLED"}


class BRDFMIX_OT_create_material(_CreatesBetweenInterestPoints, bpy.types.Operator):
    """Create the material at t between interest points A and B, or in the triangle A, B, C when C has
    materials (assigned to the active object)"""

    bl_idname = "brdfmix.create_material"
    bl_label = "Create Material"
    bl_options = {"REGISTER", "UNDO"}
    triangle = True

    def execute(self, context):
        s, atlas, points = _atlas_and_interest_points_or_report(self, context, triangle=True)
        if points is None:
            return {"CANCELLED"}
        try:
            if len(points) == 3:
                weights = panel_model.triangle_weights(s.weight_a, s.weight_b)
                name = s.material_name.strip() or panel_model.points_name(points, weights)
                material = _api().create_material(
                    atlas, points=list(points), weights=list(weights), name=name, **props.fresnel_options(s)
                )
            else:
                name = s.material_name.strip() or panel_model.material_name(points[0], points[1], s.t)
                material = _api().create_material(
                    atlas, points[0], points[1], s.t, name=name, route=s.route, **props.fresnel_options(s)
                )
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"could not create the material: {describe(exc)}")
            return {"CANCELLED"}
        obj = assign_to_active_object(context, material)
        info = _api().material_info(material)
        where = f", assigned to '{obj.name}'" if obj is not None else ""
        fresnel = f"; {panel_model.fresnel_text(info['model'])}" if "fresnel_choice" in info["model"] else ""
        self.report(
            {"INFO"},
            f"created '{material.name}' (fit error {panel_model.fit_error_text(info['fit_error'])}{fresnel}){where}",
        )
        return {"FINISHED"}


def _active_material_with_recipe(op, context):
    """(material, material_info) of the active brdfmix material with a recipe, or (material, None)
    after reporting that there is none."""
    material = props.active_brdfmix_material(context)
    info = _api().material_info(material) if material is not None else None
    if info is None or info["recipe"] is None:
        op.report({"ERROR"}, "the active material is not a brdfmix material with a recipe")
        return material, None
    return material, info


class BRDFMIX_OT_take_t(bpy.types.Operator):
    """Set the t slider (or the triangle's weights) to the active brdfmix material's (so dragging
    continues from there)"""

    bl_idname = "brdfmix.take_t"
    bl_label = "Take t from Material"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    def execute(self, context):
        material, info = _active_material_with_recipe(self, context)
        if info is None:
            return {"CANCELLED"}
        s = props.settings(context)
        props.runtime.quiet_t = True
        try:
            if info["t"] is not None:
                s.t = info["t"]
            elif len(info["point_weights"]) == 3:
                s.weight_a, s.weight_b = info["point_weights"][:2]
        finally:
            props.runtime.quiet_t = False
        return {"FINISHED"}


class BRDFMIX_OT_check_fresnel(bpy.types.Operator):
    """Run the Fresnel render check again at the active material's current blend (the panel's IOR):
    it keeps the Fresnel terms only if they bring the material closer to its measurement there"""

    bl_idname = "brdfmix.check_fresnel"
    bl_label = "Check Fresnel Here"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    def execute(self, context):
        material, info = _active_material_with_recipe(self, context)
        if info is None:
            return {"CANCELLED"}
        atlas = props.runtime.matching_atlas(info["recipe"])
        if atlas is None:
            self.report(
                {"ERROR"}, f"the atlas of '{material.name}' is not in this session yet: move t once, then check"
            )
            return {"CANCELLED"}
        try:
            _api().set_material_fresnel(material, props.settings(context).fresnel_ior, atlas=atlas, check=True)
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"could not check the Fresnel terms: {describe(exc)}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"'{material.name}': {panel_model.fresnel_text(_api().material_info(material)['model'])}")
        return {"FINISHED"}


class BRDFMIX_OT_create_sequence(_CreatesBetweenInterestPoints, bpy.types.Operator):
    """Create evenly spaced materials from A (t = 0) to B (t = 1), optionally on a row of spheres"""

    bl_idname = "brdfmix.create_sequence"
    bl_label = "Create Sequence"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s, atlas, points = _atlas_and_interest_points_or_report(self, context)
        if points is None:
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 100)  # the cursor shows the fits' progress (a checked step takes ~2 s)
        try:
            materials = _api().create_sequence(
                atlas,
                points[0],
                points[1],
                steps=s.steps,
                name=s.sequence_name.strip() or "transition",
                spheres=s.spheres,
                route=s.route,
                progress=lambda fraction, _status: wm.progress_update(int(round(100 * fraction))),
                **props.fresnel_options(s),
            )
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"could not create the sequence: {describe(exc)}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        extra = " and a row of spheres" if s.spheres else ""
        self.report(
            {"INFO"}, f"created {len(materials)} materials '{materials[0].name}' .. '{materials[-1].name}'{extra}"
        )
        return {"FINISHED"}


class _ExportsActiveMaterial(ExportHelper):
    """Shared by the export operators: the active brdfmix material, a file browser that proposes
    MATERIAL.ext beside the .blend, and the checks before writing (reported, never raised)."""

    overwrite: BoolProperty(
        name="Overwrite",
        default=False,
        description="Replace the files if they exist (otherwise existing files are kept)",
    )

    @classmethod
    def poll(cls, context):
        return props.active_brdfmix_material(context) is not None

    def invoke(self, context, event):
        material = props.active_brdfmix_material(context)
        if material is not None and not self.filepath:
            safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in material.name)
            folder = os.path.dirname(bpy.data.filepath) or os.path.expanduser("~")
            self.filepath = os.path.join(folder, safe + self.filename_ext)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def _material_and_path(self, context):
        """(material, path with the extension) or (None, None) after reporting why not."""
        material = props.active_brdfmix_material(context)
        if material is None:
            self.report(
                {"ERROR"},
                "the active object's material is not a brdfmix material: select one made with Create Material",
            )
            return None, None
        path = bpy.path.abspath(self.filepath)
        if not path.lower().endswith(self.filename_ext):
            path += self.filename_ext
        return material, path

    def _refuse_existing(self, paths):
        """True (after reporting) when one of `paths` exists and Overwrite is off."""
        existing = [p for p in paths if p is not None and os.path.exists(p)]
        if existing and not self.overwrite:
            self.report(
                {"ERROR"},
                f"'{existing[0]}' exists: tick Overwrite in the file browser's options or choose another name",
            )
            return True
        return False


class BRDFMIX_OT_export_binary(_ExportsActiveMaterial, bpy.types.Operator):
    """Write the active brdfmix material's full measured table as a MERL .binary file"""

    bl_idname = "brdfmix.export_binary"
    bl_label = "Export .binary"
    bl_options = {"REGISTER"}

    filename_ext = ".binary"
    filter_glob: StringProperty(default="*.binary", options={"HIDDEN"})

    def execute(self, context):
        material, path = self._material_and_path(context)
        if material is None or self._refuse_existing([path]):
            return {"CANCELLED"}
        try:
            _api().export_binary(material, path, overwrite=self.overwrite)
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"could not export '{material.name}': {describe(exc)}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote '{path}'")
        return {"FINISHED"}


class BRDFMIX_OT_export_mtlx(_ExportsActiveMaterial, bpy.types.Operator):
    """Write the active brdfmix material as a MaterialX 1.39 document (its lookup texture beside it) and
    optionally a USD stage that binds it to a sphere, for Houdini/Karma, Omniverse, Maya"""

    bl_idname = "brdfmix.export_mtlx"
    bl_label = "Export MaterialX"
    bl_options = {"REGISTER"}

    filename_ext = ".mtlx"
    filter_glob: StringProperty(default="*.mtlx", options={"HIDDEN"})
    write_usd: BoolProperty(
        name="USD stage",
        default=True,
        description="Also write NAME.usda: a sphere bound to a material referencing the .mtlx",
    )

    def execute(self, context):
        from ..core.mtlx import output_paths

        material, path = self._material_and_path(context)
        if material is None:
            return {"CANCELLED"}
        usd = os.path.splitext(path)[0] + ".usda" if self.write_usd else None
        if self._refuse_existing(output_paths(path, usd)):
            return {"CANCELLED"}
        try:
            out = _api().export_materialx(material, path, usd_path=usd, overwrite=self.overwrite)
        except Exception as exc:  # noqa: BLE001 (reported)
            self.report({"ERROR"}, f"could not export '{material.name}' as MaterialX: {describe(exc)}")
            return {"CANCELLED"}
        extra = f" and '{out['usd']}'" if out["usd"] else ""
        self.report({"INFO"}, f"wrote '{out['mtlx']}' (LUT '{os.path.basename(out['lut'])}' beside it){extra}")
        return {"FINISHED"}


classes = (
    BRDFMIX_OT_build_atlas,
    BRDFMIX_OT_cancel_build,
    BRDFMIX_OT_open_database,
    BRDFMIX_OT_interest_add,
    BRDFMIX_OT_interest_remove,
    BRDFMIX_OT_create_material,
    BRDFMIX_OT_take_t,
    BRDFMIX_OT_check_fresnel,
    BRDFMIX_OT_create_sequence,
    BRDFMIX_OT_export_binary,
    BRDFMIX_OT_export_mtlx,
)
