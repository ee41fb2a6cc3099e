"""brdfmix: new, realistic materials from databases of measured BRDFs.

Plain-Python API (no Blender needed)::

    import brdfmix
    db = brdfmix.open_database("builtin")          # or a MERL / NBRDF folder
    values, valid = db.table(db.names[0])          # (3, 90, 90, 180) float32, (90, 90, 180) uint8
    base = db.slices("native")                     # SliceBase: X (N, 24300), names, ...
    atlas = brdfmix.Atlas(method="mds", auto=True).fit(db)
    values, valid, info = atlas.create("gold-polished", "red-plastic-glossy", t=0.3)

The same package is the Blender add-on (bl_info, register, unregister). The API names are imported on
first use, so `import brdfmix` (and enabling the add-on) works even when the native module is missing
or built for another Python: the add-on then explains why in its preferences instead of failing.
"""

import importlib

# bl_info["version"] is brdfmix's one version source. Blender reads bl_info without importing the module
# (ast.literal_eval), so it stays a literal; __version__ below, the wheel's metadata (pyproject.toml's
# regex provider), CMake's project version (hence _native.__version__) and the extension manifest
# (tools/build_addon.py, from the wheel) all derive from it. addon/tests/test_version.py checks them.
bl_info = {
    "name": "brdfmix",
    "author": "brdfmix contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Edit > Preferences > Add-ons > brdfmix",
    "description": "New realistic materials from databases of measured BRDFs (MERL and kin)",
    "category": "Material",
}

_API = {
    "BrdfmixError": ".core.errors",
    "BrdfmixIOError": ".core.errors",
    "Cancelled": ".core.errors",
    "FormatError": ".core.errors",
    "GeometryError": ".core.errors",
    "InvalidArgument": ".core.errors",
    "Database": ".core.database",
    "SliceBase": ".core.database",
    "open_database": ".core.database",
    "parse_resolution": ".core.database",
    "Atlas": ".core.atlas",
}

__all__ = [
    "BrdfmixError",
    "BrdfmixIOError",
    "Cancelled",
    "FormatError",
    "GeometryError",
    "InvalidArgument",
    "Atlas",
    "Database",
    "SliceBase",
    "open_database",
    "parse_resolution",
]
__version__ = ".".join(str(part) for part in bl_info["version"])


def __getattr__(name):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'brdfmix' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_API))


def register(addon_name=None):
    """Blender entry point. `addon_name` is the add-on's module name as Blender knows it: this package's
    name for a legacy add-on (the default), the extension's `__package__` (e.g.
    'bl_ext.user_default.brdfmix') when the thin extension wrapper calls it."""
    from .blender import addon

    addon.register(addon_name or __name__)


def unregister():
    from .blender import addon

    addon.unregister()
