#!/usr/bin/env python3
"""Generates addon/brdfmix/_native.pyi, the type stub of the pybind11 module, from the built module.

    .venv/bin/python tools/native_stub.py            # rewrite the checked-in stub (after changing a binding)
    .venv/bin/python tools/native_stub.py --check    # exit 1 if it differs (addon/tests/test_native_stub.py)

The module is the brdfmix._native that this Python imports (the installed wheel, or addon/ on PYTHONPATH
with tools/dev_build.sh's link). pybind11-stubgen (pinned in tools/requirements-dev.txt, as pybind11 is
in tools/requirements-build.txt: both shape the text) writes the stub, kept as it writes it (so ruff
leaves it alone: pyproject.toml excludes it); the text holds no addresses and no paths, so every
machine that builds the same sources gets the same bytes."""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
STUB = REPO / "addon" / "brdfmix" / "_native.pyi"
HEADER = "# Generated from the built brdfmix._native by tools/native_stub.py (pybind11-stubgen); do not edit.\n"


def generate():
    """The stub's text for the brdfmix._native this Python imports."""
    import brdfmix

    package_parent = str(Path(brdfmix.__file__).resolve().parent.parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package_parent, os.environ.get("PYTHONPATH", "")]))
    with tempfile.TemporaryDirectory(prefix="brdfmix-stub-") as out:
        subprocess.run(
            [sys.executable, "-m", "pybind11_stubgen", "--exit-code", "-o", out, "brdfmix._native"],
            check=True,
            env=env,
            cwd=out,
            stdout=subprocess.DEVNULL,
        )
        text = (Path(out) / "brdfmix" / "_native.pyi").read_text(encoding="utf-8")
    return HEADER + text


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare with the checked-in stub instead of writing")
    args = parser.parse_args(argv)
    text = generate()
    if args.check:
        if not STUB.exists() or STUB.read_text(encoding="utf-8") != text:
            print(
                f"{STUB.relative_to(REPO)} is not current; run: .venv/bin/python tools/native_stub.py", file=sys.stderr
            )
            return 1
        return 0
    tmp = STUB.with_name(f".{STUB.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, STUB)  # atomic: a failed run leaves the old stub
    print(STUB.relative_to(REPO))
    return 0


if __name__ == "__main__":
    sys.exit(main())
