"""The `brdfmix` command line. Every command has --help and --json; errors print one line and
exit with status 1 (2 for usage errors), never a traceback."""
import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

from .core.errors import BrdfmixError
from .core.progress import ProgressBar


def _emit(args, data, text_lines):
    if args.json:
        json.dump(data, sys.stdout, indent=2, ensure_ascii=False)
        sys.stdout.write("\n")
    else:
        for line in text_lines:
            print(line)


def _open(path):
    from .core.database import open_database

    return open_database(path)


def cmd_list(args):
    db = _open(args.database)
    data = {"database": db.path, "kind": db.kind, "count": len(db),
            "materials": [{"name": n, "kind": db.kind, "category": db.material(n).category,
                           "source": db.material(n).source} for n in db.names]}
    lines = [f"{db.kind} database '{db.path}': {len(db)} materials"]
    lines += [f"  {m['name']:<40} {m['category']}".rstrip() for m in data["materials"]]
    _emit(args, data, lines)


def _table_stats(values, valid):
    mask = valid.astype(bool)
    per_channel = []
    for c, name in enumerate("RGB"):
        v = values[c][mask]
        per_channel.append({"channel": name, "min": float(v.min()) if v.size else None,
                            "max": float(v.max()) if v.size else None, "mean": float(v.mean()) if v.size else None})
    return {"samples": int(mask.size), "valid_samples": int(mask.sum()), "channels": per_channel}


def cmd_info(args):
    from .core.native import native

    path = os.fspath(args.file)
    db = _open(path)
    name = db.names[0] if len(db) == 1 else None
    if name is None:
        raise BrdfmixError(f"'{path}' is a database of {len(db)} materials; use 'brdfmix list' for folders")
    material = db.material(name)
    values, valid = material.table()
    data = {"file": path, "name": name, "kind": material.kind, "bytes": os.path.getsize(path),
            "grid": {"theta_h": native.THETA_H_BINS, "theta_d": native.THETA_D_BINS, "phi_d": native.PHI_D_BINS},
            **_table_stats(values, valid)}
    lines = [f"{path}: {material.kind} material '{name}', {data['bytes']} bytes",
             f"  grid 90 x 90 x 180, {data['valid_samples']} of {data['samples']} samples valid"]
    lines += [f"  {c['channel']}: min {c['min']:.6g}  max {c['max']:.6g}  mean {c['mean']:.6g} (1/sr)"
              for c in data["channels"] if c["min"] is not None]
    _emit(args, data, lines)


def cmd_export(args):
    db = _open(args.database)
    out = db.export(args.name, args.output, overwrite=args.force)
    _emit(args, {"database": db.path, "name": args.name, "output": os.path.abspath(out)},
          [f"wrote {out} ({args.name}, MERL .binary)"])


def cmd_slices(args):
    from .core.pictures import slice_sheet

    db = _open(args.database)
    with ProgressBar("slices", enabled=not args.quiet) as bar:
        base = db.slices(args.resolution, progress=bar)
    title = f"{Path(db.path).name if db.kind != 'builtin' else 'built-in'} database: image slices " \
            f"(phi_d = 90 deg; theta_h across, theta_d down), {len(db)} materials"
    slice_sheet(base, args.output, columns=args.columns, cell=args.cell, title=title)
    _emit(args, {"database": db.path, "kind": db.kind, "materials": list(base.names), "resolution": base.resolution,
                 "rows": base.rows, "cols": base.cols, "output": os.path.abspath(args.output)},
          [f"wrote {args.output}: {len(base.names)} slices ({base.rows} x {base.cols})"])


def build_parser():
    p = argparse.ArgumentParser(prog="brdfmix", description="New materials from databases of measured BRDFs.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name, fn, help_text):
        sp = sub.add_parser(name, help=help_text, description=help_text)
        sp.add_argument("--json", action="store_true", help="machine-readable output on stdout")
        sp.set_defaults(func=fn)
        return sp

    sp = add("list", cmd_list, "List the materials of a database ('builtin', a MERL folder or an NBRDF folder).")
    sp.add_argument("database", help="'builtin', a folder, or a single .binary/.h5 file")

    sp = add("info", cmd_info, "Describe one material file (.binary or .h5).")
    sp.add_argument("file")

    sp = add("export", cmd_export, "Write a material as a MERL .binary file (for Mitsuba, pbrt, BRDF Explorer).")
    sp.add_argument("database")
    sp.add_argument("name")
    sp.add_argument("-o", "--output", required=True)
    sp.add_argument("--force", action="store_true", help="replace the output file if it exists")

    sp = add("slices", cmd_slices, "Write a labelled contact sheet of the database's image slices (PNG).")
    sp.add_argument("database")
    sp.add_argument("-o", "--output", required=True, help="a .png (or .exr) path")
    sp.add_argument("--resolution", default="native", help="'native' (90x90 MERL bins, default), 'uniform' (512) or N")
    sp.add_argument("--columns", type=int, default=None)
    sp.add_argument("--cell", type=int, default=128, help="pixels per slice in the sheet")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except (BrdfmixError, OSError, ValueError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else exc.__class__.__name__
        print(f"brdfmix {args.command}: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"brdfmix {args.command}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
