"""Writes the seed corpora of the atheris harnesses into native/fuzz/corpus/{atlas,preset,pack}/:
a valid 4-material atlas (built from ../shared/data/merl_nbrdf) and the hand-made hostile atlases of
addon/tests/hostile_files.py, the shipped black-rubber preset.json and a few damaged ones, and a
one-preset pack. Run: .venv/bin/python tools/fuzz_py/make_corpus.py (the installed brdfmix)."""

import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "addon" / "tests"))
import hostile_files  # noqa: E402

from brdfmix.cli import main  # noqa: E402

OUT = ROOT / "native" / "fuzz" / "corpus"
PRESET = ROOT / "presets" / "library" / "black-rubber"
DATA = Path(os.environ.get("BRDFMIX_SHARED_DATA", ROOT.parent / "shared" / "data")) / "merl_nbrdf"


def write(folder, name, data):
    (OUT / folder).mkdir(parents=True, exist_ok=True)
    (OUT / folder / name).write_bytes(data)


with tempfile.TemporaryDirectory() as tmp:
    db = Path(tmp) / "db"
    db.mkdir()
    for n in ("alum-bronze", "blue-acrylic", "gold-paint", "nylon"):
        for ext in (".h5", ".json"):
            os.symlink(DATA / f"{n}{ext}", db / f"{n}{ext}")
    atlas = Path(tmp) / "db4.atlas"
    assert main(["atlas", str(db), "-q", "-o", str(atlas)]) == 0
    write("atlas", "valid.atlas", atlas.read_bytes())
    for case, data in hostile_files.hostile_atlases(atlas).items():
        if len(data) < 16384:
            write("atlas", f"{case}.atlas", data)

meta = json.loads((PRESET / "preset.json").read_text())
write("preset", "valid.json", (PRESET / "preset.json").read_bytes())
for case, fn in {
    "numeric-tags": lambda m: m.update(tags=[1]),
    "string-weights": lambda m: m.update(weights={"a": "1"}),
    "numeric-database": lambda m: m["recipe"].update(database=5),
}.items():
    m = json.loads(json.dumps(meta))
    fn(m)
    write("preset", f"{case}.json", json.dumps(m).encode())

import io  # noqa: E402
import zipfile  # noqa: E402

buf = io.BytesIO()
hostile_files.write_zip(buf, hostile_files.preset_members(PRESET), zipfile.ZIP_DEFLATED)
write("pack", "valid.zip", buf.getvalue())
members = hostile_files.preset_members(PRESET)
members["black-rubber/extra.png"] = b"\x89PNG"
buf = io.BytesIO()
hostile_files.write_zip(buf, members, zipfile.ZIP_DEFLATED)
write("pack", "unlisted-member.zip", buf.getvalue())
print("wrote", sum(1 for _ in OUT.glob("*/*")), "seed files under", OUT)
