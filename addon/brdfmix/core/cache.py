"""On-disk cache of per-material image slices, keyed by the material's content (file size and
modification time, or the native module's build for built-in materials) and the slice setting.

A second open of a 100-material database loads memory-mapped .npy files (milliseconds); a changed
file gets a new key, so stale entries are never read. Writes go to a temporary file, then rename.
"""

import hashlib
import json
import os
import sys
import threading
from collections import OrderedDict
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


class MaterialCache:
    """What is derived once per database material (its fit samples, the Fresnel check's renders): an
    LRU in memory (max_items) over array pairs on disk under `folder` (`disk`: a folder, True =
    default_cache_dir(), False or None = memory only), so a material is processed once per machine.
    Subclasses make the keys: _key(...) in memory, _disk_key(key) on disk. Thread-safe."""

    folder = None

    def __init__(self, max_items, disk=True):
        self.max_items = int(max_items)
        self._items = OrderedDict()
        self._lock = threading.Lock()
        self.disk = (
            None if disk is False or disk is None else ArrayPairCache(None if disk is True else disk, self.folder)
        )

    def __len__(self):
        return len(self._items)

    def clear(self):
        with self._lock:
            self._items.clear()

    def _memory(self, key):
        """The item in memory (now the most recently used), or None."""
        with self._lock:
            hit = self._items.get(key)
            if hit is not None:
                self._items.move_to_end(key)
            return hit

    def _remember(self, key, item):
        """Keeps item (or the one another thread kept first) as the most recently used. -> that item"""
        with self._lock:
            item = self._items.setdefault(key, item)
            self._items.move_to_end(key)
            while len(self._items) > max(1, self.max_items):
                self._items.popitem(last=False)
        return item

    def _stored_pair(self, key):
        """The (data, valid) arrays on disk under key (memory-mapped), or None."""
        return None if self.disk is None else self.disk.load(self._disk_key(key))

    def _is_stored(self, key):
        with self._lock:
            if key in self._items:
                return True
        return self.disk is not None and self.disk.contains(self._disk_key(key))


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
