"""Packages built brdfmix wheels (one per Python: cp311, cp313) of one platform for Blender, into
build/addon/ by default:

  brdfmix-legacy-<version>.zip         folder brdfmix/ = the cp311 wheel's package (with the _native
                                       module and the libraries auditwheel put in brdfmix/libs/);
                                       Preferences > Add-ons > Install in Blender 3.4 (Python 3.11)
  brdfmix-<version>-<platform>.zip     an extension (Blender 4.2+): blender_manifest.toml, a thin
                                       __init__.py and every wheel, unmodified, under wheels/; Blender
                                       installs the one whose Python tag matches its Python (4.2-5.0:
                                       3.11, 5.1+: 3.13) and skips the others

    python tools/build_addon.py --wheel build/wheels/brdfmix-VERSION-cp311-cp311-manylinux_2_34_x86_64.whl \
                                --wheel build/wheels/brdfmix-VERSION-cp313-cp313-manylinux_2_34_x86_64.whl
(tools/build_addon.sh builds the wheels first.) Zips are written to a temporary file, then renamed.
"""

import argparse
import email.parser
import os
import re
import sys
import tempfile
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MANIFEST_TEMPLATE = ROOT / "addon" / "blender_manifest.toml"
EXTENSION_INIT = ROOT / "addon" / "extension_init.py"
PACKAGE = "brdfmix"
FIXED_TIME = (1980, 1, 1, 0, 0, 0)  # generated entries: the same bytes on every build
LEGACY_PYTHON_TAG = "cp311"  # Blender 3.4 as Debian ships it runs Python 3.11

# Wheel platform tag (the part after the ABI tag) -> Blender's platform name.
_PLATFORMS = [
    (re.compile(r"^(many)?linux(_\d+_\d+|\d+)?_x86_64$"), "linux-x64"),
    (re.compile(r"^macosx_\d+_\d+_arm64$"), "macos-arm64"),
    (re.compile(r"^macosx_\d+_\d+_x86_64$"), "macos-x64"),
    (re.compile(r"^win_amd64$"), "windows-x64"),
]


class BuildError(Exception):
    pass


def _wheel_tags(wheel_name):
    parts = wheel_name[: -len(".whl")].split("-")
    if len(parts) < 5 or not wheel_name.endswith(".whl"):
        raise BuildError(f"{wheel_name} is not a wheel file name (name-version-python-abi-platform.whl)")
    return parts[-3], parts[-2], parts[-1]


def wheel_python(wheel_name):
    """'brdfmix-1.2.3-cp311-cp311-linux_x86_64.whl' -> 'cp311'."""
    return _wheel_tags(wheel_name)[0]


def wheel_platform(wheel_name):
    """'brdfmix-1.2.3-cp311-cp311-linux_x86_64.whl' -> 'linux-x64'."""
    parts = _wheel_tags(wheel_name)
    tags = parts[-1].split(".")
    for tag in tags:
        for pattern, platform in _PLATFORMS:
            if pattern.match(tag):
                return platform
    raise BuildError(
        f"{wheel_name}: platform tag {parts[-1]!r} has no Blender platform (linux-x64, macos-arm64, "
        "macos-x64, windows-x64); build the wheel on one of those"
    )


def wheel_metadata(wheel):
    """The wheel's METADATA (email-header format) as a Message."""
    for name in wheel.namelist():
        if re.fullmatch(r"[^/]+\.dist-info/METADATA", name):
            return email.parser.Parser().parsestr(wheel.read(name).decode("utf-8"))
    raise BuildError(f"{wheel.filename} has no .dist-info/METADATA: is it a wheel?")


def package_entries(wheel):
    """(ZipInfo, path inside the add-on zip) for every file of the brdfmix package in the wheel, wherever
    the wheel keeps it (root, or <name>.data/purelib|platlib/)."""
    out = []
    for info in wheel.infolist():
        if info.is_dir():
            continue
        name = re.sub(r"^[^/]+\.data/(purelib|platlib)/", "", info.filename)
        if name.startswith(PACKAGE + "/"):
            out.append((info, name))
    if not any(name == f"{PACKAGE}/__init__.py" for _, name in out):
        raise BuildError(f"{wheel.filename} has no {PACKAGE}/__init__.py")
    if not any(re.fullmatch(rf"{PACKAGE}/_native\..+\.(so|pyd)", name) for _, name in out):
        raise BuildError(f"{wheel.filename} has no {PACKAGE}/_native module: build the wheel with the C++ core")
    return out


def render_manifest(version, platform, wheel_names, template=MANIFEST_TEMPLATE):
    if isinstance(wheel_names, str):
        wheel_names = [wheel_names]
    wheels = ", ".join(f'"./wheels/{name}"' for name in wheel_names)
    text = Path(template).read_text(encoding="utf-8")
    text = text.replace("@VERSION@", version).replace("@PLATFORM@", platform).replace("@WHEELS@", wheels)
    left = re.findall(r"@[A-Z_]+@", text)
    if left:
        raise BuildError(f"{template}: no value for {', '.join(sorted(set(left)))}")
    tomllib.loads(text)  # a malformed manifest fails here, not in the user's Blender
    return text


def write_zip_atomically(path, fill):
    """Create `path` by calling fill(ZipFile) on a temporary file in the same folder, then renaming it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
            fill(z)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def _add_text(z, name, text):
    info = zipfile.ZipInfo(name, FIXED_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    z.writestr(info, text.encode("utf-8"))


def _read_wheel(wheel_path):
    """(platform, version, python tag) of one brdfmix wheel, checked."""
    wheel_path = Path(wheel_path)
    if not wheel_path.is_file():
        raise BuildError(f"no wheel at {wheel_path}: run tools/build_addon.sh (it builds one) or pass --wheel")
    platform = wheel_platform(wheel_path.name)
    with zipfile.ZipFile(wheel_path) as wheel:
        meta = wheel_metadata(wheel)
        if meta["Name"] != PACKAGE:
            raise BuildError(f"{wheel_path.name} is the wheel of {meta['Name']!r}, not {PACKAGE!r}")
        package_entries(wheel)
    return platform, meta["Version"], wheel_python(wheel_path.name)


def build_addon(wheel_paths, out_dir):
    """Both zips from the wheels (a path or a list of paths: one platform, one version, one wheel per
    Python) into `out_dir`; returns {'legacy': Path, 'extension': Path}."""
    if isinstance(wheel_paths, (str, os.PathLike)):
        wheel_paths = [wheel_paths]
    wheel_paths = [Path(w) for w in wheel_paths]
    if not wheel_paths:
        raise BuildError("no wheel given: pass --wheel (once per Python)")
    infos = {w: _read_wheel(w) for w in wheel_paths}
    platforms = {i[0] for i in infos.values()}
    versions = {i[1] for i in infos.values()}
    if len(platforms) != 1 or len(versions) != 1:
        raise BuildError(
            "the wheels of one extension zip must share one platform and one version; got "
            + ", ".join(w.name for w in wheel_paths)
        )
    pythons = [i[2] for i in infos.values()]
    if len(set(pythons)) != len(pythons):
        raise BuildError(
            f"two wheels for the same Python ({', '.join(w.name for w in wheel_paths)}): pass one per Python"
        )
    legacy_wheel = next((w for w in wheel_paths if infos[w][2] == LEGACY_PYTHON_TAG), None)
    if legacy_wheel is None:
        raise BuildError(
            f"the legacy zip (Blender 3.4) needs the {LEGACY_PYTHON_TAG} wheel; got "
            + ", ".join(w.name for w in wheel_paths)
        )
    platform, version = platforms.pop(), versions.pop()

    with zipfile.ZipFile(legacy_wheel) as wheel:
        entries = package_entries(wheel)

        def fill_legacy(z):
            for info, name in entries:
                copy = zipfile.ZipInfo(name, info.date_time)
                copy.compress_type = zipfile.ZIP_DEFLATED
                copy.external_attr = info.external_attr
                z.writestr(copy, wheel.read(info))

        legacy = write_zip_atomically(Path(out_dir) / f"{PACKAGE}-legacy-{version}.zip", fill_legacy)

    ordered = sorted(wheel_paths, key=lambda w: w.name)
    manifest = render_manifest(version, platform, [w.name for w in ordered])

    def fill_extension(z):
        _add_text(z, "blender_manifest.toml", manifest)
        _add_text(z, "__init__.py", EXTENSION_INIT.read_text(encoding="utf-8"))
        for w in ordered:
            z.write(w, f"wheels/{w.name}", compress_type=zipfile.ZIP_STORED)

    extension = write_zip_atomically(
        Path(out_dir) / f"{PACKAGE}-{version}-{platform.replace('-', '_')}.zip", fill_extension
    )
    return {"legacy": legacy, "extension": extension}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--wheel",
        action="append",
        help="a brdfmix wheel; once per Python (default: $BRDFMIX_WHEELS, "
        "space-separated, as tools/setup.sh exports it)",
    )
    parser.add_argument("--out", default=str(ROOT / "build" / "addon"), help="output folder (default: build/addon)")
    args = parser.parse_args(argv)
    if not args.wheel:
        args.wheel = os.environ.get("BRDFMIX_WHEELS", "").split()
    if not args.wheel:
        parser.error("no wheel: pass --wheel (once per Python) or set BRDFMIX_WHEELS (tools/build_addon.sh does)")
    try:
        built = build_addon(args.wheel, args.out)
    except (BuildError, zipfile.BadZipFile, OSError) as exc:
        print(f"build_addon: {exc}", file=sys.stderr)
        return 1
    for path in built.values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
