"""Builds brdfmix's shipped preset library from the built-in database (reproducible: the same
brdfmix gives the same bytes on every run).

    python presets/build_library.py                 # -> presets/library, contact_sheet.png
    python presets/build_library.py --force         # rebuild in place
    python presets/build_library.py --database ~/merl --recipes my.json -o my_presets

The same thing for any database: `brdfmix presets build DB --from recipes.json -o DIR`."""

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--database", default="builtin")
    p.add_argument("--recipes", default=os.path.join(HERE, "recipes.json"))
    p.add_argument("-o", "--output", default=os.path.join(HERE, "library"))
    p.add_argument("--sheet", default=os.path.join(HERE, "contact_sheet.png"))
    p.add_argument("--force", action="store_true", help="replace existing presets")
    args = p.parse_args(argv)

    from brdfmix.core import presets
    from brdfmix.core.database import open_database

    db = open_database(args.database)

    def progress(fraction, status):
        print(f"  {100 * fraction:5.1f}%  {status}", flush=True)

    built = presets.build_library(db, args.recipes, args.output, overwrite=args.force, progress=progress)
    presets.library_sheet(
        built,
        args.sheet,
        columns=9,
        cell=96,
        title=f"brdfmix preset library: {len(built)} presets from the built-in database",
    )
    print(f"wrote {len(built)} presets to {args.output} and {args.sheet}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
