"""Foundation benchmarks, measured side by side in one run (the machine is shared and noisy):

  1. reading one MERL .binary into float32 + mask: brdfmix vs numpy.fromfile + conversion, and vs
     `cat file > /dev/null` (the I/O floor from the page cache);
  2. the slice base of a 100-material MERL folder: cold (no slice cache) vs cached open.

Usage: python native/bench/bench_foundation.py [--merl-folder DIR] [--repeat N]
Without --merl-folder, a folder of 100 MERL files is made from ../shared/data/merl_nbrdf in a temp dir."""

import argparse
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import brdfmix
from brdfmix.core.native import native
from timing import median_time  # this folder (the script's own)

ROOT = Path(__file__).resolve().parents[2]
SCALE = np.array([1.0 / 1500, 1.15 / 1500, 1.66 / 1500])


def numpy_read(path):
    stored = np.fromfile(path, dtype="<f8", offset=12).reshape(3, -1)
    valid = np.all(np.isfinite(stored) & (stored >= 0), axis=0)
    values = (stored * SCALE[:, None]).astype(np.float32)
    values[:, ~valid] = 0
    return values, valid


def make_merl_folder(target):
    nbrdf = brdfmix.open_database(ROOT.parent / "shared" / "data" / "merl_nbrdf")
    for name in nbrdf.names:
        nbrdf.export(name, Path(target) / f"{name}.binary", overwrite=True)
    return target


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--merl-folder")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    tmp = None
    folder = args.merl_folder
    if folder is None:
        tmp = tempfile.mkdtemp(prefix="brdfmix-bench-")
        t = time.perf_counter()
        folder = make_merl_folder(tmp)
        print(f"made a 100-material MERL folder in {time.perf_counter() - t:.1f} s (NBRDF tabulation + export)")
    try:
        files = sorted(Path(folder).glob("*.binary"))
        one = str(files[0])
        for _ in range(2):  # warm the page cache for every contender alike
            subprocess.run(["cat", one], stdout=subprocess.DEVNULL, check=True)
        t_ours = median_time(lambda: native.read_merl(one), args.repeat)
        t_numpy = median_time(lambda: numpy_read(one), args.repeat)
        t_cat = median_time(lambda: subprocess.run(f"cat '{one}' > /dev/null", shell=True, check=True), args.repeat)
        print(
            f"MERL read ({os.path.getsize(one) / 1e6:.0f} MB): brdfmix {t_ours * 1e3:.1f} ms, "
            f"numpy.fromfile+convert {t_numpy * 1e3:.1f} ms ({t_numpy / t_ours:.1f}x slower), "
            f"cat>/dev/null {t_cat * 1e3:.1f} ms (brdfmix / floor = {t_ours / t_cat:.2f}; target <= 1.5)"
        )

        cache = tempfile.mkdtemp(prefix="brdfmix-bench-cache-")
        try:
            for res in ("native", 512):
                shutil.rmtree(cache, ignore_errors=True)
                t = time.perf_counter()
                brdfmix.open_database(folder, cache_dir=cache).slices(res)
                cold = time.perf_counter() - t
                warm = median_time(lambda: brdfmix.open_database(folder, cache_dir=cache).slices(res), args.repeat)
                print(
                    f"slice base, {len(files)} materials, {res}: cold {cold * 1e3:.0f} ms, cached {warm * 1e3:.1f} ms "
                    f"({cold / warm:.0f}x)"
                )
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
