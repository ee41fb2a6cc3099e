"""Shared driver of brdfmix's atheris harnesses (tools/fuzz_py.sh): each harness gives a loader that
reads a path; the fuzzer's bytes are written to one file in a private temp folder and loaded. The
only acceptable outcome besides success is a brdfmix error (BrdfmixError); anything else (a Python
exception of another type, a crash, a hang past -timeout, memory past -rss_limit_mb) is a finding."""

import os
import sys
import tempfile

import atheris

with atheris.instrument_imports(include=["brdfmix"]):
    import brdfmix  # noqa: F401  (instrumented: coverage guides the mutations)
    from brdfmix.core import errors


def run(load, file_name):
    """Fuzzes load(path, folder) with path = folder/file_name in a new temp folder."""
    run_in(load, os.path.join(tempfile.mkdtemp(prefix="brdfmix-fuzz-"), file_name))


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
