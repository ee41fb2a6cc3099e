"""Hand-made damaged and hostile files, shared by the bad-input tests, the Blender test and
the fuzz seed corpora (tools/fuzz_py.sh). Each maker writes one file and returns its path."""

import io
import json
import zipfile

import numpy as np


def npz_members(path):
    """{member name: bytes} of an .npz (atlas) file."""
    with zipfile.ZipFile(path) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def write_zip(path, members, compression=zipfile.ZIP_STORED):
    with zipfile.ZipFile(path, "w", compression) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


def npy_bytes(array):
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return buf.getvalue()


def npy_header_only(descr, shape):
    """A .npy whose header claims `shape` of `descr` but holds no data (the 800 GB claim)."""
    header = repr({"descr": descr, "fortran_order": False, "shape": tuple(shape)}).encode("latin1")
    header += b" " * (63 - (10 + len(header)) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header


def atlas_meta(members):
    return json.loads(bytes(np.load(io.BytesIO(members["meta.npy"]))).decode("utf-8"))


def with_meta(members, meta):
    out = dict(members)
    out["meta.npy"] = npy_bytes(np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8))
    return out


def edit_meta(members, fn):
    meta = atlas_meta(members)
    fn(meta)
    return with_meta(members, meta)


def _set(path, value):
    def fn(meta):
        d = meta
        for key in path[:-1]:
            d = d[key]
        d[path[-1]] = value

    return fn


def _drop(key):
    def fn(meta):
        del meta[key]

    return fn


def hostile_atlases(good_path):
    """{case: bytes of an atlas file} made from a valid atlas (good_path); each must be refused."""
    with open(good_path, "rb") as f:
        good = f.read()
    m = npz_members(good_path)
    meta = atlas_meta(m)
    n = len(meta["names"])
    labels = np.load(io.BytesIO(m["labels.npy"]))
    emb = np.load(io.BytesIO(m["embedding.npy"]))

    def z(members):
        buf = io.BytesIO()
        write_zip(buf, members)
        return buf.getvalue()

    cases = {
        "empty": b"",
        "truncated": good[: len(good) // 2],
        "not-a-zip": b"PK\x03\x04" + b"\x00" * 100,
        "meta-is-a-list": z(with_meta(m, [meta])),
        "meta-not-json": z({**m, "meta.npy": npy_bytes(np.frombuffer(b"{not json", dtype=np.uint8))}),
        "unknown-param": z(edit_meta(m, _set(["params", "evil"], 1))),
        "param-wrong-type": z(edit_meta(m, _set(["params", "auto"], "yes"))),
        "no-database": z(edit_meta(m, _drop("database"))),
        "database-not-a-dict": z(edit_meta(m, _set(["database"], "/tmp"))),
        "names-truncated": z(edit_meta(m, _set(["names"], meta["names"][:-1]))),
        "names-not-strings": z(edit_meta(m, _set(["names"], list(range(n))))),
        "n-neighbors-1e12": z(edit_meta(m, _set(["n_neighbors"], 1e12))),
        "n-neighbors-huge-int": z(edit_meta(m, _set(["n_neighbors"], 10**12))),
        "n-clusters-string": z(edit_meta(m, _set(["n_clusters"], "2"))),
        "embedding-too-few-rows": z({**m, "embedding.npy": npy_bytes(emb[:-1])}),
        "embedding-nan": z({**m, "embedding.npy": npy_bytes(np.full_like(emb, np.nan))}),
        "labels-all-equal": z({**m, "labels.npy": npy_bytes(np.zeros_like(labels))}),
        "labels-out-of-range": z({**m, "labels.npy": npy_bytes(labels + 100)}),
        "embedding-800GB-header": z({**m, "embedding.npy": npy_header_only("<f8", (10**11, 1000))}),
        "embedding-object-dtype": z({**m, "embedding.npy": npy_header_only("|O", (n, emb.shape[1]))}),
        "unlisted-member": z({**m, "evil.npy": npy_bytes(np.zeros(3))}),
        "many-members": z({**m, **{f"x{i}.npy": npy_bytes(np.zeros(1)) for i in range(40)}}),
        "missing-labels": z({k: v for k, v in m.items() if k != "labels.npy"}),
        "wrong-format": z(edit_meta(m, _set(["format"], "something-else"))),
        "wrong-version": z(edit_meta(m, _set(["version"], 99))),
    }
    return cases


def bit_flips(data, count, seed=0):
    """`count` copies of data with one random bit flipped each."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        b = bytearray(data)
        i = int(rng.integers(len(b)))
        b[i] ^= 1 << int(rng.integers(8))
        out.append(bytes(b))
    return out


# --------------------------------------------------------------------------------------------------
# Presets and packs
# --------------------------------------------------------------------------------------------------
def raw_zip(members):
    """Zip bytes built by hand from [(name, compressed bytes, method, crc, declared size)], so a
    member's header can state any size (zipfile would write the true one)."""
    import struct

    local, central = bytearray(), bytearray()
    for name, data, method, crc, size in members:
        n = name.encode()
        offset = len(local)
        local += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, method, 0, 0x21, crc, len(data), size, len(n), 0) + n
        local += data
        central += (
            struct.pack(
                "<IHHHHHHIIIHHHHHII",
                0x02014B50,
                20,
                20,
                0,
                method,
                0,
                0x21,
                crc,
                len(data),
                size,
                len(n),
                0,
                0,
                0,
                0,
                0o100644 << 16,
                offset,
            )
            + n
        )
    eocd = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members), len(members), len(central), len(local), 0)
    return bytes(local + central + eocd)


def deflate_zeros(n_bytes, chunk=1 << 24):
    """(raw deflate stream of n_bytes zeros, crc32) without holding them in memory."""
    import zlib

    comp = zlib.compressobj(9, zlib.DEFLATED, -15)
    out, crc, block = [], 0, bytes(chunk)
    left = n_bytes
    while left:
        part = block[: min(chunk, left)]
        out.append(comp.compress(part))
        crc = zlib.crc32(part, crc)
        left -= len(part)
    out.append(comp.flush())
    return b"".join(out), crc


def preset_members(folder):
    """{"SLUG/FILE": bytes} of a preset folder (what export_pack writes)."""
    from pathlib import Path

    folder = Path(folder)
    return {f"{folder.name}/{p.name}": p.read_bytes() for p in sorted(folder.iterdir())}


# --------------------------------------------------------------------------------------------------
# NBRDF .h5 files
# --------------------------------------------------------------------------------------------------
def rewrite_h5(src, dst, hostile, other):
    """An NBRDF .h5 (src) written again with h5py as dst (its .json copied beside), dense_1's kernel
    made `hostile`: "external storage", "external link", "virtual", "soft link", "plugin filter", or
    None (plain); `other` is the file the hostile feature points at."""
    import os
    import shutil

    import h5py

    k1 = "dense_1/dense_1/kernel:0"
    with h5py.File(src, "r") as f:
        weights = {
            k: np.asarray(f[k]) for k in [f"dense_{i}/dense_{i}/{w}:0" for i in (1, 2, 3) for w in ("kernel", "bias")]
        }
    with h5py.File(dst, "w", libver="earliest") as f:
        for k, v in weights.items():
            if k != k1:
                f.create_dataset(k, data=v)
        v = weights[k1]
        if hostile == "external storage":
            if not os.path.exists(other):
                with open(other, "wb") as out:
                    out.write(v.astype("<f4").tobytes())
            f.create_dataset(k1, shape=v.shape, dtype="<f4", external=[(str(other), 0, v.nbytes)])
        elif hostile == "external link":
            f["dense_1/dense_1"]["kernel:0"] = h5py.ExternalLink(str(other), "/w")
        elif hostile == "virtual":
            layout = h5py.VirtualLayout(shape=v.shape, dtype="<f4")
            layout[...] = h5py.VirtualSource(str(other), "/w", shape=v.shape)
            f.create_virtual_dataset(k1, layout)
        elif hostile == "soft link":
            f.create_dataset("elsewhere/kernel", data=v)
            f["dense_1/dense_1"]["kernel:0"] = h5py.SoftLink("/elsewhere/kernel")
        elif hostile == "plugin filter":  # a filter libhdf5 would look for as a plugin
            f.create_dataset(k1, data=v, chunks=v.shape, compression=32123, allow_unknown_filter=True)
        else:
            f.create_dataset(k1, data=v)
    shutil.copy(src.with_suffix(".json"), dst.with_suffix(".json"))
