"""Pictures people look at: tone-mapped image slices and labelled contact sheets (PNG via the native write_image)."""

import os
import textwrap
from pathlib import Path

import numpy as np

from . import limits
from .errors import InvalidArgument
from .native import native

_BUNDLED_FONT = Path(__file__).resolve().parent.parent / "fonts" / "DejaVuSans.ttf"  # the wheel carries it
_FONT_CANDIDATES = (
    _BUNDLED_FONT,
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:/Windows/Fonts/arial.ttf",
)


def label_font():
    """A TrueType font for labels: BRDFMIX_FONT, else the wheel's DejaVu Sans, else a common system font,
    else "" (draw_text then says no font was given)."""
    env = os.environ.get("BRDFMIX_FONT")
    if env:
        return env
    for candidate in _FONT_CANDIDATES:
        if Path(candidate).is_file():
            return str(candidate)
    return ""


def srgb_oetf(linear):
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)


def tone_map_slice(rgb, valid=None):
    """Display mapping of a BRDF slice (1/sr, huge dynamic range): Reinhard x / (1 + x), then sRGB.
    The same fixed mapping for every material keeps sheets comparable; invalid pixels show magenta."""
    rgb = np.asarray(rgb, dtype=np.float32)
    out = srgb_oetf(rgb / (1.0 + rgb)).astype(np.float32)
    if valid is not None:
        bad = ~np.asarray(valid, dtype=bool)
        out[bad] = (1.0, 0.0, 1.0)
    return out


def contact_sheet(images, labels, path, columns=None, cell=128, label_height=18, title=None):
    """Writes a labelled grid of (h, w, 3) display-ready images (values in [0, 1]) to `path` (PNG/EXR).
    cell: 8 .. 1024 pixels; columns: 1 .. 1024 (more columns than images: one row)."""
    n = len(images)
    if n == 0:
        raise InvalidArgument("contact_sheet needs at least one image")
    cell = limits.integer("cell", cell, *limits.SHEET_CELL)
    if columns is not None:
        columns = limits.integer("columns", columns, *limits.SHEET_COLUMNS)
    columns = min(columns or int(np.ceil(np.sqrt(n * 1.6))), n)
    rows = int(np.ceil(n / columns))
    pad = 4
    limits.check_memory(
        f"a contact sheet of {rows} x {columns} cells of {cell} px",
        (columns * (cell + pad) + pad) * (rows * (cell + label_height + pad) + 200) * 3 * 4 * 2,
        "choose a smaller --cell",
    )
    title_lines = textwrap.wrap(title, max(20, (columns * (cell + pad)) // 9)) if title else []
    title_h = 22 * len(title_lines) + (6 if title_lines else 0)
    width = columns * (cell + pad) + pad
    height = title_h + rows * (cell + label_height + pad) + pad
    sheet = np.full((height, width, 3), 0.12, dtype=np.float32)
    font = label_font()
    for k, (img, label) in enumerate(zip(images, labels)):
        r, c = divmod(k, columns)
        y0 = title_h + pad + r * (cell + label_height + pad)
        x0 = pad + c * (cell + pad)
        sheet[y0 : y0 + cell, x0 : x0 + cell] = _resize_nearest(np.asarray(img, dtype=np.float32), cell)
        limit = max(4, cell // 7)
        text = label if len(label) <= limit else label[: limit - 2] + ".."
        native.draw_text(sheet, x0 + 2, y0 + cell + label_height - 5, text, 12, (0.92, 0.92, 0.92), font)
    for k, line in enumerate(title_lines):
        native.draw_text(sheet, pad + 2, 20 + 22 * k, line, 16, (1.0, 1.0, 1.0), font)
    native.write_image(os.fspath(path), sheet)
    return sheet


def _resize_nearest(img, size):
    h, w = img.shape[:2]
    ys = (np.arange(size) * h // size).clip(0, h - 1)
    xs = (np.arange(size) * w // size).clip(0, w - 1)
    return img[ys][:, xs, :3]


def slice_sheet(base, path, columns=None, cell=128, title=None):
    """Contact sheet of a SliceBase's slices, tone-mapped and labelled with the material names."""
    images = [
        tone_map_slice(base.image(i), base.valid[i].reshape(base.rows, base.cols)) for i in range(len(base.names))
    ]
    return contact_sheet(images, list(base.names), path, columns=columns, cell=cell, title=title)
