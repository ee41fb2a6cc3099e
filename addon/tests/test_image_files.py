"""The native image files (tinyexr + stb, native/src/oiio/image_io.cpp): float EXR kept exactly, the
channel layout OpenEXR readers expect (checked on the file's own header, parsed here), 8-bit PNG
quantisation, label text, and readable errors. Blender reading these files is in
blender_tests/test_native_in_blender.py."""

import math
import struct
from pathlib import Path

import numpy as np
import pytest

from brdfmix.core.errors import BrdfmixIOError, FormatError, InvalidArgument
from brdfmix.core.native import native
from brdfmix.core.pictures import label_font


def exr_header(path):
    """{attribute name: (type, raw value)} of a single-part EXR header (OpenEXR file layout spec)."""
    data = Path(path).read_bytes()
    assert data[:4] == b"\x76\x2f\x31\x01"
    attrs, pos = {}, 8
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        tend = data.index(b"\0", end + 1)
        size = struct.unpack_from("<i", data, tend + 1)[0]
        attrs[data[pos:end].decode()] = (data[end + 1 : tend].decode(), data[tend + 5 : tend + 5 + size])
        pos = tend + 5 + size
    return attrs


def channel_list(raw):
    """chlist: (name, pixel type) entries, each name NUL-terminated then 16 bytes; a final NUL."""
    out, pos = [], 0
    while raw[pos] != 0:
        end = raw.index(b"\0", pos)
        out.append((raw[pos:end].decode(), struct.unpack_from("<i", raw, end + 1)[0]))
        pos = end + 1 + 16
    return out


@pytest.mark.parametrize(
    "channels, names",
    [
        (1, ["Y"]),
        (2, ["G", "R"]),
        (3, ["B", "G", "R"]),
        (4, ["A", "B", "G", "R"]),
        (5, ["A", "B", "G", "R", "channel4"]),
    ],
)
def test_exr_keeps_floats_exactly_and_stores_sorted_named_channels(tmp_path, channels, names):
    rng = np.random.default_rng(channels)
    px = rng.normal(0, 100, (9, 13, channels)).astype(np.float32)
    px[0, 0, 0], px[0, 1, 0], px[1, 0, 0] = np.inf, -np.inf, 1e-42  # non-finite and subnormal survive
    path = tmp_path / "x.exr"
    native.write_image(str(path), px)
    back = np.asarray(native.read_image(str(path)))
    assert back.shape == px.shape and back.dtype == np.float32
    np.testing.assert_array_equal(back, px)
    header = exr_header(path)
    assert [n for n, _ in channel_list(header["channels"][1])] == names  # OpenEXR needs sorted names
    assert all(t == 2 for _, t in channel_list(header["channels"][1]))  # FLOAT, not HALF
    assert header["compression"] == ("compression", b"\x03")  # ZIP (lossless)
    xmin, ymin, xmax, ymax = struct.unpack("<4i", header["dataWindow"][1])
    assert (xmax - xmin + 1, ymax - ymin + 1) == (13, 9)
    assert header["lineOrder"][1] == b"\x00"  # increasing y: first row on top


def test_exr_bytes_depend_only_on_pixels(tmp_path):
    px = np.linspace(0, 1, 4 * 6 * 3, dtype=np.float32).reshape(4, 6, 3)
    native.write_image(str(tmp_path / "a.exr"), px)
    native.write_image(str(tmp_path / "b.exr"), px)
    assert (tmp_path / "a.exr").read_bytes() == (tmp_path / "b.exr").read_bytes()


def test_png_stores_8_bits_of_clamped_values(tmp_path):
    v = np.array([-1.0, 0.0, 0.4 / 255, 0.6 / 255, 0.5, 1.0, 2.0, math.nan, 0.2], np.float32)
    px = np.stack([v, v[::-1], np.full_like(v, 0.75)], axis=-1).reshape(1, 9, 3)
    path = tmp_path / "x.png"
    native.write_image(str(path), px)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    back = np.asarray(native.read_image(str(path)))
    expected = np.round(np.clip(np.nan_to_num(px, nan=0.0), 0, 1) * 255) / 255
    assert back.shape == (1, 9, 3)
    np.testing.assert_allclose(back, expected, atol=1e-7)


def test_labels_draw_inside_their_box_only(tmp_path):
    font = label_font()
    assert font and Path(font).is_file()
    img = np.zeros((40, 120, 3), np.float32)
    native.draw_text(img, 10, 30, "Gold 0.5", 16, (1.0, 0.5, 0.25), font)
    ink = np.argwhere(img[..., 0] > 0)
    assert len(ink) > 50
    assert ink[:, 0].max() <= 30 + 5 and ink[:, 0].min() >= 30 - 16  # rows: ascent above the baseline
    assert ink[:, 1].min() >= 10 and ink[:, 1].max() < 10 + 8 * 16
    full = img[img[..., 0] > 0.99]
    np.testing.assert_allclose(full, np.broadcast_to([1.0, 0.5, 0.25], full.shape), atol=0.01)


def test_label_font_is_the_bundled_one_when_nothing_is_set(monkeypatch):
    monkeypatch.delenv("BRDFMIX_FONT", raising=False)
    assert Path(label_font()).name == "DejaVuSans.ttf"


def test_bad_files_and_arguments_are_named(tmp_path):
    with pytest.raises(BrdfmixIOError, match="cannot read image '.*missing.exr'"):
        native.read_image(str(tmp_path / "missing.exr"))
    (tmp_path / "bad.exr").write_bytes(b"\x76\x2f\x31\x01" + b"\0" * 20)
    with pytest.raises(FormatError, match="bad.exr"):
        native.read_image(str(tmp_path / "bad.exr"))
    (tmp_path / "text.png").write_text("not a picture")
    with pytest.raises(FormatError, match="text.png"):
        native.read_image(str(tmp_path / "text.png"))
    with pytest.raises(InvalidArgument, match="unsupported image extension '.tif'"):
        native.write_image(str(tmp_path / "x.tif"), np.zeros((2, 2, 3), np.float32))
    with pytest.raises(InvalidArgument, match="5 channels; PNG holds 1 to 4"):
        native.write_image(str(tmp_path / "x.png"), np.zeros((2, 2, 5), np.float32))
    # No JPEG either way (Debian's stb JPEG decoder is not safe on damaged files: docs/RELIABILITY.md).
    with pytest.raises(InvalidArgument, match=r"unsupported image extension '.jpg'.*\(use .exr or .png\)"):
        native.write_image(str(tmp_path / "x.jpg"), np.zeros((2, 2, 3), np.float32))
    (tmp_path / "photo.png").write_bytes(b"\xff\xd8\xff\xe0" + b"\0" * 60)  # a JPEG, whatever its name
    with pytest.raises(FormatError, match="photo.png': it is a JPEG; brdfmix reads .exr and .png"):
        native.read_image(str(tmp_path / "photo.png"))
    img = np.zeros((8, 8, 3), np.float32)
    with pytest.raises(InvalidArgument, match="no font file given"):
        native.draw_text(img, 0, 6, "x", 8, (1, 1, 1), "")
    with pytest.raises(FormatError, match="text.png' is not a TrueType font"):
        native.draw_text(img, 0, 6, "x", 8, (1, 1, 1), str(tmp_path / "text.png"))
