"""Databases over the three sources, image slices and their on-disk cache."""

import os
import shutil

import numpy as np
import pytest

import brdfmix
from brdfmix.core.native import native
from conftest import load_nbrdf_weights, merl_bin_angles, nbrdf_forward


def tabulate_numpy(h5):
    th, td, pd = merl_bin_angles()
    v = np.maximum(nbrdf_forward(load_nbrdf_weights(h5), th[:, None, None], td[None, :, None], pd[None, None, :]), 0)
    return np.ascontiguousarray(np.moveaxis(v, -1, 0)).astype(np.float32)


@pytest.fixture(scope="session")
def merl_folder(tmp_path_factory, merl_nbrdf_dir):
    """A MERL folder: chrome, blue-acrylic (tabulated independently with numpy) and a Lambertian."""
    d = tmp_path_factory.mktemp("merl folder é")  # spaces and non-ASCII in the path
    ones = np.ones((90, 90, 180), np.uint8)
    for name in ("chrome", "blue-acrylic"):
        native.write_merl(d / f"{name}.binary", tabulate_numpy(merl_nbrdf_dir / f"{name}.h5"), ones)
    lambert = np.empty((3, 90, 90, 180), np.float32)
    lambert[:] = np.array([0.5, 0.3, 0.1], np.float32)[:, None, None, None] / np.float32(np.pi)
    native.write_merl(d / "lambert-test.binary", lambert, ones)
    return d


def test_folder_lists_sorted_names_and_tables(merl_folder):
    db = brdfmix.open_database(merl_folder)
    assert db.kind == "merl" and db.names == ("blue-acrylic", "chrome", "lambert-test")
    values, valid = db.table("lambert-test")
    assert values.shape == (3, 90, 90, 180) and valid.all()
    np.testing.assert_allclose(values[:, 5, 5, 5], np.array([0.5, 0.3, 0.1]) / np.pi, rtol=1e-6)


@pytest.mark.parametrize("resolution", ["native", 64, "uniform 128"])
def test_specular_maximum_is_in_the_theta_h_zero_column(merl_folder, resolution, tmp_path):
    db = brdfmix.open_database(merl_folder, cache_dir=tmp_path)
    base = db.slices(resolution)
    for name in ("chrome", "blue-acrylic"):
        img = base.image(db.names.index(name)).sum(axis=2)  # rows theta_d, cols theta_h
        row, col = np.unravel_index(np.argmax(img), img.shape)
        assert col == 0, (name, row, col)


def test_lambertian_slice_is_constant(merl_folder, tmp_path):
    db = brdfmix.open_database(merl_folder, cache_dir=tmp_path)
    for res in ("native", 32):
        img = db.slices(res).image(db.names.index("lambert-test"))
        np.testing.assert_allclose(
            img, np.broadcast_to(np.array([0.5, 0.3, 0.1], np.float32) / np.pi, img.shape), rtol=1e-6
        )


def test_native_slice_is_the_phi_d_90_plane_of_the_table(merl_folder, tmp_path):
    db = brdfmix.open_database(merl_folder, cache_dir=tmp_path)
    values, _ = db.table("chrome")
    expected = np.moveaxis(values[:, :, :, 90], 0, -1).transpose(1, 0, 2)  # (theta_d, theta_h, 3)
    np.testing.assert_array_equal(db.slices("native").image(db.names.index("chrome")), expected)


def test_uniform_slice_interpolates_the_table(merl_folder, tmp_path):
    """Independent bilinear interpolation in MERL bin coordinates (theta_h through the sqrt warp)."""
    db = brdfmix.open_database(merl_folder, cache_dir=tmp_path)
    n = 48
    img = db.slices(n).image(db.names.index("blue-acrylic"))
    plane = np.moveaxis(db.table("blue-acrylic")[0][:, :, :, 90], 0, -1).transpose(1, 0, 2)
    ang = np.linspace(0, np.pi / 2, n)
    x = np.minimum(np.sqrt(ang / (np.pi / 2)) * 90, 89)
    y = np.minimum(ang / (np.pi / 2) * 90, 89)
    x0, y0 = np.minimum(x.astype(int), 88), np.minimum(y.astype(int), 88)
    fx, fy = (x - x0)[None, :, None], (y - y0)[:, None, None]
    p = lambda yy, xx: plane[yy][:, xx]  # noqa: E731
    ref = (
        p(y0, x0) * (1 - fx) * (1 - fy)
        + p(y0, x0 + 1) * fx * (1 - fy)
        + p(y0 + 1, x0) * (1 - fx) * fy
        + p(y0 + 1, x0 + 1) * fx * fy
    )
    np.testing.assert_allclose(img, ref, rtol=2e-5, atol=1e-7)


def test_slice_cache_is_used_and_invalidated_when_a_file_changes(merl_folder, tmp_path):
    folder = tmp_path / "db"
    shutil.copytree(merl_folder, folder)
    cache = tmp_path / "cache"
    first = brdfmix.open_database(folder, cache_dir=cache).slices("native")
    assert len(list((cache / "slices").glob("*.rgb.npy"))) == 3
    again = brdfmix.open_database(folder, cache_dir=cache).slices("native")
    np.testing.assert_array_equal(first.X, again.X)
    assert isinstance(again.X, np.ndarray)
    # Change one material's content: its slice must change, the others come from the cache.
    values, valid = native.read_merl(folder / "lambert-test.binary")
    native.write_merl(folder / "lambert-test.binary", values * 2, valid)
    st = os.stat(folder / "lambert-test.binary")
    os.utime(folder / "lambert-test.binary", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    changed = brdfmix.open_database(folder, cache_dir=cache).slices("native")
    i = changed.names.index("lambert-test")
    np.testing.assert_allclose(changed.X[i], first.X[i] * 2, rtol=1e-6)
    np.testing.assert_array_equal(np.delete(changed.X, i, 0), np.delete(first.X, i, 0))


def test_cached_open_reads_no_table(merl_folder, tmp_path):
    """A cached open costs no table reads (the behaviour behind "milliseconds", not a wall time): with
    every file's values rewritten behind the cache's back (same size, same modification time), the
    second open still gives the first open's slices, so it read none of them."""
    folder = tmp_path / "db"
    shutil.copytree(merl_folder, folder)
    first = brdfmix.open_database(folder, cache_dir=tmp_path / "cache").slices(256)
    for path in folder.glob("*.binary"):
        st = os.stat(path)
        values, valid = native.read_merl(path)
        native.write_merl(path, values * 3, valid)
        assert os.stat(path).st_size == st.st_size
        os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))
    again = brdfmix.open_database(folder, cache_dir=tmp_path / "cache").slices(256)
    np.testing.assert_array_equal(again.X, first.X)
    reread = brdfmix.open_database(folder, cache_dir=tmp_path / "other-cache").slices(256)
    assert not np.array_equal(reread.X, first.X)  # the files did change: a read would have seen it


def test_identity_hash_depends_on_content_not_location(merl_folder, tmp_path):
    other = tmp_path / "elsewhere"
    shutil.copytree(merl_folder, other)
    a = brdfmix.open_database(merl_folder, cache_dir=tmp_path).identity()
    b = brdfmix.open_database(other, cache_dir=tmp_path).identity()
    assert a["content_hash"] == b["content_hash"] and a["path"] != b["path"]
    (other / "chrome.binary").unlink()
    assert brdfmix.open_database(other, cache_dir=tmp_path).identity()["content_hash"] != a["content_hash"]


def _hash_of_slices(folder):
    """The content hash as its definition says (names + native slices' bytes), from an uncached read."""
    import hashlib

    db = brdfmix.open_database(folder)
    base = db.slices("native", use_cache=False)
    h = hashlib.sha256("\n".join(db.names).encode("utf-8"))
    h.update(np.ascontiguousarray(base.X).tobytes())
    h.update(np.ascontiguousarray(base.valid).tobytes())
    return h.hexdigest()[:32]


def test_identity_is_cached_by_file_stamps(merl_folder, tmp_path):
    """The content hash is stored keyed by the files' stamps: a file rewritten behind the cache's back
    (same size, same mtime) is not re-read, a touched or modified file is."""
    folder = tmp_path / "db"
    shutil.copytree(merl_folder, folder)
    cache = tmp_path / "cache"
    first = brdfmix.open_database(folder, cache_dir=cache).identity()
    assert first["content_hash"] == _hash_of_slices(folder)
    assert len(list((cache / "identity").iterdir())) == 1
    path = folder / "lambert-test.binary"
    st = os.stat(path)
    values, valid = native.read_merl(path)
    native.write_merl(path, values * 3, valid)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))
    changed = _hash_of_slices(folder)
    assert changed != first["content_hash"]  # the content did change ...
    assert brdfmix.open_database(folder, cache_dir=cache).identity() == first  # ... unseen: same stamps
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # touched: a new stamp
    assert brdfmix.open_database(folder, cache_dir=cache).identity()["content_hash"] == changed
    # Touched again without a change of content: recomputed, the same hash.
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 2 * 10**9))
    assert brdfmix.open_database(folder, cache_dir=cache).identity()["content_hash"] == changed
    assert len(list((cache / "identity").iterdir())) == 3


def test_identity_cache_entry_damaged_is_recomputed(merl_folder, tmp_path):
    cache = tmp_path / "cache"
    first = brdfmix.open_database(merl_folder, cache_dir=cache).identity()
    (entry,) = (cache / "identity").iterdir()
    for garbage in ("", "not a hash", "0" * 31, "z" * 32):
        entry.write_text(garbage)
        assert brdfmix.open_database(merl_folder, cache_dir=cache).identity() == first
        assert entry.read_text() == first["content_hash"]  # and rewritten


def test_unknown_material_suggests_the_closest(merl_folder):
    db = brdfmix.open_database(merl_folder)
    with pytest.raises(brdfmix.InvalidArgument, match="did you mean 'chrome'"):
        db.material("crome")


def test_empty_folder(tmp_path):
    with pytest.raises(brdfmix.FormatError, match="has no materials"):
        brdfmix.open_database(tmp_path)


def test_folder_with_one_file_is_a_one_material_database(merl_folder, tmp_path):
    shutil.copy(merl_folder / "chrome.binary", tmp_path / "chrome.binary")
    db = brdfmix.open_database(tmp_path)
    assert db.names == ("chrome",)
    assert db.slices("native").X.shape == (1, 24300)


def test_missing_path_and_unreadable_file(tmp_path):
    with pytest.raises(brdfmix.BrdfmixIOError, match="no such database"):
        brdfmix.open_database(tmp_path / "nowhere")
    (tmp_path / "ghost.binary").symlink_to(tmp_path / "deleted-target.binary")  # unreadable: dangling link
    with pytest.raises(brdfmix.BrdfmixError, match="ghost.binary"):
        brdfmix.open_database(tmp_path)


def test_a_bad_file_in_a_folder_names_that_file(merl_folder, tmp_path):
    shutil.copy(merl_folder / "chrome.binary", tmp_path / "good.binary")
    (tmp_path / "broken.binary").write_bytes(b"\x5a\x00\x00\x00" * 3 + b"\0" * 100)
    with pytest.raises(brdfmix.FormatError, match="broken.binary"):
        brdfmix.open_database(tmp_path)


def test_non_utf8_folder_name(merl_folder, tmp_path):
    raw = os.fsencode(tmp_path) + b"/caf\xe9 \xff db"
    os.mkdir(raw)
    shutil.copy(merl_folder / "chrome.binary", os.fsdecode(raw + b"/chrome.binary"))
    db = brdfmix.open_database(os.fsdecode(raw), cache_dir=tmp_path / "c")
    assert db.names == ("chrome",)
    assert os.fsencode(db.path) == raw
    assert db.slices("native").X.shape == (1, 24300)


def test_mixed_folder_is_refused(merl_folder, merl_nbrdf_dir, tmp_path):
    shutil.copy(merl_folder / "chrome.binary", tmp_path)
    shutil.copy(merl_nbrdf_dir / "chrome.h5", tmp_path)
    shutil.copy(merl_nbrdf_dir / "chrome.json", tmp_path)
    with pytest.raises(brdfmix.FormatError, match="mixes"):
        brdfmix.open_database(tmp_path)


@pytest.mark.parametrize("bad", ["uniform 1", "uniform 9000", "bogus", -3])
def test_bad_slice_resolution(merl_folder, bad):
    with pytest.raises(brdfmix.InvalidArgument):
        brdfmix.open_database(merl_folder).slices(bad)


def test_cancel_from_progress_callback(merl_folder, tmp_path):
    db = brdfmix.open_database(merl_folder, cache_dir=tmp_path)
    with pytest.raises(brdfmix.Cancelled):
        db.slices("native", progress=lambda f, s: False)
    assert not (tmp_path / "slices").exists()  # nothing half-written
