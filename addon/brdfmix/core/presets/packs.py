"""Preset packs: deterministic zip files of preset folders (export_pack) and their validated import
(import_pack), which writes nothing unless every member and every preset is sound (bpy-free)."""
import os
import shutil
import stat
import tempfile
import zipfile
from pathlib import Path

from ..errors import KNOB, FormatError, InvalidArgument, argument_error
from .format import _FILE_NAME, PRESET_FILE, Preset, list_presets, load_preset, slug
from .writing import _replace_dir

_MAX_MEMBER_BYTES = 64 << 20  # a foreign zip member larger than this is not a preset file
_PACK_SUFFIXES = (".json", ".exr", ".png")


# --------------------------------------------------------------------------------------------------
# Packs (zip)
# --------------------------------------------------------------------------------------------------
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def export_pack(presets, zip_path, overwrite=False):
    """Writes a zip of presets (a library folder, or a list of Presets / preset folders): members
    SLUG/FILE, sorted, with fixed dates, so the same presets give the same bytes. Atomic. -> path."""
    if isinstance(presets, (str, os.PathLike)):
        presets = list_presets(presets)
    else:
        presets = [p if isinstance(p, Preset) else load_preset(p) for p in presets]
    if not presets:
        raise InvalidArgument("no presets to export")
    zip_path = Path(os.fspath(zip_path))
    if zip_path.exists() and not overwrite:
        raise argument_error(f"'{zip_path}' exists; choose another name or pass {KNOB}", "overwrite", "True")
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".brdfmix-pack-", suffix=".zip", dir=zip_path.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(presets, key=lambda p: p.slug):
                for name in sorted([PRESET_FILE, *p.meta["files"]]):
                    info = zipfile.ZipInfo(f"{p.slug}/{name}", date_time=_ZIP_DATE)
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = (stat.S_IFREG | 0o644) << 16
                    z.writestr(info, (p.path / name).read_bytes())
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, zip_path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return zip_path


def _pack_members(z, zip_path):
    """{slug: [file names]} of a zip, refusing anything that is not a plain preset file."""
    where = f"pack '{zip_path}'"
    out = {}
    total = 0
    for info in z.infolist():
        name = info.filename
        if info.is_dir():
            continue
        mode = (info.external_attr >> 16) & 0o170000
        if mode and mode != stat.S_IFREG:
            raise FormatError(f"{where}: member '{name}' is a link or device, not a file; refusing the pack")
        parts = name.split("/")
        if name.startswith(("/", "\\")) or "\\" in name or ":" in name or len(parts) != 2 or \
                any(p in ("", ".", "..") for p in parts):
            raise FormatError(f"{where}: member '{name}' is not SLUG/FILE (absolute path, '..' or nested "
                              f"folder); refusing the pack")
        folder, fname = parts
        if not _FILE_NAME.match(folder) or not _FILE_NAME.match(fname) or not fname.endswith(_PACK_SUFFIXES):
            raise FormatError(f"{where}: member '{name}' is not a preset file; refusing the pack")
        if info.file_size > _MAX_MEMBER_BYTES:
            raise FormatError(f"{where}: member '{name}' is {info.file_size} bytes, too large for a preset file")
        total += info.file_size
        out.setdefault(folder, []).append(fname)
    if not out:
        raise FormatError(f"{where}: no presets in it")
    return out


def import_pack(zip_path, library, overwrite=False):
    """Extracts a pack into folder `library` after validating every member and every preset in a
    temporary folder; on any error nothing in `library` changes. Existing presets are refused unless
    overwrite=True. -> [Preset] (the imported ones)."""
    zip_path = Path(os.fspath(zip_path))
    where = f"pack '{zip_path}'"
    if not zip_path.is_file():
        raise InvalidArgument(f"{where}: no such file")
    try:
        z = zipfile.ZipFile(zip_path)
    except zipfile.BadZipFile as exc:
        raise FormatError(f"{where} is not a zip file ({exc})") from None
    library = Path(os.fspath(library))
    with z:
        members = _pack_members(z, zip_path)
        if not overwrite:
            existing = [s for s in sorted(members) if (library / s).exists()]
            if existing:
                raise argument_error(f"preset '{library / existing[0]}' exists; pass {KNOB}", "overwrite", "True")
        library.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".brdfmix-import-", dir=library))
        try:
            for folder, names in members.items():
                (staging / folder).mkdir()
                for fname in names:
                    try:
                        data = z.read(f"{folder}/{fname}")
                    except (zipfile.BadZipFile, OSError, EOFError) as exc:
                        raise FormatError(f"{where}: member '{folder}/{fname}' is corrupt ({exc})") from None
                    (staging / folder / fname).write_bytes(data)
            for folder in sorted(members):
                try:
                    p = load_preset(staging / folder)
                except FormatError as exc:
                    raise FormatError(f"{where}: {str(exc).replace(str(staging / folder), folder)}") from None
                if slug(p.name) != folder:
                    raise FormatError(f"{where}: folder '{folder}' holds preset '{p.name}' (expected folder "
                                      f"'{slug(p.name)}')")
            for folder in sorted(members):
                os.chmod(staging / folder, 0o755)
                _replace_dir(staging / folder, library / folder)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return [load_preset(library / f) for f in sorted(members)]
