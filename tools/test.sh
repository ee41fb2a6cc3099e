#!/usr/bin/env bash
# The whole test suite (README: "run every test"): installs what it needs, builds, then runs the
# C++ unit tests (ctest; the readers' tests again under ASan + UBSan, tools/sanitize.sh readers, and a
# 30-second smoke of each libFuzzer harness, tools/fuzz.sh 30), the Python tests of the bpy-free layer (pytest, on ../shared/data) and the
# Blender tests in Debian's Blender 3.4 (Python 3.11) and PyPI bpy 4.5, 5.0 (Python 3.11) and 5.2
# (Python 3.13, the cp313 wheel), the UI test, and every command the README and docs tell a reader
# to run (tools/check_docs.py).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BRDFMIX_BLENDER=1 BRDFMIX_SANITIZE=1 source "$ROOT/tools/setup.sh"
cd "$ROOT"
export BRDFMIX_CACHE_DIR="$(mktemp -d)"   # tests never touch the user's cache
trap 'rm -rf "$BRDFMIX_CACHE_DIR"' EXIT
status=0

echo "== Lint (tools/lint.sh --format: ruff lint + format, clang-format)"
bash tools/lint.sh --format || status=1

echo "== C++ unit tests (ctest)"
ctest --test-dir build/py --output-on-failure -j 2 || status=1

echo "== C++ reader tests under ASan + UBSan (tools/sanitize.sh readers, build/sanitize)"
bash tools/sanitize.sh readers || status=1

echo "== Fuzz smoke: each libFuzzer harness for 30 s under ASan + UBSan (tools/fuzz.sh 30)"
BRDFMIX_FUZZ_SEED=1 bash tools/fuzz.sh "${BRDFMIX_FUZZ_SMOKE_SECONDS:-30}" || status=1

echo "== Python tests (pytest, bpy-free layer)"
# Run from the tests folder so `import brdfmix` is the installed package, not the source tree.
(cd addon/tests && "$ROOT/.venv/bin/python" -m pytest -q -p no:cacheprovider -c "$ROOT/pyproject.toml" \
  --rootdir "$ROOT" "$ROOT/addon/tests") || status=1

echo "== Fuzz smoke of the Python loaders (atheris: atlas, preset, pack; 30 s each)"
tools/fuzz_py.sh 30 || status=1

echo "== UI test (Debian Blender under Xvfb)"
(cd ui_tests && "$ROOT/.venv/bin/python" -m pytest -q -p no:cacheprovider -c "$ROOT/pyproject.toml" \
  --rootdir "$ROOT" "$ROOT/ui_tests") || status=1

echo "== Blender tests: Debian Blender $(blender --version 2>/dev/null | head -1 | cut -d' ' -f2)"
BRDFMIX_SITE="$BRDFMIX_BLENDER_SITE" blender -b --factory-startup --python-exit-code 1 \
  --python blender_tests/run.py || status=1
for v in ${BRDFMIX_BPY_VERSIONS-4.5 5.0 5.2}; do
  echo "== Blender tests: PyPI bpy $v"
  (cd blender_tests && "$ROOT/build/venv-bpy-$v/bin/python" -m pytest -p no:cacheprovider -c pytest.ini \
    --rootdir . .) || status=1
done
echo "== Docs as tests (tools/check_docs.py: every command of the README and docs)"
"$ROOT/.venv/bin/python" tools/check_docs.py || status=1
exit $status
