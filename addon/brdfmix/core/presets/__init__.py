"""Presets: brdfmix materials that travel (bpy-free).

A preset is one folder (its name is the preset's slug) holding

    preset.json          the description below (format "brdfmix-preset", version 1)
    lut-<smith>.exr      the baked lookup texture of one fit (bridge.bake; layout in native lut.h)
    lut-<smith>.json     its sidecar (alphas, layout, fit quality)
    thumbnail.png        a sphere rendered by brdfmix's renderer from the baked model (core/thumbnails.py lighting)

preset.json (keys sorted, 2-space indent, so equal presets are equal bytes):

    format, version      "brdfmix-preset", 1 (a newer version is refused with a clear message)
    name                 display name ("Gold Satin")
    category             one word or phrase ("metals", "paints", "transitions", ...); Asset Browser catalog
    tags                 list of strings (search)
    description          one or two sentences
    recipe               Atlas.recipe(...) (core/atlas.py): database identity with its content hash, the
                         atlas' chosen parameters, interest points with weights, t; null for a preset that
                         was saved from a material whose database is unknown (it still renders)
    weights, simplex     the database materials the recipe blends, {name: weight}, and the simplex id
    fit                  {"n_lobes", "n_bins"}: how the bakes were fitted (core/live.py's fit of a blend:
                         the same model api.create_material gives, so a preset renders as the live material)
    bakes                {smith_g: {"lut", "sidecar", "alphas", "roughness", "fit_error", "distribution"}}
                         one fit per Smith masking ('height_correlated' for Blender >= 3.6, 'separable'
                         for <= 3.5); applying picks the one of the running Blender
    thumbnail            file name of the thumbnail
    files                {file name: sha256 hex} of every other file of the folder (checked on load)

A single database material is stored as the recipe a = the material, b = its nearest neighbour in the
reduced space, t = 0, so it re-derives exactly (t = 0 is the interest point itself) and stays editable.

Writes are atomic: a preset is assembled in a temporary folder next to its target and renamed into
place; an existing preset is replaced only with overwrite=True. Re-deriving a preset from its
database (rederive / verify) repeats the deterministic fit and bake: on the CPU that made the files it
reproduces them bit for bit; on another CPU (glibc's exp/log/pow, numpy's and OpenBLAS's kernels are
chosen per CPU) it matches in the units of compare.py (alphas and LUT texels to 1e-3 relative, else
the rendered CIEDE2000 below 0.05), which `verify` applies and names.
Packs are zip files of preset folders (export_pack / import_pack); importing validates every member
(no absolute paths, no '..', no links, only preset files) and every preset before anything is writt

The package splits these jobs by module: format (the layout, Preset, validation on load), writing
(atomic writes and the EXR header date), derive (re-derivation and verify), compare (the tolerances
of a re-derived bake), library (recipes files and
library builds) and packs (zip export and import). Every public name is importable from here.
"""

from .compare import ALPHA_RTOL, DELTA_E_MAX, TEXEL_RTOL, TOLERANCES, Comparison, Verification, compare_models
from .derive import Deriver, rederive, verify
from .format import (
    DEFAULT_FIT,
    PRESET_FILE,
    PRESET_FORMAT,
    PRESET_VERSION,
    RECIPES_FORMAT,
    RECIPES_VERSION,
    SMITH_VARIANTS,
    THUMBNAIL_FILE,
    THUMBNAIL_SIZE,
    Preset,
    list_presets,
    load_preset,
    model_from_lut,
    read_model,
    slug,
)
from .library import build_library, expand_recipes, library_sheet, read_recipes, read_thumbnail
from .packs import export_pack, import_pack
from .writing import render_thumbnail, write_preset

__all__ = [
    "ALPHA_RTOL",
    "DELTA_E_MAX",
    "TEXEL_RTOL",
    "TOLERANCES",
    "Comparison",
    "Verification",
    "compare_models",
    "DEFAULT_FIT",
    "PRESET_FILE",
    "PRESET_FORMAT",
    "PRESET_VERSION",
    "RECIPES_FORMAT",
    "RECIPES_VERSION",
    "SMITH_VARIANTS",
    "THUMBNAIL_FILE",
    "THUMBNAIL_SIZE",
    "Deriver",
    "Preset",
    "build_library",
    "expand_recipes",
    "export_pack",
    "import_pack",
    "library_sheet",
    "list_presets",
    "load_preset",
    "model_from_lut",
    "read_model",
    "read_recipes",
    "read_thumbnail",
    "rederive",
    "render_thumbnail",
    "slug",
    "verify",
    "write_preset",
]
