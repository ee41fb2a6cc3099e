"""Whole `auto` atlas build on MERL-100 (the networks in ../shared/data/merl_nbrdf): both k sweeps with
silhouettes, the PCA/MDS/Isomap error sweeps over 10 components x 30 neighbours and the LLE sweep.
Slices come from the on-disk cache (built once first, as a user's second build would). Reports the
time per resolution and the peak resident memory; the peers of its two halves are measured in
bench_clustering.py and bench_reduction.py (scikit-learn / SciPy / numpy)."""

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

import brdfmix

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolutions", default="native,512")
    args = ap.parse_args()
    cache = tempfile.mkdtemp(prefix="brdfmix-bench-atlas-")
    try:
        db = brdfmix.open_database(ROOT.parent / "shared" / "data" / "merl_nbrdf", cache_dir=cache)
        for res in args.resolutions.split(","):
            t = time.perf_counter()
            db.slices(res)
            slices = time.perf_counter() - t
            for method in ("mds", "isomap", "lle"):
                t = time.perf_counter()
                atlas = brdfmix.Atlas(method=method, auto=True, resolution=res).fit(db)
                build = time.perf_counter() - t
                p = atlas.chosen_params_()
                print(
                    f"atlas build, MERL-100, {res} slices, {method}: {build:.2f} s (slices {slices:.1f} s, "
                    f"once, then cached); k = {p['n_clusters']} ({p['cluster_algorithm']}), "
                    f"h = {p['n_components']}, neighbours = {p['n_neighbors']}"
                )
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"peak resident memory of this process: {peak:.0f} MB (target for the 512x512 atlas: < 1024 MB)")
    finally:
        shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
