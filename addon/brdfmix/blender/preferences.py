"""The add-on's preferences: database sources, cache location and whether the native module loaded.

The class's bl_idname must equal the add-on's module name as Blender knows it ('brdfmix' for a legacy
add-on, e.g. 'bl_ext.user_default.brdfmix' for an extension), so addon.register() sets it at runtime
from the name it is given instead of hard-coding it here."""

import os
import textwrap

import bpy
from bpy.props import BoolProperty, CollectionProperty, IntProperty, StringProperty

from ..core.cache import default_cache_dir

# Filled by addon.register(): the add-on's module name and the native-module check's outcome.
state = {"addon_name": None, "native_ok": False, "native_message": "not checked yet"}


class BRDFMIX_PG_source(bpy.types.PropertyGroup):
    """One MERL or NBRDF database folder (the kind is detected from the files when opened)."""

    path: StringProperty(
        name="Folder", subtype="DIR_PATH", description="A folder of MERL .binary files or NBRDF networks"
    )
    enabled: BoolProperty(name="Use", default=True, description="Offer this database's materials")


class BRDFMIX_OT_source_add(bpy.types.Operator):
    """Add a MERL or NBRDF database folder"""

    bl_idname = "brdfmix.source_add"
    bl_label = "Add Database Folder"
    bl_options = {"REGISTER", "INTERNAL"}

    directory: StringProperty(subtype="DIR_PATH")

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        prefs = get_preferences(context)
        if prefs is None:
            self.report({"ERROR"}, "brdfmix is not enabled: enable it in Preferences > Add-ons first")
            return {"CANCELLED"}
        path = _folder(self.directory)
        if not path:
            self.report({"ERROR"}, "no folder given: pick a folder of MERL .binary files or NBRDF networks")
            return {"CANCELLED"}
        if any(_folder(s.path) == path for s in prefs.sources):
            self.report({"WARNING"}, f"{path} is already a database source")
            return {"CANCELLED"}
        item = prefs.sources.add()
        item.path = path
        prefs.active_source = len(prefs.sources) - 1
        return {"FINISHED"}


class BRDFMIX_OT_source_remove(bpy.types.Operator):
    """Remove the selected database folder (the built-in database cannot be removed)"""

    bl_idname = "brdfmix.source_remove"
    bl_label = "Remove Database Folder"
    bl_options = {"REGISTER", "INTERNAL"}

    index: IntProperty(default=-1, description="Which folder; -1 = the selected one")

    def execute(self, context):
        prefs = get_preferences(context)
        if prefs is None:
            self.report({"ERROR"}, "brdfmix is not enabled: enable it in Preferences > Add-ons first")
            return {"CANCELLED"}
        index = prefs.active_source if self.index < 0 else self.index
        if not 0 <= index < len(prefs.sources):
            self.report({"ERROR"}, f"no database folder number {index} (there are {len(prefs.sources)})")
            return {"CANCELLED"}
        prefs.sources.remove(index)
        prefs.active_source = min(index, len(prefs.sources) - 1)
        return {"FINISHED"}


class BRDFMIX_UL_sources(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "path", text="", emboss=False)


class BRDFMIX_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = "brdfmix"  # replaced by the runtime module name in addon.register()

    sources: CollectionProperty(type=BRDFMIX_PG_source)
    active_source: IntProperty(default=0)
    cache_dir: StringProperty(
        name="Cache",
        subtype="DIR_PATH",
        default=str(default_cache_dir()),
        description="Where per-material slices are cached (safe to delete; rebuilt on demand)",
    )
    preset_library: StringProperty(
        name="Preset Library",
        subtype="DIR_PATH",
        default=os.path.join(os.path.expanduser("~"), "brdfmix_presets"),
        description="Folder of your presets (Save Current Material writes here; packs are imported here)",
    )

    def draw(self, context):
        layout = self.layout
        status = layout.box()
        if state["native_ok"]:
            status.label(text=f"Native module: {state['native_message']}", icon="CHECKMARK")
        else:
            status.label(text="Native module not loaded: brdfmix's tools are disabled.", icon="ERROR")
            for line in textwrap.wrap(state["native_message"], 90):
                status.label(text=line)

        layout.label(text="Databases")
        layout.label(text="Built-in (always available)", icon="MATERIAL")
        row = layout.row()
        row.template_list("BRDFMIX_UL_sources", "", self, "sources", self, "active_source", rows=3)
        col = row.column(align=True)
        col.operator(BRDFMIX_OT_source_add.bl_idname, text="", icon="ADD")
        col.operator(BRDFMIX_OT_source_remove.bl_idname, text="", icon="REMOVE")
        layout.prop(self, "cache_dir")
        layout.prop(self, "preset_library")


def _folder(path):
    """Absolute, without the trailing separator the file browser adds ('' stays '')."""
    return os.path.normpath(bpy.path.abspath(path)) if path else ""


def get_preferences(context=None):
    """This add-on's preferences, or None when it is not enabled under its registered name."""
    context = context or bpy.context
    addon = context.preferences.addons.get(state["addon_name"] or "")
    return addon.preferences if addon is not None else None


def database_sources(prefs):
    """What to open, in order: 'builtin' first (always), then the enabled folders (absolute, unique)."""
    out = ["builtin"]
    for item in prefs.sources:
        path = _folder(item.path)
        if item.enabled and path and path not in out:
            out.append(path)
    return out


classes = (
    BRDFMIX_PG_source,
    BRDFMIX_OT_source_add,
    BRDFMIX_OT_source_remove,
    BRDFMIX_UL_sources,
    BRDFMIX_AddonPreferences,
)
