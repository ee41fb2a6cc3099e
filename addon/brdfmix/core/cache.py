"""On-disk cache of per-material image slices, keyed by the material's content (file size and
modification time, or the native module's build for built-in materials) and the slice setting.

A second open of a 100-material database loads memory-mapped .npy files (milliseconds); a changed
file gets a new key, so stale entries are never read. Writes go to a temporary file, then rename.
"""

import hashlib
import json
import os
import sys
from pathlib import Path

import numpy as np

from . import atomic
from .errors import InvalidArgument

CACHE_FORMAT = 1


def default_cache_dir():
    """BRDFMIX_CACHE_DIR, else the platform's user cache folder."""
    env = os.environ.get("BRDFMIX_CACHE_DIR")
    if env:
        return Path(env)
    if sys.platform == "win32":
        return Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local")) / "brdfmix" / "cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "brdfmix"
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "brdfmix"


def content_key(*parts):
    """A stable hex digest of JSON-serialisable parts."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode("utf-8")).hexdigest()[:40]


def save_array_atomically(path, array):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic.atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, np.ascontiguousarray(array))


class ArrayPairCache:
    """Pairs of arrays (data, valid) under `root/<folder>/<key>.<what>.npy`."""

    folder = "slices"

    def __init__(self, root=None, folder=None):
        self.root = Path(root) if root is not None else default_cache_dir()
        if folder is not None:
            self.folder = folder

    def _path(self, key, what):
        return self.root / self.folder / f"{key}.{what}.npy"

    def contains(self, key):
        return self._path(key, "rgb").is_file() and self._path(key, "valid").is_file()

    def load(self, key):
        """(rgb, valid) memory-mapped read-only, or None when absent or unreadable."""
        try:
            rgb = np.load(self._path(key, "rgb"), mmap_mode="r")
            valid = np.load(self._path(key, "valid"), mmap_mode="r")
        except (OSError, ValueError):
            return None
        return rgb, valid

    def store(self, key, rgb, valid):
        """Best effort: a read-only or full cache folder must not stop the user's work."""
        try:
            save_array_atomically(self._path(key, "valid"), valid)
            save_array_atomically(self._path(key, "rgb"), rgb)
        except OSError:
            pass


class TextCache:
    """Short text values (content hashes) under `root/<folder>/<key>.txt`, keyed like the slices by
    file stamps: what costs a pass over the data is paid once per content, not once per process."""

    def __init__(self, root=None, folder="identity"):
        self.root = Path(root) if root is not None else default_cache_dir()
        self.folder = folder

    def _path(self, key):
        return self.root / self.folder / f"{key}.txt"

    def load(self, key):
        """The stored text, or None when absent or unreadable."""
        try:
            return self._path(key).read_text(encoding="ascii").strip() or None
        except (OSError, ValueError):
            return None

    def store(self, key, text):
        """Best effort, atomically (a cache that cannot be written only costs the recomputation)."""
        path = self._path(key)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic.write_text(path, text)
        except (OSError, InvalidArgument):  # unwritable, or the folder replaced by a file meanwhile
            pass


class SliceCache(ArrayPairCache):
    """Per-material slice arrays under `root/slices/<key>.npy`."""

    folder = "slices"
