#!/usr/bin/env bash
# The whole test suite (README: "run every test"): installs what it needs, builds, then runs the
# C++ unit tests (ctest) and the Python tests of the bpy-free layer (pytest) on ../shared/data.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BRDFMIX_WITH_TESTS=1 source "$ROOT/tools/setup.sh"
cd "$ROOT"
export BRDFMIX_CACHE_DIR="$(mktemp -d)"   # tests never touch the user's cache
trap 'rm -rf "$BRDFMIX_CACHE_DIR"' EXIT

echo "== C++ unit tests (ctest)"
ctest --test-dir build/ci --output-on-failure -j 2
echo "== Python tests (pytest)"
cd "$ROOT/addon/tests"   # import the installed package, not the source folder
"$ROOT/.venv/bin/python" -m pytest -q -p no:cacheprovider -c "$ROOT/pyproject.toml" --rootdir "$ROOT" "$ROOT/addon/tests"
