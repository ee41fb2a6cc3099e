"""Hostile preset.json files and preset packs: wrong types are FormatErrors naming the
file and the field, one broken preset does not stop a listing, packs are capped (member count,
declared AND inflated sizes), carry nothing their presets do not list, and a refused import changes
nothing on disk (not even a missing target folder appears). CLI runs: one line, status 1, < 300 MB."""

import json
import shutil
import zipfile
import zlib
from pathlib import Path

import pytest

import brdfmix
from brdfmix.core import presets
from brdfmix.core.presets import packs
from hostile_files import deflate_zeros, preset_members, raw_zip, write_zip
from test_hostile import assert_one_line_error, run_cli, snapshot

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "presets" / "library"
GOOD = "black-rubber"


@pytest.fixture
def library(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    for name in (GOOD, "blue-cotton"):
        shutil.copytree(SHIPPED / name, lib / name)
    return lib


def edit(folder, fn):
    path = Path(folder) / "preset.json"
    meta = json.loads(path.read_text())
    fn(meta)
    path.write_text(json.dumps(meta))


WRONG_TYPES = {  # case -> (edit, the field the message names)
    "numeric-tags": (lambda m: m.update(tags=[1, 2]), r"tags\[0\] must be a string, got int 1"),
    "tags-a-number": (lambda m: m.update(tags=5), "tags must be a list of strings, got int 5"),
    "numeric-recipe-database": (
        lambda m: m["recipe"].update(database=5),
        r"recipe.database must be an object \(the database identity\), got int 5",
    ),
    "numeric-bake-entry": (
        lambda m: m["bakes"].update(height_correlated=5),
        "bakes.height_correlated must be an object, got int 5",
    ),
    "numeric-bake-lut": (lambda m: m["bakes"]["separable"].update(lut=7), "bakes.separable.lut must be a string"),
    "string-weights": (
        lambda m: m.update(weights={"black-rubber": "1.0"}),
        "weights.black-rubber must be a number, got str '1.0'",
    ),
    "weights-a-string": (lambda m: m.update(weights="all"), r"weights must be an object \{material: weight\}"),
    "name-a-list": (lambda m: m.update(name=["x"]), "name must be a string"),
    "fit-huge": (lambda m: m["fit"].update(n_bins=10**9), "fit.n_bins must be between 2 and 256"),
    "t-a-string": (lambda m: m["recipe"].update(t="0.5"), "recipe.t must be a number"),
    "unknown-route": (lambda m: m["recipe"].update(route="graph"), "recipe.route must be one of segment, path"),
    "files-digest-number": (
        lambda m: m["files"].update({"thumbnail.png": 3}),
        "files.thumbnail.png must be a sha256 hex digest",
    ),
    "unknown-field": (lambda m: m.update(evil=1), "field 'evil' is unknown"),
    "a-list": (lambda m: None, "is not a brdfmix preset"),
}


@pytest.mark.parametrize("case", sorted(WRONG_TYPES))
def test_wrong_types_in_preset_json_name_file_and_field(case, library):
    fn, pattern = WRONG_TYPES[case]
    folder = library / GOOD
    if case == "a-list":
        (folder / "preset.json").write_text("[1, 2]")
    else:
        edit(folder, fn)
    with pytest.raises(brdfmix.FormatError, match=pattern) as info:
        presets.load_preset(folder)
    assert str(folder) in str(info.value) and "preset.json" in str(info.value)


def test_listing_reports_a_broken_preset_and_lists_the_others(library):
    edit(library / GOOD, lambda m: m.update(tags=[1, 2]))
    errors = []
    found = presets.list_presets(library, errors=errors)
    assert [p.slug for p in found] == ["blue-cotton"]
    assert len(errors) == 1 and GOOD in errors[0] and "tags[0] must be a string" in errors[0]
    rc, out, err, rss = run_cli("presets", "list", library)
    assert rc == 0 and err == ""
    assert "1 presets" in out and "blue-cotton" in out
    assert any(line.strip().startswith("broken:") and "tags[0]" in line for line in out.splitlines())


def test_preset_with_a_fifo_file_is_refused_without_reading_it(library):
    import os

    (library / GOOD / "thumbnail.png").unlink()
    os.mkfifo(library / GOOD / "thumbnail.png")
    with pytest.raises(brdfmix.FormatError, match="'thumbnail.png' is not a regular file"):
        presets.load_preset(library / GOOD)
    (library / GOOD / "preset.json").unlink()
    os.mkfifo(library / GOOD / "preset.json")
    with pytest.raises(brdfmix.FormatError, match="is a FIFO, not a regular file"):
        presets.load_preset(library / GOOD)


# --- packs -----------------------------------------------------------------------------------
def _pack(tmp_path, members, name="pack.zip", compression=zipfile.ZIP_DEFLATED):
    return write_zip(tmp_path / name, members, compression)


def _refused(pack, target, pattern):
    """The import is refused with FormatError matching `pattern` and nothing changes under target's parent."""
    parent = Path(target).parent
    before = snapshot(parent)
    with pytest.raises(brdfmix.FormatError, match=pattern):
        presets.import_pack(pack, target)
    assert snapshot(parent) == before
    line = assert_one_line_error(["presets", "import", pack, "-o", target], pattern)
    assert snapshot(parent) == before
    return line


def test_pack_with_a_wrong_typed_preset_is_refused_cleanly(tmp_path, library):
    edit(library / GOOD, lambda m: m.update(weights={"black-rubber": "1.0"}))
    pack = _pack(tmp_path, preset_members(library / GOOD))
    _refused(pack, tmp_path / "out" / "new-lib", "weights.black-rubber must be a number")
    assert not (tmp_path / "out").exists()


def test_pack_member_the_preset_does_not_list_is_refused(tmp_path):
    members = preset_members(SHIPPED / GOOD)
    members[f"{GOOD}/extra.png"] = b"\x89PNG" + bytes(1000)
    _refused(_pack(tmp_path, members), tmp_path / "lib", f"member '{GOOD}/extra.png' is not listed")
    assert not (tmp_path / "lib").exists()


def test_refused_import_does_not_create_the_target_folder(tmp_path):
    members = preset_members(SHIPPED / GOOD)
    members[f"{GOOD}/thumbnail.png"] = b"not the file the checksum names"
    target = tmp_path / "a" / "b" / "lib"
    _refused(_pack(tmp_path, members), target, "does not match its checksum")
    assert not (tmp_path / "a").exists()


def test_good_pack_imports_into_a_new_folder(tmp_path):
    pack = _pack(tmp_path, preset_members(SHIPPED / GOOD))
    got = presets.import_pack(pack, tmp_path / "new" / "lib")
    assert [p.slug for p in got] == [GOOD]
    assert sorted(p.name for p in (tmp_path / "new" / "lib").iterdir()) == [GOOD]  # no staging left
    assert (tmp_path / "new" / "lib" / GOOD / "thumbnail.png").read_bytes() == (
        SHIPPED / GOOD / "thumbnail.png"
    ).read_bytes()


def test_member_that_inflates_beyond_its_header_is_refused_while_inflating(tmp_path):
    """A header claiming 1000 bytes over a deflate stream of 1 GiB (the 2.2 GB-resident case): at most
    the declared bytes are inflated, the CRC fails, the CLI stays under 300 MB."""
    data, crc = deflate_zeros(1 << 30)
    members = [
        (f"{GOOD}/preset.json", *_stored(SHIPPED / GOOD / "preset.json")),
        (f"{GOOD}/thumbnail.png", data, 8, crc, 1000),
    ]
    pack = tmp_path / "bomb.zip"
    pack.write_bytes(raw_zip(members))
    _refused(pack, tmp_path / "lib", f"member '{GOOD}/thumbnail.png'")


def _stored(path):
    data = Path(path).read_bytes()
    return data, 0, zlib.crc32(data), len(data)


def test_member_declaring_a_huge_size_is_refused_before_reading(tmp_path):
    data, crc = deflate_zeros(1 << 20)
    pack = tmp_path / "big.zip"
    pack.write_bytes(raw_zip([(f"{GOOD}/thumbnail.png", data, 8, crc, 1 << 30)]))
    _refused(pack, tmp_path / "lib", r"is 1073741824 bytes; the limit per member is 16777216")


def test_total_inflated_size_is_capped(tmp_path, monkeypatch):
    """The sum over members is counted as they inflate (limit lowered so the test stays small)."""
    members = preset_members(SHIPPED / GOOD)
    total = sum(len(v) for v in members.values())
    monkeypatch.setattr(packs, "MAX_PACK_BYTES", total - 1)
    pack = _pack(tmp_path, members)
    with pytest.raises(brdfmix.FormatError, match=f"more than {total - 1} bytes"):
        presets.import_pack(pack, tmp_path / "lib")
    assert not (tmp_path / "lib").exists()


def test_member_with_an_empty_name_is_refused(tmp_path):
    """zipfile's ZipInfo.is_dir() indexes the last character of the name: an empty one was an IndexError
    (found by the atheris pack harness)."""
    data = b"{}"
    pack = tmp_path / "empty-name.zip"
    pack.write_bytes(raw_zip([("", data, 0, zlib.crc32(data), len(data))]))
    _refused(pack, tmp_path / "lib", "member '' is not SLUG/FILE")


def test_twenty_thousand_entry_pack_is_refused_before_per_entry_work(tmp_path):
    members = {f"p{i}/preset.json": b"{}" for i in range(20000)}
    pack = _pack(tmp_path, members, compression=zipfile.ZIP_STORED)
    _refused(pack, tmp_path / "lib", "20000 members; a pack has at most 4096")


def test_pack_that_is_not_a_regular_file_or_not_a_zip(tmp_path):
    import os

    fifo = tmp_path / "fifo.zip"
    os.mkfifo(fifo)
    _refused(fifo, tmp_path / "lib", "is a FIFO, not a regular file")
    (tmp_path / "junk.zip").write_bytes(b"PK\x03\x04junk")
    _refused(tmp_path / "junk.zip", tmp_path / "lib", "is not a zip file")
