#!/usr/bin/env bash
# Every benchmark, side by side in one run (ratios against the peers named in the issues), after the
# same set-up as the tests. Prints to stdout; docs/BENCHMARKS.md records the latest figures.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BRDFMIX_BLENDER=1 BRDFMIX_BPY_VERSIONS="" source "$ROOT/tools/setup.sh"
cd "$ROOT"
export BRDFMIX_CACHE_DIR="$(mktemp -d)"
trap 'rm -rf "$BRDFMIX_CACHE_DIR"' EXIT
echo "brdfmix benchmarks — $(date -u +%Y-%m-%d), $(nproc) cores, $(uname -m)"
# The clustering peer (scikit-learn KMeans + numpy PAM for every k up to 99) takes a quarter of an
# hour here; by default it runs k = 2..12 and the script extrapolates the ratio (BENCH_FULL=1: all k).
clustering_args=(--k-max 12); [ "${BENCH_FULL:-0}" = "1" ] && clustering_args=()
# Likewise the previous cluster sweep (k = 2..N-1) beside the builtin:1000 atlas build: two minutes of
# it, then extrapolated (BENCH_FULL=1: all of it).
instant_args=(); [ "${BENCH_FULL:-0}" = "1" ] && instant_args=(--full-old-sweep)
for script in native/bench/bench_*.py; do
  echo "== $(basename "$script" .py)"
  case "$script" in
    *bench_clustering.py) "$ROOT/.venv/bin/python" "$script" "${clustering_args[@]}" ;;
    *bench_instant.py) "$ROOT/.venv/bin/python" "$script" "${instant_args[@]}" ;;
    # Run inside Blender (Debian's 3.4): the live t update of a material, t change -> LUT pixels, and
    # the live refit's CPU time with the renderable Fresnel terms against without (Fresnel / plain).
    *bench_live_t.py | *bench_live_fresnel.py) BRDFMIX_SITE="$BRDFMIX_BLENDER_SITE" blender -b --factory-startup \
        --python-exit-code 1 --python "$script" 2>/dev/null | grep -v '^Blender quit' ;;
    *) "$ROOT/.venv/bin/python" "$script" ;;
  esac
done
echo "== C++ benchmarks"
for exe in build/py/native/bench_* build/py/native/delaunay_bench; do
  [ -x "$exe" ] && { echo "-- $(basename "$exe")"; "$exe"; }
done
