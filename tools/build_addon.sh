#!/usr/bin/env bash
# Builds the brdfmix wheel (tools/setup.sh) and packages it for Blender into build/addon/:
# a legacy add-on zip (Blender 3.4+) and an extension zip (Blender 4.2+). See tools/build_addon.py.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
"$ROOT/.venv/bin/python" "$ROOT/tools/build_addon.py" --wheel "$BRDFMIX_WHEEL" "$@"
