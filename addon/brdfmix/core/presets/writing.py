"""Writing a preset folder atomically (write_preset), its thumbnail, and the patch of the EXR header
date that makes equal bakes equal bytes (bpy-free)."""
import copy
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..errors import KNOB, FormatError, InvalidArgument, argument_error
from .format import (PRESET_FILE, PRESET_FORMAT, PRESET_VERSION, SMITH_VARIANTS, THUMBNAIL_FILE, THUMBNAIL_SIZE,
                     _check_recipe, _dumps, _sha256, _tags, _write_text, load_preset, slug)


# --------------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------------
def render_thumbnail(model, path, size=THUMBNAIL_SIZE):
    """Writes the thumbnail PNG (RGBA, sRGB) of a baked model, lit and tone-mapped as the add-on's
    database thumbnails (core/thumbnails.py), so presets and database materials compare at a glance."""
    from .. import thumbnails
    from ..native import native

    rgba = thumbnails.render_model_thumbnail(model, size=int(size)).astype(np.float32) / np.float32(255.0)
    native.write_image(os.fspath(path), np.ascontiguousarray(rgba))


_FIXED_DATE = b"1980:01:01 00:00:00"


def _fix_exr_date(path):
    """OpenImageIO stamps every EXR with the time of writing (header attribute capDate), which would
    make equal bakes differ; set it to a fixed date of the same length so bytes depend only on content.
    Walks the header's attributes (name, type, size, value) up to its terminating empty name."""
    with open(path, "r+b") as f:
        data = f.read(1 << 16)
        if data[:4] != b"\x76\x2f\x31\x01":
            raise FormatError(f"'{path}' is not an OpenEXR file")
        pos = 8
        while pos < len(data) and data[pos] != 0:
            end = data.index(b"\0", pos)
            name = data[pos:end]
            tend = data.index(b"\0", end + 1)
            kind = data[end + 1:tend]
            size = int.from_bytes(data[tend + 1:tend + 5], "little")
            value = tend + 5
            if name == b"capDate" and kind == b"string":
                f.seek(value)
                f.write(_FIXED_DATE[:size].ljust(size, b" "))
                return
            pos = value + size


def _model_summary(model):
    return {"alphas": [float(a) for a in model["alphas"]], "roughness": [float(r) for r in model["roughness"]],
            "fit_error": float(model["error"]), "distribution": str(model.get("distribution", "GGX"))}


def write_preset(library, name, models, recipe=None, category="", tags=(), description="", weights=None,
                 simplex=None, fit=None, thumbnail_size=THUMBNAIL_SIZE, thumbnail=None, overwrite=False):
    """Writes preset `name` into folder `library` (as library/slug(name)) and returns the loaded Preset.

    models: {smith_g: model dict} (bridge.fit_material or bridge.read_baked output), at least one.
    recipe: Atlas.recipe(...) or None. weights/simplex: what the recipe blends (info of Atlas.create).
    fit: {"n_lobes", "n_bins"} the models were fitted with.
    thumbnail: PNG bytes to use instead of rendering one (the thumbnail of the preset a Blender material
    came from: it was rendered from the bake Blender may not have).
    Refuses to replace an existing preset unless overwrite=True; the folder appears complete or not at all."""
    from .. import bridge

    if thumbnail is not None and not bytes(thumbnail[:8]) == b"\x89PNG\r\n\x1a\n":
        raise InvalidArgument("write_preset: thumbnail must be the bytes of a PNG file")

    if not models:
        raise InvalidArgument("a preset needs at least one baked model")
    for smith in models:
        if smith not in SMITH_VARIANTS:
            raise InvalidArgument(f"unknown Smith masking '{smith}' (known: {', '.join(SMITH_VARIANTS)})")
    library = Path(os.fspath(library))
    target = library / slug(name)
    if target.exists() and not overwrite:
        raise argument_error(f"preset '{target}' exists; choose another name or pass {KNOB}", "overwrite", "True")
    if recipe is not None:
        recipe = json.loads(recipe) if isinstance(recipe, str) else copy.deepcopy(recipe)
        _check_recipe(recipe, f"preset '{name}'")
    first = models[next(s for s in SMITH_VARIANTS if s in models)]
    if fit is None:
        fit = {"n_lobes": int(len(first["alphas"])), "n_bins": int(np.asarray(first["diffuse"]).shape[0])}
    library.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=library))
    try:
        bakes = {}
        for smith in SMITH_VARIANTS:
            if smith not in models:
                continue
            stem = f"lut-{smith}"
            exr, _ = bridge.bake(models[smith], tmp, stem)
            _fix_exr_date(exr)
            bakes[smith] = {"lut": stem + ".exr", "sidecar": stem + ".json", **_model_summary(models[smith])}
        if thumbnail is None:
            render_thumbnail(first, tmp / THUMBNAIL_FILE, thumbnail_size)
        else:
            (tmp / THUMBNAIL_FILE).write_bytes(bytes(thumbnail))
        files = {p.name: _sha256(p) for p in sorted(tmp.iterdir())}
        meta = {"format": PRESET_FORMAT, "version": PRESET_VERSION, "name": str(name), "category": str(category),
                "tags": _tags(tags), "description": str(description), "recipe": recipe,
                "weights": {str(k): float(v) for k, v in (weights or {}).items()},
                "simplex": None if simplex is None else int(simplex),
                "fit": {"n_lobes": int(fit["n_lobes"]), "n_bins": int(fit["n_bins"])},
                "bakes": bakes, "thumbnail": THUMBNAIL_FILE, "files": files}
        _write_text(tmp / PRESET_FILE, _dumps(meta))
        os.chmod(tmp, 0o755)
        _replace_dir(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return load_preset(target)


def _replace_dir(src, target):
    """Renames folder src to target; an existing target is moved aside first and removed afterwards."""
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        os.rename(target, old / "x")
        try:
            os.rename(src, target)
        except BaseException:
            os.rename(old / "x", target)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(src, target)
