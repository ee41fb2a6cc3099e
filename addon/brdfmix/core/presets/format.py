"""The preset format: the folder layout, its constants, the Preset class and validation on load
(load_preset, list_presets), and the model <-> LUT conversions a preset's bakes need (bpy-free).
The format itself is described in this package's __init__ (brdfmix.core.presets)."""
import copy
import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..bridge import N_BINS, N_LOBES
from ..errors import FormatError, InvalidArgument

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
    from ..atlas import RECIPE_FORMAT, RECIPE_VERSION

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
