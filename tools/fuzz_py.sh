#!/usr/bin/env bash
# atheris (libFuzzer for Python) runs of brdfmix's Python loaders: the atlas file (Atlas.load), a
# preset folder's preset.json (presets.load_preset) and a preset pack (presets.import_pack).
#   tools/fuzz_py.sh [SECONDS] [HARNESS...]     default 30 seconds each; harnesses: atlas preset pack
# BRDFMIX_FUZZ_RUNS=N stops each harness after N executions instead (SECONDS 0: no time limit), as
# for the 10^7 runs: BRDFMIX_FUZZ_RUNS=10000000 tools/fuzz_py.sh 0 atlas
# Seeds: native/fuzz/corpus/<harness>/ (copied to a temp corpus, so the repo's seeds stay as they are).
# Limits: -timeout=2 (an input taking longer is a hang) and -rss_limit_mb=300 (the issue's budget);
# any exception other than a brdfmix error is a crash. Prints one summary line per harness:
#   fuzz_py <harness>: <executions> executions in <s> s, peak RSS <MB> MB, crashes <n>, hangs <n>
# Needs the installed package (tools/setup.sh) and atheris (tools/requirements-dev.txt).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_EACH="${1:-30}"
shift || true
HARNESSES="${*:-atlas preset pack}"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
"$PY" -c "import atheris" 2>/dev/null || { echo "fuzz_py: atheris is not installed in $PY (tools/setup.sh installs it)" >&2; exit 1; }
WORK="$(mktemp -d)"
# The harnesses' input files and pack libraries: on a RAM file system when there is one (harness.py).
SCRATCH="$(mktemp -d -p /dev/shm 2>/dev/null || mktemp -d)"
trap 'rm -rf "$WORK" "$SCRATCH"' EXIT
export BRDFMIX_FUZZ_TMP="$SCRATCH"
export BRDFMIX_CACHE_DIR="$WORK/cache"
export BRDFMIX_FUZZ_PRESET="$ROOT/presets/library/black-rubber"
status=0
for h in $HARNESSES; do
  corpus="$WORK/corpus-$h"
  mkdir -p "$corpus" "$WORK/findings-$h"
  cp "$ROOT/native/fuzz/corpus/$h/"* "$corpus/"
  log="$WORK/$h.log"
  set +e
  # Run from the harness folder (harness.py is imported from there), not from the source tree: the
  # brdfmix imported is the installed one.
  (cd "$ROOT/tools/fuzz_py" && "$PY" "fuzz_$h.py" -max_total_time="$SECONDS_EACH" ${BRDFMIX_FUZZ_RUNS:+-runs=$BRDFMIX_FUZZ_RUNS} \
     -timeout=2 -rss_limit_mb=300 -max_len=1048576 -artifact_prefix="$WORK/findings-$h/" -print_final_stats=1 "$corpus" >"$log" 2>&1)
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  rss=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  secs=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' | tail -1 || true)
  # A harness whose loader is not instrumented runs blind (libFuzzer keeps one 1-byte input).
  blind=$(grep -c 'no interesting inputs were found' "$log" || true)
  crashes=$(ls "$WORK/findings-$h" | grep -c '^crash-' || true)
  hangs=$(ls "$WORK/findings-$h" | grep -c '^timeout-' || true)
  ooms=$(ls "$WORK/findings-$h" | grep -c '^oom-' || true)
  cov=$(grep -o 'cov: [0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  echo "fuzz_py $h: ${runs:-?} executions in ${secs:-?} s, coverage ${cov:-none}, peak RSS ${rss:-?} MB, crashes $crashes, hangs $hangs, out-of-memory $ooms"
  if [ "$blind" -ne 0 ]; then
    echo "fuzz_py $h: libFuzzer found no coverage: the loader's module is not instrumented (tools/fuzz_py/harness.py)" >&2
  fi
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ] || [ "$hangs" -ne 0 ] || [ "$ooms" -ne 0 ] || [ "$blind" -ne 0 ]; then
    status=1
    echo "fuzz_py $h: FAILED (exit $rc); log and findings:" >&2
    tail -40 "$log" >&2
    mkdir -p "$ROOT/build/fuzz_py-findings/$h"
    cp "$WORK/findings-$h/"* "$ROOT/build/fuzz_py-findings/$h/" 2>/dev/null || true
  fi
done
exit $status
