"""The atlas file's schema and its validating reader (the one validation layer of Atlas.load).

An atlas is an uncompressed (or deflated) .npz: `meta.npy` (uint8 bytes of a JSON object) and the
arrays `labels` (N,) int, `embedding` (N, h) float64, `curve_<algorithm>` (1-D float),
`grid_<method>` (2-D float). Everything is checked before anything large is allocated:

- the file: a regular file (never a FIFO or device), 1 byte .. MAX_BYTES (64 MiB);
- the zip: at most MAX_MEMBERS members, only the names above, each .npy header parsed and its
  dtype and shape checked against the metadata before its bytes are read, CRCs checked;
- the metadata: every field's type and range (names: 3 .. MAX_MATERIALS distinct non-empty strings;
  n_clusters 2 .. N-1 with every cluster used; n_components, n_neighbors 1 .. N-1; params: only the
  known keys, each of its type; database: content hash, kind and material count).

Any failure raises FormatError "atlas 'PATH': FIELD ..." (BrdfmixIOError when the OS refuses).
"""

import os
import re
import zipfile

import numpy as np

from . import limits
from .errors import BrdfmixError, FormatError
from .untrusted import Schema, format_error_from, key_text, open_regular, parse_json, read_npy, value_text

ATLAS_FORMAT = "brdfmix-atlas"
ATLAS_VERSION = 1
MAX_BYTES = 64 << 20
MAX_MEMBERS = 16
MAX_MATERIALS = 100000
MAX_META_BYTES = 16 << 20
_METHODS = ("mds", "isomap", "lle", "pca")
_ALGORITHMS = ("kmeans", "kmedoids")
_HASH = re.compile(r"^[0-9a-f]{8,128}$")


class _Schema(Schema):
    def __init__(self, path):
        super().__init__(f"atlas '{path}': ", " (rebuild it with 'brdfmix atlas')")
        self.path = path


def _check_meta(meta, s):
    if not isinstance(meta, dict):
        s.fail("metadata", f"must be a JSON object, got {type(meta).__name__}")
    if meta.get("format") != ATLAS_FORMAT:
        raise FormatError(f"'{s.path}' is not a brdfmix atlas (format {value_text(meta.get('format'))})")
    if meta.get("version") != ATLAS_VERSION:
        raise FormatError(
            f"atlas '{s.path}' has format version {value_text(meta.get('version'))}; this brdfmix reads "
            f"version {ATLAS_VERSION} (rebuild it with 'brdfmix atlas')"
        )
    known = {
        "format",
        "version",
        "params",
        "names",
        "n_clusters",
        "cluster_algorithm",
        "n_components",
        "n_neighbors",
        "database",
        "curves",
        "grids",
    }
    for key in meta:
        if key not in known:
            s.fail(f"field '{key_text(key)}'", "is unknown")
    for key in sorted(known - set(meta)):
        s.fail(f"field '{key}'", "is missing")
    names = s.typed(meta["names"], "names", (list,), "a list of material names")
    if not 3 <= len(names) <= MAX_MATERIALS:
        s.fail("names", f"must list 3 to {MAX_MATERIALS} materials, got {len(names)}")
    for i, n in enumerate(names):
        if not isinstance(n, str) or not n.strip() or len(n) > 4096:
            s.fail(f"names[{i}]", f"must be a non-empty material name, got {value_text(n)}")
    if len(set(names)) != len(names):
        s.fail("names", "has duplicates")
    n = len(names)
    db = s.typed(meta["database"], "database", (dict,), "an object naming the database")
    for key in db:
        if key not in ("kind", "path", "materials", "content_hash"):
            s.fail(f"database.{key_text(key)}", "is unknown")
    if not isinstance(db.get("content_hash"), str) or not _HASH.match(db["content_hash"]):
        s.fail("database.content_hash", f"must be a hex digest, got {value_text(db.get('content_hash'))}")
    s.typed(db.get("kind"), "database.kind", (str,), "a database kind")
    if db.get("materials") != n or isinstance(db.get("materials"), bool):
        s.fail("database.materials", f"must be {n} (the number of names), got {value_text(db.get('materials'))}")
    if db.get("path") is not None:
        s.typed(db["path"], "database.path", (str,), "a path")
    s.integer(meta["n_clusters"], "n_clusters", 2, n - 1)
    s.choice(meta["cluster_algorithm"], "cluster_algorithm", _ALGORITHMS)
    s.integer(meta["n_components"], "n_components", 1, n - 1)
    s.integer(meta["n_neighbors"], "n_neighbors", 1, n - 1)
    _check_params(s.typed(meta["params"], "params", (dict,), "an object"), s, n)
    for key, choices in (("curves", _ALGORITHMS), ("grids", _METHODS)):
        items = s.typed(meta[key], key, (list,), "a list")
        if len(set(map(str, items))) != len(items):
            s.fail(key, "has duplicates")
        for i, item in enumerate(items):
            s.choice(item, f"{key}[{i}]", choices)


# The Atlas parameters a file records (Atlas.get_params; max_cached_tables is not one: it is memory).
PARAM_NAMES = (
    "method",
    "auto",
    "n_components",
    "n_neighbors",
    "n_clusters",
    "k_min",
    "resolution",
    "normalization",
    "random_state",
    "reduction_input",
)


def _check_params(p, s, n):
    from .database import parse_resolution

    for key in p:
        if key not in PARAM_NAMES:
            s.fail(f"params.{key_text(key)}", "is unknown")
    s.choice(p.get("method"), "params.method", _METHODS)
    s.typed(p.get("auto"), "params.auto", (bool,), "true or false")
    for key in ("n_components", "n_neighbors"):
        s.integer(p.get(key), f"params.{key}", 1, n - 1, optional=True)
    s.integer(p.get("n_clusters"), "params.n_clusters", 2, n - 1, optional=True)
    s.integer(p.get("k_min"), "params.k_min", 2, limits.NEIGHBORS_MAX)
    s.integer(p.get("random_state"), "params.random_state", *limits.RANDOM_STATE)
    s.choice(p.get("normalization"), "params.normalization", ("zscore", "log_relative", "log-relative", "none"))
    s.choice(p.get("reduction_input"), "params.reduction_input", ("normalized", "raw"))
    res = s.typed(p.get("resolution"), "params.resolution", (str, int), "'native' or 'uniform N'")
    try:
        parse_resolution(res)
    except BrdfmixError as exc:
        s.fail("params.resolution", str(exc))


def _member_shapes(meta):
    n, h = len(meta["names"]), meta["n_components"]
    shapes = {"labels": ("i", (n,)), "embedding": ("f", (n, h))}
    for a in meta["curves"]:
        shapes[f"curve_{a}"] = ("f", None)
    for m in meta["grids"]:
        shapes[f"grid_{m}"] = ("f", None)
    return shapes


def read_atlas(path):
    """(metadata dict, {array name: array}) of a valid atlas file; FormatError names file and field."""
    path = os.fspath(path)
    s = _Schema(path)
    with open_regular(path, MAX_BYTES, "atlas") as f:
        try:
            zf = zipfile.ZipFile(f)
        except Exception as exc:  # noqa: BLE001 (reported or recorded below)
            raise FormatError(f"'{path}' is not a brdfmix atlas (not a readable .npz: {exc})") from None
        try:
            with zf:
                return _read_members(zf, s)
        except Exception as exc:  # noqa: BLE001 (reported or recorded below)
            raise format_error_from(exc, f"atlas '{path}'") from None


def _read_members(zf, s):
    infos = zf.infolist()
    if len(infos) > MAX_MEMBERS:
        s.fail("archive", f"has {len(infos)} members; an atlas has at most {MAX_MEMBERS}")
    members = {}
    for info in infos:
        if not info.filename.endswith(".npy") or info.filename[:-4] in members:
            s.fail(f"member '{key_text(info.filename)}'", "is not an atlas array (or is repeated)")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            s.fail(f"member '{info.filename}'", "uses an unsupported compression")
        members[info.filename[:-4]] = info
    if "meta" not in members:
        raise FormatError(f"'{s.path}' is not a brdfmix atlas (no metadata)")
    with zf.open(members["meta"]) as f:
        raw = read_npy(f, f"atlas '{s.path}': meta", MAX_META_BYTES)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        s.fail("meta", "must be a byte string")
    meta = parse_json(raw.tobytes(), f"atlas '{s.path}': metadata")
    _check_meta(meta, s)
    shapes = _member_shapes(meta)
    for name in members:
        if name != "meta" and name not in shapes:
            s.fail(f"member '{key_text(name)}'", "is not listed by the metadata")
    n = len(meta["names"])
    arrays = {}
    for name, (kind, shape) in shapes.items():
        if name not in members:
            s.fail(f"array '{name}'", "is missing")
        limit = 8 * max(n * n, n * meta["n_components"], 1024)
        with zf.open(members[name]) as f:
            a = read_npy(f, f"atlas '{s.path}': array '{name}'", limit)
        if (kind == "i" and a.dtype.kind not in "iu") or (kind == "f" and a.dtype.kind != "f"):
            s.fail(f"array '{name}'", f"must be of {'integer' if kind == 'i' else 'float'} type, got {a.dtype}")
        if shape is not None and a.shape != shape:
            s.fail(f"array '{name}'", f"must have shape {shape} (from the metadata), got {a.shape}")
        if name.startswith("curve_") and (a.ndim != 1 or a.size > n):
            s.fail(f"array '{name}'", f"must be 1-D with at most {n} values, got shape {a.shape}")
        if name.startswith("grid_") and (a.ndim != 2 or max(a.shape, default=0) > n):
            s.fail(f"array '{name}'", f"must be 2-D with at most {n} rows and columns, got shape {a.shape}")
        arrays[name] = a
    labels = arrays["labels"].astype(np.int64)
    k = meta["n_clusters"]
    if labels.min() < 0 or labels.max() >= k:
        s.fail("array 'labels'", f"must be cluster numbers 0 .. {k - 1}, got {labels.min()} .. {labels.max()}")
    used = np.unique(labels).size
    if used != k:
        s.fail("array 'labels'", f"uses {used} of the {k} clusters the metadata states (every cluster has a member)")
    arrays["labels"] = labels
    emb = arrays["embedding"].astype(np.float64)
    if not np.isfinite(emb).all():
        s.fail("array 'embedding'", "has values that are not finite")
    arrays["embedding"] = emb
    for name in arrays:
        if name.startswith(("curve_", "grid_")):
            arrays[name] = arrays[name].astype(np.float64)
    return meta, arrays
