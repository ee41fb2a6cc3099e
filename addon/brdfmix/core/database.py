"""Databases of measured materials: the Python face of the native `Database`, plus cached slices.

db = open_database("builtin")         # or a MERL .binary folder, an NBRDF folder, or one file
db.names                              # ordered material names
db.table(name)                        # (values (3, 90, 90, 180) float32 1/sr, valid (90, 90, 180) uint8)
db.slices("native")                   # SliceBase with X (N, rows*cols*3), cached on disk
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import numpy.typing as npt

from . import limits
from .cache import CACHE_FORMAT, ArrayPairCache, SliceCache, TextCache, content_key
from .errors import KNOB, InvalidArgument, argument_error
from .hints import Json, PathLike, Progress, Table
from .native import native

DEFAULT_UNIFORM_RESOLUTION = 512  # the thesis' slices (ALTA, 512 x 512)


def parse_resolution(resolution: int | str) -> int:
    """'native' -> 0; 'uniform' -> 512; 'uniform N', 'uniform:N', 'N' or an int N >= 2 -> N."""
    if isinstance(resolution, (int, np.integer)) and not isinstance(resolution, bool):
        value = int(resolution)
    else:
        text = str(resolution).strip().lower().replace(":", " ").replace("=", " ")
        parts = text.split()
        if parts == ["native"]:
            return 0
        if parts == ["uniform"]:
            return DEFAULT_UNIFORM_RESOLUTION
        if len(parts) == 2 and parts[0] == "uniform":
            parts = parts[1:]
        try:
            value = int(parts[0]) if len(parts) == 1 else None
        except ValueError:
            value = None
        if value is None:
            raise InvalidArgument(f"slice resolution {resolution!r} is not 'native', 'uniform' or 'uniform N'")
    if value != 0 and not 2 <= value <= 4096:
        raise InvalidArgument(f"uniform slice resolution must be between 2 and 4096, got {value}")
    return value


def slices_bytes(resolution, n_materials, itemsize=4, copies=1):
    """Bytes of a slice base at `resolution` (parse_resolution's value) for n_materials: `copies`
    feature arrays of `itemsize` bytes per value plus the validity mask (one while it is built)."""
    side = 90 if resolution == 0 else int(resolution)
    per = side * side
    return n_materials * per * (3 * itemsize * copies + 1) + per * 3 * 4 * 2


def check_slices_memory(resolution, n_materials, itemsize=4, copies=1):
    """InvalidArgument (with the estimate) when the slices would exceed limits.memory_limit()."""
    need = slices_bytes(resolution, n_materials, itemsize, copies)
    limits.check_memory(
        f"{resolution_label(resolution)} slices of {n_materials} materials",
        need,
        "choose a smaller resolution ('native' or 'uniform N' with a smaller N)",
    )


def resolution_label(resolution):
    return "native" if resolution == 0 else f"uniform {resolution}"


@dataclass(frozen=True)
class SliceBase:
    """The slice base of docs/PIPELINE.md §1: one image slice per material (row), flattened HWC."""

    names: tuple
    X: np.ndarray  # (N, rows * cols * 3) float32
    valid: np.ndarray  # (N, rows * cols) uint8
    rows: int
    cols: int
    resolution: int  # 0 = native

    def image(self, index: int) -> np.ndarray:
        """(rows, cols, 3) view of material `index`'s slice (theta_d down, theta_h across)."""
        return self.X[index].reshape(self.rows, self.cols, 3)

    def common_valid_features(self) -> np.ndarray:
        """Boolean mask over the H features valid in every material (invalid ones are never used as numbers)."""
        px = np.all(self.valid.astype(bool), axis=0)
        return np.repeat(px, 3)


class Database:
    """An ordered, named set of materials from one source (wraps the native Database)."""

    def __init__(self, native_db: Any, cache_dir: PathLike | None = None) -> None:
        self._db = native_db
        self._cache = SliceCache(cache_dir)
        self._tables = ArrayPairCache(cache_dir, folder="tables")
        self._hashes = TextCache(cache_dir, folder="identity")
        self._names = tuple(native_db.names)

    # --- identity -------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return self._names

    @property
    def kind(self) -> str:
        return self._db.kind

    @property
    def path(self) -> str:
        return self._db.path

    def __len__(self) -> int:
        return len(self._names)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __contains__(self, name: object) -> bool:
        return name in self._names

    def __repr__(self) -> str:
        return f"<brdfmix.Database {self.kind} '{self.path}' with {len(self)} materials>"

    def _material_stamps(self):
        """Per-material content identity, for cache keys and recipes."""
        stamps = self._db.stamps
        if self.kind == "builtin":  # built-in content is the code: key it by the native module's build
            so = Path(native.__file__)
            st = so.stat()
            build = (so.name, st.st_size, st.st_mtime_ns)
            return {name: [stamp, build] for name, stamp in zip(self._names, stamps)}
        if self.kind == "nbrdf":  # .h5 + .json per material
            return {name: [stamps[2 * i], stamps[2 * i + 1]] for i, name in enumerate(self._names)}
        return {name: [stamps[i]] for i, name in enumerate(self._names)}

    def identity(self) -> Json:
        """Name and content hash of this database (recipes record it). The hash covers the names and
        the native slices' bytes: the same materials give the same hash on any machine, wherever
        the files live, and any change to a material's data changes it. Computing it reads every
        slice, so it is cached on disk keyed by the files' stamps (path, size, mtime_ns of each, as
        the slices are): a changed, touched or moved file recomputes it."""
        key = content_key(CACHE_FORMAT, "identity", self.kind, list(self._names), self._material_stamps())
        digest = self._hashes.load(key)
        if digest is None or len(digest) != 32 or any(c not in "0123456789abcdef" for c in digest):
            digest = self._content_hash()
            self._hashes.store(key, digest)
        return {"kind": self.kind, "path": self.path, "materials": len(self), "content_hash": digest}

    def _content_hash(self):
        import hashlib

        base = self.slices("native")
        h = hashlib.sha256()
        h.update("\n".join(self._names).encode("utf-8"))
        h.update(np.ascontiguousarray(base.X).tobytes())
        h.update(np.ascontiguousarray(base.valid).tobytes())
        return h.hexdigest()[:32]

    # --- materials ------------------------------------------------------------------------
    def material(self, name: str) -> Any:
        """The native Material; an unknown name raises InvalidArgument suggesting the closest one."""
        return self._db.material(name)

    def table(self, name: str, cache: bool = True) -> Table:
        """(values (3, 90, 90, 180) float32 in 1/sr, valid (90, 90, 180) uint8) on the MERL grid.

        Tables that are computed (NBRDF networks evaluated on the whole grid, built-in models
        tabulated: 0.1-1 s each) are cached on disk beside the slices (19 MB each), keyed by the
        material's content, when `cache` (the materials a user blends; a pass over the whole
        database passes cache=False). MERL .binary files are read directly (the file is the table)."""
        material = self._db.material(name)
        if self.kind not in ("nbrdf", "builtin"):
            return material.table()
        key = content_key(CACHE_FORMAT, "table", self.kind, name, self._material_stamps()[name])
        cached = self._tables.load(key)
        if cached is not None:
            return np.array(cached[0]), np.array(cached[1])  # writable copies, the map released
        values, valid = material.table()
        if cache:
            self._tables.store(key, values, valid)
        return values, valid

    def export(self, name: str, path: PathLike, overwrite: bool = False) -> str:
        """Writes material `name` as a MERL .binary at `path` (atomically; refuses to replace a file
        unless overwrite=True)."""
        path = os.fspath(path)
        if os.path.exists(path) and not overwrite:
            raise argument_error(f"'{path}' exists; choose another name or pass {KNOB}", "overwrite", "True")
        native.export_merl(self._db.material(name), path)
        return path

    # --- slices ---------------------------------------------------------------------------
    def slices(
        self,
        resolution: int | str = "native",
        progress: Progress | None = None,
        use_cache: bool = True,
        dtype: npt.DTypeLike = np.float32,
    ) -> SliceBase:
        """The slice base at `resolution` ('native', 'uniform', 'uniform N' or N).

        Cached per material on disk; `progress(fraction, status)` may return False to cancel.
        dtype: of X (float64 for numerics that need it, built without a float32 copy first)."""
        res = parse_resolution(resolution)
        if not self._names:
            raise InvalidArgument(f"database '{self.path}' has no materials")
        check_slices_memory(res, len(self._names), np.dtype(dtype).itemsize)
        stamps = self._material_stamps()
        keys = [content_key(CACHE_FORMAT, "slice", res, self.kind, n, stamps[n]) for n in self._names]
        cached = [self._cache.load(k) if use_cache else None for k in keys]
        missing = [i for i, c in enumerate(cached) if c is None]
        if len(missing) == len(self._names):
            all_rgb, all_valid = self._db.slice_base(res, progress)
            rows = [(all_rgb[i], all_valid[i]) for i in range(len(self._names))]
            del all_rgb, all_valid
        else:
            rows = list(cached)
        del cached
        if len(missing) < len(self._names):
            for done, i in enumerate(missing):
                if progress is not None and progress(done / len(missing), f"slices: {self._names[i]}") is False:
                    raise native.Cancelled()
                rgb, ok = self._db.material_at(i).slice(res)
                rows[i] = (rgb.reshape(-1), ok.reshape(-1))
        if use_cache:
            for i in missing:
                self._cache.store(keys[i], rows[i][0], rows[i][1])
        X = np.empty((len(rows), rows[0][0].size), dtype=dtype)
        valid = np.empty((len(rows), rows[0][1].size), dtype=np.uint8)
        for i in range(len(rows)):  # row by row, releasing each cached memory map once copied
            X[i], valid[i] = rows[i]
            rows[i] = None
        n = 90 if res == 0 else res
        return SliceBase(self._names, X, valid, n, n, res)


def open_database(path_or_builtin: PathLike = "builtin", cache_dir: PathLike | None = None) -> Database:
    """Opens 'builtin', 'builtin:N' (N deterministic, physically based random materials of the built-in
    families, named by what they are, e.g. 'red-plastic-glossy-0012'), a folder of MERL .binary files,
    a folder of NBRDF networks, or one file."""
    return Database(native.Database.open(path_or_builtin), cache_dir=cache_dir)
