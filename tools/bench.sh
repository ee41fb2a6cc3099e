#!/usr/bin/env bash
# Every benchmark, side by side in one run (ratios against the peers named in the issues), after the
# same set-up as the tests. Prints to stdout; docs/BENCHMARKS.md records the latest figures.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/tools/setup.sh"
cd "$ROOT"
export BRDFMIX_CACHE_DIR="$(mktemp -d)"
trap 'rm -rf "$BRDFMIX_CACHE_DIR"' EXIT
echo "brdfmix benchmarks — $(date -u +%Y-%m-%d), $(nproc) cores, $(uname -m)"
for script in native/bench/bench_*.py; do
  echo "== $(basename "$script" .py)"
  "$ROOT/.venv/bin/python" "$script"
done
