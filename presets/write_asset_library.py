"""Writes a Blender Asset Browser library from a brdfmix preset folder (background Blender):

    blender -b --factory-startup --python presets/write_asset_library.py -- presets/library /tmp/assets/brdfmix.blend
        [--register [--save-preferences]] [--name "brdfmix presets"] [--force]

One material asset per preset (its thumbnail as preview, tags, description, a catalog per category in
blender_assets.cats.txt next to the .blend). brdfmix is found as tools/blender_site.py says
(BRDFMIX_SITE, an installed add-on, or build/blender-site/ from the README's set-up)."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
import blender_site

blender_site.make_importable()

from brdfmix.blender import presets_blender  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
sys.exit(presets_blender.main(argv))
