"""Writes a Blender Asset Browser library from a brdfmix preset folder (background Blender):

    blender -b --factory-startup --python presets/write_asset_library.py -- presets/library /tmp/assets/brdfmix.blend
        [--register [--save-preferences]] [--name "brdfmix presets"] [--force]

One material asset per preset (its thumbnail as preview, tags, description, a catalog per category in
blender_assets.cats.txt next to the .blend). BRDFMIX_SITE may name the folder holding the brdfmix
package; default: the installed add-on, else this source tree's addon/ folder."""
import os
import sys

site = os.environ.get("BRDFMIX_SITE") or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "addon")
try:
    import brdfmix  # noqa: F401  (an installed add-on)
except ImportError:
    sys.path.insert(0, site)

from brdfmix.blender import presets_blender  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
sys.exit(presets_blender.main(argv))
