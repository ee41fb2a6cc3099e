"""atheris harness: Atlas.load on arbitrary bytes (the atlas file: zip + .npy + JSON metadata)."""

import harness

from brdfmix.core.atlas import Atlas


def load(path, folder):
    Atlas.load(path)


if __name__ == "__main__":
    harness.run(load, "fuzz.atlas")
