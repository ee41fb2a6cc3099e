#!/usr/bin/env bash
# Atlas(auto=True).fit of a database with a previous build of brdfmix and with this one, one after the
# other in one run: the fit's wall and CPU seconds (measured inside the process, the slices loaded
# first), the process's /usr/bin/time -v figures (wall, user + system CPU, peak RSS), the load average
# before and after each, and whether the auto choices (k, algorithm, h, neighbours) and the labels agree.
# Usage: native/bench/compare_fit.sh BEFORE_SITE [DATABASE ...]
#   BEFORE_SITE  a folder holding the previous build's brdfmix package (put first on PYTHONPATH)
#   DATABASE     default builtin:1000 and ../shared/data/merl_nbrdf
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
PY="$ROOT/.venv/bin/python"
BEFORE="${1:?usage: compare_fit.sh BEFORE_SITE [DATABASE ...]}"
shift
[ $# -gt 0 ] || set -- builtin:1000 "$ROOT/../shared/data/merl_nbrdf"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
cat >"$OUT/fit.py" <<'EOF'
import json, sys, time
import numpy as np
import brdfmix
db = brdfmix.open_database(sys.argv[1])
db.slices("native")
t, c = time.perf_counter(), time.process_time()
a = brdfmix.Atlas(auto=True).fit(db)
res = {"fit_wall": time.perf_counter() - t, "fit_cpu": time.process_time() - c, "k": a.n_clusters_,
       "alg": a.cluster_algorithm_, "h": a.n_components_, "kn": a.n_neighbors_}
np.savez(sys.argv[2], labels=a.labels_)
print(json.dumps(res))
EOF
for db in "$@"; do
  for v in before after; do
    site=""; [ "$v" = before ] && site="$BEFORE"
    load0=$(cut -d' ' -f1-3 /proc/loadavg)
    res=$(PYTHONPATH="$site" nice -n 10 /usr/bin/time -v "$PY" "$OUT/fit.py" "$db" "$OUT/$v.npz" 2>"$OUT/time.txt" | tail -1)
    load1=$(cut -d' ' -f1-3 /proc/loadavg)
    t() { grep "$1" "$OUT/time.txt" | sed 's/.*: //'; }
    echo "$(basename "$db") $v: fit $res; process $(t 'Elapsed') wall, $(t 'User time') s user + $(t 'System time') s" \
      "system, peak RSS $(t 'Maximum resident') kB; load $load0 -> $load1"
  done
  "$PY" -c "import numpy as np, sys; a, b = (np.load(f'$OUT/{v}.npz')['labels'] for v in ('before', 'after'));
print('labels identical' if np.array_equal(a, b) else 'labels DIFFER')"
done
