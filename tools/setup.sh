#!/usr/bin/env bash
# Installs everything brdfmix needs on Debian 12, idempotently, builds the brdfmix wheel (C++ core,
# its unit tests and the Python module; incremental in build/py) and installs it into ./.venv.
# Sourced by tools/demo.sh and tools/test.sh (the README's two commands).
#   BRDFMIX_SANITIZE=1 also install clang and its sanitizer / libFuzzer runtimes (tools/fuzz.sh,
#                      tools/sanitize.sh; tools/test.sh sets it).
#   BRDFMIX_PACKAGES_ONLY=1  install the Debian packages and stop (no venv, no build).
#   BRDFMIX_BLENDER=1  also set up the Blender test targets: Debian's Blender 3.4 (package installed
#                      into build/blender-site for its Python) and PyPI bpy 4.5 / 5.0 venvs.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

APT_PACKAGES="build-essential pkg-config libeigen3-dev libcgal-dev libopenimageio-dev openimageio-tools libhdf5-dev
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
stamp=".venv/.requirements-$(sha1sum tools/requirements-dev.txt | cut -c1-12)"
if [ ! -f "$stamp" ]; then
  echo "setup: installing Python packages (tools/requirements-dev.txt)" >&2
  "$VPY" -m pip install -q --upgrade pip >/dev/null
  "$VPY" -m pip install -q -r tools/requirements-dev.txt
  touch "$stamp"
fi

echo "setup: building brdfmix (C++ core, unit tests, Python module)" >&2
rm -rf build/wheels
launcher=""   # ccache, where present, makes rebuilds in other checkouts cheap
command -v ccache >/dev/null 2>&1 && launcher="-Ccmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache"
CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}" \
  "$VPY" -m pip wheel $launcher -q --no-deps --no-build-isolation -w build/wheels -Cbuild-dir=build/py \
  -Ccmake.define.BRDFMIX_BUILD_TESTS=ON -Ccmake.define.BRDFMIX_BUILD_BENCH=ON . >/dev/null
WHEEL="$(ls "$ROOT"/build/wheels/brdfmix-*.whl)"
"$VPY" -m pip install -q --no-deps --force-reinstall "$WHEEL"
export PATH="$ROOT/.venv/bin:$PATH"
export BRDFMIX_WHEEL="$WHEEL"

if [ "${BRDFMIX_BLENDER:-0}" = "1" ]; then
  # Debian's Blender runs the system Python 3.11: give it the same cp311 package in a folder of its own.
  rm -rf build/blender-site
  /usr/bin/python3 -m pip --version >/dev/null 2>&1 && PIP_SYS="/usr/bin/python3 -m pip" || PIP_SYS="$VPY -m pip"
  $PIP_SYS install -q --no-deps --target build/blender-site "$WHEEL" >/dev/null
  export BRDFMIX_BLENDER_SITE="$ROOT/build/blender-site"
  for v in ${BRDFMIX_BPY_VERSIONS-4.5 5.0}; do
    venv="build/venv-bpy-$v"
    if [ ! -f "$venv/.ready" ]; then
      echo "setup: installing PyPI bpy $v into $venv (a few hundred MB, once)" >&2
      "$PYTHON" -m venv "$venv"
      "$venv/bin/python" -m pip install -q "bpy==$v.*" numpy pytest
      touch "$venv/.ready"
    fi
    "$venv/bin/python" -m pip install -q --no-deps --force-reinstall "$WHEEL"
  done
fi
