"""The schemas of preset.json and of preset packs, and their validating readers (issue 13).

preset.json (core/presets documents the fields) is read as a regular file of at most
MAX_PRESET_JSON bytes and every field is checked for its type and range before it is used; a wrong
type is a FormatError "preset 'FOLDER': preset.json: FIELD must be ...", never a TypeError.

A pack (zip of SLUG/FILE members) is checked in two passes before anything is written:
  1. the central directory: at most MAX_PACK_MEMBERS members (refused before any per-member work), a
     declared size of at most MAX_MEMBER_BYTES per member and MAX_PACK_BYTES in all, plain SLUG/FILE
     names of preset files, no links or devices;
  2. each preset's preset.json (bounded read, schema above): a member the preset does not list is
     refused; every listed file is extracted with a bounded stream that counts the TRUE inflated
     bytes against the same limits (a member whose header understates its size is caught while it
     inflates, not after).
Limits: MAX_PACK_FILE_BYTES 256 MiB (the zip), MAX_PACK_MEMBERS 4096, MAX_MEMBER_BYTES 16 MiB,
MAX_PACK_BYTES 256 MiB (inflated, all members). A preset of the shipped library is ~40 kB.
"""
import math
import os
import re
import stat
import zipfile

from . import limits
from .errors import BrdfmixError, FormatError, InvalidArgument
from .untrusted import open_regular, parse_json, read_bounded

PRESET_FORMAT = "brdfmix-preset"
PRESET_VERSION = 1
PRESET_FILE = "preset.json"
SMITH_VARIANTS = ("height_correlated", "separable")
MAX_PRESET_JSON = 1 << 20
MAX_PRESET_FILES = 16
MAX_PACK_FILE_BYTES = 256 << 20
MAX_PACK_MEMBERS = 4096
MAX_MEMBER_BYTES = 16 << 20
MAX_PACK_BYTES = 256 << 20
FILE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
PACK_SUFFIXES = (".json", ".exr", ".png")
_HEX64 = re.compile(r"^[0-9a-f]{64}$")
_HASH = re.compile(r"^[0-9a-f]{8,128}$")
_KEYS = {"format", "version", "name", "category", "tags", "description", "recipe", "weights", "simplex", "fit",
         "bakes", "thumbnail", "files"}
_BAKE_KEYS = {"lut", "sidecar", "alphas", "roughness", "fit_error", "distribution"}


class _Check:
    def __init__(self, where):
        self.where = where

    def fail(self, field, message):
        raise FormatError(f"{self.where}: {PRESET_FILE}: {field} {message}")

    def of(self, value, field, kind, label):
        if isinstance(value, bool) and kind is not bool:
            self.fail(field, f"must be {label}, got {value!r}")
        if not isinstance(value, kind):
            self.fail(field, f"must be {label}, got {type(value).__name__} {_short(value)}")
        return value

    def text(self, value, field, max_len=10000):
        self.of(value, field, str, "a string")
        if len(value) > max_len:
            self.fail(field, f"is longer than {max_len} characters")
        return value

    def number(self, value, field, lo=None, hi=None):
        self.of(value, field, (int, float), "a number")
        if not math.isfinite(value) or (lo is not None and value < lo) or (hi is not None and value > hi):
            rng = f" in [{lo}, {hi}]" if lo is not None and hi is not None else (f" >= {lo}" if lo is not None else "")
            self.fail(field, f"must be a finite number{rng}, got {_short(value)}")
        return value

    def integer(self, value, field, lo, hi):
        self.of(value, field, int, "an integer")
        if not lo <= value <= hi:
            self.fail(field, f"must be between {lo} and {hi}, got {_short(value)}")
        return value

    def file_name(self, value, field):
        self.text(value, field, 255)
        if not FILE_NAME.match(value) or value == PRESET_FILE:
            self.fail(field, f"must be a plain file name, got {_short(value)}")
        return value

    def numbers(self, value, field, max_len=64):
        self.of(value, field, list, "a list of numbers")
        if len(value) > max_len:
            self.fail(field, f"has more than {max_len} values")
        for i, x in enumerate(value):
            self.number(x, f"{field}[{i}]")
        return value

    def weights(self, value, field, max_len=100000):
        self.of(value, field, dict, "an object {material: weight}")
        if len(value) > max_len:
            self.fail(field, f"has more than {max_len} entries")
        for k, w in value.items():
            self.number(w, f"{field}.{_key(k)}", 0.0)
        return value


def _key(key):
    text = str(key)
    return text if len(text) <= 60 else text[:57] + "..."


def _short(value):
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_recipe(recipe, c):
    from .atlas import RECIPE_FORMAT, RECIPE_VERSION

    c.of(recipe, "recipe", dict, "a recipe object or null")
    if recipe.get("format") != RECIPE_FORMAT or recipe.get("version") != RECIPE_VERSION:
        c.fail("recipe", f"is not a brdfmix recipe of version {RECIPE_VERSION}")
    for key in ("database", "atlas", "interest_points", "t"):
        if key not in recipe:
            c.fail("recipe", f"lacks '{key}'")
    db = c.of(recipe["database"], "recipe.database", dict, "an object (the database identity)")
    if not isinstance(db.get("content_hash"), str) or not _HASH.match(db["content_hash"]):
        c.fail("recipe.database.content_hash", f"must be a hex digest, got {_short(db.get('content_hash'))}")
    for key in ("kind", "path"):
        if db.get(key) is not None:
            c.text(db[key], f"recipe.database.{key}", 4096)
    if db.get("materials") is not None:
        c.integer(db["materials"], "recipe.database.materials", 1, 10 ** 6)
    c.of(recipe["atlas"], "recipe.atlas", dict, "an object (the atlas parameters)")
    ip = c.of(recipe["interest_points"], "recipe.interest_points", dict, "an object {a, b}")
    for end in ("a", "b"):
        if end not in ip:
            c.fail("recipe.interest_points", f"lacks '{end}'")
        c.weights(ip[end], f"recipe.interest_points.{end}")
    c.number(recipe["t"], "recipe.t")
    for key in ("extrapolate", "project_outside"):
        if key in recipe:
            c.of(recipe[key], f"recipe.{key}", bool, "true or false")


def check_preset_meta(meta, where):
    """Raises FormatError naming `where` and the field unless `meta` is a valid preset.json."""
    c = _Check(where)
    if not isinstance(meta, dict):
        raise FormatError(f"{where}: {PRESET_FILE} is not a brdfmix preset (a JSON object)")
    if meta.get("format") != PRESET_FORMAT:
        raise FormatError(f"{where}: {PRESET_FILE} is not a brdfmix preset (format {_short(meta.get('format'))}"
                          f" instead of '{PRESET_FORMAT}')")
    if meta.get("version") != PRESET_VERSION:
        raise FormatError(f"{where}: preset format version {_short(meta.get('version'))}; this brdfmix reads version "
                          f"{PRESET_VERSION} (update brdfmix, or rebuild the preset with this one)")
    for key in meta:
        if key not in _KEYS:
            c.fail(f"field '{_key(key)}'", "is unknown")
    for key in sorted(_KEYS - set(meta) - {"simplex"}):
        c.fail(f"'{key}'", "is missing")
    name = c.text(meta["name"], "name", 200)
    if not name.strip():
        c.fail("name", "is empty")
    c.text(meta["category"], "category", 200)
    c.text(meta["description"], "description")
    tags = c.of(meta["tags"], "tags", list, "a list of strings")
    if len(tags) > 100:
        c.fail("tags", "has more than 100 entries")
    for i, t in enumerate(tags):
        c.text(t, f"tags[{i}]", 100)
    if meta["recipe"] is not None:
        check_recipe(meta["recipe"], c)
    c.weights(meta["weights"], "weights")
    if meta.get("simplex") is not None:
        c.integer(meta["simplex"], "simplex", 0, 2 ** 62)
    fit = c.of(meta["fit"], "fit", dict, "an object {n_lobes, n_bins}")
    for key in ("n_lobes", "n_bins"):
        if key not in fit:
            c.fail("fit", f"lacks '{key}'")
    c.integer(fit["n_lobes"], "fit.n_lobes", *limits.LOBES)
    c.integer(fit["n_bins"], "fit.n_bins", *limits.LUT_BINS)
    bakes = c.of(meta["bakes"], "bakes", dict, "an object {smith_g: bake}")
    if not bakes:
        c.fail("bakes", "lists no bakes")
    for smith, b in bakes.items():
        if smith not in SMITH_VARIANTS:
            c.fail(f"bakes.{_key(smith)}", f"is not a Smith masking (known: {', '.join(SMITH_VARIANTS)})")
        c.of(b, f"bakes.{smith}", dict, "an object")
        for key in sorted(_BAKE_KEYS - set(b)):
            c.fail(f"bakes.{smith}", f"lacks '{key}'")
        for key in sorted(set(b) - _BAKE_KEYS):
            c.fail(f"bakes.{smith}.{_key(key)}", "is unknown")
        c.file_name(b["lut"], f"bakes.{smith}.lut")
        c.file_name(b["sidecar"], f"bakes.{smith}.sidecar")
        c.numbers(b["alphas"], f"bakes.{smith}.alphas")
        c.numbers(b["roughness"], f"bakes.{smith}.roughness")
        c.number(b["fit_error"], f"bakes.{smith}.fit_error")
        c.text(b["distribution"], f"bakes.{smith}.distribution", 100)
    c.file_name(meta["thumbnail"], "thumbnail")
    files = c.of(meta["files"], "files", dict, "an object {file name: sha256}")
    if len(files) > MAX_PRESET_FILES:
        c.fail("files", f"lists {len(files)} files; a preset has at most {MAX_PRESET_FILES}")
    for fname, digest in files.items():
        c.file_name(fname, f"files.{_key(fname)}")
        if not isinstance(digest, str) or not _HEX64.match(digest):
            c.fail(f"files.{_key(fname)}", f"must be a sha256 hex digest, got {_short(digest)}")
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


def check_preset_file(path, where, max_bytes=MAX_MEMBER_BYTES):
    """FormatError unless `path` is a regular file of at most max_bytes (a FIFO would hang a read)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise FormatError(f"{where}: missing file '{os.path.basename(path)}' (the preset is incomplete; "
                          f"re-download or rebuild it)") from None
    if not stat.S_ISREG(st.st_mode):
        raise FormatError(f"{where}: '{os.path.basename(path)}' is not a regular file")
    if st.st_size > max_bytes:
        raise FormatError(f"{where}: '{os.path.basename(path)}' has {st.st_size} bytes; the limit is {max_bytes}")


# --------------------------------------------------------------------------------------------------
# Packs
# --------------------------------------------------------------------------------------------------
def open_pack(zip_path):
    """(open file, ZipFile) of a pack: a regular file of at most MAX_PACK_FILE_BYTES that is a zip."""
    where = f"pack '{zip_path}'"
    f = open_regular(zip_path, MAX_PACK_FILE_BYTES, "pack")
    try:
        z = zipfile.ZipFile(f)
    except Exception as exc:
        f.close()
        raise FormatError(f"{where} is not a zip file ({exc})") from None
    return f, z


def pack_members(z, zip_path):
    """{slug: {file name: ZipInfo}} of a pack, after the central-directory checks (pass 1)."""
    where = f"pack '{zip_path}'"
    infos = z.infolist()
    if len(infos) > MAX_PACK_MEMBERS:
        raise FormatError(f"{where}: {len(infos)} members; a pack has at most {MAX_PACK_MEMBERS}; refusing the pack")
    out = {}
    total = 0
    for info in infos:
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
        if not FILE_NAME.match(folder) or not FILE_NAME.match(fname) or not fname.endswith(PACK_SUFFIXES):
            raise FormatError(f"{where}: member '{name}' is not a preset file; refusing the pack")
        if info.flag_bits & 0x1:
            raise FormatError(f"{where}: member '{name}' is encrypted; refusing the pack")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise FormatError(f"{where}: member '{name}' uses an unsupported compression; refusing the pack")
        if info.file_size > MAX_MEMBER_BYTES:
            raise FormatError(f"{where}: member '{name}' is {info.file_size} bytes; the limit per member is "
                              f"{MAX_MEMBER_BYTES}")
        total += info.file_size
        if total > MAX_PACK_BYTES:
            raise FormatError(f"{where}: its members hold more than {MAX_PACK_BYTES} bytes (the limit of a pack)")
        if fname in out.setdefault(folder, {}):
            raise FormatError(f"{where}: member '{name}' is repeated; refusing the pack")
        out[folder][fname] = info
    if not out:
        raise FormatError(f"{where}: no presets in it")
    return out


class _Budget:
    def __init__(self, where):
        self.where = where
        self.total = 0

    def read(self, z, info):
        """The member's bytes, inflated in bounded chunks: its TRUE size counts against the limits."""
        name = info.filename
        data = bytearray()
        try:
            with z.open(info) as f:
                while True:
                    chunk = f.read(1 << 16)
                    if not chunk:
                        break
                    data += chunk
                    self.total += len(chunk)
                    if len(data) > MAX_MEMBER_BYTES:
                        raise FormatError(f"{self.where}: member '{name}' inflates beyond the limit of "
                                          f"{MAX_MEMBER_BYTES} bytes per member; refusing the pack")
                    if self.total > MAX_PACK_BYTES:
                        raise FormatError(f"{self.where}: its members inflate beyond {MAX_PACK_BYTES} bytes "
                                          f"(the limit of a pack); refusing the pack")
        except BrdfmixError:
            raise
        except Exception as exc:
            raise FormatError(f"{self.where}: member '{name}' is corrupt ({exc})") from None
        if len(data) != info.file_size:
            raise FormatError(f"{self.where}: member '{name}' inflates to {len(data)} bytes, not the {info.file_size} "
                              f"its header states; refusing the pack")
        return bytes(data)


def extract_pack(z, zip_path, members, staging):
    """Pass 2: for each preset, its preset.json (schema-checked), then the files it lists, into
    staging/SLUG/. A member the preset does not list is refused. -> {slug: checked meta}."""
    where = f"pack '{zip_path}'"
    budget = _Budget(where)
    metas = {}
    for folder in sorted(members):
        files = members[folder]
        if PRESET_FILE not in files:
            raise FormatError(f"{where}: folder '{folder}' has no {PRESET_FILE}")
        data = budget.read(z, files[PRESET_FILE])
        if len(data) > MAX_PRESET_JSON:
            raise FormatError(f"{where}: {folder}/{PRESET_FILE} has {len(data)} bytes; the limit is {MAX_PRESET_JSON}")
        meta = check_preset_meta(parse_json(data, f"{where}: {folder}/{PRESET_FILE}"), f"{where}: preset '{folder}'")
        listed = set(meta["files"]) | {PRESET_FILE}
        extra = sorted(set(files) - listed)
        if extra:
            raise FormatError(f"{where}: member '{folder}/{extra[0]}' is not listed by {folder}/{PRESET_FILE}; "
                              f"refusing the pack")
        os.mkdir(os.path.join(staging, folder))
        with open(os.path.join(staging, folder, PRESET_FILE), "wb") as f:
            f.write(data)
        for fname in sorted(files):
            if fname == PRESET_FILE:
                continue
            content = budget.read(z, files[fname])
            with open(os.path.join(staging, folder, fname), "wb") as f:
                f.write(content)
        metas[folder] = meta
    return metas


def check_library_target(library):
    """InvalidArgument when `library` exists and is not a folder."""
    if os.path.lexists(library) and not os.path.isdir(library):
        raise InvalidArgument(f"preset library '{library}' is not a folder")
