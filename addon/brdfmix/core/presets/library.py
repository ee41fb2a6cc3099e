"""Preset libraries: recipes files (read_recipes, expand_recipes), building a library from a database
(build_library), and reading thumbnails into a contact sheet (bpy-free)."""

import json
import os
from pathlib import Path

import numpy as np

from .. import limits, live
from ..errors import KNOB, FormatError, InvalidArgument, argument_error
from .derive import Deriver
from .format import DEFAULT_FIT, RECIPES_FORMAT, RECIPES_VERSION, SMITH_VARIANTS, THUMBNAIL_SIZE, slug
from .writing import write_preset


# --------------------------------------------------------------------------------------------------
# Recipes files and libraries
# --------------------------------------------------------------------------------------------------
def read_recipes(source):
    """A recipes file (path or dict) -> dict, validated. Format:

        {"format": "brdfmix-recipes", "version": 1,
         "atlas": {Atlas keywords, e.g. "method": "mds", "auto": true},      (default: Atlas defaults)
         "fit": {"n_lobes": 3, "n_bins": 32},                                (default as shown)
         "smith_g": ["height_correlated", "separable"],                     (bakes per preset)
         "fresnel_ior": 0,                  Fresnel terms for every preset: 0 (none) or an IOR 1.01..10
         "thumbnail_size": 96,
         "presets": [
            {"name", "category", "tags", "description", "material": NAME},   one database material
            {"name", ..., "a": INTEREST, "b": INTEREST, "t": 0.3},           a new material
            {"name", ..., "a": INTEREST, "b": INTEREST, "steps": 5},         a transition: `steps`
                                                                             presets "NAME 1/5".."NAME 5/5"
            {"name", ..., "points": [INTEREST, ...], "weights": [u, ...]}]}  among 2+ interest points
    INTEREST is a material name or {name: weight}. A preset's own "fresnel_ior" overrides the file's:
    its recipe then carries it, as the add-on's Fresnel option writes it (live.with_fresnel)."""
    where = "recipes"
    if not isinstance(source, dict):
        where = f"recipes file '{source}'"
        try:
            with open(source, encoding="utf-8") as f:
                source = json.load(f)
        except FileNotFoundError:
            raise InvalidArgument(f"{where}: no such file") from None
        except (ValueError, UnicodeDecodeError) as exc:
            raise FormatError(f"{where} is not valid JSON ({exc})") from None
    if source.get("format") != RECIPES_FORMAT or source.get("version") != RECIPES_VERSION:
        raise FormatError(f"{where}: not a '{RECIPES_FORMAT}' file of version {RECIPES_VERSION}")
    entries = source.get("presets")
    if not isinstance(entries, list) or not entries:
        raise FormatError(f"{where}: 'presets' must be a non-empty list")
    for k, e in enumerate(entries):
        if not isinstance(e, dict) or not isinstance(e.get("name"), str):
            raise FormatError(f"{where}: preset {k} has no 'name'")
        kinds = [key for key in ("material", "t", "steps", "points") if key in e]
        if len(kinds) != 1 or (kinds[0] in ("t", "steps") and not ("a" in e and "b" in e)):
            raise FormatError(
                f"{where}: preset {k} ('{e['name']}') needs exactly one of 'material', 'a'+'b'+'t', 'a'+'b'+'steps' "
                f"or 'points'+'weights'"
            )
        if "points" in e and (
            not isinstance(e["points"], list) or not isinstance(e.get("weights"), list) or "a" in e or "b" in e
        ):
            raise FormatError(
                f"{where}: preset {k} ('{e['name']}'): 'points' is a list of interest points with a list "
                f"'weights' (one per point), without 'a' and 'b'"
            )
        if "steps" in e and (not isinstance(e["steps"], int) or e["steps"] < 2):
            raise FormatError(f"{where}: preset {k} ('{e['name']}'): steps must be an integer >= 2")
        if "fresnel_ior" in e:
            _fresnel_ior(e["fresnel_ior"], f"{where}: preset {k} ('{e['name']}')")
    _fresnel_ior(source.get("fresnel_ior", 0.0), where)
    for s in source.get("smith_g", SMITH_VARIANTS):
        if s not in SMITH_VARIANTS:
            raise FormatError(f"{where}: unknown smith_g '{s}' (known: {', '.join(SMITH_VARIANTS)})")
    return source


def _fresnel_ior(value, where):
    try:
        return limits.fresnel_ior("fresnel_ior", value)
    except InvalidArgument as exc:
        raise FormatError(f"{where}: {exc}") from None


def expand_recipes(recipes):
    """The presets a recipes dict describes, transitions expanded: [(entry, a, b, t)]; for a preset
    among points, (entry, points, None, weights)."""
    out = []
    for e in recipes["presets"]:
        if "points" in e:
            out.append((e, e["points"], None, e["weights"]))
        elif "material" in e:
            out.append((e, e["material"], None, 0.0))
        elif "t" in e:
            out.append((e, e["a"], e["b"], float(e["t"])))
        else:
            n = int(e["steps"])
            for k in range(n):
                step = dict(
                    e,
                    name=f"{e['name']} {k + 1}/{n}",
                    description=(e.get("description", "") + f" Step {k + 1} of {n}.").strip(),
                )
                out.append((step, e["a"], e["b"], k / (n - 1)))
    return out


def _nearest_other(atlas, name):
    i = atlas.names_.index(name)
    d = ((atlas.embedding_ - atlas.embedding_[i]) ** 2).sum(1)
    d[i] = np.inf
    return atlas.names_[int(np.argmin(d))]


def build_library(database, recipes, out_dir, overwrite=False, progress=None):
    """Builds every preset of a recipes file (path or dict, see read_recipes) from `database` into
    `out_dir`. Existing presets are refused unless overwrite=True (checked for all before writing any).
    progress(fraction, status) -> bool may cancel. Returns [Preset]."""
    recipes = read_recipes(recipes)
    items = expand_recipes(recipes)
    out_dir = Path(os.fspath(out_dir))
    slugs = [slug(e["name"]) for e, *_ in items]
    dup = sorted({s for s in slugs if slugs.count(s) > 1})
    if dup:
        raise InvalidArgument(f"two presets would share the folder '{dup[0]}'; rename one")
    if not overwrite:
        existing = [s for s in slugs if (out_dir / s).exists()]
        if existing:
            raise argument_error(f"preset '{out_dir / existing[0]}' exists; pass {KNOB}", "overwrite", "True")
    deriver = Deriver(database)
    atlas = deriver.fitted_atlas(recipes.get("atlas", {}))
    fit = dict(DEFAULT_FIT, **recipes.get("fit", {}))
    variants = tuple(s for s in SMITH_VARIANTS if s in recipes.get("smith_g", SMITH_VARIANTS))
    size = int(recipes.get("thumbnail_size", THUMBNAIL_SIZE))
    done = []
    for k, (entry, a, b, t) in enumerate(items):
        if progress is not None and progress(k / len(items), entry["name"]) is False:
            from ..errors import Cancelled

            raise Cancelled()
        if "points" in entry:
            recipe = atlas.points_recipe(a, t)  # a: the points, t: their weights
        else:
            if b is None:
                if a not in atlas.names_:
                    atlas.interest(a)  # raises the unknown-name error with a suggestion
                b = _nearest_other(atlas, a)
            recipe = atlas.recipe(a, b, t)
        recipe = live.with_fresnel(recipe, entry.get("fresnel_ior", recipes.get("fresnel_ior", 0.0)))
        models, weights, simplex = deriver.models(recipe, fit, variants)  # building IS re-deriving
        done.append(
            write_preset(
                out_dir,
                entry["name"],
                models,
                recipe=recipe,
                category=entry.get("category", ""),
                tags=entry.get("tags", ()),
                description=entry.get("description", ""),
                weights=weights,
                simplex=simplex,
                fit=fit,
                thumbnail_size=size,
                overwrite=overwrite,
            )
        )
    if progress is not None:
        progress(1.0, "done")
    return done


def read_thumbnail(path):
    """A thumbnail PNG as (h, w, 4) float32 RGBA in [0, 1], top row first (alpha 1 if it has none)."""
    from ..native import native

    img = np.asarray(native.read_image(os.fspath(path)), dtype=np.float32)
    rgba = np.ones(img.shape[:2] + (4,), dtype=np.float32)
    rgba[..., : min(4, img.shape[2])] = img[..., :4]
    if img.shape[2] < 3:
        rgba[..., 1:3] = rgba[..., :1]
    return rgba


def library_sheet(presets, path, columns=8, cell=96, title=None):
    """A contact sheet (PNG) of the presets' thumbnails, labelled with their names."""
    from ..native import native
    from ..pictures import contact_sheet

    images = []
    for p in presets:
        img = np.asarray(native.read_image(str(p.thumbnail)), dtype=np.float32)
        rgb, alpha = img[..., :3], img[..., 3:4] if img.shape[-1] == 4 else 1.0
        images.append(rgb * alpha + 0.12 * (1.0 - alpha))
    return contact_sheet(
        images, [p.name for p in presets], path, columns=min(columns, len(images)), cell=cell, title=title
    )
