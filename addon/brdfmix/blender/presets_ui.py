"""The preset browser: panel BRDFMIX_PT_presets (3D View sidebar, tab "brdfmix") and its operators.

Thumbnails come from bpy.utils.previews (one collection, freed on unregister). The presets offered are
the shipped library (if the add-on carries one) and the user library folder of the add-on's
preferences; search filters by name, tag, category and description. The work is done by
presets_blender.py (headless); this module only draws and reports. The core is imported inside the
operators so that registering never needs the native module."""

import os
from pathlib import Path

import bpy
from bpy.props import BoolProperty, EnumProperty, PointerProperty, StringProperty

from . import preferences
from .panel import SidebarPanel

_previews = {"collection": None}
_cache = {"key": None, "presets": [], "errors": [], "items": []}


def shipped_library():
    """The library that comes with brdfmix: the package's presets/ folder when installed, else the
    source tree's presets/library."""
    here = Path(__file__).resolve().parent.parent
    for candidate in (here / "presets", here.parent.parent / "presets" / "library"):
        if candidate.is_dir():
            return str(candidate)
    return None


def user_library(context=None):
    prefs = preferences.get_preferences(context)
    path = getattr(prefs, "preset_library", "") if prefs is not None else ""
    return os.path.normpath(bpy.path.abspath(path)) if path else ""


def libraries(context=None):
    out = []
    for path in (shipped_library(), user_library(context)):
        if path and path not in out and os.path.isdir(path):
            out.append(path)
    return out


def available_presets(context=None, refresh=False):
    """[(library, Preset)] of every library, loaded once per change of folders (refresh=True reloads);
    damaged presets are skipped and listed in _cache['errors']."""
    from ..core import presets

    libs = libraries(context)
    key = tuple(libs)
    if refresh or _cache["key"] != key:
        found, errors = [], []
        for lib in libs:
            found += [(lib, p) for p in presets.list_presets(lib, errors=errors)]
        _cache.update(key=key, presets=found, errors=errors, items=[])
        if _previews["collection"] is not None:
            _previews["collection"].clear()
    return _cache["presets"]


def _icon(preset):
    pcoll = _previews["collection"]
    if pcoll is None:
        import bpy.utils.previews as previews

        pcoll = _previews["collection"] = previews.new()
    key = str(preset.path)
    if key not in pcoll:
        pcoll.load(key, str(preset.thumbnail), "IMAGE")
    return pcoll[key].icon_id


def _preset_items(self, context):
    """EnumProperty items of the presets matching the search (kept alive in _cache: Blender needs
    the strings to outlive the call)."""
    try:
        found = available_presets(context)
    except Exception as exc:  # noqa: BLE001 (a missing native module or an unreadable folder: show nothing, say why)
        _cache["errors"] = [str(exc)]
        found = []
    search = self.search.strip()
    items = []
    for k, (_, p) in enumerate(found):
        if search and not p.matches(search):
            continue
        items.append((str(p.path), p.name, f"{p.category}: {p.description} [{', '.join(p.tags)}]", _icon(p), k))
    if not items:
        items = [("", "No presets", "No preset matches (or no library folder is set)", "MATERIAL", 0)]
    _cache["items"] = items
    return items


class BRDFMIX_PG_presets(bpy.types.PropertyGroup):
    """The browser's state (window manager: not saved in .blend files)."""

    search: StringProperty(
        name="Search", description="Words of the name, tags or category", options={"TEXTEDIT_UPDATE"}
    )
    preset: EnumProperty(name="Preset", items=_preset_items)
    save_name: StringProperty(name="Name", description="Preset name (default: the material's)")
    save_category: StringProperty(name="Category", description="e.g. metals, paints, fabrics")
    save_tags: StringProperty(name="Tags", description="Comma-separated tags")
    save_description: StringProperty(name="Description")
    overwrite: BoolProperty(name="Overwrite", description="Replace a preset of the same name")

    @classmethod
    def register(cls):
        bpy.types.WindowManager.brdfmix_presets = PointerProperty(type=cls)

    @classmethod
    def unregister(cls):
        del bpy.types.WindowManager.brdfmix_presets
        if _previews["collection"] is not None:
            import bpy.utils.previews as previews

            previews.remove(_previews["collection"])
            _previews["collection"] = None
        _cache.update(key=None, presets=[], errors=[], items=[])


def _state(context):
    return context.window_manager.brdfmix_presets


def _user_library_or_report(op, context):
    """The user preset library folder, or None after telling the user where to set it."""
    library = user_library(context)
    if not library:
        op.report({"ERROR"}, "no user preset library: set one in Preferences > Add-ons > brdfmix")
    return library


def _fail(op, exc):
    """Reports exc in one line; a parameter it names is worded as the operator's or panel's field."""
    from ..core.errors import worded
    from .props import field_words

    text = worded(exc, field_words(op, BRDFMIX_PG_presets)).strip()
    op.report({"ERROR"}, text.splitlines()[0] if text else type(exc).__name__)
    return {"CANCELLED"}


def _run(op, job):
    """Runs job() for the operator op: reports the line it returns, or its failure through _fail."""
    try:
        message = job()
    except Exception as exc:  # noqa: BLE001 (_fail reports it)
        return _fail(op, exc)
    op.report({"INFO"}, message)
    return {"FINISHED"}


class _AsksForAFile:
    """Mixed into an operator that opens the file browser for its filepath before it runs."""

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}


class _PackOfTheUserLibrary(_AsksForAFile):
    """Mixed into an operator that moves a preset pack (.zip, its filepath) into or out of the user library:
    its move(context, library, path) does the job and returns the line to report."""

    filter_glob: StringProperty(default="*.zip", options={"HIDDEN"})

    def execute(self, context):
        library = _user_library_or_report(self, context)
        if not library:
            return {"CANCELLED"}
        return _run(self, lambda: self.move(context, library, bpy.path.abspath(self.filepath)))


class BRDFMIX_OT_preset_apply(bpy.types.Operator):
    """Give the selected objects a new material made from the preset (no database needed)"""

    bl_idname = "brdfmix.preset_apply"
    bl_label = "Apply to Selection"
    bl_options = {"REGISTER", "UNDO"}

    preset: StringProperty(name="Preset", description="Preset folder (default: the one picked in the browser)")

    def execute(self, context):
        from . import presets_blender

        path = self.preset or _state(context).preset
        if not path:
            self.report({"ERROR"}, "no preset picked: choose one in the brdfmix Presets panel")
            return {"CANCELLED"}
        objects = list(context.selected_objects)
        if not objects:
            self.report({"ERROR"}, "nothing selected: select the objects that get the material")
            return {"CANCELLED"}

        def apply():
            material = presets_blender.apply_preset(path, objects)
            return f"applied '{material.name}' to {len(objects)} object(s)"

        return _run(self, apply)


class BRDFMIX_OT_preset_save(bpy.types.Operator):
    """Save the active object's brdfmix material as a preset in the user library (Preferences)"""

    bl_idname = "brdfmix.preset_save"
    bl_label = "Save Current Material"
    bl_options = {"REGISTER"}

    def execute(self, context):
        from . import presets_blender

        obj = context.active_object
        material = obj.active_material if obj is not None else None
        if material is None:
            self.report({"ERROR"}, "the active object has no material: select an object with a brdfmix material")
            return {"CANCELLED"}
        library = _user_library_or_report(self, context)
        if not library:
            return {"CANCELLED"}
        s = _state(context)

        def save():
            p = presets_blender.save_preset(
                material,
                library,
                name=s.save_name.strip() or None,
                category=s.save_category.strip() or None,
                tags=s.save_tags if s.save_tags.strip() else None,
                description=s.save_description.strip() or None,
                overwrite=s.overwrite,
            )
            available_presets(context, refresh=True)
            return f"saved preset '{p.name}' to {p.path}"

        return _run(self, save)


class BRDFMIX_OT_preset_refresh(bpy.types.Operator):
    """Read the preset libraries again"""

    bl_idname = "brdfmix.preset_refresh"
    bl_label = "Refresh Presets"
    bl_options = {"REGISTER", "INTERNAL"}

    def execute(self, context):
        def refresh():
            found = available_presets(context, refresh=True)
            return f"{len(found)} presets" + (
                f", {len(_cache['errors'])} damaged (skipped)" if _cache["errors"] else ""
            )

        return _run(self, refresh)


class BRDFMIX_OT_preset_import(_PackOfTheUserLibrary, bpy.types.Operator):
    """Import a preset pack (.zip) into the user library; a damaged or foreign pack changes nothing"""

    bl_idname = "brdfmix.preset_import"
    bl_label = "Import Pack"
    bl_options = {"REGISTER"}

    filepath: StringProperty(subtype="FILE_PATH")
    overwrite: BoolProperty(name="Overwrite", description="Replace presets of the same name")

    def move(self, context, library, path):
        from ..core import presets

        got = presets.import_pack(path, library, overwrite=self.overwrite)
        available_presets(context, refresh=True)
        return f"imported {len(got)} presets into {library}"


class BRDFMIX_OT_preset_export(_PackOfTheUserLibrary, bpy.types.Operator):
    """Write the user library as a preset pack (.zip)"""

    bl_idname = "brdfmix.preset_export"
    bl_label = "Export Pack"
    bl_options = {"REGISTER"}

    filepath: StringProperty(subtype="FILE_PATH", default="brdfmix_presets.zip")
    overwrite: BoolProperty(name="Overwrite", description="Replace the file if it exists")

    def move(self, context, library, path):
        from ..core import presets

        return f"wrote {presets.export_pack(library, path, overwrite=self.overwrite)}"


class BRDFMIX_OT_preset_asset_library(_AsksForAFile, bpy.types.Operator):
    """Write the presets as an Asset Browser library (.blend with material assets, previews, catalogs)"""

    bl_idname = "brdfmix.preset_asset_library"
    bl_label = "Write Asset Library"
    bl_options = {"REGISTER"}

    filepath: StringProperty(subtype="FILE_PATH", default="brdfmix_presets.blend")
    filter_glob: StringProperty(default="*.blend", options={"HIDDEN"})
    source: EnumProperty(
        name="Presets",
        items=[
            ("USER", "User Library", "The user library of the preferences"),
            ("SHIPPED", "Shipped Library", "The presets that come with brdfmix"),
        ],
    )
    register_library: BoolProperty(
        name="Register in Preferences",
        default=True,
        description="Add the folder to Preferences > File Paths > Asset Libraries",
    )
    overwrite: BoolProperty(name="Overwrite", default=True)

    def execute(self, context):
        from . import presets_blender

        library = user_library(context) if self.source == "USER" else shipped_library()
        if not library:
            self.report({"ERROR"}, "that preset library is not available (set the user library in the preferences)")
            return {"CANCELLED"}

        def write():
            out = presets_blender.write_asset_library(
                library, bpy.path.abspath(self.filepath), register=self.register_library, overwrite=self.overwrite
            )
            return f"wrote {len(out['assets'])} material assets to {out['blend']}"

        return _run(self, write)


class BRDFMIX_PT_presets(SidebarPanel, bpy.types.Panel):
    bl_idname = "BRDFMIX_PT_presets"
    bl_label = "Presets"

    def draw(self, context):
        layout = self.layout
        s = _state(context)
        row = layout.row(align=True)
        row.prop(s, "search", text="", icon="VIEWZOOM")
        row.operator(BRDFMIX_OT_preset_refresh.bl_idname, text="", icon="FILE_REFRESH")
        layout.template_icon_view(s, "preset", show_labels=True, scale=6.0, scale_popup=4.0)
        picked = next((p for _, p in _cache["presets"] if str(p.path) == s.preset), None)
        if picked is not None:
            col = layout.column(align=True)
            col.label(text=f"{picked.name} ({picked.category})")
            if picked.tags:
                col.label(text=", ".join(picked.tags), icon="BOOKMARKS")
            if picked.meta["recipe"] is None:
                col.label(text="No recipe: renders, cannot be re-derived", icon="INFO")
        layout.operator(BRDFMIX_OT_preset_apply.bl_idname, icon="MATERIAL")
        for message in _cache["errors"][:3]:
            layout.label(text=message[:90], icon="ERROR")

        box = layout.box()
        box.label(text="Save Current Material", icon="FILE_NEW")
        box.prop(s, "save_name")
        box.prop(s, "save_category")
        box.prop(s, "save_tags")
        box.prop(s, "save_description")
        box.prop(s, "overwrite")
        box.operator(BRDFMIX_OT_preset_save.bl_idname, text="Save as Preset")
        if not user_library(context):
            box.label(text="Set a user library in the add-on preferences", icon="INFO")

        row = layout.row(align=True)
        row.operator(BRDFMIX_OT_preset_import.bl_idname, icon="IMPORT")
        row.operator(BRDFMIX_OT_preset_export.bl_idname, icon="EXPORT")
        layout.operator(BRDFMIX_OT_preset_asset_library.bl_idname, icon="ASSET_MANAGER")


classes = (
    BRDFMIX_PG_presets,
    BRDFMIX_OT_preset_apply,
    BRDFMIX_OT_preset_save,
    BRDFMIX_OT_preset_refresh,
    BRDFMIX_OT_preset_import,
    BRDFMIX_OT_preset_export,
    BRDFMIX_OT_preset_asset_library,
    BRDFMIX_PT_presets,
)
