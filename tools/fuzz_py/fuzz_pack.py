"""atheris harness: presets.import_pack of arbitrary bytes into an empty library folder (emptied again
after every input, so each import starts from the same state)."""

import os
import shutil

import harness

from brdfmix.core import presets


def load(path, folder):
    library = os.path.join(folder, "library")
    try:
        presets.import_pack(path, library)
    finally:
        shutil.rmtree(library, ignore_errors=True)


if __name__ == "__main__":
    harness.run(load, "fuzz.zip")
