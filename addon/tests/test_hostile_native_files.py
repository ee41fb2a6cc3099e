"""The bad-input reproducers on the C++ readers, end to end through the CLI and the Python API: a FIFO
in a database folder, .h5 files whose datasets live elsewhere (external storage, external link,
virtual dataset, soft link, plugin filter; built here with h5py), MERL values beyond float32 and an all-invalid MERL file.
Each gives one error line and exit status 1. The subprocess timeout only turns a hang into a
failure (it asserts nothing about speed)."""

import os
import struct
import subprocess
import sys

import numpy as np
import pytest

import brdfmix
from brdfmix.core.native import native
from hostile_files import rewrite_h5

HANG = 120  # seconds: a hang guard, far above the time any of these takes


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "brdfmix", *map(str, args)], capture_output=True, text=True, timeout=HANG
    )


def one_error_line(r, *fragments):
    assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for f in fragments:
        assert f in lines[0], lines[0]


def test_list_folder_with_a_fifo_names_it(tmp_path):
    native.write_merl(
        tmp_path / "b.binary", np.full((3, 90, 90, 180), 0.5, np.float32), np.ones((90, 90, 180), np.uint8)
    )
    os.mkfifo(tmp_path / "a.binary")
    one_error_line(run("list", tmp_path), "a.binary", "is a FIFO, not a regular file")


@pytest.mark.parametrize(
    "hostile, other_is_fifo, message",
    [
        ("external storage", True, "'dense_1/dense_1/kernel:0' uses external storage"),
        ("external storage", False, "'dense_1/dense_1/kernel:0' uses external storage"),
        ("external link", True, "'dense_1/dense_1/kernel:0' is an external link"),
        ("virtual", True, "'dense_1/dense_1/kernel:0' is a virtual dataset"),
        ("soft link", False, "'dense_1/dense_1/kernel:0' is a soft link"),
        ("plugin filter", False, "'dense_1/dense_1/kernel:0' uses HDF5 filter 32123"),
    ],
)
def test_info_refuses_h5_datasets_stored_elsewhere(tmp_path, merl_nbrdf_dir, hostile, other_is_fifo, message):
    other = tmp_path / "other.bin"
    if other_is_fifo:
        os.mkfifo(other)
    h5 = tmp_path / "net.h5"
    rewrite_h5(merl_nbrdf_dir / "alum-bronze.h5", h5, hostile, other)
    one_error_line(run("info", h5), "net.h5", message)
    with pytest.raises(brdfmix.FormatError, match=message):
        brdfmix.open_database(h5)


def test_the_rewrite_itself_loads(tmp_path, merl_nbrdf_dir):
    # Without the hostile feature the rewritten file loads: the refusals above are the feature's.
    h5 = tmp_path / "net.h5"
    rewrite_h5(merl_nbrdf_dir / "alum-bronze.h5", h5, None, None)
    r = run("info", h5)
    assert r.returncode == 0, r.stderr


def _merl_file(path, stored):
    with open(path, "wb") as f:
        f.write(struct.pack("<3i", 90, 90, 180))
        f.write(np.ascontiguousarray(stored, "<f8").tobytes())


def test_merl_values_beyond_float32_are_invalid(tmp_path):
    stored = np.full((3, 90 * 90 * 180), 0.5)
    stored[:, :1000] = 1e300  # finite in float64, +inf in float32
    _merl_file(tmp_path / "big.binary", stored)
    values, valid = brdfmix.open_database(tmp_path / "big.binary").material("big").table()
    valid = np.asarray(valid).reshape(-1)
    assert valid[:1000].sum() == 0 and valid[1000:].all()
    assert np.isfinite(np.asarray(values)).all()
    r = run("info", tmp_path / "big.binary")
    assert r.returncode == 0 and "inf" not in r.stdout, r.stdout


def test_all_invalid_file_in_a_database_is_named(tmp_path):
    rng = np.random.default_rng(13)
    for name in ("a", "b", "c"):
        _merl_file(tmp_path / f"{name}.binary", rng.uniform(0.01, 1.0, (3, 90 * 90 * 180)))
    _merl_file(tmp_path / "dead.binary", np.full((3, 90 * 90 * 180), -1.0))
    db = brdfmix.open_database(tmp_path)
    from brdfmix.core.atlas import Atlas

    with pytest.raises(brdfmix.FormatError, match=r"material 'dead' \(.*dead\.binary'\) has no valid sample"):
        Atlas(method="mds", auto=False, n_components=2, n_neighbors=2, n_clusters=2).fit(db)
