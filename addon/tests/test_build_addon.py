"""tools/build_addon.py on a wheel made here from the source tree (the real package files and the
built _native module, zipped as a wheel with zipfile): zip layouts, manifest fields, atomic writes,
and the readable errors for wheels it cannot package."""

import ast
import importlib.util
import os
import subprocess
import sys
import tomllib
import types
import zipfile
from pathlib import Path

import brdfmix

import pytest

ROOT = Path(__file__).resolve().parents[2]
# The imported package: the source tree in a developer build, site-packages under tools/test.sh.
PACKAGE_DIR = Path(brdfmix.__file__).resolve().parent
WHEEL_NAME = "brdfmix-0.1.0-cp311-cp311-linux_x86_64.whl"

spec = importlib.util.spec_from_file_location("build_addon", ROOT / "tools" / "build_addon.py")
build_addon = importlib.util.module_from_spec(spec)
spec.loader.exec_module(build_addon)


def package_files():
    """{path inside the wheel: bytes} of the source tree's package, the native module resolved."""
    files = {}
    for path in sorted(PACKAGE_DIR.rglob("*")):
        if "__pycache__" in path.parts or path.is_dir() or not path.exists():
            continue
        files["brdfmix/" + path.relative_to(PACKAGE_DIR).as_posix()] = path.resolve().read_bytes()
    assert any(name.startswith("brdfmix/_native.") for name in files), (
        "build the native module first (tools/dev_build.sh)"
    )
    return files


def make_wheel(folder, files, name=WHEEL_NAME, version="0.1.0", prefix=""):
    dist = f"brdfmix-{version}.dist-info"
    tag = "-".join(name[: -len(".whl")].split("-")[-3:])
    path = Path(folder) / name
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for inner, data in files.items():
            z.writestr(prefix + inner, data)
        z.writestr(f"{dist}/METADATA", f"Metadata-Version: 2.1\nName: brdfmix\nVersion: {version}\n\n")
        z.writestr(f"{dist}/WHEEL", f"Wheel-Version: 1.0\nRoot-Is-Purelib: false\nTag: {tag}\n")
        z.writestr(f"{dist}/RECORD", "")
    return path


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("wheel")
    files = package_files()
    wheel = make_wheel(folder, files)
    out = folder / "out"
    return files, wheel, out, build_addon.build_addon(wheel, out)


def test_output_names_and_no_temporary_files_left(built):
    _, _, out, result = built
    assert result["legacy"] == out / "brdfmix-legacy-0.1.0.zip"
    assert result["extension"] == out / "brdfmix-0.1.0-linux_x64.zip"
    assert sorted(p.name for p in out.iterdir()) == ["brdfmix-0.1.0-linux_x64.zip", "brdfmix-legacy-0.1.0.zip"]


def test_legacy_zip_is_the_package_folder_byte_for_byte(built):
    files, _, _, result = built
    with zipfile.ZipFile(result["legacy"]) as z:
        assert z.testzip() is None
        assert sorted(z.namelist()) == sorted(files)
        for name, data in files.items():
            assert z.read(name) == data, name
        init = z.read("brdfmix/__init__.py").decode()
    bl_info = next(
        ast.literal_eval(node.value)
        for node in ast.parse(init).body
        if isinstance(node, ast.Assign) and node.targets[0].id == "bl_info"
    )
    assert bl_info["name"] == "brdfmix" and bl_info["blender"] == (3, 4, 0) and bl_info["category"] == "Material"
    assert bl_info["description"]


def test_legacy_zip_imports_with_its_native_module_and_without_bpy(built, tmp_path):
    _, _, _, result = built
    with zipfile.ZipFile(result["legacy"]) as z:
        z.extractall(tmp_path)
    code = (
        "import sys, brdfmix; assert 'bpy' not in sys.modules; from brdfmix.core.native_status import native_status; "
        "ok, msg = native_status(); print(brdfmix.__file__); print(ok, msg)"
    )
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    lines = run.stdout.splitlines()
    assert lines[0] == str(tmp_path / "brdfmix" / "__init__.py")
    assert lines[1].startswith("True native module loaded") and str(tmp_path) in lines[1], lines[1]


def test_extension_zip_layout_and_unmodified_wheel(built):
    _, wheel, _, result = built
    with zipfile.ZipFile(result["extension"]) as z:
        assert sorted(z.namelist()) == ["__init__.py", "blender_manifest.toml", f"wheels/{WHEEL_NAME}"]
        assert z.read(f"wheels/{WHEEL_NAME}") == wheel.read_bytes()


def test_extension_manifest_fields(built):
    _, _, _, result = built
    with zipfile.ZipFile(result["extension"]) as z:
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
    assert manifest["schema_version"] == "1.0.0"
    assert manifest["id"] == "brdfmix"
    assert manifest["version"] == "0.1.0"
    assert manifest["name"] == "brdfmix"
    assert manifest["type"] == "add-on"
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert manifest["platforms"] == ["linux-x64"]
    assert manifest["wheels"] == [f"./wheels/{WHEEL_NAME}"]
    assert manifest["maintainer"]
    # Blender's validator: tagline at most 64 characters, not ending in punctuation
    assert 0 < len(manifest["tagline"]) <= 64 and manifest["tagline"][-1] not in ".!?,;:"


WHEEL_313 = "brdfmix-0.1.0-cp313-cp313-manylinux_2_35_x86_64.whl"
WHEEL_311 = "brdfmix-0.1.0-cp311-cp311-manylinux_2_35_x86_64.whl"


def test_one_extension_zip_carries_the_wheel_of_each_python(tmp_path):
    """Blender 4.2-5.0 (Python 3.11) and 5.1+ (3.13) install the same zip: both wheels are listed, and
    the legacy zip is the cp311 wheel's package whatever order the wheels come in."""
    files = {
        "brdfmix/__init__.py": b"bl_info = {}\n",
        "brdfmix/_native.cpython-311-x86_64-linux-gnu.so": b"311",
        "brdfmix/libs/libgmp-0123abcd.so.10.4.1": b"gmp",
    }
    w313 = make_wheel(tmp_path, {**files, "brdfmix/_native.cpython-311-x86_64-linux-gnu.so": b"313"}, name=WHEEL_313)
    w311 = make_wheel(tmp_path, files, name=WHEEL_311)
    result = build_addon.build_addon([w313, w311], tmp_path / "out")
    with zipfile.ZipFile(result["extension"]) as z:
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        assert sorted(z.namelist()) == [
            "__init__.py",
            "blender_manifest.toml",
            f"wheels/{WHEEL_311}",
            f"wheels/{WHEEL_313}",
        ]
        assert z.read(f"wheels/{WHEEL_313}") == w313.read_bytes()
    assert manifest["wheels"] == [f"./wheels/{WHEEL_311}", f"./wheels/{WHEEL_313}"]
    assert manifest["platforms"] == ["linux-x64"]
    with zipfile.ZipFile(result["legacy"]) as z:
        assert z.read("brdfmix/_native.cpython-311-x86_64-linux-gnu.so") == b"311"
        assert z.read("brdfmix/libs/libgmp-0123abcd.so.10.4.1") == b"gmp"


def test_wheels_that_do_not_belong_together_are_refused(tmp_path):
    files = {"brdfmix/__init__.py": b"", "brdfmix/_native.cpython-311-x86_64-linux-gnu.so": b""}
    w311 = make_wheel(tmp_path, files, name=WHEEL_311)
    other_version = make_wheel(tmp_path, files, name=WHEEL_313.replace("0.1.0", "0.2.0"), version="0.2.0")
    with pytest.raises(build_addon.BuildError, match="share one platform and one version"):
        build_addon.build_addon([w311, other_version], tmp_path / "out")
    mac = make_wheel(tmp_path, files, name="brdfmix-0.1.0-cp313-cp313-macosx_11_0_arm64.whl")
    with pytest.raises(build_addon.BuildError, match="share one platform and one version"):
        build_addon.build_addon([w311, mac], tmp_path / "out")
    only_313 = make_wheel(tmp_path, files, name=WHEEL_313)
    with pytest.raises(build_addon.BuildError, match="the legacy zip \\(Blender 3.4\\) needs the cp311 wheel"):
        build_addon.build_addon([only_313], tmp_path / "out")
    with pytest.raises(build_addon.BuildError, match="two wheels for the same Python"):
        build_addon.build_addon([w311, make_wheel(tmp_path, files)], tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_extension_init_hands_its_package_name_to_brdfmix(built, monkeypatch):
    _, _, _, result = built
    with zipfile.ZipFile(result["extension"]) as z:
        source = z.read("__init__.py").decode()
    calls = []
    fake = types.ModuleType("brdfmix")
    fake.register = lambda addon_name=None: calls.append(("register", addon_name))
    fake.unregister = lambda: calls.append(("unregister",))
    monkeypatch.setitem(sys.modules, "brdfmix", fake)
    module = types.ModuleType("bl_ext.user_default.brdfmix")
    module.__package__ = "bl_ext.user_default.brdfmix"
    exec(compile(source, "__init__.py", "exec"), module.__dict__)
    module.register()
    module.unregister()
    assert calls == [("register", "bl_ext.user_default.brdfmix"), ("unregister",)]


def test_rebuild_replaces_existing_zips(built, tmp_path):
    files, _, _, _ = built
    wheel = make_wheel(tmp_path, files, name="brdfmix-0.2.0-cp311-cp311-linux_x86_64.whl", version="0.2.0")
    out = tmp_path / "out"
    out.mkdir()
    (out / "brdfmix-legacy-0.2.0.zip").write_bytes(b"stale")
    result = build_addon.build_addon(wheel, out)
    with zipfile.ZipFile(result["legacy"]) as z:
        assert "brdfmix/__init__.py" in z.namelist()
    with zipfile.ZipFile(result["extension"]) as z:
        assert tomllib.loads(z.read("blender_manifest.toml").decode())["version"] == "0.2.0"
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_platlib_layout_is_packaged_too(tmp_path):
    files = {"brdfmix/__init__.py": b"bl_info = {}\n", "brdfmix/_native.cpython-311-x86_64-linux-gnu.so": b"\x7fELF"}
    wheel = make_wheel(tmp_path, files, prefix="brdfmix-0.1.0.data/platlib/")
    result = build_addon.build_addon(wheel, tmp_path / "out")
    with zipfile.ZipFile(result["legacy"]) as z:
        assert sorted(z.namelist()) == sorted(files)


@pytest.mark.parametrize(
    "tag, platform",
    [
        ("linux_x86_64", "linux-x64"),
        ("manylinux_2_28_x86_64", "linux-x64"),
        ("manylinux_2_17_x86_64.manylinux2014_x86_64", "linux-x64"),
        ("macosx_11_0_arm64", "macos-arm64"),
        ("macosx_10_9_x86_64", "macos-x64"),
        ("win_amd64", "windows-x64"),
    ],
)
def test_wheel_platform_names(tag, platform):
    assert build_addon.wheel_platform(f"brdfmix-0.1.0-cp311-cp311-{tag}.whl") == platform


def test_unknown_platform_is_refused():
    with pytest.raises(build_addon.BuildError, match="platform tag 'linux_aarch64' has no Blender platform"):
        build_addon.wheel_platform("brdfmix-0.1.0-cp311-cp311-linux_aarch64.whl")


def test_wheel_without_native_module_is_refused(tmp_path):
    wheel = make_wheel(tmp_path, {"brdfmix/__init__.py": b""})
    with pytest.raises(build_addon.BuildError, match="has no brdfmix/_native module: build the wheel with the C"):
        build_addon.build_addon(wheel, tmp_path / "out")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_missing_wheel_is_refused(tmp_path):
    with pytest.raises(build_addon.BuildError, match="no wheel at .*nothing.whl: run tools/build_addon.sh"):
        build_addon.build_addon(tmp_path / "nothing.whl", tmp_path / "out")


def test_main_reports_errors_without_traceback(tmp_path, capsys):
    assert build_addon.main(["--wheel", str(tmp_path / "nothing.whl"), "--out", str(tmp_path)]) == 1
    assert "build_addon: no wheel at" in capsys.readouterr().err
