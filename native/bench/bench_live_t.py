"""Latency of the live t update inside Blender: the time from a t change to
updated LUT pixels, i.e. one api.set_material_t call (Delaunay locate, combine the cached fit samples,
colours-only refit, LUT pixels written with foreach_set + image.update() + re-pack, properties).

Usage (Debian Blender; any Blender with brdfmix importable):
    blender -b --factory-startup --python native/bench/bench_live_t.py -- [--repeats 200]
            [--merl ../shared/data/merl_nbrdf] [--databases builtin,merl] [--json]
    /path/to/venv-bpy-4.5/bin/python native/bench/bench_live_t.py [same options]

Per database: build the atlas (auto), create a material between two interest points, then
  * first use: a pass over `repeats` random t values in which database materials are met for the
    first time: their tables are loaded and sampled once (reported separately: count, seconds);
  * live: the same number of fresh random t values with every sample cached: median / p95 / max of
    set_material_t, plus a breakdown (locate, combine, refit, pixels) from the core functions.
Target: median <= 50 ms on the built-in database and on MERL-100."""

import argparse
import json
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import blender_site  # noqa: E402

blender_site.make_importable()

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from brdfmix.blender import api  # noqa: E402
from brdfmix.core import live  # noqa: E402

# Per database: the demo's pair of materials (a segment that is one Delaunay edge: 2 vertices) and a
# mix of two materials to a mix of two others (4 to 11 vertices per simplex: the expensive case).
SCENARIOS = {
    "builtin": [
        ("pair", "gold-polished", "red-fabric-velvet"),
        ("mix", {"gold-polished": 0.5, "white-marble-polished": 0.5}, {"red-fabric-velvet": 0.6, "blue-rubber": 0.4}),
    ],
    "merl": [
        ("pair", "gold-metallic-paint", "blue-fabric"),
        ("mix", {"gold-metallic-paint": 0.5, "white-marble": 0.5}, {"blue-fabric": 0.6, "red-phenolic": 0.4}),
    ],
}


def percentile(xs, q):
    return float(np.percentile(np.asarray(xs), q))


def timed_ms(fn):
    start = time.perf_counter()
    out = fn()
    return out, (time.perf_counter() - start) * 1e3


def bench(atlas, a, b, repeats, seed=0):
    api.clear_caches()
    api._atlases.register(atlas)
    material, create_ms = timed_ms(lambda: api.create_material(atlas, a, b, 0.0, name="bench"))
    rng = np.random.default_rng(seed)
    first, live_ms = [], []
    sampled_before, seconds_before = api._samples.misses, api._samples.first_use_seconds
    for t in rng.uniform(0.0, 1.0, repeats):
        first.append(timed_ms(lambda: api.set_material_t(material, float(t)))[1])
    sampled = api._samples.misses - sampled_before
    sampling_s = api._samples.first_use_seconds - seconds_before
    misses = api._samples.misses
    ts = rng.uniform(0.0, 1.0, repeats)
    for t in ts:  # values of t the first pass did not see; their vertices are (nearly always) sampled
        live_ms.append(timed_ms(lambda: api.set_material_t(material, float(t)))[1])
    late_misses = api._samples.misses - misses

    # Where the time goes (the same steps as set_material_t, timed one by one).
    recipe, record = api._read(material)
    parts = {"locate": [], "combine": [], "refit": [], "pixels": []}
    image = api._lut_image(material)
    for t in ts[: min(100, repeats)]:
        (simplex, weights), ms = timed_ms(lambda: live.weights_at(atlas, a, b, float(t)))
        parts["locate"].append(ms)
        samples, ms = timed_ms(lambda: api._samples.combined(atlas, weights, record["n_bins"]))
        parts["combine"].append(ms)
        fit, ms = timed_ms(
            lambda: live.native.fit_lobes_from_samples(
                samples,
                n_lobes=len(record["alphas"]),
                smith_g=record["smith_g"],
                initial_alphas=record["alphas"],
                max_evaluations=0,
            )
        )
        parts["refit"].append(ms)
        parts["pixels"].append(timed_ms(lambda: api._write_pixels(image, live.lut_pixels(fit)))[1])
    vertices = [len(live.weights_at(atlas, a, b, float(t))[1]) for t in ts]
    result = {
        "materials": len(atlas.names_),
        "a": a,
        "b": b,
        "repeats": repeats,
        "create_material_ms": create_ms,
        "creation_space": len(atlas.creation_space(a, b).names),
        "first_use": {
            "median_ms": statistics.median(first),
            "max_ms": max(first),
            "materials_sampled": sampled,
            "sampling_s": sampling_s,
            "per_material_ms": 1e3 * sampling_s / max(1, sampled),
        },
        "live": {
            "median_ms": statistics.median(live_ms),
            "p95_ms": percentile(live_ms, 95),
            "max_ms": max(live_ms),
            "late_first_uses": late_misses,
        },
        "breakdown_median_ms": {k: statistics.median(v) for k, v in parts.items()},
        "simplex_vertices_median": statistics.median(vertices),
    }
    bpy.data.materials.remove(material)
    return result


def main(argv):
    ap = argparse.ArgumentParser(prog="bench_live_t.py")
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument(
        "--merl",
        default=os.path.join(
            os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data", "merl_nbrdf"
        ),
        help="MERL-100 (NBRDF folder; default ../shared/data/merl_nbrdf beside the repository)",
    )
    ap.add_argument("--databases", default="builtin,merl")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    print(f"Blender {bpy.app.version_string}, load average {os.getloadavg()}, {os.cpu_count()} cpus")
    results = []
    for which in args.databases.split(","):
        source = "builtin" if which == "builtin" else args.merl
        database = api.open_database(source)
        atlas, atlas_ms = timed_ms(lambda: api.build_atlas(database, method="mds", auto=True))
        print(
            f"{which}: {len(atlas.names_)} materials, atlas (auto) {atlas_ms / 1e3:.1f} s, "
            f"{atlas.n_components_}-D MDS space"
        )
        for label, a, b in SCENARIOS["builtin" if which == "builtin" else "merl"]:
            r = bench(atlas, a, b, args.repeats)
            r.update(database=which, scenario=label, atlas_build_s=atlas_ms / 1e3)
            results.append(r)
            report(r, args.repeats)
    if args.json:
        print(json.dumps(results, indent=2))
    return results


def label(interest):
    if isinstance(interest, str):
        return interest
    return "+".join(f"{w:g} {n}" for n, w in interest.items())


def report(r, repeats):
    f, lv, br = r["first_use"], r["live"], r["breakdown_median_ms"]
    names = [label(r["a"]), label(r["b"])]
    print(
        f"  {r['scenario']}: {names[0]} -> {names[1]} (creation space {r['creation_space']} materials, "
        f"median {r['simplex_vertices_median']:g} vertices per blend), create_material {r['create_material_ms']:.0f} ms"
    )
    print(
        f"    live t -> LUT pixels: median {lv['median_ms']:.1f} ms, p95 {lv['p95_ms']:.1f} ms, "
        f"max {lv['max_ms']:.1f} ms over {repeats} random t (target median <= 50 ms: "
        f"{'met' if lv['median_ms'] <= 50 else 'NOT met'}; {lv['late_first_uses']} late first uses)"
    )
    print(
        f"    breakdown (median): locate {br['locate']:.2f} ms, combine {br['combine']:.2f} ms, "
        f"refit {br['refit']:.2f} ms, pixels+pack {br['pixels']:.2f} ms"
    )
    print(
        f"    first use: {f['materials_sampled']} materials sampled in {f['sampling_s']:.1f} s "
        f"({f['per_material_ms']:.0f} ms each: table + fit samples); first pass median {f['median_ms']:.1f} ms, "
        f"max {f['max_ms']:.0f} ms"
    )


if __name__ == "__main__":
    if "--" in sys.argv:
        main(sys.argv[sys.argv.index("--") + 1 :])
    else:  # inside the blender binary without "--" its own arguments are not ours
        main([] if os.path.basename(sys.argv[0]).startswith("blender") else sys.argv[1:])
