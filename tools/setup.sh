#!/usr/bin/env bash
# Installs everything brdfmix needs on Debian 12, idempotently, then builds and installs the package
# into ./.venv. Sourced by tools/demo.sh and tools/test.sh (the README's two commands).
#   BRDFMIX_WITH_TESTS=1  also build the C++ unit tests and benchmarks (into build/ci)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

APT_PACKAGES="build-essential pkg-config libeigen3-dev libcgal-dev libopenimageio-dev libhdf5-dev
  nlohmann-json3-dev libgtest-dev fonts-dejavu-core python3-venv"
missing=""
for p in $APT_PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  echo "setup: installing Debian packages:$missing" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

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

# Build + install brdfmix (incremental: the CMake build directory is kept under build/).
extra=()
if [ "${BRDFMIX_WITH_TESTS:-0}" = "1" ]; then
  extra+=(-Ccmake.define.BRDFMIX_BUILD_TESTS=ON -Ccmake.define.BRDFMIX_BUILD_BENCH=ON -Cbuild-dir=build/ci)
else
  extra+=(-Cbuild-dir=build/release)
fi
echo "setup: building brdfmix (C++ core + Python module)" >&2
CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}" \
  "$VPY" -m pip install -q --no-build-isolation --no-deps "${extra[@]}" . 
export PATH="$ROOT/.venv/bin:$PATH"
