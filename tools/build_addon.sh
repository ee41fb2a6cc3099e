#!/usr/bin/env bash
# Builds the brdfmix wheels (tools/setup.sh: cp311 + cp313, repaired by auditwheel) and packages them for
# Blender into build/addon/:
# a legacy add-on zip (Blender 3.4+) and an extension zip (Blender 4.2+). See tools/build_addon.py.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
"$ROOT/.venv/bin/python" "$ROOT/tools/build_addon.py" "$@"   # the wheels: $BRDFMIX_WHEELS
