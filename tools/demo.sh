#!/usr/bin/env bash
# The main job (README): installs what it needs (Debian packages incl. Blender, the brdfmix build),
# then, on the built-in database (no download):
#   1. the command line: lists the materials, writes a contact sheet of their image slices, builds an
#      atlas (clusters + reduced space) and a 7-step transition (MERL .binary files, slice strip, RMSE
#      plot, map of the space) in out/transition/;
#   2. Blender, headless (docs/headless_example.py): builds the atlas, creates a material and a 7-step
#      transition gold-polished -> red-fabric-velvet as Blender materials on a row of spheres, renders
#      the row with Cycles (out/blender/strip.png), saves out/demo.blend and every step as a MERL
#      .binary (out/blender/binary/).
# BRDFMIX_DEMO_SIZE / BRDFMIX_DEMO_SAMPLES: pixels per sphere (128) and Cycles samples (16).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Blender from Debian and the package installed for its Python; the PyPI bpy venvs are for tests only.
BRDFMIX_BLENDER=1 BRDFMIX_BPY_VERSIONS="" source "$ROOT/tools/setup.sh"
cd "$ROOT"
mkdir -p out
brdfmix list builtin
brdfmix slices builtin -o out/builtin-slices.png --columns 10
brdfmix atlas builtin -o out/builtin.atlas
rm -rf out/transition
brdfmix sequence out/builtin.atlas --db builtin --a gold-polished --b red-fabric-velvet --steps 7 -o out/transition

echo "demo: Blender $(blender --version 2>/dev/null | head -1 | cut -d' ' -f2) (headless): atlas, 7 materials, Cycles strip"
rm -rf out/blender out/demo.blend out/demo.blend1
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! BRDFMIX_SITE="$BRDFMIX_BLENDER_SITE" blender -b --factory-startup --python-exit-code 1 \
    --python docs/headless_example.py -- out/blender --a gold-polished --b red-fabric-velvet --steps 7 \
    --blend out/demo.blend --size "${BRDFMIX_DEMO_SIZE:-128}" --samples "${BRDFMIX_DEMO_SAMPLES:-16}" >"$log" 2>&1; then
  cat "$log" >&2
  echo "demo: the Blender step failed (log above)" >&2
  exit 1
fi
grep '^brdfmix: ' "$log"

echo "demo: contact sheet   $ROOT/out/builtin-slices.png"
echo "demo: atlas           $ROOT/out/builtin.atlas"
echo "demo: transition      $ROOT/out/transition/ (step_*.binary, strip.png, rmse.png, map.png)"
echo "demo: Blender file    $ROOT/out/demo.blend (materials 'transition 00'..'transition 06' on spheres, 'brdfmix example')"
echo "demo: Cycles strip    $ROOT/out/blender/strip.png"
echo "demo: MERL files      $ROOT/out/blender/binary/ (transition_00..06.binary), $ROOT/out/blender/material.binary"
