#!/usr/bin/env bash
# The C++ unit tests (ctest) built with clang under AddressSanitizer + UndefinedBehaviorSanitizer
# (build/sanitize, shared with tools/fuzz.sh). Exit status: ctest's.
#   sanitize.sh          the whole suite (brdfmix_tests)
#   sanitize.sh readers  only the readers' tests (hostile files, MERL, NBRDF, LUT: brdfmix_reader_tests,
#                        tests named readers.*), which build without the rest of the suite: what
#                        tools/test.sh runs in CI
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ "${1:-all}" = "readers" ]; then
  source "$ROOT/tools/sanitize_build.sh" brdfmix_reader_tests
  select=(-R '^readers\.')
else
  source "$ROOT/tools/sanitize_build.sh" brdfmix_tests
  select=(-E '^readers\.|^brdfmix_reader_tests_NOT_BUILT$')
fi
cd "$ROOT"
ctest --test-dir build/sanitize --output-on-failure -j 2 "${select[@]}"
