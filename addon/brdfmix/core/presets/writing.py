"""Writing a preset folder atomically (write_preset) and its thumbnail (bpy-free). Equal bakes are
equal bytes: the native EXR writer stamps no date or other run-dependent header attribute."""

import copy
import json
import os
from pathlib import Path

import numpy as np

from .. import atomic
from ..errors import KNOB, InvalidArgument, argument_error
from .format import (
    PRESET_FILE,
    PRESET_FORMAT,
    PRESET_VERSION,
    SMITH_VARIANTS,
    THUMBNAIL_FILE,
    THUMBNAIL_SIZE,
    _check_recipe,
    _dumps,
    _sha256,
    _tags,
    _write_text,
    load_preset,
    slug,
)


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


def _model_summary(model):
    return {
        "alphas": [float(a) for a in model["alphas"]],
        "roughness": [float(r) for r in model["roughness"]],
        "fit_error": float(model["error"]),
        "distribution": str(model.get("distribution", "GGX")),
    }


def write_preset(
    library,
    name,
    models,
    recipe=None,
    category="",
    tags=(),
    description="",
    weights=None,
    simplex=None,
    fit=None,
    thumbnail_size=THUMBNAIL_SIZE,
    thumbnail=None,
    overwrite=False,
):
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
    with atomic.atomic_dir(target, overwrite=overwrite) as tmp:
        tmp = Path(tmp)
        bakes = {}
        for smith in SMITH_VARIANTS:
            if smith not in models:
                continue
            stem = f"lut-{smith}"
            exr, _ = bridge.bake(models[smith], tmp, stem)
            bakes[smith] = {"lut": stem + ".exr", "sidecar": stem + ".json", **_model_summary(models[smith])}
        if thumbnail is None:
            render_thumbnail(first, tmp / THUMBNAIL_FILE, thumbnail_size)
        else:
            (tmp / THUMBNAIL_FILE).write_bytes(bytes(thumbnail))
        files = {p.name: _sha256(p) for p in sorted(tmp.iterdir())}
        meta = {
            "format": PRESET_FORMAT,
            "version": PRESET_VERSION,
            "name": str(name),
            "category": str(category),
            "tags": _tags(tags),
            "description": str(description),
            "recipe": recipe,
            "weights": {str(k): float(v) for k, v in (weights or {}).items()},
            "simplex": None if simplex is None else int(simplex),
            "fit": {"n_lobes": int(fit["n_lobes"]), "n_bins": int(fit["n_bins"])},
            "bakes": bakes,
            "thumbnail": THUMBNAIL_FILE,
            "files": files,
        }
        _write_text(tmp / PRESET_FILE, _dumps(meta))
    return load_preset(target)
