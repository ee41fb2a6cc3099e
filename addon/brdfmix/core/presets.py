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
database (rederive / verify) repeats the deterministic fit and bake and reproduces the files bit for bit.
Packs are zip files of preset folders (export_pack / import_pack); importing validates every member
(no absolute paths, no '..', no links, only preset files) and every preset before anything is written.
"""
import copy
import hashlib
import json
import os
import re
import shutil
import stat
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .bridge import N_BINS, N_LOBES
from .errors import KNOB, FormatError, InvalidArgument, argument_error

PRESET_FORMAT = "brdfmix-preset"
PRESET_VERSION = 1
RECIPES_FORMAT = "brdfmix-recipes"
RECIPES_VERSION = 1
PRESET_FILE = "preset.json"
THUMBNAIL_FILE = "thumbnail.png"
SMITH_VARIANTS = ("height_correlated", "separable")
DEFAULT_FIT = {"n_lobes": N_LOBES, "n_bins": N_BINS}  # the live materials' (core/live.py)
THUMBNAIL_SIZE = 96
_FILE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
_MAX_MEMBER_BYTES = 64 << 20  # a foreign zip member larger than this is not a preset file
_PACK_SUFFIXES = (".json", ".exr", ".png")


# --------------------------------------------------------------------------------------------------
# Names and small helpers
# --------------------------------------------------------------------------------------------------
def slug(name):
    """Folder name of a preset: lower case letters, digits and '-' ("Gold Satin 2/5" -> "gold-satin-2-5")."""
    s = re.sub(r"[^a-z0-9]+", "-", str(name).lower()).strip("-")
    if not s:
        raise InvalidArgument(f"preset name {name!r} has no letters or digits; give it a name")
    return s


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _dumps(data):
    return json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def _write_text(path, text):
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def _tags(tags):
    if tags is None:
        return []
    if isinstance(tags, str):
        tags = [t for t in re.split(r"[,\s]+", tags) if t]
    return sorted({str(t).strip().lower() for t in tags if str(t).strip()})


# --------------------------------------------------------------------------------------------------
# The preset on disk
# --------------------------------------------------------------------------------------------------
@dataclass
class Preset:
    """A validated preset folder. `meta` is preset.json's content."""

    path: Path
    meta: dict

    @property
    def name(self):
        return self.meta["name"]

    @property
    def slug(self):
        return self.path.name

    @property
    def category(self):
        return self.meta["category"]

    @property
    def tags(self):
        return list(self.meta["tags"])

    @property
    def description(self):
        return self.meta["description"]

    @property
    def recipe(self):
        return copy.deepcopy(self.meta["recipe"])

    @property
    def thumbnail(self):
        return self.path / self.meta["thumbnail"]

    @property
    def smith_variants(self):
        return sorted(self.meta["bakes"])

    def bake_files(self, smith_g=None):
        """(lut .exr path, sidecar .json path) of the bake for `smith_g` (None: the first variant;
        a variant the preset lacks falls back to the one it has, since both render)."""
        bakes = self.meta["bakes"]
        key = smith_g if smith_g in bakes else next(s for s in SMITH_VARIANTS if s in bakes)
        b = bakes[key]
        return self.path / b["lut"], self.path / b["sidecar"]

    def model(self, smith_g=None):
        """The baked model dict for `smith_g` (see bake_files and read_model)."""
        return read_model(*self.bake_files(smith_g))

    def sidecar(self, smith_g=None):
        """The sidecar JSON (dict) of the bake for `smith_g`."""
        with open(self.bake_files(smith_g)[1], encoding="utf-8") as f:
            return json.load(f)

    def matches(self, text):
        """Case-insensitive search over name, slug, category, tags and description (all words must match)."""
        hay = " ".join([self.name, self.slug, self.category, self.description, *self.tags]).lower()
        return all(word in hay for word in str(text).lower().split())

    def summary(self):
        """JSON-ready description (for `brdfmix presets list/show --json`)."""
        m = self.meta
        rec = m["recipe"]
        out = {"name": m["name"], "slug": self.slug, "path": str(self.path), "category": m["category"],
               "tags": list(m["tags"]), "description": m["description"], "thumbnail": str(self.thumbnail),
               "weights": m["weights"], "fit": m["fit"],
               "bakes": {s: {k: b[k] for k in ("alphas", "roughness", "fit_error", "distribution")}
                         for s, b in m["bakes"].items()}}
        if rec is not None:
            out["database"] = rec["database"]
            out["interest_points"] = rec["interest_points"]
            out["t"] = rec["t"]
        else:
            out["database"] = None
        return out


def read_model(exr_path, sidecar_path):
    """bridge.read_baked plus the fit flags the sidecar records but read_baked omits (cap factors,
    bins whose measured albedo exceeds one), so baking the result again gives the same files."""
    from . import bridge

    model = bridge.read_baked(exr_path, sidecar_path)
    with open(sidecar_path, encoding="utf-8") as f:
        _complete_flags(model, json.load(f))
    return model


def _complete_flags(model, sidecar):
    fit = sidecar.get("fit", {})
    flags = dict(model.get("flags") or {})
    for key in ("filled_bins", "capped_bins", "cap_factors", "measured_albedo_above_one"):
        if key in fit:
            flags[key] = list(fit[key])
    model["flags"] = flags
    return model


def model_from_lut(pixels, sidecar):
    """The model dict of a LUT given as pixels in Blender's order ((H, W, C) float, BOTTOM row first,
    C >= 3) and its sidecar (dict): what a Blender material holds, back to what bridge.bake takes.
    Term t (0 diffuse, 1..K lobes) occupies rows [t P, (t + 1) P) from the bottom (native lut.h)."""
    px = np.asarray(pixels, dtype=np.float32)
    layout = sidecar["layout"]
    K, W, P = int(sidecar["n_lobes"]), int(sidecar["n_bins"]), int(layout["rows_per_term"])
    if px.ndim != 3 or px.shape[0] != (K + 1) * P or px.shape[1] != W or px.shape[2] < 3:
        raise FormatError(f"LUT image is {px.shape[:2]} pixels; its sidecar says {(K + 1) * P} x {W} "
                          f"({K} lobes, {W} bins, {P} rows per term)")
    terms = [px[t * P, :, :3].astype(np.float64) for t in range(K + 1)]
    for t in range(K + 1):
        if not (px[t * P:(t + 1) * P, :, :3] == px[t * P, :, :3]).all():
            raise FormatError(f"LUT image: the rows of term {t} differ (the texture was edited)")
    fit = sidecar.get("fit", {})
    alphas = np.asarray(sidecar["alphas"], dtype=np.float64)
    model = {"alphas": alphas, "roughness": np.asarray(sidecar["roughness"], dtype=np.float64),
             "diffuse": terms[0], "lobes": np.stack(terms[1:]) if K else np.zeros((0, W, 3)),
             "smith_g": sidecar["smith_g"], "rows_per_term": P, "error": float(fit.get("relative_error", 0.0)),
             "objective": float(fit.get("objective", 0.0)),
             "per_bin_error": np.asarray(fit.get("per_bin_error", [0.0] * W), dtype=np.float64),
             "recipe_json": json.dumps(sidecar["recipe"]) if sidecar.get("recipe") is not None else ""}
    return _complete_flags(model, sidecar)


def load_preset(path):
    """Reads and validates a preset folder (or its preset.json). FormatError names the folder and what
    is wrong: not a preset, corrupt JSON, unknown version, missing or corrupt files."""
    path = Path(os.fspath(path))
    if path.name == PRESET_FILE and path.is_file():
        path = path.parent
    where = f"preset '{path}'"
    if not path.is_dir():
        raise FormatError(f"{where}: no such folder (a preset is a folder with {PRESET_FILE})")
    jpath = path / PRESET_FILE
    if not jpath.is_file():
        raise FormatError(f"{where}: no {PRESET_FILE}; this folder is not a brdfmix preset")
    try:
        with open(jpath, encoding="utf-8") as f:
            meta = json.load(f)
    except (ValueError, UnicodeDecodeError) as exc:
        raise FormatError(f"{where}: {PRESET_FILE} is not valid JSON ({exc}); re-download or rebuild it") from None
    if not isinstance(meta, dict) or meta.get("format") != PRESET_FORMAT:
        raise FormatError(f"{where}: {PRESET_FILE} is not a brdfmix preset (format {meta.get('format')!r}"
                          f" instead of '{PRESET_FORMAT}')" if isinstance(meta, dict) else
                          f"{where}: {PRESET_FILE} is not a brdfmix preset")
    version = meta.get("version")
    if version != PRESET_VERSION:
        raise FormatError(f"{where}: preset format version {version!r}; this brdfmix reads version "
                          f"{PRESET_VERSION} (update brdfmix, or rebuild the preset with this one)")
    for key, kind in (("name", str), ("category", str), ("description", str), ("tags", list), ("bakes", dict),
                      ("files", dict), ("thumbnail", str), ("fit", dict), ("weights", dict)):
        if not isinstance(meta.get(key), kind):
            raise FormatError(f"{where}: {PRESET_FILE} lacks '{key}' ({kind.__name__})")
    if "recipe" not in meta or not (meta["recipe"] is None or isinstance(meta["recipe"], dict)):
        raise FormatError(f"{where}: {PRESET_FILE} lacks 'recipe' (a recipe object or null)")
    if meta["recipe"] is not None:
        _check_recipe(meta["recipe"], where)
    if not meta["bakes"]:
        raise FormatError(f"{where}: {PRESET_FILE} lists no bakes")
    files = meta["files"]
    referenced = {meta["thumbnail"]}
    for smith, b in meta["bakes"].items():
        if smith not in SMITH_VARIANTS:
            raise FormatError(f"{where}: unknown Smith masking '{smith}' (known: {', '.join(SMITH_VARIANTS)})")
        for key in ("lut", "sidecar", "alphas", "roughness", "fit_error", "distribution"):
            if key not in b:
                raise FormatError(f"{where}: bake '{smith}' lacks '{key}'")
        referenced.update((b["lut"], b["sidecar"]))
    unlisted = sorted(referenced - set(files))
    if unlisted:
        raise FormatError(f"{where}: '{unlisted[0]}' has no checksum in {PRESET_FILE}")
    for name, digest in sorted(files.items()):
        if not isinstance(name, str) or not _FILE_NAME.match(name) or name == PRESET_FILE:
            raise FormatError(f"{where}: file entry {name!r} is not a plain file name")
        fpath = path / name
        if not fpath.is_file():
            raise FormatError(f"{where}: missing file '{name}' (the preset is incomplete; re-download or rebuild it)")
        if _sha256(fpath) != digest:
            raise FormatError(f"{where}: '{name}' does not match its checksum (the file is corrupt or was "
                              f"edited; re-download the preset or re-derive it from its database)")
    return Preset(path, meta)


def _check_recipe(recipe, where):
    from .atlas import RECIPE_FORMAT, RECIPE_VERSION

    if recipe.get("format") != RECIPE_FORMAT or recipe.get("version") != RECIPE_VERSION:
        raise FormatError(f"{where}: its recipe is not a brdfmix recipe of version {RECIPE_VERSION}")
    for key in ("database", "atlas", "interest_points", "t"):
        if key not in recipe:
            raise FormatError(f"{where}: its recipe lacks '{key}'")
    if "content_hash" not in recipe["database"]:
        raise FormatError(f"{where}: its recipe's database has no content hash")


def list_presets(folder, errors=None):
    """The presets in `folder` (sub-folders with preset.json), sorted by slug. A folder that fails to
    load is skipped and its message appended to `errors` (a list) when given, else raised."""
    folder = Path(os.fspath(folder))
    if not folder.is_dir():
        raise InvalidArgument(f"preset library '{folder}' is not a folder")
    out = []
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if not (sub / PRESET_FILE).exists():
            continue
        try:
            out.append(load_preset(sub))
        except FormatError as exc:
            if errors is None:
                raise
            errors.append(str(exc))
    return out


# --------------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------------
def render_thumbnail(model, path, size=THUMBNAIL_SIZE):
    """Writes the thumbnail PNG (RGBA, sRGB) of a baked model, lit and tone-mapped as the add-on's
    database thumbnails (core/thumbnails.py), so presets and database materials compare at a glance."""
    from . import thumbnails
    from .native import native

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
    from . import bridge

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


# --------------------------------------------------------------------------------------------------
# Deriving from a database
# --------------------------------------------------------------------------------------------------
class Deriver:
    """Re-creates recipes' materials from one database, fitting each distinct atlas once and sampling
    each database material once (core/live.py)."""

    def __init__(self, database):
        from . import live

        self.database = database
        self._identity = None
        self._atlases = {}
        self.samples = live.SampleCache()

    @property
    def identity(self):
        if self._identity is None:
            self._identity = self.database.identity()
        return self._identity

    def check(self, recipe):
        """InvalidArgument "re-derive needs database X (hash ...)" unless this is the recipe's database."""
        want = recipe["database"]
        if want["content_hash"] != self.identity["content_hash"]:
            raise InvalidArgument(f"re-derive needs {want.get('kind')} database '{want.get('path')}' "
                                  f"({want.get('materials')} materials, hash {want['content_hash']}); "
                                  f"'{self.identity['path']}' has hash {self.identity['content_hash']}")

    def atlas(self, recipe):
        """The fitted Atlas a recipe names (Atlas.from_recipe, cached)."""
        from .atlas import Atlas

        self.check(recipe)
        key = json.dumps(recipe["atlas"], sort_keys=True)
        if key not in self._atlases:
            self._atlases[key] = Atlas.from_recipe(recipe, self.database)
        return self._atlases[key]

    def fitted_atlas(self, atlas_params):
        """An atlas fitted with `atlas_params` (Atlas keywords), for writing recipes."""
        from .atlas import Atlas

        key = "params:" + json.dumps(atlas_params, sort_keys=True)
        if key not in self._atlases:
            self._atlases[key] = Atlas(**atlas_params).fit(self.database)
        return self._atlases[key]

    def models(self, recipe, fit=None, smith_variants=SMITH_VARIANTS):
        """({smith_g: model}, weights, simplex) of a recipe's material: the live fit of its blend
        (live.create_state, what api.create_material does), deterministic."""
        from . import live

        fit = dict(DEFAULT_FIT, **(fit or {}))
        atlas = self.atlas(recipe)
        a, b = recipe["interest_points"]["a"], recipe["interest_points"]["b"]
        out, state = {}, None
        for smith in smith_variants:
            state = live.create_state(atlas, a, b, recipe["t"], n_lobes=int(fit["n_lobes"]), n_bins=int(fit["n_bins"]),
                                      smith_g=smith, extrapolate=bool(recipe.get("extrapolate", False)),
                                      cache=self.samples)
            out[smith] = state.model
        return out, state.record["weights"], state.record["simplex"][0]


def rederive(preset, database, deriver=None):
    """({smith_g: model}, weights, simplex) of a preset re-fitted from its database (InvalidArgument if
    the database is not the recipe's, or the preset has no recipe)."""
    if isinstance(preset, (str, os.PathLike)):
        preset = load_preset(preset)
    if preset.meta["recipe"] is None:
        raise InvalidArgument(f"preset '{preset.name}' has no recipe (it was saved without its database); "
                              f"it renders but cannot be re-derived")
    deriver = deriver or Deriver(database)
    return deriver.models(preset.meta["recipe"], preset.meta["fit"], preset.smith_variants)


def verify(preset, database, deriver=None):
    """Re-derives a preset into a temporary folder and compares bytes: {file name: equal} for every
    file (preset.json included)."""
    if isinstance(preset, (str, os.PathLike)):
        preset = load_preset(preset)
    models, weights, simplex = rederive(preset, database, deriver)
    m = preset.meta
    with tempfile.TemporaryDirectory() as tmp:
        again = write_preset(tmp, m["name"], models, recipe=m["recipe"], category=m["category"], tags=m["tags"],
                             description=m["description"], weights=weights, simplex=simplex,
                             fit=m["fit"], thumbnail_size=_png_size(preset.thumbnail))
        return {name: (preset.path / name).read_bytes() == (again.path / name).read_bytes()
                for name in sorted(set(m["files"]) | set(again.meta["files"]) | {PRESET_FILE})}


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    return int.from_bytes(head[16:20], "big")


# --------------------------------------------------------------------------------------------------
# Recipes files and libraries
# --------------------------------------------------------------------------------------------------
def read_recipes(source):
    """A recipes file (path or dict) -> dict, validated. Format:

        {"format": "brdfmix-recipes", "version": 1,
         "atlas": {Atlas keywords, e.g. "method": "mds", "auto": true},      (default: Atlas defaults)
         "fit": {"n_lobes": 3, "n_bins": 32},                                (default as shown)
         "smith_g": ["height_correlated", "separable"],                     (bakes per preset)
         "thumbnail_size": 96,
         "presets": [
            {"name", "category", "tags", "description", "material": NAME},   one database material
            {"name", ..., "a": INTEREST, "b": INTEREST, "t": 0.3},           a new material
            {"name", ..., "a": INTEREST, "b": INTEREST, "steps": 5}]}        a transition: `steps`
                                                                             presets "NAME 1/5".."NAME 5/5"
    INTEREST is a material name or {name: weight}."""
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
        kinds = [key for key in ("material", "t", "steps") if key in e]
        if len(kinds) != 1 or (kinds[0] != "material" and not ("a" in e and "b" in e)):
            raise FormatError(f"{where}: preset {k} ('{e['name']}') needs exactly one of 'material', "
                              f"'a'+'b'+'t' or 'a'+'b'+'steps'")
        if "steps" in e and (not isinstance(e["steps"], int) or e["steps"] < 2):
            raise FormatError(f"{where}: preset {k} ('{e['name']}'): steps must be an integer >= 2")
    for s in source.get("smith_g", SMITH_VARIANTS):
        if s not in SMITH_VARIANTS:
            raise FormatError(f"{where}: unknown smith_g '{s}' (known: {', '.join(SMITH_VARIANTS)})")
    return source


def expand_recipes(recipes):
    """The presets a recipes dict describes, transitions expanded: [(entry, a, b, t)]."""
    out = []
    for e in recipes["presets"]:
        if "material" in e:
            out.append((e, e["material"], None, 0.0))
        elif "t" in e:
            out.append((e, e["a"], e["b"], float(e["t"])))
        else:
            n = int(e["steps"])
            for k in range(n):
                step = dict(e, name=f"{e['name']} {k + 1}/{n}",
                            description=(e.get("description", "") + f" Step {k + 1} of {n}.").strip())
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
            from .errors import Cancelled

            raise Cancelled()
        if b is None:
            if a not in atlas.names_:
                atlas.interest(a)  # raises the unknown-name error with a suggestion
            b = _nearest_other(atlas, a)
        recipe = atlas.recipe(a, b, t)
        models, weights, simplex = deriver.models(recipe, fit, variants)  # building IS re-deriving
        done.append(write_preset(out_dir, entry["name"], models, recipe=recipe, category=entry.get("category", ""),
                                 tags=entry.get("tags", ()), description=entry.get("description", ""),
                                 weights=weights, simplex=simplex, fit=fit, thumbnail_size=size,
                                 overwrite=overwrite))
    if progress is not None:
        progress(1.0, "done")
    return done


def read_thumbnail(path):
    """A thumbnail PNG as (h, w, 4) float32 RGBA in [0, 1], top row first (alpha 1 if it has none)."""
    from .native import native

    img = np.asarray(native.read_image(os.fspath(path)), dtype=np.float32)
    rgba = np.ones(img.shape[:2] + (4,), dtype=np.float32)
    rgba[..., :min(4, img.shape[2])] = img[..., :4]
    if img.shape[2] < 3:
        rgba[..., 1:3] = rgba[..., :1]
    return rgba


def library_sheet(presets, path, columns=8, cell=96, title=None):
    """A contact sheet (PNG) of the presets' thumbnails, labelled with their names."""
    from .native import native
    from .pictures import contact_sheet

    images = []
    for p in presets:
        img = np.asarray(native.read_image(str(p.thumbnail)), dtype=np.float32)
        rgb, alpha = img[..., :3], img[..., 3:4] if img.shape[-1] == 4 else 1.0
        images.append(rgb * alpha + 0.12 * (1.0 - alpha))
    return contact_sheet(images, [p.name for p in presets], path, columns=min(columns, len(images)), cell=cell,
                         title=title)


# --------------------------------------------------------------------------------------------------
# Packs (zip)
# --------------------------------------------------------------------------------------------------
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def export_pack(presets, zip_path, overwrite=False):
    """Writes a zip of presets (a library folder, or a list of Presets / preset folders): members
    SLUG/FILE, sorted, with fixed dates, so the same presets give the same bytes. Atomic. -> path."""
    if isinstance(presets, (str, os.PathLike)):
        presets = list_presets(presets)
    else:
        presets = [p if isinstance(p, Preset) else load_preset(p) for p in presets]
    if not presets:
        raise InvalidArgument("no presets to export")
    zip_path = Path(os.fspath(zip_path))
    if zip_path.exists() and not overwrite:
        raise argument_error(f"'{zip_path}' exists; choose another name or pass {KNOB}", "overwrite", "True")
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".brdfmix-pack-", suffix=".zip", dir=zip_path.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(presets, key=lambda p: p.slug):
                for name in sorted([PRESET_FILE, *p.meta["files"]]):
                    info = zipfile.ZipInfo(f"{p.slug}/{name}", date_time=_ZIP_DATE)
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = (stat.S_IFREG | 0o644) << 16
                    z.writestr(info, (p.path / name).read_bytes())
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, zip_path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return zip_path


def _pack_members(z, zip_path):
    """{slug: [file names]} of a zip, refusing anything that is not a plain preset file."""
    where = f"pack '{zip_path}'"
    out = {}
    total = 0
    for info in z.infolist():
        name = info.filename
        if info.is_dir():
            continue
        mode = (info.external_attr >> 16) & 0o170000
        if mode and mode != stat.S_IFREG:
            raise FormatError(f"{where}: member '{name}' is a link or device, not a file; refusing the pack")
        parts = name.split("/")
        if name.startswith(("/", "\\")) or "\\" in name or ":" in name or len(parts) != 2 or \
                any(p in ("", ".", "..") for p in parts):
            raise FormatError(f"{where}: member '{name}' is not SLUG/FILE (absolute path, '..' or nested "
                              f"folder); refusing the pack")
        folder, fname = parts
        if not _FILE_NAME.match(folder) or not _FILE_NAME.match(fname) or not fname.endswith(_PACK_SUFFIXES):
            raise FormatError(f"{where}: member '{name}' is not a preset file; refusing the pack")
        if info.file_size > _MAX_MEMBER_BYTES:
            raise FormatError(f"{where}: member '{name}' is {info.file_size} bytes, too large for a preset file")
        total += info.file_size
        out.setdefault(folder, []).append(fname)
    if not out:
        raise FormatError(f"{where}: no presets in it")
    return out


def import_pack(zip_path, library, overwrite=False):
    """Extracts a pack into folder `library` after validating every member and every preset in a
    temporary folder; on any error nothing in `library` changes. Existing presets are refused unless
    overwrite=True. -> [Preset] (the imported ones)."""
    zip_path = Path(os.fspath(zip_path))
    where = f"pack '{zip_path}'"
    if not zip_path.is_file():
        raise InvalidArgument(f"{where}: no such file")
    try:
        z = zipfile.ZipFile(zip_path)
    except zipfile.BadZipFile as exc:
        raise FormatError(f"{where} is not a zip file ({exc})") from None
    library = Path(os.fspath(library))
    with z:
        members = _pack_members(z, zip_path)
        if not overwrite:
            existing = [s for s in sorted(members) if (library / s).exists()]
            if existing:
                raise argument_error(f"preset '{library / existing[0]}' exists; pass {KNOB}", "overwrite", "True")
        library.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".brdfmix-import-", dir=library))
        try:
            for folder, names in members.items():
                (staging / folder).mkdir()
                for fname in names:
                    try:
                        data = z.read(f"{folder}/{fname}")
                    except (zipfile.BadZipFile, OSError, EOFError) as exc:
                        raise FormatError(f"{where}: member '{folder}/{fname}' is corrupt ({exc})") from None
                    (staging / folder / fname).write_bytes(data)
            for folder in sorted(members):
                try:
                    p = load_preset(staging / folder)
                except FormatError as exc:
                    raise FormatError(f"{where}: {str(exc).replace(str(staging / folder), folder)}") from None
                if slug(p.name) != folder:
                    raise FormatError(f"{where}: folder '{folder}' holds preset '{p.name}' (expected folder "
                                      f"'{slug(p.name)}')")
            for folder in sorted(members):
                os.chmod(staging / folder, 0o755)
                _replace_dir(staging / folder, library / folder)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return [load_preset(library / f) for f in sorted(members)]
