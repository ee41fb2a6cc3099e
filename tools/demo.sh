#!/usr/bin/env bash
# The main job (README): installs what it needs, then, on the built-in database (no download):
# lists the materials, writes a contact sheet of their image slices, builds an atlas (clusters +
# reduced space) and a 7-step transition between two materials (MERL .binary files, slice strip,
# RMSE plot, map of the space). Outputs go to ./out/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/tools/setup.sh"
cd "$ROOT"
mkdir -p out
brdfmix list builtin
brdfmix slices builtin -o out/builtin-slices.png --columns 10
brdfmix atlas builtin -o out/builtin.atlas
rm -rf out/transition
brdfmix sequence out/builtin.atlas --a gold-polished --b red-fabric-velvet --steps 7 -o out/transition
echo "demo: contact sheet   $ROOT/out/builtin-slices.png"
echo "demo: atlas           $ROOT/out/builtin.atlas"
echo "demo: transition      $ROOT/out/transition/ (step_*.binary, strip.png, rmse.png, map.png)"
