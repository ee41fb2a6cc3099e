"""Preset packs: deterministic zip files of preset folders (export_pack) and their validated import
(import_pack), which writes nothing unless every member and every preset is sound (bpy-free).

A pack (zip of SLUG/FILE members) is checked in two passes before anything is written:
  1. the central directory: at most MAX_PACK_MEMBERS members (refused before any per-member work), a
     declared size of at most format.MAX_FILE_BYTES (16 MiB) per member and MAX_PACK_BYTES (256 MiB)
     in all, plain SLUG/FILE names of preset files, no links, devices or encryption;
  2. each preset's preset.json (bounded read, format.check_preset_meta): a member the preset does not
     list is refused; every listed file is inflated in 64 kB chunks that count the TRUE bytes against
     the same limits (a member whose header understates its size stops at the stated size and fails
     its CRC), into a staging folder in the nearest existing folder of the target; only a sound pack
     is moved into the library (whose folder is created only then).
The zip file itself is a regular file of at most MAX_PACK_FILE_BYTES (256 MiB)."""

import os
import shutil
import stat
import tempfile
import zipfile
from pathlib import Path

from .. import atomic
from ..errors import KNOB, BrdfmixError, FormatError, InvalidArgument, argument_error
from ..untrusted import open_regular, parse_json
from .format import (
    _FILE_NAME,
    MAX_FILE_BYTES,
    MAX_PRESET_JSON,
    PRESET_FILE,
    Preset,
    check_preset_meta,
    list_presets,
    load_preset,
    slug,
)

# Pack limits (checked before per-member work; the inflated bytes are counted as they inflate):
MAX_PACK_FILE_BYTES = 256 << 20  # the zip file
MAX_PACK_MEMBERS = 4096  # members (a preset has 5 or 6)
MAX_PACK_BYTES = 256 << 20  # inflated bytes of all members; per member: format.MAX_FILE_BYTES (16 MiB)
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
    with atomic.atomic_path(zip_path, overwrite=overwrite) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(presets, key=lambda p: p.slug):
                for name in sorted([PRESET_FILE, *p.meta["files"]]):
                    info = zipfile.ZipInfo(f"{p.slug}/{name}", date_time=_ZIP_DATE)
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = (stat.S_IFREG | 0o644) << 16
                    z.writestr(info, (p.path / name).read_bytes())
    return zip_path


def open_pack(zip_path):
    """(open file, ZipFile) of a pack: a regular file of at most MAX_PACK_FILE_BYTES that is a zip."""
    where = f"pack '{zip_path}'"
    f = open_regular(zip_path, MAX_PACK_FILE_BYTES, "pack")
    try:
        z = zipfile.ZipFile(f)
    except Exception as exc:  # noqa: BLE001 (reported or recorded below)
        f.close()
        raise FormatError(f"{where} is not a zip file ({exc})") from None
    return f, z


def pack_members(z, zip_path):
    """{slug: {file name: ZipInfo}} of a pack, after the central-directory checks (pass 1)."""
    where = f"pack '{zip_path}'"
    infos = z.infolist()
    if len(infos) > MAX_PACK_MEMBERS:
        raise FormatError(f"{where}: {len(infos)} members; a pack has at most {MAX_PACK_MEMBERS}; refusing the pack")
    out = {}
    total = 0
    for info in infos:
        name = info.filename
        if name.endswith("/"):  # a folder entry (not ZipInfo.is_dir(): it indexes the name, which may be empty)
            continue
        mode = (info.external_attr >> 16) & 0o170000
        if mode and mode != stat.S_IFREG:
            raise FormatError(f"{where}: member '{name}' is a link or device, not a file; refusing the pack")
        parts = name.split("/")
        if (
            name.startswith(("/", "\\"))
            or "\\" in name
            or ":" in name
            or len(parts) != 2
            or any(p in ("", ".", "..") for p in parts)
        ):
            raise FormatError(
                f"{where}: member '{name}' is not SLUG/FILE (absolute path, '..' or nested folder); refusing the pack"
            )
        folder, fname = parts
        if not _FILE_NAME.match(folder) or not _FILE_NAME.match(fname) or not fname.endswith(_PACK_SUFFIXES):
            raise FormatError(f"{where}: member '{name}' is not a preset file; refusing the pack")
        if info.flag_bits & 0x1:
            raise FormatError(f"{where}: member '{name}' is encrypted; refusing the pack")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise FormatError(f"{where}: member '{name}' uses an unsupported compression; refusing the pack")
        if info.file_size > MAX_FILE_BYTES:
            raise FormatError(
                f"{where}: member '{name}' is {info.file_size} bytes; the limit per member is {MAX_FILE_BYTES}"
            )
        total += info.file_size
        if total > MAX_PACK_BYTES:
            raise FormatError(f"{where}: its members hold more than {MAX_PACK_BYTES} bytes (the limit of a pack)")
        if fname in out.setdefault(folder, {}):
            raise FormatError(f"{where}: member '{name}' is repeated; refusing the pack")
        out[folder][fname] = info
    if not out:
        raise FormatError(f"{where}: no presets in it")
    return out


class _Budget:
    def __init__(self, where):
        self.where = where
        self.total = 0

    def read(self, z, info):
        """The member's bytes, inflated in bounded chunks: its TRUE size counts against the limits."""
        name = info.filename
        data = bytearray()
        try:
            with z.open(info) as f:
                while True:
                    chunk = f.read(1 << 16)
                    if not chunk:
                        break
                    data += chunk
                    self.total += len(chunk)
                    if len(data) > MAX_FILE_BYTES:
                        raise FormatError(
                            f"{self.where}: member '{name}' inflates beyond the limit of "
                            f"{MAX_FILE_BYTES} bytes per member; refusing the pack"
                        )
                    if self.total > MAX_PACK_BYTES:
                        raise FormatError(
                            f"{self.where}: its members inflate beyond {MAX_PACK_BYTES} bytes "
                            f"(the limit of a pack); refusing the pack"
                        )
        except BrdfmixError:
            raise
        except Exception as exc:  # noqa: BLE001 (reported or recorded below)
            raise FormatError(f"{self.where}: member '{name}' is corrupt ({exc})") from None
        if len(data) != info.file_size:
            raise FormatError(
                f"{self.where}: member '{name}' inflates to {len(data)} bytes, not the {info.file_size} "
                f"its header states; refusing the pack"
            )
        return bytes(data)


def extract_pack(z, zip_path, members, staging):
    """Pass 2: for each preset, its preset.json (schema-checked), then the files it lists, into
    staging/SLUG/. A member the preset does not list is refused. -> {slug: checked meta}."""
    where = f"pack '{zip_path}'"
    budget = _Budget(where)
    metas = {}
    for folder in sorted(members):
        files = members[folder]
        if PRESET_FILE not in files:
            raise FormatError(f"{where}: folder '{folder}' has no {PRESET_FILE}")
        data = budget.read(z, files[PRESET_FILE])
        if len(data) > MAX_PRESET_JSON:
            raise FormatError(f"{where}: {folder}/{PRESET_FILE} has {len(data)} bytes; the limit is {MAX_PRESET_JSON}")
        meta = check_preset_meta(parse_json(data, f"{where}: {folder}/{PRESET_FILE}"), f"{where}: preset '{folder}'")
        listed = set(meta["files"]) | {PRESET_FILE}
        extra = sorted(set(files) - listed)
        if extra:
            raise FormatError(
                f"{where}: member '{folder}/{extra[0]}' is not listed by {folder}/{PRESET_FILE}; refusing the pack"
            )
        os.mkdir(os.path.join(staging, folder))
        with open(os.path.join(staging, folder, PRESET_FILE), "wb") as f:
            f.write(data)
        for fname in sorted(files):
            if fname == PRESET_FILE:
                continue
            content = budget.read(z, files[fname])
            with open(os.path.join(staging, folder, fname), "wb") as f:
                f.write(content)
        metas[folder] = meta
    return metas


def import_pack(zip_path, library, overwrite=False):
    """Extracts a pack into folder `library` after validating every member (pass 1: the zip's
    directory; pass 2: each preset's preset.json, then its listed files through a bounded stream)
    and every preset in a staging folder; on any error nothing changes on disk, not even a missing
    `library` appears. Existing presets are refused unless overwrite=True. -> [Preset] imported."""
    zip_path = Path(os.fspath(zip_path))
    library = Path(os.fspath(library))
    where = f"pack '{zip_path}'"
    if os.path.lexists(library) and not library.is_dir():
        raise InvalidArgument(f"preset library '{library}' is not a folder")
    f, z = open_pack(zip_path)
    with f, z:
        members = pack_members(z, zip_path)
        if not overwrite:
            existing = [s for s in sorted(members) if (library / s).exists()]
            if existing:
                raise argument_error(f"preset '{library / existing[0]}' exists; pass {KNOB}", "overwrite", "True")
        anchor = library.absolute()
        while not anchor.is_dir():  # the staging folder lives in the nearest existing folder
            anchor = anchor.parent
        staging = Path(tempfile.mkdtemp(prefix=".brdfmix-import-", suffix=".tmp", dir=anchor))
        try:
            extract_pack(z, zip_path, members, staging)
            for folder in sorted(members):
                try:
                    p = load_preset(staging / folder)
                except FormatError as exc:
                    raise FormatError(f"{where}: {str(exc).replace(str(staging / folder), folder)}") from None
                if slug(p.name) != folder:
                    raise FormatError(
                        f"{where}: folder '{folder}' holds preset '{p.name}' (expected folder '{slug(p.name)}')"
                    )
            library.mkdir(parents=True, exist_ok=True)  # only now that the pack is known to be sound
            for folder in sorted(members):
                os.chmod(staging / folder, 0o777 & ~atomic.current_umask())
                atomic.replace_dir(staging / folder, library / folder)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return [load_preset(library / f) for f in sorted(members)]
