#!/usr/bin/env bash
# Builds the C++ unit tests and the libFuzzer harnesses with clang under ASan + UBSan in one build
# dir of its own, build/sanitize (-O1 -g; the core also carries libFuzzer's coverage
# instrumentation so the harnesses and the tests share one build). Sourced by tools/sanitize.sh
# and tools/fuzz.sh; installs clang and its runtimes through tools/setup.sh (BRDFMIX_SANITIZE=1).
#   $@  build targets (default: all)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BRDFMIX_SANITIZE=1 BRDFMIX_PACKAGES_ONLY=1 source "$ROOT/tools/setup.sh"
cd "$ROOT"
SAN_DIR="$ROOT/build/sanitize"
SAN_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link"
launcher=""
command -v ccache >/dev/null 2>&1 && launcher="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
generator=""
command -v ninja >/dev/null 2>&1 && generator="-G Ninja"
if [ ! -f "$SAN_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$SAN_DIR" $generator $launcher -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Sanitize \
    -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g $SAN_FLAGS" \
    -DCMAKE_EXE_LINKER_FLAGS_SANITIZE="-fsanitize=address,undefined" \
    -DBRDFMIX_BUILD_PYTHON=OFF -DBRDFMIX_BUILD_TESTS=ON -DBRDFMIX_BUILD_BENCH=OFF -DBRDFMIX_BUILD_FUZZ=ON \
    -DBRDFMIX_WERROR=OFF >/dev/null
fi
cmake --build "$SAN_DIR" -j "${JOBS:-2}" ${1:+--target "$@"}
# Sanitizer settings for everything run from this build: stop at the first error, symbolised.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/native/fuzz/lsan.supp:print_suppressions=0}"
command -v llvm-symbolizer >/dev/null 2>&1 && export ASAN_SYMBOLIZER_PATH="$(command -v llvm-symbolizer)"
true
