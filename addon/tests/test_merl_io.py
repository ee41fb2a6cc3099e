"""MERL .binary reading and writing, checked against an independent numpy reader/writer and a
numpy port of MERL's own sample reader (BRDFRead.cpp: square-root theta_h index, phi_d folding)."""

import os

import numpy as np
import pytest

import brdfmix
from brdfmix.core.native import native

SCALE = np.array([1.0 / 1500, 1.15 / 1500, 1.66 / 1500])


def write_numpy_merl(path, stored):
    """Independent writer: int32 dims then float64 stored values, channel-major."""
    with open(path, "wb") as f:
        np.array([90, 90, 180], dtype="<i4").tofile(f)
        np.asarray(stored, dtype="<f8").reshape(-1).tofile(f)


def read_numpy_merl(path):
    dims = np.fromfile(path, dtype="<i4", count=3)
    assert tuple(dims) == (90, 90, 180)
    return np.fromfile(path, dtype="<f8", offset=12).reshape(3, 90, 90, 180)


def merl_reference_lookup(stored, wi, wo):
    """MERL's lookup_brdf_val(): half/diff angles, theta_h index = floor(sqrt(th/(pi/2))*90),
    theta_d index = floor(td/(pi/2)*90), phi_d folded into [0, pi) then floor(pd/pi*180); scaled."""
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    th = np.arccos(np.clip(h[:, 2], -1, 1))
    ph = np.arctan2(h[:, 1], h[:, 0])

    def rot(v, axis, ang):  # Rodrigues, as MERL's rotate_vector
        c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
        return v * c + axis * (v * axis).sum(1, keepdims=True) * (1 - c) + np.cross(axis, v) * s

    n = len(wi)
    d = rot(rot(wi, np.tile([0.0, 0, 1], (n, 1)), -ph), np.tile([0.0, 1, 0], (n, 1)), -th)
    td = np.arccos(np.clip(d[:, 2], -1, 1))
    pd = np.arctan2(d[:, 1], d[:, 0])
    ih = np.clip((np.sqrt(th / (np.pi / 2)) * 90).astype(int), 0, 89)
    ih[th <= 0] = 0
    idd = np.clip((td / (np.pi / 2) * 90).astype(int), 0, 89)
    pd = np.where(pd < 0, pd + np.pi, pd)
    ip = np.clip((pd / np.pi * 180).astype(int), 0, 179)
    return stored[:, ih, idd, ip].T * SCALE


def random_directions(rng, n):
    def hemi():
        ct = rng.uniform(0.05, 1, n)
        phi = rng.uniform(0, 2 * np.pi, n)
        st = np.sqrt(1 - ct**2)
        return np.stack([st * np.cos(phi), st * np.sin(phi), ct], 1)

    return hemi(), hemi()


@pytest.fixture
def handmade(tmp_path):
    rng = np.random.default_rng(11)
    stored = rng.uniform(0, 4000, size=(3, 90, 90, 180))  # full float64 precision
    path = tmp_path / "handmade.binary"
    write_numpy_merl(path, stored)
    return path, stored


def test_table_matches_numpy_fromfile_at_random_bins(handmade):
    path, stored = handmade
    values, valid = native.read_merl(path)
    assert values.dtype == np.float32 and values.shape == (3, 90, 90, 180)
    assert valid.all()
    rng = np.random.default_rng(0)
    idx = tuple(rng.integers(0, n, 5000) for n in (3, 90, 90, 180))
    expected = (stored * SCALE[:, None, None, None])[idx].astype(np.float32)
    np.testing.assert_array_equal(values[idx], expected)


def test_merl_bin_lookup_matches_merls_reader(handmade):
    path, stored = handmade
    values, valid = native.read_merl(path)
    wi, wo = random_directions(np.random.default_rng(1), 20000)
    rgb, ok = native.lookup_table(values, valid, wi, wo, trilinear=False)
    ref = merl_reference_lookup(stored, wi, wo)
    assert ok.all()
    # Bin boundaries: the two computations may differ on which side an angle within 1e-9 of a boundary falls.
    close = np.isclose(rgb, ref.astype(np.float32), rtol=1e-6).all(1)
    assert close.mean() > 0.999, close.mean()


def test_export_is_bit_exact_and_float32_tables_round_trip(handmade, tmp_path):
    path, _ = handmade
    db = brdfmix.open_database(path)
    out = tmp_path / "copy.binary"
    db.export(db.names[0], out)
    assert out.read_bytes() == path.read_bytes()
    values, valid = native.read_merl(path)
    native.write_merl(tmp_path / "a.binary", values, valid)
    v2, m2 = native.read_merl(tmp_path / "a.binary")
    np.testing.assert_array_equal(v2, values)
    native.write_merl(tmp_path / "b.binary", v2, m2)
    assert (tmp_path / "a.binary").read_bytes() == (tmp_path / "b.binary").read_bytes()
    # and the written file is exactly what an independent writer makes of the same float32 values
    write_numpy_merl(tmp_path / "c.binary", values.astype(np.float64) / SCALE[:, None, None, None])
    np.testing.assert_array_equal(read_numpy_merl(tmp_path / "a.binary"), read_numpy_merl(tmp_path / "c.binary"))


def test_export_refuses_to_overwrite_without_force(handmade, tmp_path):
    path, _ = handmade
    db = brdfmix.open_database(path)
    target = tmp_path / "keep.binary"
    target.write_bytes(b"user data")
    with pytest.raises(brdfmix.InvalidArgument, match="exists"):
        db.export(db.names[0], target)
    assert target.read_bytes() == b"user data"


def test_negative_and_nonfinite_samples_are_masked(tmp_path):
    stored = np.full((3, 90, 90, 180), 1500.0)
    stored[0, 1, 2, 3] = -1.0
    stored[1, 4, 5, 6] = np.nan
    stored[2, 7, 8, 9] = np.inf
    path = tmp_path / "holes.binary"
    write_numpy_merl(path, stored)
    values, valid = native.read_merl(path)
    assert valid.sum() == valid.size - 3
    for t in [(1, 2, 3), (4, 5, 6), (7, 8, 9)]:
        assert not valid[t] and (values[(slice(None),) + t] == 0).all()
    assert np.isfinite(values).all()


@pytest.mark.parametrize("size", [0, 5, 12, 1000, 34992011])
def test_truncated_files_name_the_file(tmp_path, handmade, size):
    path, _ = handmade
    bad = tmp_path / "cut.binary"
    bad.write_bytes(path.read_bytes()[:size])
    with pytest.raises(brdfmix.FormatError, match="cut.binary"):
        brdfmix.open_database(bad)


@pytest.mark.parametrize("dims", [(90, 90, 360), (2**30, 2**30, 4), (-1, 90, 180), (180, 90, 90)])
def test_wrong_header_dims_are_refused(tmp_path, dims):
    bad = tmp_path / "dims.binary"
    with open(bad, "wb") as f:
        np.array(dims, dtype="<i4").tofile(f)
        np.zeros(16).tofile(f)
    with pytest.raises(brdfmix.FormatError, match="header dimensions"):
        brdfmix.open_database(bad)


def test_size_not_matching_header(tmp_path, handmade):
    path, _ = handmade
    bad = tmp_path / "long.binary"
    bad.write_bytes(path.read_bytes() + b"\0" * 8)
    with pytest.raises(brdfmix.FormatError, match="trailing"):
        brdfmix.open_database(bad)


def test_write_to_unwritable_place_leaves_nothing(tmp_path, handmade):
    path, _ = handmade
    values, valid = native.read_merl(path)
    with pytest.raises(brdfmix.BrdfmixIOError):
        native.write_merl(tmp_path / "missing-dir" / "x.binary", values, valid)
    assert not (tmp_path / "missing-dir").exists()
    with pytest.raises(brdfmix.InvalidArgument, match="shape"):
        native.write_merl(tmp_path / "y.binary", values[:2], valid)
    assert sorted(os.listdir(tmp_path)) == ["handmade.binary"]
