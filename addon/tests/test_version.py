"""brdfmix has one version source, bl_info["version"] in addon/brdfmix/__init__.py: the package's
__version__, the installed wheel's metadata, the native module, `brdfmix --version` and the build
files all agree with it, and no other file spells the version out."""

import ast
import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import brdfmix
from brdfmix import _native

ROOT = Path(__file__).resolve().parents[2]


def source_version():
    """bl_info["version"] read the way Blender reads it: ast.literal_eval of the source, no import."""
    tree = ast.parse((ROOT / "addon" / "brdfmix" / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", None) == "bl_info":
            return ".".join(str(part) for part in ast.literal_eval(node.value)["version"])
    raise AssertionError("no bl_info in addon/brdfmix/__init__.py")


def test_package_metadata_native_module_and_source_agree():
    version = source_version()
    assert re.fullmatch(r"\d+\.\d+\.\d+", version)
    assert brdfmix.__version__ == version
    assert importlib.metadata.version("brdfmix") == version
    assert _native.__version__ == version


def test_cli_version_flag_prints_the_version():
    proc = subprocess.run([sys.executable, "-m", "brdfmix", "--version"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"brdfmix {source_version()}"


def test_no_other_file_spells_out_the_version():
    version = source_version()
    for rel in (
        "pyproject.toml",
        "CMakeLists.txt",
        "native/CMakeLists.txt",
        "native/python/module.cpp",
        "addon/blender_manifest.toml",
        "addon/brdfmix/__init__.py",
        "tools/build_addon.py",
    ):
        path = ROOT / rel
        if path.exists():
            assert version not in path.read_text(), f"{rel} spells out the version {version}: derive it instead"
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in pyproject
