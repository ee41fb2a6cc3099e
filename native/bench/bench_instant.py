"""Instant creation at any database size, each figure beside the previous method, one run:

  1. first atlas.create on MERL-100 for light-brown-fabric -> specular-black-phenolic: LP point
     location (DelaunayLP) vs building the full triangulation (Delaunay), and the two along a 51-step
     sequence (same simplices, max weight difference);
  2. a second `brdfmix create` CLI call with the same pair (tables and the database identity from the
     disk cache) vs the same call with the content hash recomputed (the previous identity check) and
     the first call (tables not cached);
  3. the first drag of t across a mix that meets 20+ MERL materials: the preparation (every material
     sampled, in parallel, stored) and the max single update after it with its steps (locate, combine,
     refit), vs sampling on first use;
  4. Atlas(auto=True).fit on builtin:N (default 1000): wall, CPU and peak RSS in a child process, with
     the bounded cluster sweep vs the previous full sweep (k = 2..N-1) on the same features (two
     minutes of it, the rest extrapolated, unless --full-old-sweep), and its reduction sweep with
     Dijkstra's shortest paths vs the previous Floyd-Warshall ones;
  5. the first locate in a 300-member creation space in 10-D (no triangulation can be built there).

Usage: python native/bench/bench_instant.py [--builtin N] [--skip-builtin] [--full-old-sweep]
       [--old-sweep-budget S] [--sections create,300,cli,live,builtin]"""

import argparse
import json
import os
import shutil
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

    def create(k):
        out = tmp / f"create{k}.binary"
        args = ["create", str(atlas_path), "--db", str(MERL), "--a", PAIR[0], "--b", PAIR[1], "--t", "0.3"]
        run = [*cli, *args, "-o", str(out), "--force"]
        return timed(lambda: subprocess.run(run, check=True, env=env, stdout=subprocess.DEVNULL))[0]

    shutil.rmtree(Path(env["BRDFMIX_CACHE_DIR"]) / "tables", ignore_errors=True)  # as a first call finds them
    first = create(0)  # the two tables computed and cached (the atlas build cached the slices and the identity)
    second = min(create(k) for k in (1, 2, 3))
    # The previous method: the database's content hash recomputed on every call (all slices read).
    shutil.rmtree(Path(env["BRDFMIX_CACHE_DIR"]) / "identity", ignore_errors=True)
    previous = create(4)
    size = (tmp / "create1.binary").stat().st_size / 1e6
    print(
        f"| `brdfmix create` same pair, second call (best of 3) | {second:.2f} s wall | content hash recomputed "
        f"(the previous identity check) {previous:.2f} s; first call (tables not cached) {first:.2f} s | "
        f"{previous / second:.1f}x; writes {size:.0f} MB |"
    )


def section_live(atlas, tmp):
    from brdfmix.core import live
    from brdfmix.core.native import native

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
    # Now: the preparation after the atlas build, then the same drag on a fresh creation space, each
    # update's steps timed (locate, combine of the fit samples, colours-only refit).
    atlas._spaces.clear()
    warm = live.SampleCache(disk=tmp / "samples")
    t_prep, n = timed(lambda: warm.precompute(atlas))
    state = live.create_state(atlas, a, b, 0.0, cache=warm)
    steps = {}
    originals = (live.weights_at, live.SampleCache.combined, native.fit_lobes_from_samples)

    def wrapped(fn, label):
        def call(*args, **kwargs):
            dt, out = timed(lambda: fn(*args, **kwargs))
            steps[label] = steps.get(label, 0.0) + dt
            return out

        return call

    live.weights_at = wrapped(originals[0], "locate")
    live.SampleCache.combined = wrapped(originals[1], "combine")
    native.fit_lobes_from_samples = wrapped(originals[2], "refit")
    times, parts = [], []
    try:
        for t in ts[1:]:
            steps.clear()
            dt, state = timed(lambda: live.update_state(state.recipe, state.record, float(t), atlas, cache=warm))
            times.append(dt)
            parts.append(dict(steps))
    finally:
        live.weights_at, live.SampleCache.combined, native.fit_lobes_from_samples = originals
    worst = int(np.argmax(times))

    def ms(label, f):
        return f"{f([p.get(label, 0.0) for p in parts]) * 1e3:.1f}"

    breakdown = " / ".join(f"{ms(k, np.median)} ({ms(k, np.max)})" for k in ("locate", "combine", "refit"))
    print(
        f"| first t drag (100 steps) across the MERL mix, {len(met)} materials met, after the preparation | max update "
        f"{times[worst] * 1e3:.0f} ms, median {np.median(times) * 1e3:.0f} ms; locate / combine / refit median (max) "
        f"{breakdown} ms (core; Blender adds ~1-5 ms of pixels) | sampling on first use: max update "
        f"{worst_cold:.2f} s, first pass {cold.first_use_seconds:.1f} s of sampling | target max <= 100 ms |"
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
n, old, budget = int(sys.argv[1]), sys.argv[2] == "1", float(sys.argv[3])
db = brdfmix.open_database(f"builtin:{n}")
t0 = time.perf_counter()
db.slices("native")
t_slices = time.perf_counter() - t0
t0, c0 = time.perf_counter(), time.process_time()
atlas = brdfmix.Atlas(auto=True).fit(db)
t_fit, c_fit = time.perf_counter() - t0, time.process_time() - c0
res = {"slices_s": t_slices, "fit_s": t_fit, "fit_cpu_s": c_fit, "k": atlas.n_clusters_, "h": atlas.n_components_}
res["peak_rss_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # the fit's (before the sweeps below)
print(json.dumps(res), flush=True)
# The bounded sweep and the previous one (k = 2..N-1) on the same normalised features the fit clustered.
base = db.slices("native")
X = np.asarray(base.X[:, base.common_valid_features()], dtype=np.float64)
Z = np.ascontiguousarray(native.normalize_features(X, method="zscore"))
t0 = time.perf_counter(); native.cluster_sweep(Z, k_max=0); res["sweep_new_s"] = time.perf_counter() - t0
# The fit's reduction sweep (mds, h = 1..10 x k = 1..30) with its shortest paths (Dijkstra beyond 700
# materials) and with the previous ones (Floyd-Warshall for every graph); CPU time as well, for the load.
from brdfmix.core.atlas import _sweep_ranges
for apsp in ("auto", "floyd_warshall"):
    t0, c0 = time.perf_counter(), time.process_time()
    native.reduction_sweep(Z, methods=["mds"], apsp=apsp, **_sweep_ranges(n))
    res[f"reduce_{apsp}_s"], res[f"reduce_{apsp}_cpu"] = time.perf_counter() - t0, time.process_time() - c0
# The previous sweep, within a time budget unless old: the time of each k, the rest extrapolated
# linearly in k (k-means and PAM cost grows with k).
stamps = []
def progress(f, status=""):
    stamps.append((time.perf_counter(), f))
    return old or time.perf_counter() - t0 < budget
t0 = time.perf_counter()
try:
    native.cluster_sweep(Z, k_max=n - 1, progress=progress)
    res["sweep_old_s"], res["sweep_old_done_k"] = time.perf_counter() - t0, n - 1
except native.Cancelled:
    t_done = stamps[-1][0] - t0
    k_done = 2 + int(round(stamps[-1][1] * (n - 2)))
    ts = np.array([t for t, _ in stamps]) - t0
    ks = 2 + np.round(np.array([f for _, f in stamps]) * (n - 2))
    sel = ks >= max(2, k_done // 2)  # the per-k cost from the second half of what ran
    slope = np.polyfit(ks[sel], ts[sel], 2) if sel.sum() >= 3 else None
    rest = float(np.polyval(slope, n - 1) - np.polyval(slope, k_done)) if slope is not None else float("nan")
    res["sweep_old_s"], res["sweep_old_done_k"], res["sweep_old_done_s"] = t_done + max(rest, 0.0), k_done, t_done
print(json.dumps(res))
"""


def section_builtin(n, old, budget):
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(n), "1" if old else "0", str(budget)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    bound = min(n - 1, max(100, int(2 * n**0.5)))
    how = (
        "measured"
        if r["sweep_old_done_k"] == n - 1
        else f"extrapolated from k <= {r['sweep_old_done_k']} ({r['sweep_old_done_s']:.0f} s; --full-old-sweep runs it all)"
    )
    print(
        f"| Atlas(auto=True).fit on builtin:{n} | {r['fit_s']:.1f} s wall ({r['fit_cpu_s']:.1f} s CPU), peak RSS "
        f"{r['peak_rss_gb']:.2f} GB (slices first: {r['slices_s']:.1f} s, cached after), k = {r['k']}, h = {r['h']}; "
        f"its cluster sweep k = 2..{bound}: {r['sweep_new_s']:.1f} s | previous sweep k = 2..{n - 1}: "
        f"{r['sweep_old_s']:.0f} s ({how}) | sweep {r['sweep_old_s'] / r['sweep_new_s']:.1f}x; target < 60 s, < 4 GB |"
    )
    a, f = (r["reduce_auto_s"], r["reduce_auto_cpu"]), (r["reduce_floyd_warshall_s"], r["reduce_floyd_warshall_cpu"])
    print(
        f"| its reduction sweep (mds, h = 1..10 x k = 1..30), Dijkstra APSP | {a[0]:.1f} s wall ({a[1]:.1f} s CPU) | "
        f"Floyd-Warshall APSP {f[0]:.1f} s wall ({f[1]:.1f} s CPU) | {f[0] / a[0]:.1f}x wall, {f[1] / a[1]:.1f}x CPU |"
    )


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
    ap.add_argument("--full-old-sweep", action="store_true", help="run the previous k = 2..N-1 sweep to the end")
    ap.add_argument(
        "--old-sweep-budget", type=float, default=120.0, help="seconds of the previous sweep, then extrapolated"
    )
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
        section_builtin(args.builtin, args.full_old_sweep, args.old_sweep_budget)


if __name__ == "__main__":
    main()
