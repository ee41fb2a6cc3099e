"""Shared driver of brdfmix's atheris harnesses (tools/fuzz_py.sh): each harness gives a loader that
reads a path; the fuzzer's bytes are written to one file in a private temp folder and loaded. The
only acceptable outcome besides success is a brdfmix error (BrdfmixError); anything else (a Python
exception of another type, a crash, a hang past -timeout, memory past -rss_limit_mb) is a finding.
The temp folder is on a RAM file system when there is one (BRDFMIX_FUZZ_TMP, else /dev/shm): on ext4,
rewriting the input file cost about 2 ms an input (truncating a file flushes it), time spent outside
the loaders."""

import os
import sys
import tempfile

import atheris

# Only modules first imported inside this block are instrumented: the loaders' modules (and what they
# import from brdfmix) must be imported here, not later in the harness files, or libFuzzer sees no
# coverage and mutates blind.
with atheris.instrument_imports(include=["brdfmix"]):
    import brdfmix  # noqa: F401
    from brdfmix.core import atlas, errors, presets  # noqa: F401  (the loaders of the harnesses)


def scratch_folder():
    """A new private temp folder, on a RAM file system where there is one."""
    root = os.environ.get("BRDFMIX_FUZZ_TMP") or ("/dev/shm" if os.access("/dev/shm", os.W_OK) else None)
    return tempfile.mkdtemp(prefix="brdfmix-fuzz-", dir=root)


def run(load, file_name):
    """Fuzzes load(path, folder) with path = folder/file_name in a new temp folder."""
    run_in(load, os.path.join(scratch_folder(), file_name))


def run_in(load, path):
    """Fuzzes load(path, folder of path): each input is written to `path` first."""
    folder = os.path.dirname(path)

    def one_input(data):
        with open(path, "wb") as f:
            f.write(data)
        try:
            load(path, folder)
        except errors.BrdfmixError:
            pass

    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
