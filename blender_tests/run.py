"""Runs the Blender tests inside Blender:

    blender -b --factory-startup --python-exit-code 1 --python blender_tests/run.py -- [pytest args]

BRDFMIX_SITE names a folder holding the installed brdfmix package (tools/test.sh installs one for
Blender's own Python); without it the source tree's addon/ folder is used (developer builds)."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
site = os.environ.get("BRDFMIX_SITE") or os.path.join(os.path.dirname(HERE), "addon")
sys.path.insert(0, site)

import pytest  # noqa: E402  (Blender's Python needs the path first)

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main([HERE, "-p", "no:cacheprovider", "-c", os.path.join(HERE, "pytest.ini"), "--rootdir", HERE, *args])
sys.exit(int(code))
