"""Makes the installed brdfmix package importable in a script that Blender runs from this repository
(docs/headless_example.py, presets/write_asset_library.py, blender_tests/ui_screenshot.py,
native/bench/bench_live_t.py). Never the source tree: its addon/brdfmix/ has no compiled module.

Where brdfmix is looked for, first hit wins:
  1. the folder named by the environment variable BRDFMIX_SITE;
  2. whatever Blender's Python already imports (an installed add-on or extension, a bpy venv with the wheel);
  3. build/blender-site/ of this repository, where the README's set-up (tools/demo.sh, tools/test.sh)
     installs the wheel for Debian's Blender.
Otherwise the script stops with a message that says how to get it."""

import importlib.util
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SET_UP_SITE = os.path.join(ROOT, "build", "blender-site")


def make_importable():
    """Puts the folder holding brdfmix first on sys.path if it is not importable yet; returns it
    (None when brdfmix was already importable)."""
    site = os.environ.get("BRDFMIX_SITE")
    if site:
        if not os.path.isdir(os.path.join(site, "brdfmix")):
            sys.exit(f"BRDFMIX_SITE={site!r} holds no brdfmix package")
    elif importlib.util.find_spec("brdfmix") is not None:
        return None
    elif os.path.isdir(os.path.join(SET_UP_SITE, "brdfmix")):
        site = SET_UP_SITE
    else:
        sys.exit(
            "brdfmix is not importable in this Blender: run `bash tools/demo.sh` once (it installs the "
            f"package into {SET_UP_SITE}), set BRDFMIX_SITE to a folder holding it, or install the add-on"
        )
    if site not in sys.path:
        sys.path.insert(0, site)
    return site
