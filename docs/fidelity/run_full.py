"""The full fidelity run of docs/FIDELITY.md: all materials of ../shared/data/merl_nbrdf plus three
created between MERL materials (Atlas.create at t = 0.5), Cycles for all, EEVEE on a subset: every
third material in name order plus six hard ones (EEVEE on software GL costs ~10 s per material).

    python docs/fidelity/run_full.py [--size 64] [--samples 16] [--eevee-samples 32]
    python docs/fidelity/run_full.py --report-only   # rewrite FIDELITY.md from the JSON

The hold-out section comes from docs/fidelity/nielsen.json when it exists (HOLDOUT_COMMAND writes it),
with docs/fidelity/nielsen_notes.md after its tables.
"""

import argparse
import json
import os
import time

HERE = os.path.dirname(os.path.abspath(__file__))

from brdfmix.core import fidelity  # noqa: E402
from brdfmix.core.atlas import Atlas  # noqa: E402
from brdfmix.core.database import open_database  # noqa: E402
from experiment_sets import MERL  # noqa: E402

DATABASE = MERL
CREATED = [
    ("created-gold-blue", "gold-metallic-paint", "blue-acrylic"),
    ("created-felt-nickel", "pink-felt", "nickel"),
    ("created-obsidian-fabric", "black-obsidian", "white-fabric"),
]
HARD = ["chrome", "black-obsidian", "white-fabric", "gold-metallic-paint", "pink-felt", "red-plastic"]
HOLDOUT_JSON = os.path.join(HERE, "nielsen.json")
HOLDOUT_COMMAND = (
    "brdfmix fidelity ../shared/data/nielsen_nbrdf --size 64 --samples 16 --eevee-samples 32 --json "
    "> docs/fidelity/nielsen.json"
)
PICTURES = ["white-fabric", "pink-felt", "black-obsidian", "chrome", "brass"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--eevee-samples", type=int, default=32)
    ap.add_argument("--materials", default=None)
    ap.add_argument("--no-created", action="store_true")
    ap.add_argument("--output", default=os.path.join(HERE, "..", "FIDELITY.md"))
    ap.add_argument("--json", default=os.path.join(HERE, "fidelity.json"))
    ap.add_argument("--blender", default="blender", help="Blender, or a Python with PyPI's bpy (see brdfmix fidelity)")
    ap.add_argument(
        "--eevee-only-subset",
        action="store_true",
        help="benchmark only the EEVEE subset (for a second Blender version's Cycles vs EEVEE)",
    )
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the report (with notes.md / header.md) from --json, keeping its pictures",
    )
    args = ap.parse_args()
    if args.report_only:
        with open(args.json) as f:
            result = json.load(f)
        write(result, args)
        return
    t0 = time.perf_counter()
    db = open_database(DATABASE)
    created = {}
    if not args.no_created:
        atlas = Atlas().fit(db)
        for name, a, b in CREATED:
            values, valid, info = atlas.create(a, b, 0.5)
            created[name] = (values, valid, {"atlas_create": {"a": a, "b": b, "t": 0.5}, "weights": info["weights"]})
        print(f"atlas + created materials: {time.perf_counter() - t0:.1f} s", flush=True)
    materials = args.materials.split(",") if args.materials else None
    every_third = sorted(db.names)[::3]
    eevee_materials = [m for m in dict.fromkeys(every_third + HARD) if materials is None or m in materials]
    if args.eevee_only_subset:
        materials = eevee_materials
    result = fidelity.run_fidelity(
        db,
        materials=materials,
        size=args.size,
        samples=args.samples,
        blender=args.blender,
        eevee_samples=args.eevee_samples,
        created=created,
        eevee_materials=eevee_materials,
        progress=lambda f, s: print(f"{f:.2f} {s}", flush=True) or True,
    )
    write(result, args)
    with open(args.json, "w") as f:
        json.dump(fidelity.public(result), f, indent=1)
    print(f"done in {time.perf_counter() - t0:.1f} s", flush=True)


def write(result, args):
    notes_path = os.path.join(HERE, "notes.md")
    notes = open(notes_path).read() if os.path.exists(notes_path) else None
    header_path = os.path.join(HERE, "header.md")
    header = open(header_path).read() if os.path.exists(header_path) else None
    holdout = holdout_notes = None
    if os.path.exists(HOLDOUT_JSON):
        with open(HOLDOUT_JSON) as f:
            holdout = json.load(f)
        holdout_notes_path = os.path.join(HERE, "nielsen_notes.md")
        if os.path.exists(holdout_notes_path):
            holdout_notes = open(holdout_notes_path).read()
    names = set(result["materials"])
    fidelity.write_report(
        result,
        args.output,
        notes=notes,
        header=header,
        picture_names=[p for p in PICTURES if p in names],
        holdout=holdout,
        holdout_command=HOLDOUT_COMMAND,
        holdout_notes=holdout_notes,
    )


if __name__ == "__main__":
    main()
