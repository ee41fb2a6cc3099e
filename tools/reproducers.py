#!/usr/bin/env python3
"""Runs every bad-input reproducer of the hostile-files work through the CLI, each under
`/usr/bin/time -v`, and prints a Markdown table: reproducer, exit status (expected), lines on
stderr, wall time, peak RSS, and whether the run left its output folder unchanged. The budget:
exit status 1 with one line (or the stated status for the cases that now succeed), at most 2 s and
300 MB. Exit status: 0 when every run is within it, 1 otherwise.

    .venv/bin/python tools/reproducers.py [--keep DIR]

The files are made here from ../shared/data (read only) with the makers the tests use
(addon/tests/hostile_files.py), in a temporary folder. Timing is of one run each on whatever
machine this is; the tests (addon/tests/test_hostile*.py) assert the behaviour, not the speed."""

import argparse
import json
import os
import shutil
import re
import struct
import subprocess
import sys
import tempfile
import zipfile
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "addon" / "tests"))
from hostile_files import (  # noqa: E402
    bit_flips,
    deflate_zeros,
    edit_meta,
    hostile_atlases,
    npz_members,
    preset_members,
    raw_zip,
    rewrite_h5,
    write_zip,
)

DATA = Path(os.environ.get("BRDFMIX_SHARED_DATA", ROOT.parent / "shared" / "data"))
MERL_NBRDF = DATA / "merl_nbrdf"
SHIPPED = ROOT / "presets" / "library"
GOOD = "black-rubber"
SMALL = ["alum-bronze", "blue-acrylic", "gold-paint", "nylon"]
WALL_LIMIT_S, RSS_LIMIT_MB = 2.0, 300


def merl_file(path, stored):
    with open(path, "wb") as f:
        f.write(struct.pack("<3i", 90, 90, 180))
        f.write(np.ascontiguousarray(stored, "<f8").tobytes())


def snapshot(folder):
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            st = os.lstat(os.path.join(root, name))
            out[os.path.relpath(os.path.join(root, name), folder)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


def build(tmp):
    """[(name, argv, expected status, folder that must not change)] with their files made under tmp."""
    from brdfmix.core.native import native

    cases = []
    db = tmp / "db4"
    db.mkdir()
    for n in SMALL:
        for ext in (".h5", ".json"):
            os.symlink(MERL_NBRDF / f"{n}{ext}", db / f"{n}{ext}")
    atlas = tmp / "db4.atlas"
    subprocess.run([sys.executable, "-m", "brdfmix", "atlas", str(db), "-q", "-o", str(atlas)], check=True)
    out = tmp / "out"
    out.mkdir()

    def create(a, *extra):
        return ["create", a, "--db", db, "--a", SMALL[0], "--b", SMALL[1], "--t", "0.5", "-o", out / "x.binary"] + [
            *extra
        ]

    # --- files that hung or read elsewhere (the C++ readers) ---
    fifo_db = tmp / "fifo-db"
    fifo_db.mkdir()
    native.write_merl(
        fifo_db / "b.binary", np.full((3, 90, 90, 180), 0.5, np.float32), np.ones((90, 90, 180), np.uint8)
    )
    os.mkfifo(fifo_db / "a.binary")
    cases.append(("FIFO a.binary in a database folder", ["list", fifo_db], 1, out))
    for hostile, fifo, label in (
        ("external storage", True, ".h5 external storage -> FIFO"),
        ("external link", True, ".h5 external link -> FIFO"),
        ("external storage", False, ".h5 external storage -> a local file"),
        ("virtual", True, ".h5 virtual dataset -> FIFO"),
    ):
        d = tmp / f"h5-{len(cases)}"
        d.mkdir()
        other = d / "other.bin"
        if fifo:
            os.mkfifo(other)
        rewrite_h5(MERL_NBRDF / "alum-bronze.h5", d / "net.h5", hostile, other)
        cases.append((label, ["info", d / "net.h5"], 1, out))
    trap = tmp / "trap"
    trap.mkdir()
    os.mkfifo(trap / "a.binary")
    m = edit_meta(npz_members(atlas), lambda meta: meta["database"].update(path=str(trap)))
    trap_atlas = write_zip(tmp / "trap.atlas", m)
    no_db = ["create", trap_atlas, "--a", SMALL[0], "--b", SMALL[1], "--t", "0.5", "-o", out / "x.binary"]
    cases.append(("atlas naming a FIFO folder as its database", no_db, 1, out))
    cases.append(("atlas, --db a folder with a FIFO", no_db[:2] + ["--db", trap] + no_db[2:], 1, out))

    # --- MERL values ---
    big = tmp / "big.binary"
    stored = np.full((3, 90 * 90 * 180), 0.5)
    stored[:, :1000] = 1e300  # finite in float64, +inf in float32
    merl_file(big, stored)
    cases.append(("MERL values beyond float32 (info succeeds, no inf)", ["info", big], 0, out))
    dead_db = tmp / "dead-db"
    dead_db.mkdir()
    rng = np.random.default_rng(13)
    for name in ("a", "b", "c"):
        merl_file(dead_db / f"{name}.binary", rng.uniform(0.01, 1.0, (3, 90 * 90 * 180)))
    merl_file(dead_db / "dead.binary", np.full((3, 90 * 90 * 180), -1.0))
    cases.append(
        (
            "all-invalid MERL file in a database",
            ["atlas", dead_db, "-q", "--no-auto", "--n-components", "2", "--n-neighbors", "2", "--n-clusters", "2"]
            + ["-o", out / "d.atlas"],
            1,
            out,
        )
    )

    # --- damaged atlases ---
    bad = hostile_atlases(atlas)
    for case in (
        "empty",
        "truncated",
        "meta-is-a-list",
        "unknown-param",
        "no-database",
        "names-truncated",
        "n-neighbors-1e12",
        "embedding-too-few-rows",
        "embedding-800GB-header",
        "labels-all-equal",
    ):
        p = tmp / f"{case}.atlas"
        p.write_bytes(bad[case])
        cases.append((f"atlas: {case}", create(p), 1, out))
    import brdfmix
    from brdfmix.core.atlas import Atlas

    for i, flipped in enumerate(bit_flips(atlas.read_bytes(), 50, seed=1)):
        p = tmp / "flipped.atlas"
        p.write_bytes(flipped)
        try:
            Atlas.load(p)
        except brdfmix.FormatError:  # the first flip that is refused (most are)
            cases.append((f"atlas: one bit flipped (flip {i} of seed 1)", create(p), 1, out))
            break
    cases.append(("create -o ATLAS --force (output = input)", create(atlas)[:-1] + [atlas, "--force"], 1, out))

    # --- arguments ---
    for label, argv in (
        ("atlas --random-state -1", ["atlas", db, "-q", "--random-state", "-1", "-o", out / "a.atlas"]),
        ("atlas --random-state 2^70", ["atlas", db, "-q", "--random-state", str(2**70), "-o", out / "a.atlas"]),
        (
            "sequence --steps 1000000000",
            ["sequence", atlas, "--db", db, "--a", SMALL[0], "--b", SMALL[1], "-q", "--steps", "1000000000"]
            + ["-o", out / "seq"],
        ),
        (
            'slices --resolution "uniform 4096" (100 materials)',
            ["slices", MERL_NBRDF, "--resolution", "uniform 4096", "-q", "-o", out / "s.png"],
        ),
        ("slices --cell 100000", ["slices", db, "-q", "--cell", "100000", "-o", out / "s.png"]),
        ("slices --columns 1000000", ["slices", db, "-q", "--columns", "1000000", "-o", out / "s.png"]),
        ("bake --bins 1000000", ["bake", db, SMALL[0], "--bins", "1000000", "-o", out / "bake"]),
    ):
        cases.append((label, argv, 1, out))

    # --- preset packs and preset.json ---
    packs = tmp / "packs"
    packs.mkdir()
    members = preset_members(SHIPPED / GOOD)
    big_members = dict(members)
    for i in range(80):  # 80 x 16,000,000 zeros: 1.28 GB inflated from a zip of about 1.3 MB
        big_members[f"{GOOD}/x{i}.png"] = bytes(16_000_000)
    write_zip(packs / "total.zip", big_members, zipfile.ZIP_DEFLATED)
    cases.append(("pack: 1.3 MB zip of 1.28 GB", ["presets", "import", packs / "total.zip", "-o", out / "lib"], 1, out))
    data, crc = deflate_zeros(1 << 30)
    pj = (SHIPPED / GOOD / "preset.json").read_bytes()
    (packs / "bomb.zip").write_bytes(
        raw_zip(
            [(f"{GOOD}/preset.json", pj, 0, zlib.crc32(pj), len(pj)), (f"{GOOD}/thumbnail.png", data, 8, crc, 1000)]
        )
    )
    cases.append(
        (
            "pack: member claiming 1000 bytes, inflating to 1 GiB",
            ["presets", "import", packs / "bomb.zip", "-o", out / "lib"],
            1,
            out,
        )
    )
    mism = dict(members)
    mism[f"{GOOD}/thumbnail.png"] = b"not the file the checksum names"
    write_zip(packs / "mismatch.zip", mism, zipfile.ZIP_DEFLATED)
    cases.append(
        (
            "pack: refused import into a missing folder",
            ["presets", "import", packs / "mismatch.zip", "-o", out / "a" / "b" / "lib"],
            1,
            out,
        )
    )
    unlisted = dict(members)
    unlisted[f"{GOOD}/extra.png"] = b"\x89PNG" + bytes(1000)
    write_zip(packs / "unlisted.zip", unlisted, zipfile.ZIP_DEFLATED)
    cases.append(
        (
            "pack: member the preset does not list",
            ["presets", "import", packs / "unlisted.zip", "-o", out / "lib"],
            1,
            out,
        )
    )
    write_zip(packs / "many.zip", {f"p{i}/preset.json": b"{}" for i in range(20000)})
    cases.append(("pack: 20,000 entries", ["presets", "import", packs / "many.zip", "-o", out / "lib"], 1, out))
    lib = tmp / "lib"
    lib.mkdir()
    for name in (GOOD, "blue-cotton"):
        shutil.copytree(SHIPPED / name, lib / name)
    meta = json.loads((lib / GOOD / "preset.json").read_text())
    meta["tags"] = [1, 2]
    (lib / GOOD / "preset.json").write_text(json.dumps(meta))
    cases.append(("presets list with a numeric-tags preset (lists it as broken)", ["presets", "list", lib], 0, lib))
    typed = preset_members(lib / GOOD)
    write_zip(packs / "typed.zip", typed, zipfile.ZIP_DEFLATED)
    cases.append(
        ("pack: preset.json with numeric tags", ["presets", "import", packs / "typed.zip", "-o", out / "lib"], 1, out)
    )
    return cases


def run(argv, workdir):
    timing = workdir / "time.txt"
    r = subprocess.run(
        ["/usr/bin/time", "-v", "-o", str(timing), sys.executable, "-m", "brdfmix", *map(str, argv)],
        capture_output=True,
        text=True,
    )
    t = timing.read_text()
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", t)
    seconds = int(wall.group(1) or 0) * 3600 + int(wall.group(2)) * 60 + float(wall.group(3))
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1))
    return r.returncode, r.stderr, seconds, rss_kb / 1024


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", type=Path, help="make the files in this (new) folder and keep them")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="brdfmix-repro-") as t:
        tmp = args.keep or Path(t)
        tmp.mkdir(parents=True, exist_ok=True)
        cases = build(tmp)
        print("| reproducer | exit (expected) | stderr lines | wall | peak RSS | disk unchanged |")
        print("|---|---|---|---|---|---|")
        misses = 0
        for name, argv, expected, watched in cases:
            before = snapshot(watched)
            rc, err, wall, rss = run(argv, tmp)
            lines = len(err.strip().splitlines())
            unchanged = snapshot(watched) == before
            ok = (
                rc == expected
                and lines == (1 if expected == 1 else 0)
                and "Traceback" not in err
                and wall <= WALL_LIMIT_S
                and rss <= RSS_LIMIT_MB
                and unchanged
            )
            misses += not ok
            print(
                f"| {name} | {rc} ({expected}) | {lines} | {wall:.2f} s | {rss:.0f} MB | "
                f"{'yes' if unchanged else 'NO'} |{'' if ok else ' **miss**'}"
            )
            if not ok:
                print(f"<!-- {name}: {err.strip()[:300]!r} -->")
        print(
            f"\n{len(cases)} runs, {misses} outside the budget (exit status, one line, {WALL_LIMIT_S} s, "
            f"{RSS_LIMIT_MB} MB, nothing written)"
        )
    return 1 if misses else 0


if __name__ == "__main__":
    sys.exit(main())
