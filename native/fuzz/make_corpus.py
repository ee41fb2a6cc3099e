#!/usr/bin/env python3
"""Writes the seed corpora of the libFuzzer harnesses into native/fuzz/corpus/<reader>/ (small files
only): valid inputs, near misses and the bad-input reproducers. Run from the repository root with
the project's venv (numpy, h5py) and oiiotool on PATH:  .venv/bin/python native/fuzz/make_corpus.py
The harness input formats are described at the top of each fuzz_*.cpp."""

import base64
import json
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "native" / "fuzz" / "corpus"
SCALE = (1.0 / 1500, 1.15 / 1500, 1.66 / 1500)  # MERL channel scales (docs/PIPELINE.md section 0)
FLT_MAX = float(np.finfo(np.float32).max)


def put(reader, name, data):
    d = OUT / reader
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data)


def merl():
    dims = struct.pack("<3i", 90, 90, 180)
    put("merl", "header_only", dims)
    put("merl", "wrong_dims", struct.pack("<3i", 90, 90, 181) + b"\0" * 64)
    put("merl", "negative_dims", struct.pack("<3i", -1, 90, 180))
    put("merl", "short", dims[:7])
    # Stored values as the decoder sees them: valid, missing (-1, NaN, inf), and beyond float32 once
    # scaled (finite in float64, +inf in float32).
    values = [
        0.0,
        0.5,
        1500.0,
        -1.0,
        float("nan"),
        float("inf"),
        -float("inf"),
        1e300,
        5e-324,
        FLT_MAX / SCALE[0],
        FLT_MAX / SCALE[0] * 1.0000001,
        FLT_MAX / SCALE[1],
        1e39,
        -0.0,
    ]
    put("merl", "values", dims + struct.pack(f"<{len(values)}d", *values))
    put("merl", "beyond_float32", dims + struct.pack("<6d", 1e300, 1e300, 1e300, 1e39, 1e39, 1e39))


def pack_nbrdf(json_bytes, h5_bytes):
    return struct.pack("<I", len(json_bytes)) + json_bytes + h5_bytes


def architecture():
    """A Keras Sequential 6-21-21-3 + Lambda exp(x) - 1, as the published networks' .json (written
    here, not copied: no shared data in the repository)."""

    def dense(name, units, act, **kw):
        return {
            "class_name": "Dense",
            "config": dict(name=name, units=units, activation=act, use_bias=True, **kw),
        }

    code = base64.b64encode(b"\xe3\x01\x00\x00\x00tf.math.exp(x) - 1").decode()
    layers = [
        dense("dense_1", 21, "relu", batch_input_shape=[None, 6]),
        dense("dense_2", 21, "relu"),
        dense("dense_3", 3, "linear"),
        {"class_name": "Lambda", "config": {"name": "lambda_1", "function": [code, None, None]}},
    ]
    return json.dumps({"class_name": "Sequential", "config": {"name": "sequential_1", "layers": layers}}).encode()


def weights():
    rng = np.random.default_rng(13)
    shapes = {1: (6, 21), 2: (21, 21), 3: (21, 3)}
    out = {}
    for i, (a, b) in shapes.items():
        out[f"dense_{i}/dense_{i}/kernel:0"] = rng.normal(0, 0.3, (a, b)).astype("<f4")
        out[f"dense_{i}/dense_{i}/bias:0"] = rng.normal(0, 0.1, (b,)).astype("<f4")
    return out


def write_net(path, hostile=None, other=None):
    """A 6-21-21-3 network of random weights; dense_1's kernel made hostile as asked."""
    w = weights()
    k1 = "dense_1/dense_1/kernel:0"
    with h5py.File(path, "w", libver="earliest") as f:
        for k, v in w.items():
            if k != k1:
                f.create_dataset(k, data=v)
        v = w[k1]
        if hostile is None:
            f.create_dataset(k1, data=v)
        elif hostile == "external_storage":
            Path(other).write_bytes(v.astype("<f4").tobytes())
            f.create_dataset(k1, shape=v.shape, dtype="<f4", external=[(other, 0, v.nbytes)])
        elif hostile == "external_link":
            f["dense_1/dense_1"]["kernel:0"] = h5py.ExternalLink(other, "/w")
        elif hostile == "soft_link":
            f.create_dataset("elsewhere/kernel", data=v)
            f["dense_1/dense_1"]["kernel:0"] = h5py.SoftLink("/elsewhere/kernel")
        elif hostile == "virtual":
            layout = h5py.VirtualLayout(shape=v.shape, dtype="<f4")
            layout[...] = h5py.VirtualSource(other, "/w", shape=v.shape)
            f.create_virtual_dataset(k1, layout)
        elif hostile == "plugin_filter":  # a filter libhdf5 would look for as a plugin
            f.create_dataset(k1, data=v, chunks=v.shape, compression=32123, allow_unknown_filter=True)
        elif hostile == "deflate":  # a filter built into libhdf5, refused all the same
            f.create_dataset(k1, data=v, chunks=v.shape, compression="gzip")


def nbrdf():
    js = architecture()
    with tempfile.TemporaryDirectory() as tmp:
        for hostile, other in (
            (None, None),
            ("external_storage", "weights.bin"),
            ("external_link", "fifo.h5"),
            ("soft_link", None),
            ("virtual", "fifo.h5"),
            ("plugin_filter", None),
            ("deflate", None),
        ):
            p = Path(tmp) / "n.h5"
            write_net(p, hostile, other and str(Path(tmp) / other))
            h5 = p.read_bytes()
            put("nbrdf", f"network_{hostile or 'plain'}", pack_nbrdf(js, h5))
            if hostile is None:
                put("nbrdf", "truncated", pack_nbrdf(js, h5[: len(h5) // 2]))
                put("nbrdf", "json_only", pack_nbrdf(js, b""))
                put("nbrdf", "bad_json", pack_nbrdf(js[:100], h5))
            p.unlink()


def lut_sidecar(n_lobes=1, n_bins=8, rows=4, **extra):
    d = {
        "format": "brdfmix-lut",
        "version": 1,
        "n_lobes": n_lobes,
        "n_bins": n_bins,
        "alphas": [0.1 * (k + 1) for k in range(n_lobes)],
        "smith_g": "height_correlated",
        "layout": {"width": n_bins, "height": (n_lobes + 1) * rows, "rows_per_term": rows},
        "fit": {
            "relative_error": 0.1,
            "objective": 0.2,
            "per_bin_error": [0.1, None],
            "capped_bins": [1],
            "cap_factors": [0.5],
            "filled_bins": [],
        },
        "recipe": {"t": 0.5},
    }
    d.update(extra)
    return json.dumps(d).encode()


def lut_texture(w, h, c, values):
    return bytes([w, h, c]) + struct.pack(f"<{len(values)}f", *values)


def lut():
    put("lut", "valid_1_lobe", lut_sidecar() + b"\0" + lut_texture(8, 8, 3, [0.1, 0.2, 0.3]))
    put("lut", "valid_0_lobes", lut_sidecar(0, 4, 1) + b"\0" + lut_texture(4, 1, 4, [0.5]))
    put("lut", "rows_differ", lut_sidecar(1, 2, 2) + b"\0" + lut_texture(2, 4, 3, [0.1, 0.2, 0.3, 0.4, 0.5]))
    put("lut", "huge_n_bins", lut_sidecar(1, 2147483647))
    put("lut", "huge_rows", lut_sidecar(1, 8, 2000000000))
    put("lut", "many_lobes", lut_sidecar(1000, 8))
    put("lut", "not_object", b"[1, 2, 3]")
    put("lut", "nan_alpha", lut_sidecar().replace(b"0.1]", b"NaN]"))
    # Fresnel terms: 3 terms (diffuse, lobe, Fresnel); renderable (largest Fresnel channel <= 1, the
    # lobe colour >= its complement), a Fresnel colour above 1, and IORs out of range / mistyped.
    fresnel = dict(fresnel_ior=1.5, layout={"width": 8, "height": 12, "rows_per_term": 4})
    put("lut", "valid_fresnel", lut_sidecar(**fresnel) + b"\0" + lut_texture(8, 12, 3, [0.4, 0.3, 0.2]))
    put("lut", "fresnel_above_one", lut_sidecar(**fresnel) + b"\0" + lut_texture(8, 12, 3, [2.0, 0.3, 0.2]))
    put("lut", "fresnel_ior_1e308", lut_sidecar(**dict(fresnel, fresnel_ior=1e308)))
    put("lut", "fresnel_ior_string", lut_sidecar(**dict(fresnel, fresnel_ior="1.5")))


def lut_exr():
    oiiotool = shutil.which("oiiotool")
    if not oiiotool:
        sys.exit("make_corpus: oiiotool (Debian openimageio-tools) is needed for the EXR seeds")
    with tempfile.TemporaryDirectory() as tmp:
        for comp in ("none", "zip", "piz", "rle", "b44"):
            p = Path(tmp) / f"{comp}.exr"
            subprocess.run(
                [
                    oiiotool,
                    "--pattern",
                    "fill:top=0.1,0.2,0.3:bottom=0.9,0.5,0.1",
                    "8x8",
                    "3",
                    "-d",
                    "float" if comp != "b44" else "half",
                    "--compression",
                    comp,
                    "-o",
                    str(p),
                ],
                check=True,
            )
            put("lut_exr", f"lut_8x8_{comp}", p.read_bytes())
    put("lut_exr", "png_magic", b"\x89PNG\r\n\x1a\n" + b"\0" * 32)


# ---- Hand-built EXRs (no library: each field as the OpenEXR file layout gives it), for the inputs
# on which tinyexr 1.0.1 asserts or reads out of bounds unless brdfmix refuses them first.
def exr_attr(name, type_, value):
    return name.encode() + b"\0" + type_.encode() + b"\0" + struct.pack("<I", len(value)) + value


def exr_header(w, h, compression=0, tiles=None, extra=(), channels=("B", "G", "R"), tiled_bit=None):
    chlist = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for c in channels) + b"\0"
    box = struct.pack("<4i", 0, 0, w - 1, h - 1)
    attrs = [
        exr_attr("channels", "chlist", chlist),
        exr_attr("compression", "compression", bytes([compression])),
        exr_attr("dataWindow", "box2i", box),
        exr_attr("displayWindow", "box2i", box),
        exr_attr("lineOrder", "lineOrder", b"\0"),
        exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
        exr_attr("screenWindowCenter", "v2f", struct.pack("<2f", 0.0, 0.0)),
        exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0)),
    ]
    if tiles is not None:
        attrs.append(exr_attr("tiles", "tiledesc", struct.pack("<IIB", *tiles)))
    attrs += list(extra)
    version = 2 | (0x200 if (tiles is not None if tiled_bit is None else tiled_bit) else 0)
    return struct.pack("<Ii", 20000630, version) + b"".join(attrs) + b"\0"


def exr_tiled(w, h, tile, pixel, coords=None, mode=0, compression=0, extra=(), offsets=None, channels=3):
    """A tiled EXR of float channels, uncompressed: pixel(x, y, c) gives each value of level 0 (rounding
    down: level l of a mipmap, mode 1, adds 10 l; level (lx, ly) of a ripmap, mode 2, adds 10 lx + 100 ly);
    edge tiles hold their valid part only, as OpenEXR writes them, and the levels follow OpenEXR's order
    (a ripmap's x levels inside its y levels). coords / offsets replace the tile coordinates / offset
    table the layout would give."""
    count = {0: (1, 1), 1: (max(w, h).bit_length(),) * 2, 2: (w.bit_length(), h.bit_length())}.get(mode, (1, 1))
    levels = [(lx, ly) for ly in range(count[1]) for lx in range(count[0]) if mode != 1 or lx == ly]
    head = exr_header(w, h, compression, (tile, tile, mode), extra, ("B", "G", "R")[:channels])
    chunks = []
    for lx, ly in levels:
        lw, lh, shift = max(w >> lx, 1), max(h >> ly, 1), 10 * lx + (100 if mode == 2 else 0) * ly
        for ty in range(-(-lh // tile)):
            for tx in range(-(-lw // tile)):
                tw, th = min(tile, lw - tx * tile), min(tile, lh - ty * tile)
                data = b"".join(
                    struct.pack(f"<{tw}f", *(pixel(tx * tile + x, ty * tile + y, c) + shift for x in range(tw)))
                    for y in range(th)
                    for c in range(channels)  # file order B, G, R: c indexes that order
                )
                cx, cy = coords[len(chunks)] if coords else (tx, ty)
                chunks.append(struct.pack("<5i", cx, cy, lx, ly, len(data)) + data)
    table_end = len(head) + 8 * len(chunks)
    starts = [table_end + sum(len(c) for c in chunks[:i]) for i in range(len(chunks))]
    table = struct.pack(f"<{len(chunks)}Q", *(offsets or starts))
    return head + table + b"".join(chunks)


def exr_value(x, y, c):
    return 0.25 * c + x / 16.0 + y / 64.0


def lut_exr_hostile():
    """Each of these ended the process (an assert of tinyexr, a division by zero, a wild read or write)
    before brdfmix refused it; image_io.cpp says which check refuses it."""
    put("lut_exr", "tiled_8x8_valid", exr_tiled(8, 8, 4, exr_value))
    put("lut_exr", "tiled_6x5_mipmap_valid", exr_tiled(6, 5, 4, exr_value, mode=1))
    put("lut_exr", "tiled_6x5_ripmap_valid", exr_tiled(6, 5, 4, exr_value, mode=2))
    put("lut_exr", "tile_level_mode_3", exr_tiled(8, 8, 4, exr_value, mode=3))
    put("lut_exr", "tile_size_0", exr_header(8, 8, 0, (0, 0, 0)) + b"\0" * 64)
    put("lut_exr", "tiles_beyond_any_memory", exr_header(1, 1, 0, (8388608, 8388608, 0)) + b"\0" * 64)
    put("lut_exr", "a_million_tiles", exr_header(1100, 1000, 0, (1, 1, 0), channels=("Y",)) + b"\0" * 64)
    # A tile whose coordinates put it at (or past) the data window's edge: 0 columns to decode (ZIP
    # asserts on the empty buffer), or left of the image (the copy into the image writes before it).
    put(
        "lut_exr",
        "tile_at_the_edge_zip",
        exr_tiled(8, 8, 4, exr_value, coords=[(0, 0), (2, 0), (0, 1), (1, 1)], compression=3),
    )
    put("lut_exr", "tile_left_of_the_image", exr_tiled(8, 8, 4, exr_value, coords=[(0, 0), (-1, 0), (0, 1), (1, 1)]))
    # An offset of 0 makes tinyexr rebuild the table by walking the tiles, reading wherever their
    # sizes point; this tile claims 2^31 - 1 bytes.
    bad_walk = bytearray(exr_tiled(8, 8, 4, exr_value, offsets=[0, 0, 0, 0]))
    first = len(exr_header(8, 8, 0, (4, 4, 0))) + 32
    bad_walk[first + 16 : first + 20] = struct.pack("<i", 2**31 - 1)
    put("lut_exr", "tile_offset_0_walks_off_the_file", bytes(bad_walk))
    # tinyexr keeps the part type read before an attribute it cannot read (size 0), converts that
    # header anyway, and asserts: tiledimage before the tiles attribute, or an unknown type.
    damaged = exr_attr("damaged", "int", b"")
    put(
        "lut_exr",
        "tiled_type_before_a_damaged_attribute",
        exr_header(8, 8, 0, None, [exr_attr("type", "string", b"tiledimage"), damaged], tiled_bit=True)[:-1]
        + exr_attr("tiles", "tiledesc", struct.pack("<IIB", 4, 4, 0))
        + b"\0",
    )
    put(
        "lut_exr",
        "bad_type_then_a_damaged_attribute_then_a_good_one",
        exr_header(
            8,
            8,
            0,
            None,
            [exr_attr("type", "string", b"deeptile"), damaged, exr_attr("type", "string", b"scanlineimage")],
        ),
    )
    # chunkCount sizes tinyexr's offset table (8 bytes a chunk, zeroed) before any of it is read.
    put(
        "lut_exr",
        "chunk_count_2_billion",
        exr_header(8, 8, 0, None, [exr_attr("chunkCount", "int", struct.pack("<i", 2**31 - 1))]) + b"\0" * 64,
    )


if __name__ == "__main__":
    if sys.argv[1:] == ["lut_exr_hostile"]:  # only these (no oiiotool needed)
        lut_exr_hostile()
        sys.exit(0)
    for reader in ("merl", "nbrdf", "lut", "lut_exr"):
        shutil.rmtree(OUT / reader, ignore_errors=True)
    merl()
    nbrdf()
    lut()
    lut_exr()
    lut_exr_hostile()
    for found in sorted((ROOT / "native" / "fuzz").glob("found/*/*")):  # inputs fuzzing found, kept
        put(found.parent.name, found.name, found.read_bytes())
    for d in sorted(OUT.iterdir()):
        files = list(d.iterdir())
        print(f"{d.name}: {len(files)} files, {sum(f.stat().st_size for f in files)} bytes")
