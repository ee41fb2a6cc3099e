#!/usr/bin/env bash
# Runs every libFuzzer harness of native/fuzz/ under ASan + UBSan for SECONDS each (default 60),
# starting from its seed corpus native/fuzz/corpus/<reader>/ (seeds and the bad-input reproducers;
# never written to: new inputs go to build/sanitize/fuzz-corpus/<reader>/). Prints one line per
# harness (executions, peak RSS); exit 1 on any crash, leak, sanitizer report or timeout (the
# crashing input is kept in build/sanitize/fuzz-artifacts/).
#   fuzz.sh [SECONDS] [HARNESS...]   e.g. fuzz.sh 30, fuzz.sh 3600 nbrdf
# BRDFMIX_FUZZ_SEED=N (the smoke in tools/test.sh): a repeatable run for a regression check
# (libFuzzer's -seed, from the seed corpus alone into a fresh working corpus): the same inputs on one
# machine, though not always on another (it once found a crash in a fresh root that passed here:
# docs/RELIABILITY.md); exploration runs leave it unset.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_EACH="${1:-60}"
shift || true
HARNESSES="${*:-merl nbrdf lut lut_exr}"
targets=""
for h in $HARNESSES; do targets="$targets fuzz_$h"; done
source "$ROOT/tools/sanitize_build.sh" $targets
cd "$ROOT"
status=0
for h in $HARNESSES; do
  seeds="native/fuzz/corpus/$h"
  work="build/sanitize/fuzz-corpus/$h"
  seed_opt=""
  if [ -n "${BRDFMIX_FUZZ_SEED:-}" ]; then
    work="build/sanitize/fuzz-corpus-seed$BRDFMIX_FUZZ_SEED/$h"
    rm -rf "$work"
    # at most BRDFMIX_FUZZ_RUNS inputs (50,000: a prefix every harness ran clean when it was set),
    # so a faster machine does not go past what was checked and a slower one runs a shorter prefix
    seed_opt="-seed=$BRDFMIX_FUZZ_SEED -runs=${BRDFMIX_FUZZ_RUNS:-50000}"
  fi
  artifacts="build/sanitize/fuzz-artifacts/$h/"
  mkdir -p "$work" "$artifacts"
  log="build/sanitize/fuzz-$h.log"
  # -timeout: an input taking > 10 s is a hang; -rss_limit_mb: the readers' memory budget.
  # allocator_may_return_null: a decoder that checks malloc's result takes a huge request as its error
  # path; libFuzzer's malloc limit (= the RSS limit) still reports any single allocation over it.
  if ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}allocator_may_return_null=1" build/sanitize/native/fuzz/fuzz_$h -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 $seed_opt -artifact_prefix="$artifacts" "$work" "$seeds" >"$log" 2>&1; then
    result="ok"
  else
    result="FAILED (see $log and $artifacts)"
    status=1
  fi
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  rss="$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)"
  echo "fuzz $h: ${execs:-?} executions in ${SECONDS_EACH} s, peak RSS ${rss:-?} MB: $result"
done
exit $status
