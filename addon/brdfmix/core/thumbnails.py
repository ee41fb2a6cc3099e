"""Preview thumbnails of a database's materials, rendered by brdfmix's reference renderer and cached
on disk (Blender cannot render material previews in background mode, docs/BLENDER.md).

    cache = ThumbnailCache(cache_dir)                  # <cache_dir>/thumbnails/<database hash>/...
    pixels = cache.get(db, "gold-polished")            # (96, 96, 4) uint8 sRGB RGBA, top row first
    render_all(db, cache, progress=..., on_thumbnail=lambda name, px: ...)

Every material is lit the same way (three directional lights: key, fill, rim, plus a dim uniform
ambient environment so that polished metals show their colour instead of black) with one fixed
exposure, so thumbnails compare: a dark material looks dark. Radiance L is tone-mapped as
1 - exp(-L) (no hard clip on highlights), then encoded with the sRGB transfer function.
Entries are keyed by the database's content hash (Database.identity), the material name, the size
and the lighting, so a changed database never shows stale pictures. Writes are atomic.
"""

from pathlib import Path

import numpy as np

from .cache import content_key, default_cache_dir, save_array_atomically

THUMBNAIL_FORMAT = 1
DEFAULT_SIZE = 96
ICON_SIZE = 32  # Blender's small icons (list rows)
AMBIENT = 0.35  # uniform environment radiance
ENV_SAMPLES = 64  # looks as 256 do at 96 px, 5x faster (~0.25 s a thumbnail)
LIGHTING = "key-fill-rim-ambient-1"


def _unit(v):
    v = np.asarray(v, dtype=float)
    return tuple(float(x) for x in v / np.linalg.norm(v))


def three_lights():
    """[(direction_to_light (camera frame: x right, y up, z to camera), irradiance_rgb)] * 3: a key
    light from the upper left front, a dim fill from the right and a rim light from behind."""
    return [
        (_unit((-0.55, 0.6, 0.8)), (2.2, 2.2, 2.2)),
        (_unit((0.9, -0.1, 0.5)), (0.6, 0.6, 0.6)),
        (_unit((0.3, 0.6, -0.75)), (1.4, 1.4, 1.4)),
    ]


def srgb_encode(linear):
    """The sRGB transfer function (IEC 61966-2-1) of values in [0, 1]."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def tone_map(rgba):
    """(h, w, 4) linear radiance RGBA -> (h, w, 4) uint8 display RGBA (alpha kept)."""
    rgba = np.asarray(rgba, dtype=np.float64)
    out = np.empty(rgba.shape, dtype=np.uint8)
    display = srgb_encode(1.0 - np.exp(-np.clip(rgba[..., :3], 0.0, None)))
    out[..., :3] = np.round(display * 255.0)
    out[..., 3] = np.round(np.clip(rgba[..., 3], 0.0, 1.0) * 255.0)
    return out


def render_thumbnail(values, valid, size=DEFAULT_SIZE):
    """One table (values (3, 90, 90, 180) float32, valid (90, 90, 180)) -> (size, size, 4) uint8."""
    from .bridge import render_reference

    return tone_map(
        render_reference(
            values, valid, size=int(size), lights=three_lights(), environment=AMBIENT, env_samples=ENV_SAMPLES
        )
    )


def render_model_thumbnail(model, size=DEFAULT_SIZE, supersampling=2):
    """A fitted lobe model (a preset's bake; core/bridge.py model dict), lit and tone-mapped exactly
    as the database thumbnails -> (size, size, 4) uint8. The analytic model is cheap, so 2 x 2
    supersampling smooths the rim."""
    from .bridge import render_model

    return tone_map(
        render_model(
            model,
            size=int(size),
            lights=three_lights(),
            environment=AMBIENT,
            env_samples=ENV_SAMPLES,
            supersampling=int(supersampling),
        )
    )


def preview_pixels(rgba):
    """(h, w, 4) uint8 top row first -> flat float32 in [0, 1], bottom row first (the order of
    Blender's ImagePreview.image_pixels_float)."""
    rgba = np.asarray(rgba)
    return np.ascontiguousarray(rgba[::-1], dtype=np.float32).reshape(-1) / np.float32(255.0)


def icon(rgba, size=ICON_SIZE):
    """A thumbnail shrunk to (size, size, 4) uint8 by averaging pixel blocks (premultiplied by alpha,
    so the transparent corners do not darken the rim); size must divide the thumbnail's."""
    rgba = np.asarray(rgba, dtype=np.float64)
    h, w = rgba.shape[:2]
    if h % size or w % size:
        from .errors import InvalidArgument

        raise InvalidArgument(f"icon size {size} does not divide the thumbnail's {w} x {h}")
    alpha = rgba[..., 3:4] / 255.0
    premult = np.concatenate([rgba[..., :3] * alpha, alpha], axis=-1)
    blocks = premult.reshape(size, h // size, size, w // size, 4).mean(axis=(1, 3))
    a = blocks[..., 3:4]
    rgb = np.where(a > 0, blocks[..., :3] / np.maximum(a, 1e-12), 0.0)
    return np.round(np.concatenate([rgb, a * 255.0], axis=-1)).clip(0, 255).astype(np.uint8)


class ThumbnailCache:
    """Thumbnails under `root/thumbnails/<content hash>/<key>.npy` (uint8 RGBA arrays)."""

    def __init__(self, root=None, size=DEFAULT_SIZE):
        self.root = Path(root) if root else default_cache_dir()
        self.size = int(size)
        if not 8 <= self.size <= 1024:
            from .errors import InvalidArgument

            raise InvalidArgument(f"thumbnail size must be between 8 and 1024 pixels, got {size}")
        self._identities = {}

    def identity(self, database):
        """The database's identity (computed once per Database object)."""
        key = id(database)
        if key not in self._identities:
            self._identities[key] = (database, database.identity())
        return self._identities[key][1]

    def path(self, identity, name):
        key = content_key(THUMBNAIL_FORMAT, identity["content_hash"], name, self.size, LIGHTING)
        return self.root / "thumbnails" / identity["content_hash"] / f"{key}.npy"

    def load(self, identity, name):
        """The cached thumbnail or None (absent, unreadable or of another shape)."""
        try:
            pixels = np.load(self.path(identity, name), allow_pickle=False)
        except (OSError, ValueError, EOFError):
            return None
        if pixels.shape != (self.size, self.size, 4) or pixels.dtype != np.uint8:
            return None
        return pixels

    def get(self, database, name):
        """The thumbnail of material `name`, rendered and stored when missing. A read-only or full
        cache folder is not an error (the picture is then rendered again next time)."""
        identity = self.identity(database)
        pixels = self.load(identity, name)
        if pixels is None:
            values, valid = database.table(name)
            pixels = render_thumbnail(values, valid, self.size)
            try:
                save_array_atomically(self.path(identity, name), pixels)
            except OSError:
                pass
        return pixels


def render_all(database, cache, names=None, progress=None, on_thumbnail=None):
    """Thumbnails of `names` (default: all materials, in database order) -> {name: pixels}.

    progress(fraction, status) -> bool: returning False stops (brdfmix Cancelled is raised);
    on_thumbnail(name, pixels) is called as each one is ready (cached ones first come fast)."""
    names = list(database.names if names is None else names)
    out = {}
    for i, name in enumerate(names):
        if progress is not None and progress(i / max(len(names), 1), f"thumbnail {name}") is False:
            from .errors import Cancelled

            raise Cancelled()
        pixels = cache.get(database, name)
        out[name] = pixels
        if on_thumbnail is not None:
            on_thumbnail(name, pixels)
    if progress is not None:
        progress(1.0, "thumbnails done")
    return out
