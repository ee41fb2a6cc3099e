#!/usr/bin/env bash
# Runs every libFuzzer harness of native/fuzz/ under ASan + UBSan for SECONDS each (default 60),
# starting from its seed corpus native/fuzz/corpus/<reader>/ (seeds and the bad-input reproducers;
# never written to: new inputs go to build/sanitize/fuzz-corpus/<reader>/). Prints one line per
# harness (executions, peak RSS); exit 1 on any crash, leak, sanitizer report or timeout (the
# crashing input is kept in build/sanitize/fuzz-artifacts/).
#   fuzz.sh [SECONDS] [HARNESS...]   e.g. fuzz.sh 30, fuzz.sh 3600 nbrdf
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
  artifacts="build/sanitize/fuzz-artifacts/$h/"
  mkdir -p "$work" "$artifacts"
  log="build/sanitize/fuzz-$h.log"
  # -timeout: an input taking > 10 s is a hang; -rss_limit_mb: the readers' memory budget.
  if build/sanitize/native/fuzz/fuzz_$h -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts" "$work" "$seeds" >"$log" 2>&1; then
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
