#!/usr/bin/env bash
# Developer build (not the install path: that is tools/test.sh / tools/demo.sh): configures and builds
# the core, the C++ tests and the Python module into build/dev, and links the module into
# addon/brdfmix/ so `PYTHONPATH=addon python -m pytest` and `ctest --test-dir build/dev` work.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
cmake -S . -B build/dev -G Ninja -DCMAKE_BUILD_TYPE=Release -DBRDFMIX_BUILD_TESTS=ON -DBRDFMIX_BUILD_BENCH=ON \
  -DPython_EXECUTABLE="$($PY -c 'import sys; print(sys.executable)')" \
  -Dpybind11_DIR="$($PY -c 'import pybind11; print(pybind11.get_cmake_dir())')" >/dev/null
cmake --build build/dev -j "${JOBS:-2}" "$@"
for so in build/dev/native/_native*.so; do ln -sf "../../$so" addon/brdfmix/"$(basename "$so")"; done
