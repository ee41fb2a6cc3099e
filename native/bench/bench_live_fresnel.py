"""CPU time of the add-on's live refit with and without the renderable Fresnel terms, side by side:
one refit = live.fit_blend at the material's alphas (colours only, the cached fit samples of the
blend's members combined) + live.lut_pixels + the pixels written into the material's image
(api._write_pixels: foreach_set, update, pack) when run inside Blender.

Usage:
    blender -b --factory-startup --python native/bench/bench_live_fresnel.py -- [--pairs 100]
    .venv/bin/python native/bench/bench_live_fresnel.py [--pairs 100]     (core only: no pixel write)
    options: --merl DIR (default ../shared/data/merl_nbrdf), --ior 1.5, --ts 0,0.25,0.5,0.75,1, --seed 0,
             --repeats 3, --save FILE.npz (the refitted models), --compare FILE.npz (max abs difference
             to a saved run)

`pairs` random pairs (a, b) of MERL-100 materials (seeded); per pair and option the material's alphas
come from a full fit of the blend at t = 0.5 (what create_material does, with the same option), then
the blend (1 - t) a + t b is refitted at those alphas for every t of --ts. CPU time is
time.process_time() (all threads of the process), not wall time; each refit is timed `repeats` times
and its least CPU time kept, so another process's load on the shared cores (which inflates CPU
time too: the cores' caches and hyperthreads are shared) does not pass for a slow material. Prints
median, p95 and worst per option and the Fresnel / plain ratio of each."""

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import blender_site  # noqa: E402

blender_site.make_importable()

import numpy as np  # noqa: E402

try:
    import bpy
except ImportError:
    bpy = None

from brdfmix.core import live  # noqa: E402
from brdfmix.core.atlas import Atlas  # noqa: E402
from brdfmix.core.database import open_database  # noqa: E402

MODEL_KEYS = ("diffuse", "lobes", "fresnel")


def refit_cpu_ms(atlas, weights, alphas, smith, ior, cache, image):
    """(model, CPU ms) of one live refit: fit_blend at the alphas + LUT pixels (+ the image write)."""
    start = time.process_time()
    model = live.fit_blend(atlas, weights, smith_g=smith, alphas=alphas, cache=cache, fresnel_ior=ior)
    pixels = live.lut_pixels(model)
    if image is not None:
        from brdfmix.blender import api

        if tuple(image.size) != (pixels.shape[1], pixels.shape[0]):
            image.scale(pixels.shape[1], pixels.shape[0])
        api._write_pixels(image, pixels)
    return model, 1e3 * (time.process_time() - start)


def main(argv):
    ap = argparse.ArgumentParser(prog="bench_live_fresnel.py")
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--merl", default=os.path.join(ROOT, "..", "shared", "data", "merl_nbrdf"))
    ap.add_argument("--ior", type=float, default=1.5)
    ap.add_argument("--ts", default="0,0.25,0.5,0.75,1")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--smith", default="separable" if bpy is not None and bpy.app.version < (3, 6) else "height_correlated"
    )
    ap.add_argument("--save")
    ap.add_argument("--compare")
    args = ap.parse_args(argv)
    ts = [float(x) for x in args.ts.split(",")]
    where = f"Blender {bpy.app.version_string}" if bpy is not None else "Python (core only, no pixel write)"
    print(f"{where}, load average {os.getloadavg()}, {os.cpu_count()} cpus, smith {args.smith}")
    database = open_database(args.merl)
    atlas = Atlas(method="mds", auto=True).fit(database)
    cache = live.SampleCache()
    rng = np.random.default_rng(args.seed)
    names = list(atlas.names_)
    pairs = [tuple(rng.choice(len(names), 2, replace=False)) for _ in range(args.pairs)]
    image = None
    if bpy is not None:
        image = bpy.data.images.new("bench lut", 32, 16, alpha=True, float_buffer=True)
    options = {"plain": 0.0, "fresnel": float(args.ior)}
    times = {k: [] for k in options}
    saved = {}
    for p, (i, j) in enumerate(pairs):
        a, b = names[i], names[j]
        for label, ior in options.items():
            start = live.fit_blend(
                atlas, {a: 0.5, b: 0.5}, smith_g=args.smith, cache=cache, fresnel_ior=ior
            )  # the material's full fit (samples met here are sampled outside the timing)
            for k, t in enumerate(ts):
                weights = {a: 1.0 - t, b: t} if 0 < t < 1 else {(a if t == 0 else b): 1.0}
                runs = [
                    refit_cpu_ms(atlas, weights, start["alphas"], args.smith, ior, cache, image)
                    for _ in range(max(1, args.repeats))
                ]
                model = runs[0][0]
                times[label].append(min(ms for _, ms in runs))
                for key in MODEL_KEYS:
                    if key in model:
                        saved[f"{label}/{p}/{k}/{key}"] = np.asarray(model[key])
    for label in options:
        x = np.asarray(times[label])
        print(
            f"  {label:8s} refit ({len(x)} = {args.pairs} pairs x {len(ts)} t, least of {args.repeats}): "
            f"CPU median {np.median(x):.2f} ms, "
            f"p95 {np.percentile(x, 95):.2f} ms, worst {x.max():.2f} ms"
        )
    f, q = np.asarray(times["fresnel"]), np.asarray(times["plain"])
    print(
        f"  Fresnel / plain: median {np.median(f) / np.median(q):.2f}x, worst {f.max() / q.max():.2f}x "
        f"(target: Fresnel worst <= 20 ms CPU: {'met' if f.max() <= 20 else 'NOT met'})"
    )
    if args.save:
        np.savez_compressed(args.save, **saved)
    if args.compare:
        other = np.load(args.compare)
        diffs = [float(np.max(np.abs(other[k] - v))) for k, v in saved.items() if k in other.files]
        missing = len(saved) - len(diffs)
        print(f"  vs {args.compare}: max abs difference of the refitted colours {max(diffs):.3g} ({missing} missing)")
    if image is not None:
        bpy.data.images.remove(image)


if __name__ == "__main__":
    if "--" in sys.argv:
        main(sys.argv[sys.argv.index("--") + 1 :])
    else:
        main([] if os.path.basename(sys.argv[0]).startswith("blender") else sys.argv[1:])
