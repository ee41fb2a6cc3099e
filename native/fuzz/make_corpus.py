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


if __name__ == "__main__":
    for reader in ("merl", "nbrdf", "lut", "lut_exr"):
        shutil.rmtree(OUT / reader, ignore_errors=True)
    merl()
    nbrdf()
    lut()
    lut_exr()
    for found in sorted((ROOT / "native" / "fuzz").glob("found/*/*")):  # inputs fuzzing found, kept
        put(found.parent.name, found.name, found.read_bytes())
    for d in sorted(OUT.iterdir()):
        files = list(d.iterdir())
        print(f"{d.name}: {len(files)} files, {sum(f.stat().st_size for f in files)} bytes")
