"""The preset format: the folder layout, its constants, the Preset class and validation on load
(load_preset, list_presets), and the model <-> LUT conversions a preset's bakes need (bpy-free).
The format itself is described in this package's __init__ (brdfmix.core.presets).

Validation: preset.json is read as a regular file of at most MAX_PRESET_JSON bytes and
every field is checked for its type and range (check_preset_meta) before it is used; a wrong type is
FormatError "preset 'FOLDER': preset.json: FIELD must be ...", never a TypeError. The files it
lists must be regular files (a FIFO would hang the checksum) of at most MAX_FILE_BYTES."""

import copy
import hashlib
import json
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import limits
from ..bridge import N_BINS, N_LOBES
from ..errors import FormatError, InvalidArgument
from ..native import native
from ..untrusted import Schema, key_text, open_regular, parse_json, read_bounded, value_text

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
# Limits of what load_preset reads (a preset of the shipped library is ~40 kB in all).
MAX_PRESET_JSON = 1 << 20  # bytes of preset.json
MAX_PRESET_FILES = 16  # entries of "files"
MAX_FILE_BYTES = 16 << 20  # bytes of any other file of a preset (also the limit per pack member)
_HEX64 = re.compile(r"^[0-9a-f]{64}$")
_HASH = re.compile(r"^[0-9a-f]{8,128}$")
_KEYS = {
    "format",
    "version",
    "name",
    "category",
    "tags",
    "description",
    "recipe",
    "weights",
    "simplex",
    "fit",
    "bakes",
    "thumbnail",
    "files",
}
_BAKE_KEYS = {"lut", "sidecar", "alphas", "roughness", "fit_error", "distribution"}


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
        out = {
            "name": m["name"],
            "slug": self.slug,
            "path": str(self.path),
            "category": m["category"],
            "tags": list(m["tags"]),
            "description": m["description"],
            "thumbnail": str(self.thumbnail),
            "weights": m["weights"],
            "fit": m["fit"],
            "bakes": {
                s: {k: b[k] for k in ("alphas", "roughness", "fit_error", "distribution")}
                for s, b in m["bakes"].items()
            },
        }
        if rec is not None:
            out["database"] = rec["database"]
            out["interest_points"] = rec["interest_points"]
            out["t"] = rec.get("t")  # absent from a recipe of weighted points
        else:
            out["database"] = None
        return out


def read_model(exr_path, sidecar_path):
    """bridge.read_baked plus the fit flags the sidecar records but read_baked omits (cap factors,
    bins whose measured albedo exceeds one), so baking the result again gives the same files."""
    from .. import bridge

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
    Decoded by the native LUT reader (lut.h: the checks and errors of read_lut)."""
    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim != 3:
        raise FormatError(f"LUT image: pixels have shape {px.shape}; expected (height, width, 3 or 4)")
    model = native.lut_from_sidecar(json.dumps(sidecar), px[::-1], "sidecar")
    # a sidecar without a fit report still bakes with one (zeros), as the preset's files have
    model.setdefault("error", 0.0)
    model.setdefault("objective", 0.0)
    model.setdefault("per_bin_error", np.zeros(model["diffuse"].shape[0]))
    return _complete_flags(model, sidecar)


def load_preset(path):
    """Reads and validates a preset folder (or its preset.json). FormatError names the folder, the
    file and the field: not a preset, corrupt JSON, unknown version, a field of the wrong type or
    range (check_preset_meta), a file that is missing, not a regular file, too large or corrupt."""
    path = Path(os.fspath(path))
    if path.name == PRESET_FILE and path.is_file():
        path = path.parent
    where = f"preset '{path}'"
    if not path.is_dir():
        raise FormatError(f"{where}: no such folder (a preset is a folder with {PRESET_FILE})")
    jpath = path / PRESET_FILE
    if not os.path.lexists(jpath):
        raise FormatError(f"{where}: no {PRESET_FILE}; this folder is not a brdfmix preset")
    meta = read_preset_json(jpath, where)
    for name, digest in sorted(meta["files"].items()):
        check_preset_file(path / name, where)
        if _sha256(path / name) != digest:
            raise FormatError(
                f"{where}: '{name}' does not match its checksum (the file is corrupt or was "
                f"edited; re-download the preset or re-derive it from its database)"
            )
    return Preset(path, meta)


def _check_recipe(recipe, where):
    """FormatError unless `recipe` is a valid recipe (the schema of preset.json's "recipe")."""
    check_recipe(recipe, _Check(where))


class _Check(Schema):
    def __init__(self, where):
        super().__init__(f"{where}: {PRESET_FILE}: ")

    def file_name(self, value, field):
        self.text(value, field, 255)
        if not _FILE_NAME.match(value) or value == PRESET_FILE:
            self.fail(field, f"is not a plain file name ({value_text(value)})")
        return value


def check_recipe(recipe, c):
    from ..atlas import RECIPE_FORMAT, RECIPE_VERSION, ROUTES

    c.typed(recipe, "recipe", dict, "a recipe object or null")
    if recipe.get("format") != RECIPE_FORMAT or recipe.get("version") != RECIPE_VERSION:
        c.fail("recipe", f"is not a brdfmix recipe of version {RECIPE_VERSION}")
    ip = recipe.get("interest_points")
    points = isinstance(ip, dict) and "points" in ip  # weighted points (Atlas.points_recipe): no t
    for key in ("database", "atlas", "interest_points") + (() if points else ("t",)):
        if key not in recipe:
            c.fail("recipe", f"lacks '{key}'")
    db = c.typed(recipe["database"], "recipe.database", dict, "an object (the database identity)")
    if not isinstance(db.get("content_hash"), str) or not _HASH.match(db["content_hash"]):
        c.fail("recipe.database.content_hash", f"must be a hex digest, got {value_text(db.get('content_hash'))}")
    for key in ("kind", "path"):
        if db.get(key) is not None:
            c.text(db[key], f"recipe.database.{key}", 4096)
    if db.get("materials") is not None:
        c.integer(db["materials"], "recipe.database.materials", 1, 10**6)
    c.typed(recipe["atlas"], "recipe.atlas", dict, "an object (the atlas parameters)")
    ip = c.typed(recipe["interest_points"], "recipe.interest_points", dict, "an object {a, b} or {points, weights}")
    if points:
        from ..atlas import MAX_POINTS

        pts = c.typed(ip["points"], "recipe.interest_points.points", list, "a list of interest points")
        ws = c.typed(ip.get("weights"), "recipe.interest_points.weights", list, "a list of numbers")
        if not 2 <= len(pts) <= MAX_POINTS or len(ws) != len(pts):
            c.fail("recipe.interest_points", f"needs 2..{MAX_POINTS} points and one weight per point")
        for k, (pt, w) in enumerate(zip(pts, ws)):
            c.weights(pt, f"recipe.interest_points.points[{k}]")
            c.number(w, f"recipe.interest_points.weights[{k}]", 0.0)
    else:
        for end in ("a", "b"):
            if end not in ip:
                c.fail("recipe.interest_points", f"lacks '{end}'")
            c.weights(ip[end], f"recipe.interest_points.{end}")
        c.number(recipe["t"], "recipe.t")
    for key in ("extrapolate", "project_outside"):
        if key in recipe:
            c.typed(recipe[key], f"recipe.{key}", bool, "true or false")
    if "route" in recipe and recipe["route"] not in ROUTES:
        c.fail("recipe.route", f"must be one of {', '.join(ROUTES)}, got {value_text(recipe['route'])}")
    if "fresnel_ior" in recipe:  # absent: no Fresnel terms (every recipe before the option)
        lo, hi = limits.FRESNEL_IOR
        ior = c.number(recipe["fresnel_ior"], "recipe.fresnel_ior")
        if not (ior == 0 or lo <= ior <= hi):
            c.fail(
                "recipe.fresnel_ior", f"must be 0 (no Fresnel terms) or an IOR in [{lo}, {hi:g}], got {value_text(ior)}"
            )


def check_preset_meta(meta, where):
    """Raises FormatError naming `where` and the field unless `meta` is a valid preset.json."""
    c = _Check(where)
    if not isinstance(meta, dict):
        raise FormatError(f"{where}: {PRESET_FILE} is not a brdfmix preset (a JSON object)")
    if meta.get("format") != PRESET_FORMAT:
        raise FormatError(
            f"{where}: {PRESET_FILE} is not a brdfmix preset (format {value_text(meta.get('format'))}"
            f" instead of '{PRESET_FORMAT}')"
        )
    if meta.get("version") != PRESET_VERSION:
        raise FormatError(
            f"{where}: preset format version {value_text(meta.get('version'))}; this brdfmix reads version "
            f"{PRESET_VERSION} (update brdfmix, or rebuild the preset with this one)"
        )
    for key in meta:
        if key not in _KEYS:
            c.fail(f"field '{key_text(key)}'", "is unknown")
    for key in sorted(_KEYS - set(meta) - {"simplex"}):
        c.fail(f"'{key}'", "is missing")
    name = c.text(meta["name"], "name", 200)
    if not name.strip():
        c.fail("name", "is empty")
    c.text(meta["category"], "category", 200)
    c.text(meta["description"], "description")
    tags = c.sized(meta["tags"], "tags", list, "a list of strings", 100, "entries")
    for i, t in enumerate(tags):
        c.text(t, f"tags[{i}]", 100)
    if meta["recipe"] is not None:
        check_recipe(meta["recipe"], c)
    c.weights(meta["weights"], "weights")
    if meta.get("simplex") is not None:
        c.integer(meta["simplex"], "simplex", 0, 2**62)
    fit = c.typed(meta["fit"], "fit", dict, "an object {n_lobes, n_bins}")
    for key in ("n_lobes", "n_bins"):
        if key not in fit:
            c.fail("fit", f"lacks '{key}'")
    c.integer(fit["n_lobes"], "fit.n_lobes", *limits.LOBES)
    c.integer(fit["n_bins"], "fit.n_bins", *limits.LUT_BINS)
    bakes = c.typed(meta["bakes"], "bakes", dict, "an object {smith_g: bake}")
    if not bakes:
        c.fail("bakes", "lists no bakes")
    for smith, b in bakes.items():
        if smith not in SMITH_VARIANTS:
            c.fail(f"bakes.{key_text(smith)}", f"is not a Smith masking (known: {', '.join(SMITH_VARIANTS)})")
        c.typed(b, f"bakes.{smith}", dict, "an object")
        for key in sorted(_BAKE_KEYS - set(b)):
            c.fail(f"bakes.{smith}", f"lacks '{key}'")
        for key in sorted(set(b) - _BAKE_KEYS):
            c.fail(f"bakes.{smith}.{key_text(key)}", "is unknown")
        c.file_name(b["lut"], f"bakes.{smith}.lut")
        c.file_name(b["sidecar"], f"bakes.{smith}.sidecar")
        c.numbers(b["alphas"], f"bakes.{smith}.alphas")
        c.numbers(b["roughness"], f"bakes.{smith}.roughness")
        c.number(b["fit_error"], f"bakes.{smith}.fit_error")
        c.text(b["distribution"], f"bakes.{smith}.distribution", 100)
    c.file_name(meta["thumbnail"], "thumbnail")
    files = c.typed(meta["files"], "files", dict, "an object {file name: sha256}")
    if len(files) > MAX_PRESET_FILES:
        c.fail("files", f"lists {len(files)} files; a preset has at most {MAX_PRESET_FILES}")
    for fname, digest in files.items():
        c.file_name(fname, f"files.{key_text(fname)}")
        if not isinstance(digest, str) or not _HEX64.match(digest):
            c.fail(f"files.{key_text(fname)}", f"must be a sha256 hex digest, got {value_text(digest)}")
    referenced = {meta["thumbnail"]} | {b[k] for b in bakes.values() for k in ("lut", "sidecar")}
    unlisted = sorted(referenced - set(files))
    if unlisted:
        raise FormatError(f"{where}: '{unlisted[0]}' has no checksum in {PRESET_FILE}")
    return meta


def read_preset_json(path, where):
    """The checked content of a preset.json file (regular file, at most MAX_PRESET_JSON bytes)."""
    with open_regular(path, MAX_PRESET_JSON, f"{where}: {PRESET_FILE}") as f:
        data = read_bounded(f, MAX_PRESET_JSON, f"{where}: {PRESET_FILE}")
    try:
        meta = parse_json(data, f"{where}: {PRESET_FILE}")
    except FormatError as exc:
        raise FormatError(f"{exc}; re-download or rebuild it") from None
    return check_preset_meta(meta, where)


def check_preset_file(path, where, max_bytes=MAX_FILE_BYTES):
    """FormatError unless `path` is a regular file of at most max_bytes (a FIFO would hang a read)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise FormatError(
            f"{where}: missing file '{os.path.basename(path)}' (the preset is incomplete; re-download or rebuild it)"
        ) from None
    if not stat.S_ISREG(st.st_mode):
        raise FormatError(f"{where}: '{os.path.basename(path)}' is not a regular file")
    if st.st_size > max_bytes:
        raise FormatError(f"{where}: '{os.path.basename(path)}' has {st.st_size} bytes; the limit is {max_bytes}")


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
