"""Instant creation at any database size, each figure beside the previous method, one run:

  1. first atlas.create on MERL-100 for light-brown-fabric -> specular-black-phenolic: LP point
     location (DelaunayLP) vs building the full triangulation (Delaunay), and the two along a 51-step
     sequence (same simplices, max weight difference);
  2. a second `brdfmix create` CLI call with the same pair (tables and state from the disk cache) vs
     the first one (cold cache, what every call cost before);
  3. the first drag of t across a mix that meets 20+ MERL materials: the preparation (every material
     sampled, in parallel, stored) and the max single update after it, vs sampling on first use;
  4. Atlas(auto=True).fit on builtin:N (default 1000): wall and peak RSS in a child process, with the
     bounded cluster sweep vs the previous full sweep (k = 2..N-1) on the same features;
  5. the first locate in a 300-member creation space in 10-D (no triangulation can be built there).

Usage: python native/bench/bench_instant.py [--builtin N] [--skip-builtin] [--full-old-sweep]"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
MERL = ROOT.parent / "shared" / "data" / "merl_nbrdf"
PAIR = ("light-brown-fabric", "specular-black-phenolic")
MIX = ("gold-metallic-paint=0.5,white-marble=0.5", "blue-fabric=0.6,red-phenolic=0.4")


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def section_create(atlas, native):

    atlas._spaces.clear()
    t_lp, _ = timed(lambda: atlas.creation_space(*PAIR).locate(atlas.point(*PAIR, 0.3)))
    space = atlas.creation_space(*PAIR)
    points = np.ascontiguousarray(atlas.embedding_[space.indices])
    Q = np.array([(1 - t) * space.p + t * space.q for t in np.linspace(0, 1, 51)])
    t_tri, full = timed(lambda: native.Delaunay(points))
    t_seq_lp, (v_lp, b_lp, _) = timed(lambda: native.DelaunayLP(points).locate_many(Q, True))
    _, v_dt, b_dt, _ = full.locate_many(Q, True)
    same, worst = 0, 0.0
    for i in range(51):
        a = dict(zip(v_lp[i].tolist(), b_lp[i].tolist()))
        b = dict(zip(v_dt[i].tolist(), b_dt[i].tolist()))
        nz_a = {k: w for k, w in a.items() if w > 1e-9}
        nz_b = {k: w for k, w in b.items() if w > 1e-9}
        same += set(a) == set(b) or (b_dt[i].min() <= 1e-9 and set(nz_a) == set(nz_b))
        worst = max(worst, max(abs(nz_a.get(k, 0.0) - nz_b.get(k, 0.0)) for k in set(nz_a) | set(nz_b)))
    atlas._spaces.clear()
    t_create, _ = timed(lambda: atlas.create(*PAIR, 0.3))
    print(
        f"| first locate in the {len(space.indices)}-member space (h = {points.shape[1]}) | LP {t_lp * 1e3:.1f} ms | "
        f"full triangulation {t_tri:.2f} s ({full.n_simplices} simplices) | {t_tri / t_lp:.0f}x |"
    )
    print(f"| first atlas.create (locate + blend of the vertex tables, tables cached on disk) | {t_create:.2f} s | | |")
    print(
        f"| 51-step sequence, LP (hinted) | {t_seq_lp * 1e3:.0f} ms | same simplices at {same}/51 steps "
        f"(faces: same non-zero vertices), max weight difference {worst:.1e} | |"
    )
    return space


def section_cli(tmp):
    env = dict(os.environ)
    atlas_path = tmp / "merl.atlas"
    cli = [sys.executable, "-m", "brdfmix"]
    subprocess.run(
        cli + ["atlas", str(MERL), "-o", str(atlas_path), "--quiet"], check=True, env=env, stdout=subprocess.DEVNULL
    )
    times = []
    for k in range(2):
        out = tmp / f"create{k}.binary"
        t, _ = timed(
            lambda: subprocess.run(
                cli + ["create", str(atlas_path), "--a", PAIR[0], "--b", PAIR[1], "--t", "0.3", "-o", str(out)],
                check=True,
                env=env,
                stdout=subprocess.DEVNULL,
            )
        )
        times.append(t)
    size = (tmp / "create1.binary").stat().st_size / 1e6
    print(
        f"| `brdfmix create` same pair, second call | {times[1]:.2f} s | first call (cold cache) {times[0]:.2f} s | "
        f"{times[0] / times[1]:.1f}x; writes {size:.0f} MB |"
    )


def section_live(atlas, tmp):
    from brdfmix.core import live

    a, b = MIX
    # Previous method: each material sampled on first use, in the drag.
    cold = live.SampleCache(disk=False)
    ts = np.linspace(0.0, 1.0, 101)
    state = live.create_state(atlas, a, b, 0.0, cache=cold)
    worst_cold, met = 0.0, set()
    for t in ts[1:]:
        dt, state = timed(lambda: live.update_state(state.recipe, state.record, float(t), atlas, cache=cold))
        worst_cold = max(worst_cold, dt)
        met.update(state.record["weights"])
    # Now: the preparation after the atlas build, then the same drag.
    warm = live.SampleCache(disk=tmp / "samples")
    t_prep, n = timed(lambda: warm.precompute(atlas))
    state = live.create_state(atlas, a, b, 0.0, cache=warm)
    worst, times = 0.0, []
    for t in ts[1:]:
        dt, state = timed(lambda: live.update_state(state.recipe, state.record, float(t), atlas, cache=warm))
        times.append(dt)
    worst = max(times)
    print(
        f"| first t drag (100 steps) across the MERL mix, {len(met)} materials met | max update {worst * 1e3:.0f} ms, "
        f"median {np.median(times) * 1e3:.0f} ms (core: locate + combine + refit; Blender adds ~1-5 ms of pixels) | "
        f"sampling on first use: max update {worst_cold:.2f} s, first pass {cold.first_use_seconds:.1f} s of sampling | |"
    )
    print(
        f"| preparation after the atlas build ({n} materials, {os.cpu_count()} threads, stored on disk) | {t_prep:.1f} s | | |"
    )
    t_reload, _ = timed(lambda: live.SampleCache(disk=tmp / "samples").precompute(atlas))
    print(f"| preparation again (a reopened .blend / later session: all stored) | {t_reload * 1e3:.0f} ms | | |")


CHILD = r"""
import json, resource, sys, time
import numpy as np
import brdfmix
from brdfmix.core.native import native
n, old = int(sys.argv[1]), sys.argv[2] == "1"
db = brdfmix.open_database(f"builtin:{n}")
t0 = time.perf_counter()
db.slices("native")
t_slices = time.perf_counter() - t0
t0 = time.perf_counter()
atlas = brdfmix.Atlas(auto=True).fit(db)
t_fit = time.perf_counter() - t0
res = {"slices_s": t_slices, "fit_s": t_fit, "k": atlas.n_clusters_, "h": atlas.n_components_}
res["peak_rss_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # the fit's (before the extra sweeps)
if old:
    # The previous sweep (k = 2..N-1) on the same normalised features the fit clustered.
    base = db.slices("native")
    X = np.asarray(base.X[:, base.common_valid_features()], dtype=np.float64)
    Z = np.ascontiguousarray(native.normalize_features(X, method="zscore"))
    t0 = time.perf_counter(); native.cluster_sweep(Z, k_max=0); res["sweep_new_s"] = time.perf_counter() - t0
    t0 = time.perf_counter(); native.cluster_sweep(Z, k_max=n - 1); res["sweep_old_s"] = time.perf_counter() - t0
print(json.dumps(res))
"""


def section_builtin(n, old):
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(n), "1" if old else "0"], check=True, capture_output=True, text=True
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    line = (
        f"| Atlas(auto=True).fit on builtin:{n} | {r['fit_s']:.1f} s wall, peak RSS {r['peak_rss_gb']:.2f} GB "
        f"(slices first: {r['slices_s']:.1f} s, cached after), k = {r['k']}, h = {r['h']} |"
    )
    if old:
        line += (
            f" sweep k <= {min(n - 1, max(100, int(2 * n**0.5)))}: {r['sweep_new_s']:.1f} s; previous k = 2..{n - 1}: "
            f"{r['sweep_old_s']:.1f} s | {r['sweep_old_s'] / r['sweep_new_s']:.1f}x |"
        )
    else:
        line += " previous sweep not run (--full-old-sweep) | |"
    print(line)


def section_300(native):
    rng = np.random.default_rng(12)
    points = rng.standard_normal((300, 10))
    a, b = points[0], points[1]
    t_build, lp = timed(lambda: native.DelaunayLP(points))
    t_first, _ = timed(lambda: lp.locate(0.7 * a + 0.3 * b, True))
    Q = np.array([(1 - t) * a + t * b for t in np.linspace(0, 1, 51)])
    t_seq, _ = timed(lambda: lp.locate_many(Q, True))
    print(
        f"| first locate, 300 members in 10-D | {(t_build + t_first) * 1e3:.0f} ms (setup {t_build * 1e3:.1f} ms) | "
        f"full triangulation: not buildable here (m^4.5 growth: ~10^8 simplices, ~50 GB) | |"
    )
    print(f"| 51-step sequence there | {t_seq:.2f} s | | |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--builtin", type=int, default=1000)
    ap.add_argument("--skip-builtin", action="store_true")
    ap.add_argument("--full-old-sweep", action="store_true", help="also time the previous k = 2..N-1 sweep")
    ap.add_argument("--sections", default="create,300,cli,live,builtin", help="comma-separated subset to run")
    args = ap.parse_args()
    import brdfmix
    from brdfmix.core.native import native

    tmp = Path(tempfile.mkdtemp())
    os.environ.setdefault("BRDFMIX_CACHE_DIR", str(tmp / "cache"))
    print("| what | brdfmix | previous method | ratio |")
    print("|---|---|---|---|")
    db = brdfmix.open_database(str(MERL))
    atlas = brdfmix.Atlas(auto=True).fit(db)
    sections = set(args.sections.split(","))
    if "create" in sections:
        section_create(atlas, native)
    if "300" in sections:
        section_300(native)
    if "cli" in sections:
        section_cli(tmp)
    if "live" in sections:
        section_live(atlas, tmp)
    if "builtin" in sections and not args.skip_builtin:
        section_builtin(args.builtin, args.full_old_sweep)


if __name__ == "__main__":
    main()
