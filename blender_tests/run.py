"""Runs the Blender tests inside Blender:

    blender -b --factory-startup --python-exit-code 1 --python blender_tests/run.py -- [pytest args]

BRDFMIX_SITE names a folder holding the installed brdfmix package (tools/test.sh installs one for
Blender's own Python in build/blender-site/, the default; see tools/blender_site.py). A developer build
(tools/dev_build.sh) runs in place with BRDFMIX_SITE=addon."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tools"))
import blender_site  # noqa: E402

blender_site.make_importable()

import pytest  # noqa: E402  (Blender's Python needs the path first)

args = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
code = pytest.main([HERE, "-p", "no:cacheprovider", "-c", os.path.join(HERE, "pytest.ini"), "--rootdir", HERE, *args])
sys.exit(int(code))
