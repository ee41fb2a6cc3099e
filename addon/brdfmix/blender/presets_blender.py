"""Presets inside Blender, headless (no UI; presets_ui.py draws and calls these; scripts under
`blender --background` call them directly):

    from brdfmix.blender import presets_blender as pb
    mat = pb.apply_preset("presets/library/polished-gold", objects=bpy.context.selected_objects)
    pb.save_preset(mat, "~/brdfmix_presets", name="My Gold", category="metals", tags=["gold"])
    pb.write_asset_library("presets/library", "/tmp/assets/brdfmix_presets.blend", register=True)

or from a shell (the library's presets become material assets with previews and catalogs):

    blender -b --factory-startup --python-expr "from brdfmix.blender import presets_blender as pb; \\
        pb.write_asset_library('presets/library', '/tmp/assets/brdfmix_presets.blend')"

Applying needs no database: the preset's baked LUT becomes the material (api.material_from_model),
with the preset's recipe so that, when its database is present, the material is live (set_material_t).
The bake is the one of this Blender's Smith masking (separable up to 3.5, height-correlated from 3.6).

A material made from a preset also carries material["brdfmix_preset"] (JSON: name, category, tags,
description, the bake's sidecar, the thumbnail and a digest of its LUT pixels), so saving it again as
a preset gives the same files while it is unchanged."""

import base64
import hashlib
import json
import os
import uuid
from pathlib import Path

import bpy
import numpy as np

from ..core import atomic, bridge, presets
from ..core.errors import KNOB, InvalidArgument, argument_error
from . import api, compat

PRESET_KEY = "brdfmix_preset"
CATALOG_ROOT = "brdfmix"
CATALOG_FILE = "blender_assets.cats.txt"
_CATALOG_NAMESPACE = uuid.UUID("5b0f6f5e-8d1c-4c9a-9f3e-6f1d2a7b9c41")  # fixed: same category, same UUID


def smith_g():
    """The Smith masking of this Blender's GGX (the bake a preset applies)."""
    return bridge.smith_for_blender(compat.blender_version())


def _preset(preset):
    return preset if isinstance(preset, presets.Preset) else presets.load_preset(os.path.expanduser(os.fspath(preset)))


def _lut_digest(material):
    image = bpy.data.images.get(material.get(api.LUT_KEY) or "")
    if image is None:
        return None
    px = np.empty(image.size[0] * image.size[1] * image.channels, dtype=np.float32)
    image.pixels.foreach_get(px)
    return hashlib.sha256(px.tobytes()).hexdigest(), px.reshape(image.size[1], image.size[0], image.channels)


def material_from_preset(preset, name=None):
    """A new brdfmix material from a preset (a Preset or its folder). The preset is validated first:
    a damaged one raises FormatError and nothing is created. -> bpy.types.Material"""
    p = _preset(preset)
    smith = smith_g()
    model = p.model(smith)
    sidecar = p.sidecar(smith)
    model["weights"] = p.meta["weights"]
    model["simplex"] = p.meta["simplex"]
    model["distribution"] = sidecar.get("distribution", "GGX")
    material = api.material_from_model(model, name or p.name, recipe=p.meta["recipe"])
    try:
        digest, _ = _lut_digest(material)
        material[PRESET_KEY] = json.dumps(
            {
                "name": p.name,
                "category": p.category,
                "tags": p.tags,
                "description": p.description,
                "fit": p.meta["fit"],
                "smith_g": sidecar["smith_g"],
                "sidecar": sidecar,
                "lut_sha256": digest,
                "thumbnail_png": base64.b64encode(p.thumbnail.read_bytes()).decode(),
            }
        )
    except BaseException:
        api._remove_material(material)
        raise
    return material


def _assignable(obj):
    return obj is not None and getattr(obj, "data", None) is not None and hasattr(obj.data, "materials")


def assign_material(material, objects):
    """Puts `material` in each object's active material slot (a first slot is added when there is
    none); objects that cannot hold materials (empties, cameras, lights) are skipped. -> objects used"""
    used = []
    for obj in objects:
        if not _assignable(obj):
            continue
        if len(obj.material_slots) == 0:
            obj.data.materials.append(material)
        else:
            obj.material_slots[obj.active_material_index].material = material
        used.append(obj)
    return used


def apply_preset(preset, objects=None, name=None):
    """Applies a preset to `objects` (default: the selected objects): one new material, assigned to
    each object's active slot. Validates the preset before touching anything. -> bpy.types.Material"""
    p = _preset(preset)
    if objects is None:
        objects = list(getattr(bpy.context, "selected_objects", None) or [])
    objects = list(objects)
    if objects and not any(_assignable(o) for o in objects):
        raise InvalidArgument("none of the selected objects can hold a material (select a mesh, curve or text)")
    material = material_from_preset(p, name=name)
    assign_material(material, objects)
    return material


def preset_info(material):
    """The preset metadata a material carries (dict), or None."""
    raw = material.get(PRESET_KEY) if material is not None else None
    if raw is None:
        return None
    try:
        data = json.loads(raw)
    except (TypeError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _model_of(material, info):
    """The full model of a material for baking: exactly the preset's (LUT pixels + its sidecar) while
    the LUT is unchanged, else the material's current LUT with its record."""
    meta = preset_info(material)
    record = info["model"]
    got = _lut_digest(material)
    if (
        meta
        and got is not None
        and got[0] == meta.get("lut_sha256")
        and meta["sidecar"]["alphas"] == record["alphas"]
        and meta["sidecar"]["smith_g"] == record["smith_g"]
    ):
        return presets.model_from_lut(got[1], meta["sidecar"]), meta, base64.b64decode(meta["thumbnail_png"])
    model = api.material_model(material)
    model["error"] = record.get("fit_error") or 0.0
    return model, meta, None


def save_preset(material, library, name=None, category=None, tags=None, description=None, overwrite=False):
    """Writes a brdfmix material as a preset into folder `library` (e.g. the user library of the
    add-on's preferences). name/category/tags/description default to the preset the material came
    from (if any), else the material's name and empty fields. Only this Blender's bake is written
    (the other Smith masking needs the database: `brdfmix presets build`). -> presets.Preset"""
    if not isinstance(material, bpy.types.Material):
        raise InvalidArgument(f"expected a material, got {type(material).__name__}")
    info = api.material_info(material)
    if info is None:
        raise InvalidArgument(
            f"material '{material.name}' is not a brdfmix material; only brdfmix materials can be saved as presets"
        )
    if not library:
        raise InvalidArgument("no preset library folder: set one in the brdfmix add-on preferences")
    model, meta, thumbnail = _model_of(material, info)
    meta = meta or {}
    record = info["model"]
    fit = {"n_lobes": len(record["alphas"]), "n_bins": int(record["n_bins"])}
    simplex = record["simplex"][0] if record["simplex"] else None
    return presets.write_preset(
        os.path.expanduser(os.fspath(library)),
        name or meta.get("name") or material.name,
        {record["smith_g"]: model},
        recipe=info["recipe"],
        category=meta.get("category", "") if category is None else category,
        tags=meta.get("tags", []) if tags is None else tags,
        description=meta.get("description", "") if description is None else description,
        weights=record["weights"],
        simplex=simplex,
        fit=meta.get("fit", fit),
        thumbnail=thumbnail,
        overwrite=overwrite,
    )


# --------------------------------------------------------------------------------------------------
# Asset Browser
# --------------------------------------------------------------------------------------------------
def catalog_path(category):
    """Catalog of a category: 'metallic paints' -> 'brdfmix/Metallic Paints' (no category: 'brdfmix')."""
    words = " ".join(w[:1].upper() + w[1:] for w in str(category).replace("/", " ").split())
    return f"{CATALOG_ROOT}/{words}" if words else CATALOG_ROOT


def catalog_uuid(path):
    """A fixed UUID per catalog path (uuid5), so rewriting a library keeps its catalogs."""
    return str(uuid.uuid5(_CATALOG_NAMESPACE, path))


def read_catalogs(folder):
    """{uuid: (path, simple name)} of folder/blender_assets.cats.txt ({} if absent)."""
    out = {}
    f = Path(folder) / CATALOG_FILE
    if not f.is_file():
        return out
    for line in f.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if not line or line.startswith("#") or line.startswith("VERSION"):
            continue
        parts = line.split(":", 2)
        if len(parts) == 3:
            out[parts[0]] = (parts[1], parts[2])
    return out


def _write_catalogs(folder, paths):
    """Adds our catalogs to folder's catalog file, keeping everyone else's lines. Atomic."""
    cats = read_catalogs(folder)
    for path in paths:
        cats[catalog_uuid(path)] = (path, path.replace("/", "-"))
    lines = [
        "# This is an Asset Catalog Definition file for Blender.",
        "#",
        "# Empty lines and lines starting with `#` will be ignored.",
        "# The first non-ignored line should be the version indicator.",
        '# Other lines are of the format "UUID:catalog/path/for/assets:simple catalog name"',
        "",
        "VERSION 1",
        "",
    ]
    lines += [f"{u}:{p}:{s}" for u, (p, s) in sorted(cats.items(), key=lambda kv: kv[1][0])]
    atomic.write_text(Path(folder) / CATALOG_FILE, "\n".join(lines) + "\n")


def _set_preview(material, png):
    """The material's preview from our thumbnail (background Blender cannot render previews)."""
    rgba = presets.read_thumbnail(png)
    h, w = rgba.shape[:2]
    compat.set_preview_pixels(material, w, h, np.ascontiguousarray(rgba[::-1]).reshape(-1))  # bottom row first


def write_asset_library(library, blend_path, register=False, library_name="brdfmix presets", overwrite=False):
    """Writes an Asset Browser library from a preset folder: blend_path (a .blend with one material
    asset per preset: LUT packed, preview = the preset's thumbnail, tags, description, catalog by
    category) and blender_assets.cats.txt next to it. Every preset is validated first; the current
    file is left as it was. register=True also adds the .blend's folder to Preferences > File Paths >
    Asset Libraries as `library_name` (saved with the preferences only if the user saves them).
    -> {"blend": path, "catalogs": {uuid: path}, "assets": [names]}"""
    blend_path = Path(os.path.expanduser(os.fspath(blend_path))).absolute()
    if blend_path.suffix != ".blend":
        raise InvalidArgument(f"'{blend_path}' must end in .blend")
    if blend_path.exists() and not overwrite:
        raise argument_error(f"'{blend_path}' exists; choose another name or pass {KNOB}", "overwrite", "True")
    found = presets.list_presets(os.path.expanduser(os.fspath(library)))  # raises on any damaged preset
    if not found:
        raise InvalidArgument(f"no presets in '{library}'")
    before = {kind: set(getattr(bpy.data, kind)) for kind in ("materials", "node_groups", "images")}
    made, paths = [], set()
    try:
        for p in found:
            material = material_from_preset(p)
            made.append(material)
            material.asset_mark()
            data = material.asset_data
            data.description = p.description
            data.author = "brdfmix"
            for tag in p.tags:
                data.tags.new(tag, skip_if_exists=True)
            path = catalog_path(p.category)
            paths.add(path)
            data.catalog_id = catalog_uuid(path)
            _set_preview(material, p.thumbnail)
        blend_path.parent.mkdir(parents=True, exist_ok=True)
        with atomic.atomic_path(blend_path, suffix=".tmp.blend") as tmp:
            bpy.data.libraries.write(str(tmp), set(made), fake_user=True, compress=False)
        _write_catalogs(blend_path.parent, sorted(paths))
    finally:
        for kind in ("materials", "node_groups", "images"):
            coll = getattr(bpy.data, kind)
            for block in [b for b in coll if b not in before[kind]]:
                coll.remove(block)
    if register:
        compat.register_asset_library(library_name, str(blend_path.parent))
    return {
        "blend": str(blend_path),
        "assets": [p.name for p in found],
        "catalogs": {catalog_uuid(c): c for c in sorted(paths)},
    }


def main(argv=None):
    """The headless command (presets/write_asset_library.py calls it):

        blender -b --factory-startup --python presets/write_asset_library.py -- LIBRARY OUT.blend
            [--register] [--name NAME] [--save-preferences] [--force]

    Returns the exit status (0, or 1 with a one-line error on stderr)."""
    import argparse
    import sys

    from ..core.errors import BrdfmixError, worded

    p = argparse.ArgumentParser(
        prog="write_asset_library",
        description="Write a Blender asset library (.blend + catalogs) from a brdfmix preset folder.",
    )
    p.add_argument("library", help="preset folder (e.g. presets/library)")
    p.add_argument("output", help="the .blend to write (blender_assets.cats.txt goes next to it)")
    p.add_argument(
        "--register", action="store_true", help="add the folder to Preferences > File Paths > Asset Libraries"
    )
    p.add_argument("--name", default="brdfmix presets", help="the asset library's name in the preferences")
    p.add_argument("--save-preferences", action="store_true", help="save the preferences (with --register)")
    p.add_argument("--force", action="store_true", help="replace the .blend if it exists")
    args = p.parse_args(argv)
    try:
        out = write_asset_library(
            args.library, args.output, register=args.register, library_name=args.name, overwrite=args.force
        )
        if args.register and args.save_preferences:
            bpy.ops.wm.save_userpref()
    except (BrdfmixError, OSError, ValueError) as exc:
        text = worded(exc, lambda name, value: "--force" if name == "overwrite" else None).strip()
        msg = text.splitlines()[0] if text else type(exc).__name__
        print(f"write_asset_library: error: {msg}", file=sys.stderr)
        return 1
    print(f"wrote {len(out['assets'])} material assets in {len(out['catalogs'])} catalogs to {out['blend']}")
    return 0
