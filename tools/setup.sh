#!/usr/bin/env bash
# Installs everything brdfmix needs on Debian 12, idempotently, builds the brdfmix wheels and installs
# the cp311 one into ./.venv. Sourced by tools/demo.sh and tools/test.sh (the README's two commands).
#   cp311  C++ core, its unit tests and the Python module (incremental in build/py)
#   cp313  the Python module for Python 3.13 (Blender 5.1+; incremental in build/py313), with the
#          machine's Python 3.13 (pyenv, or BRDFMIX_PYTHON313=/path/to/python3.13)
# Both are repaired by auditwheel into self-contained manylinux wheels in build/wheels (the shared
# library they still need, GMP, copied in); build/wheels-raw holds the unrepaired ones.
# Exports BRDFMIX_WHEEL (cp311) and BRDFMIX_WHEELS (both).
#   BRDFMIX_BLENDER=1  also set up the Blender test targets: Debian's Blender 3.4 (package installed
#                      into build/blender-site for its Python) and PyPI bpy 4.5 / 5.0 (Python 3.11)
#                      and 5.2 (Python 3.13) venvs in build/venv-bpy-*; BRDFMIX_BPY_VERSIONS picks.
#   BRDFMIX_SANITIZE=1 also install clang and its sanitizer / libFuzzer runtimes (tools/fuzz.sh,
#                      tools/sanitize.sh; tools/test.sh sets it).
#   BRDFMIX_PACKAGES_ONLY=1  install the Debian packages and stop (no venv, no build).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

APT_PACKAGES="build-essential pkg-config python3-dev libeigen3-dev libcgal-dev libtinyexr-dev libstb-dev zlib1g-dev
  nlohmann-json3-dev libgtest-dev fonts-dejavu-core python3-venv"
if [ "${BRDFMIX_SANITIZE:-0}" = "1" ]; then   # tools/fuzz.sh, tools/sanitize.sh: clang + libFuzzer/ASan/UBSan runtimes
  APT_PACKAGES="$APT_PACKAGES clang libclang-rt-14-dev llvm"
fi
if [ "${BRDFMIX_BLENDER:-0}" = "1" ]; then
  APT_PACKAGES="$APT_PACKAGES blender python3-numpy python3-pytest libegl1 libgl1-mesa-dri xvfb xauth"
fi
missing=""
for p in $APT_PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  echo "setup: installing Debian packages:$missing" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

# tools/sanitize_build.sh needs only the packages: it stops here.
if [ "${BRDFMIX_PACKAGES_ONLY:-0}" = "1" ]; then return 0 2>/dev/null || exit 0; fi

PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($PYTHON --version)" >&2
  "$PYTHON" -m venv .venv
fi
VPY="$ROOT/.venv/bin/python"
stamp=".venv/.requirements-$(cat tools/requirements-dev.txt tools/requirements-build.txt | sha1sum | cut -c1-12)"
if [ ! -f "$stamp" ]; then
  echo "setup: installing Python packages (tools/requirements-dev.txt)" >&2
  "$VPY" -m pip install -q --upgrade pip >/dev/null
  "$VPY" -m pip install -q -r tools/requirements-dev.txt
  touch "$stamp"
fi

# Python 3.13 for the cp313 wheel: BRDFMIX_PYTHON313, else pyenv's newest 3.13, else python3.13 on PATH.
find_python313() {
  local candidates=("${BRDFMIX_PYTHON313:-}")
  local root="${PYENV_ROOT:-$HOME/.pyenv}"
  for d in $(ls -d "$root"/versions/3.13.* /root/.pyenv/versions/3.13.* 2>/dev/null | sort -rV); do
    candidates+=("$d/bin/python3.13")
  done
  candidates+=("$(command -v python3.13 2>/dev/null || true)")
  for c in "${candidates[@]}"; do
    [ -n "$c" ] && [ -x "$c" ] || continue
    if "$c" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info[:2] != (3, 13))' >/dev/null 2>&1; then
      echo "$c"; return 0
    fi
  done
  return 1
}
if ! PY313="$(find_python313)"; then
  echo "setup: no Python 3.13 found (needed for the cp313 wheel that Blender 5.1+ loads)." >&2
  echo "       Install one, e.g. 'pyenv install 3.13' (https://github.com/pyenv/pyenv), or set" >&2
  echo "       BRDFMIX_PYTHON313=/path/to/python3.13 (with its venv and ensurepip modules)." >&2
  return 1 2>/dev/null || exit 1
fi
BUILD313="build/venv-build-3.13"
stamp313="$BUILD313/.requirements-$(sha1sum tools/requirements-build.txt | cut -c1-12)"
if [ ! -f "$stamp313" ]; then
  echo "setup: creating $BUILD313 with $("$PY313" --version) (build tools for the cp313 wheel)" >&2
  rm -rf "$BUILD313"
  "$PY313" -m venv "$BUILD313"
  "$BUILD313/bin/python" -m pip install -q -r tools/requirements-build.txt
  touch "$stamp313"
fi

echo "setup: building brdfmix (C++ core, unit tests, Python modules for cp311 and cp313)" >&2
rm -rf build/wheels build/wheels-raw
launcher=""   # ccache, where present, makes rebuilds in other checkouts cheap
command -v ccache >/dev/null 2>&1 && launcher="-Ccmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache"
build_wheel() {  # python build-dir [extra pip -C options]
  local py="$1" dir="$2"; shift 2
  CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}" \
    "$py" -m pip wheel $launcher -q --no-deps --no-build-isolation -w build/wheels-raw -Cbuild-dir="$dir" "$@" . >/dev/null
}
build_wheel "$ROOT/.venv/bin/python" build/py -Ccmake.define.BRDFMIX_BUILD_TESTS=ON -Ccmake.define.BRDFMIX_BUILD_BENCH=ON
build_wheel "$ROOT/$BUILD313/bin/python" build/py313
# Self-contained wheels: auditwheel copies the shared libraries outside the manylinux policy into
# brdfmix/libs/ (renamed, RPATH $ORIGIN/libs; inside the package, so the legacy zip carries them too)
# and tags each wheel with the lowest manylinux it satisfies.
for raw in build/wheels-raw/brdfmix-*.whl; do
  PATH="$ROOT/.venv/bin:$PATH" "$VPY" -m auditwheel repair --strip --lib-sdir /libs -w build/wheels "$raw" 2>&1 |
    grep -v "^INFO:" >&2 || true   # (patchelf from .venv: auditwheel needs >= 0.14.5, Debian 12 has 0.14.3)
  [ -n "$(ls build/wheels/"$(basename "$raw" | cut -d- -f1-4)"-*.whl 2>/dev/null)" ] ||
    { echo "setup: auditwheel could not repair $raw" >&2; return 1 2>/dev/null || exit 1; }
done
WHEEL="$(ls "$ROOT"/build/wheels/brdfmix-*-cp311-*.whl)"
WHEEL313="$(ls "$ROOT"/build/wheels/brdfmix-*-cp313-*.whl)"
"$VPY" -m pip install -q --no-deps --force-reinstall "$WHEEL"
export PATH="$ROOT/.venv/bin:$PATH"
export BRDFMIX_WHEEL="$WHEEL"
export BRDFMIX_WHEELS="$WHEEL $WHEEL313"

if [ "${BRDFMIX_BLENDER:-0}" = "1" ]; then
  # Debian's Blender runs the system Python 3.11: give it the same cp311 package in a folder of its own.
  rm -rf build/blender-site
  /usr/bin/python3 -m pip --version >/dev/null 2>&1 && PIP_SYS="/usr/bin/python3 -m pip" || PIP_SYS="$VPY -m pip"
  $PIP_SYS install -q --no-deps --target build/blender-site "$WHEEL" >/dev/null
  export BRDFMIX_BLENDER_SITE="$ROOT/build/blender-site"
  # PyPI bpy: 4.2-5.0 run Python 3.11, 5.1+ Python 3.13 (bpy is published for that one only).
  for v in ${BRDFMIX_BPY_VERSIONS-4.5 5.0 5.2}; do
    venv="build/venv-bpy-$v"
    case "$v" in 4.*|5.0) vpython="$PYTHON"; vwheel="$WHEEL" ;; *) vpython="$PY313"; vwheel="$WHEEL313" ;; esac
    if [ ! -f "$venv/.ready" ]; then
      echo "setup: installing PyPI bpy $v into $venv (a few hundred MB, once)" >&2
      rm -rf "$venv"
      "$vpython" -m venv "$venv"
      "$venv/bin/python" -m pip install -q "bpy==$v.*" numpy pytest
      touch "$venv/.ready"
    fi
    # MaterialX + USD export from the panel (core/mtlx.py), as in tools/requirements-dev.txt
    if ! "$venv/bin/python" -c "import MaterialX, pxr.Usd" >/dev/null 2>&1; then
      "$venv/bin/python" -m pip install -q $(grep -E '^(materialx|usd-core)' tools/requirements-dev.txt)
    fi
    "$venv/bin/python" -m pip install -q --no-deps --force-reinstall "$vwheel"
  done
fi
