#!/usr/bin/env bash
# The main job (README): installs what it needs, then lists the built-in database and writes a
# contact sheet of its image slices. Outputs go to ./out/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/tools/setup.sh"
cd "$ROOT"
mkdir -p out
brdfmix list builtin
brdfmix slices builtin -o out/builtin-slices.png --columns 10
echo "demo: contact sheet at $ROOT/out/builtin-slices.png"
