"""Without a usable native module, `import brdfmix` still works (the add-on must be able to enable and
explain), native_status() says why in words, and the API names raise the clear ImportError on use.
Each case runs a fresh Python on a copy of the package's Python files."""

import importlib.machinery
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import brdfmix


# The imported package: the source tree in a developer build, site-packages under tools/test.sh.
PACKAGE_DIR = Path(brdfmix.__file__).resolve().parent
SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
PY = f"{sys.version_info.major}.{sys.version_info.minor}"

PROBE = """
import json, sys, brdfmix
from brdfmix.core.native_status import native_status
ok, message = native_status()
try:
    brdfmix.Atlas
    api = "ok"
except ImportError as exc:
    api = str(exc)
print(json.dumps({"ok": ok, "message": message, "api": api, "bpy": "bpy" in sys.modules,
                  "bl_info": brdfmix.bl_info["name"]}))
"""


def run_on_copy(tmp_path, native_files):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE_DIR, site / "brdfmix", ignore=shutil.ignore_patterns("_native*", "__pycache__"))
    for name, data in native_files.items():
        (site / "brdfmix" / name).write_bytes(data)
    env = dict(os.environ, PYTHONPATH=str(site))
    run = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    return json.loads(run.stdout), site / "brdfmix"


def test_no_native_module(tmp_path):
    result, package = run_on_copy(tmp_path, {})
    assert result["ok"] is False and result["bpy"] is False and result["bl_info"] == "brdfmix"
    assert result["message"].startswith(
        f"brdfmix's native module is not usable: there is no _native module in {package}. "
        f"Install the brdfmix build made for Python {PY}."
    )
    assert f"could not be loaded for Python {PY}" in result["api"]


def test_native_module_built_for_another_python(tmp_path):
    other = "_native.cpython-39-x86_64-linux-gnu.so"
    assert not other.endswith(SUFFIX)
    result, _ = run_on_copy(tmp_path, {other: b"\x7fELF not really"})
    assert result["ok"] is False
    assert f"{other} was built for another Python; Python {PY} needs *{SUFFIX}" in result["message"]
    assert "could not be loaded" in result["api"]


def test_native_module_that_fails_to_load(tmp_path):
    broken = "_native" + SUFFIX
    result, package = run_on_copy(tmp_path, {broken: b"\x7fELF truncated"})
    assert result["ok"] is False
    assert f"{broken} is in {package} but failed to load" in result["message"]


def test_working_native_module_is_reported():
    from brdfmix.core.native_status import native_status

    ok, message = native_status()
    assert ok, message
    assert message.startswith(f"native module loaded for Python {PY} from ") and str(PACKAGE_DIR) in message
