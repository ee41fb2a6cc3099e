"""Hostile and damaged files opened through the add-on's operators: a preset with wrong
types (apply, refresh), hostile packs (import: an inflation bomb, 20,000 entries, an unlisted member)
and a database folder with a damaged file (open database). Each gives an ERROR report (bpy.ops
raises RuntimeError carrying it in background mode), not a hang or a traceback, and changes nothing
on disk. The add-on has no operator that reads an atlas file (atlases live in the session), so the
atlas loader's hostile files are covered in addon/tests/test_hostile.py."""

import json
import shutil
import sys
import zipfile
import zlib
from pathlib import Path

import bpy
import pytest

import brdfmix
from brdfmix.blender import addon, presets_ui

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "addon" / "tests"))
from hostile_files import deflate_zeros, preset_members, raw_zip, write_zip  # noqa: E402

LIBRARY = HERE.parent / "presets" / "library"
GOOD = "black-rubber"


def snapshot(folder):
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(Path(folder).rglob("*"))
        if not p.is_fifo()
    }


@pytest.fixture()
def registered(tmp_path, monkeypatch):
    user = tmp_path / "user-library"
    user.mkdir()
    monkeypatch.setattr(presets_ui, "user_library", lambda context=None: str(user))
    monkeypatch.setattr(presets_ui, "shipped_library", lambda: "")
    addon.unregister()
    brdfmix.register()
    try:
        yield user
    finally:
        addon.unregister()


def selected_object():
    mesh = bpy.data.meshes.new("target")
    obj = bpy.data.objects.new("target", mesh)
    bpy.context.scene.collection.objects.link(obj)
    for o in bpy.context.scene.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def broken_preset(folder):
    shutil.copytree(LIBRARY / GOOD, folder)
    meta = json.loads((folder / "preset.json").read_text())
    meta["tags"] = [1, 2]
    (folder / "preset.json").write_text(json.dumps(meta))
    return folder


def test_apply_a_preset_with_wrong_types_reports(tmp_path, registered):
    preset = broken_preset(tmp_path / "bad")
    obj = selected_object()
    materials = sorted(m.name for m in bpy.data.materials)
    override = bpy.context.temp_override(selected_objects=[obj]) if hasattr(bpy.context, "temp_override") else None
    with pytest.raises(RuntimeError, match=r"tags\[0\] must be a string"):
        if override is None:
            bpy.ops.brdfmix.preset_apply(preset=str(preset))
        else:
            with override:
                bpy.ops.brdfmix.preset_apply(preset=str(preset))
    assert sorted(m.name for m in bpy.data.materials) == materials and obj.active_material is None


def test_refresh_lists_the_good_presets_and_counts_the_broken_one(registered):
    shutil.copytree(LIBRARY / "blue-cotton", registered / "blue-cotton")
    broken_preset(registered / GOOD)
    assert bpy.ops.brdfmix.preset_refresh() == {"FINISHED"}
    found = presets_ui.available_presets(bpy.context)
    assert [p.slug for _, p in found] == ["blue-cotton"]
    assert len(presets_ui._cache["errors"]) == 1 and "tags[0]" in presets_ui._cache["errors"][0]


def _bomb(tmp_path):
    data, crc = deflate_zeros(1 << 30)
    meta = (LIBRARY / GOOD / "preset.json").read_bytes()
    path = tmp_path / "bomb.zip"
    path.write_bytes(
        raw_zip(
            [
                (f"{GOOD}/preset.json", meta, 0, zlib.crc32(meta), len(meta)),
                (f"{GOOD}/thumbnail.png", data, 8, crc, 1000),
            ]
        )
    )
    return path


def _many(tmp_path):
    return write_zip(tmp_path / "many.zip", {f"p{i}/preset.json": b"{}" for i in range(20000)})


def _unlisted(tmp_path):
    members = preset_members(LIBRARY / GOOD)
    members[f"{GOOD}/extra.png"] = b"\x89PNG"
    return write_zip(tmp_path / "unlisted.zip", members, zipfile.ZIP_DEFLATED)


@pytest.mark.parametrize(
    "make, pattern", [(_bomb, "thumbnail.png"), (_many, "20000 members"), (_unlisted, "extra.png' is not listed")]
)
def test_import_a_hostile_pack_reports_and_changes_nothing(make, pattern, tmp_path, registered):
    pack = make(tmp_path)
    before = snapshot(registered)
    with pytest.raises(RuntimeError, match=pattern):
        bpy.ops.brdfmix.preset_import(filepath=str(pack))
    assert snapshot(registered) == before


def test_open_a_database_folder_with_a_damaged_file_reports(tmp_path, registered):
    folder = tmp_path / "db"
    folder.mkdir()
    (folder / "a.binary").write_bytes(b"\x05\x00\x00\x00" * 3 + b"\x00" * 100)  # dimensions that do not match
    with pytest.raises(RuntimeError, match="cannot open database"):
        bpy.ops.brdfmix.open_database(source=str(folder))
