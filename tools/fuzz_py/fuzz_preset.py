"""atheris harness: presets.load_preset on a preset folder whose preset.json is the fuzzer's bytes
(the other files of the folder are those of a real preset, copied once)."""

import os
import shutil
import sys

import harness

from brdfmix.core import presets

SEED_FOLDER = os.environ.get("BRDFMIX_FUZZ_PRESET")  # a real preset folder (tools/fuzz_py.sh gives one)


def load(path, folder):
    presets.load_preset(os.path.dirname(path))


if __name__ == "__main__":
    if not SEED_FOLDER:
        sys.exit("set BRDFMIX_FUZZ_PRESET to a preset folder (its files besides preset.json are kept)")
    root = harness.scratch_folder()
    work = os.path.join(root, "preset")
    shutil.copytree(SEED_FOLDER, work)
    harness.run_in(load, os.path.join(work, presets.PRESET_FILE))
