"""Neural-BRDF networks in the native core (nbrdf.h) against the independent h5py + numpy decoder
of conftest.py, on all 108 published networks (100 MERL + 8 Nielsen)."""

import json
import shutil

import numpy as np
import pytest

from brdfmix import _native
from conftest import SHARED_DATA, load_nbrdf_weights, merl_bin_angles, nbrdf_forward

EPS32 = float(np.finfo(np.float32).eps)
N_RANDOM = 10_000


def _all_networks():
    paths = sorted((SHARED_DATA / "merl_nbrdf").glob("*.h5")) + sorted((SHARED_DATA / "nielsen_nbrdf").glob("*.h5"))
    return [pytest.param(p, id=f"{p.parent.name}/{p.stem}") for p in paths]


NETWORKS = _all_networks()


def test_all_published_networks_are_present():
    # 100 MERL + 8 Nielsen; a missing file fails here rather than shrinking the parametrised tests.
    assert len(NETWORKS) == 108


def float32_tolerance(weights, theta_h, theta_d, phi_d, ref):
    """Allowed |ours - numpy| per value: rel 1e-5 plus the float32 rounding of the pass.

    The last pre-activation x is a sum of terms whose magnitudes add up to at most A = the same
    pass on |input|, |kernel|, |bias| (no ReLU). In float32 its rounding error is a small multiple
    of eps32 * A (the usual dot-product bound), and y = exp(x) - 1 turns an error dx into
    (1 + y) dx. Where x is a cancellation of large terms (A ~ 10..300, y ~ 0) this dominates any
    relative tolerance: at y = 1e-3 a pure rel 1e-5 would ask for 1e-8, below float32 resolution of
    the sum. Measured |error| / (eps32 (1 + y) A) stays below 1.5 over all 108 networks; 8 gives
    margin while still failing a wrong bin or angle (which moves values by percents).
    """
    th, td, pd = np.broadcast_arrays(theta_h, theta_d, phi_d)
    a = np.abs(
        np.stack(
            [np.sin(th), np.zeros_like(th), np.cos(th), np.sin(td) * np.cos(pd), np.sin(td) * np.sin(pd), np.cos(td)],
            axis=-1,
        )
    )
    for kernel, bias in weights:
        a = a @ np.abs(kernel) + np.abs(bias)
    return 1e-5 * np.abs(ref) + 8.0 * EPS32 * (1.0 + np.abs(ref)) * a


def _assert_close(ours, ref, tol, what):
    err = np.abs(ours.astype(np.float64) - ref)
    bad = err > tol
    assert not bad.any(), (
        f"{what}: {bad.sum()} values off, worst |err| {err.max():.3g} "
        f"(tolerance there {tol.reshape(-1)[np.argmax(err)]:.3g})"
    )


@pytest.mark.parametrize("h5", NETWORKS)
def test_weights_decode_bit_for_bit_as_h5py_reads_them(h5):
    # brdfmix's own HDF5 reader (nbrdf_hdf5.h) against h5py / libhdf5: same shapes, same float32 bits.
    import h5py

    ours = _native.nbrdf_weights(str(h5))
    with h5py.File(h5, "r") as f:
        ref = [f[f"dense_{i}/dense_{i}/{w}:0"][()] for i in (1, 2, 3) for w in ("kernel", "bias")]
    assert len(ours) == 6
    for a, b in zip(ours, ref):
        assert b.dtype == np.dtype("<f4") and a.dtype == np.float32
        assert a.shape == b.shape
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.mark.parametrize("h5", NETWORKS)
def test_table_matches_numpy_at_random_bins_and_evaluate_at_random_angles(h5):
    weights = load_nbrdf_weights(h5)
    values, valid = _native.nbrdf_table(str(h5))
    assert values.shape == (3, 90, 90, 180) and values.dtype == np.float32
    assert valid.shape == (90, 90, 180) and valid.dtype == np.uint8
    assert valid.all()
    assert (values >= 0).all()  # a BRDF value cannot be negative

    rng = np.random.default_rng(20211)
    i, j, k = rng.integers(0, 90, N_RANDOM), rng.integers(0, 90, N_RANDOM), rng.integers(0, 180, N_RANDOM)
    th, td, pd = merl_bin_angles()
    ref = np.maximum(nbrdf_forward(weights, th[i], td[j], pd[k]), 0.0)  # (N, 3)
    tol = float32_tolerance(weights, th[i], td[j], pd[k], ref)
    _assert_close(values[:, i, j, k].T, ref, tol, f"{h5.stem} table")

    # Continuous angles, phi_d over a full turn (evaluated as given, not folded).
    ct, cd, cp = (
        rng.uniform(0, np.pi / 2, N_RANDOM),
        rng.uniform(0, np.pi / 2, N_RANDOM),
        rng.uniform(0, 2 * np.pi, N_RANDOM),
    )
    rgb = _native.nbrdf_evaluate(str(h5), ct, cd, cp)
    assert rgb.shape == (N_RANDOM, 3) and rgb.dtype == np.float32
    ref = np.maximum(nbrdf_forward(weights, ct, cd, cp), 0.0)
    _assert_close(rgb, ref, float32_tolerance(weights, ct, cd, cp, ref), f"{h5.stem} evaluate")


def assert_whole_table_equals_numpy(h5, what):
    """nbrdf_table(h5) equals the numpy decoder in every bin, and its clamped count is that of the samples whose
    numpy output is clearly negative (none clearly positive); -> (weights, clamped count)."""
    weights = load_nbrdf_weights(h5)
    values, valid, clamped = _native.nbrdf_table(str(h5), return_clamped=True)
    th, td, pd = merl_bin_angles()
    TH, TD, PD = th[:, None, None], td[None, :, None], pd[None, None, :]
    raw = nbrdf_forward(weights, TH, TD, PD)  # (90, 90, 180, 3)
    ref = np.maximum(raw, 0.0)
    _assert_close(np.moveaxis(values, 0, -1), ref, float32_tolerance(weights, TH, TD, PD, ref), what)
    assert valid.all()
    low = raw.min(axis=-1)
    assert (low < -1e-6).sum() <= clamped <= (low < 1e-6).sum()
    return weights, clamped


def test_whole_table_of_one_material_equals_numpy_everywhere(merl_nbrdf_dir):
    _, clamped = assert_whole_table_equals_numpy(merl_nbrdf_dir / "alum-bronze.h5", "alum-bronze full table")
    assert clamped > 1000


@pytest.mark.parametrize("stem", ["beige-fabric", "black-obsidian", "alumina-oxide"])
def test_negative_outputs_are_clamped_not_dropped(merl_nbrdf_dir, stem):
    # Networks that go well below zero: beige-fabric to -0.89 at grazing theta_d, black-obsidian in
    # 28% of its bins, alumina-oxide in 5%. Those samples stay valid, with value exactly 0.
    h5 = merl_nbrdf_dir / f"{stem}.h5"
    values, valid, clamped = _native.nbrdf_table(str(h5), return_clamped=True)
    th, td, pd = merl_bin_angles()
    raw = nbrdf_forward(load_nbrdf_weights(h5), th[:, None, None], td[None, :, None], pd[None, None, :])
    assert valid.all()
    ours = np.moveaxis(values, 0, -1)
    assert (ours[raw < -1e-6] == 0).all()
    assert (ours[raw > 1e-6] > 0).all()
    low = raw.min(axis=-1)
    assert (low < -1e-6).sum() <= clamped <= (low < 1e-6).sum()
    assert clamped > 0.04 * low.size


def test_evaluate_rejects_mismatched_lengths(merl_nbrdf_dir):
    with pytest.raises(_native.InvalidArgument, match="same length"):
        _native.nbrdf_evaluate(str(merl_nbrdf_dir / "alum-bronze.h5"), np.zeros(3), np.zeros(2), np.zeros(3))


# ---- bad files made with h5py (cases the byte-patching C++ tests cannot build) ----


def _copy_pair(tmp_path, merl_nbrdf_dir, stem="m"):
    h5 = tmp_path / f"{stem}.h5"
    shutil.copyfile(merl_nbrdf_dir / "alum-bronze.h5", h5)
    shutil.copyfile(merl_nbrdf_dir / "alum-bronze.json", tmp_path / f"{stem}.json")
    return h5


def _replace(key, data=None):
    """An h5py edit that deletes dataset `key` and, unless `data` is None, writes `data` in its place."""

    def edit(f):
        del f[key]
        if data is not None:
            f[key] = data

    return edit


def _make_infinite(f):
    f["dense_1/dense_1/kernel:0"][2, 5] = np.inf


def _table(h5):
    return _native.nbrdf_table(str(h5))


def _evaluate(h5):
    return _native.nbrdf_evaluate(str(h5), [0.1], [0.1], [0.1])


@pytest.mark.parametrize(
    "edit, read, pattern",
    [
        pytest.param(
            _replace("dense_2/dense_2/bias:0", np.zeros(20, np.float32)),
            _table,
            r"m\.h5.*dense_2.*bias \(21,\).*\(20,\)",
            id="bias-of-wrong-length",
        ),
        pytest.param(
            _replace("dense_3/dense_3/bias:0"),
            _evaluate,
            r"m\.h5.*no dataset 'dense_3/dense_3/bias:0'",
            id="deleted-bias-is-a-missing-dataset",
        ),
        pytest.param(_make_infinite, _table, r"m\.h5.*non-finite weight", id="infinite-weight"),
        pytest.param(
            _replace("dense_3/dense_3/bias:0", np.zeros(3, np.int32)),
            _table,
            "not floating point",
            id="integer-dataset",
        ),
    ],
)
def test_damaged_weights_are_a_format_error(edit, read, pattern, tmp_path, merl_nbrdf_dir):
    import h5py

    h5 = _copy_pair(tmp_path, merl_nbrdf_dir)
    with h5py.File(h5, "r+") as f:
        edit(f)
    with pytest.raises(_native.FormatError, match=pattern):
        read(h5)


@pytest.mark.parametrize("libver", [None, "earliest"])
def test_weights_rewritten_by_h5py_load_with_the_same_values(tmp_path, merl_nbrdf_dir, libver):
    # What h5py writes by default (libver "earliest": the structures of the published files) is read.
    import h5py

    h5 = _copy_pair(tmp_path, merl_nbrdf_dir)
    with h5py.File(merl_nbrdf_dir / "alum-bronze.h5", "r") as f:
        ref = {k: f[k][()] for k in [f"dense_{i}/dense_{i}/{w}:0" for i in (1, 2, 3) for w in ("kernel", "bias")]}
    with h5py.File(h5, "w", **({"libver": libver} if libver else {})) as f:
        for k, v in ref.items():
            f.create_dataset(k, data=v)
    for a, b in zip(_native.nbrdf_weights(str(h5)), ref.values()):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("libver", ["v108", "latest"])
def test_weights_written_in_a_newer_hdf5_format_are_refused_by_name(tmp_path, merl_nbrdf_dir, libver):
    import h5py

    h5 = _copy_pair(tmp_path, merl_nbrdf_dir)
    with h5py.File(h5, "w", libver=libver) as f:
        f.create_dataset("dense_1/dense_1/kernel:0", data=np.zeros((6, 21), np.float32))
    with pytest.raises(_native.FormatError, match=r"m\.h5.*HDF5 superblock version [23]; brdfmix reads"):
        _native.nbrdf_table(str(h5))


def test_json_that_is_not_sequential_is_a_format_error(tmp_path, merl_nbrdf_dir):
    h5 = _copy_pair(tmp_path, merl_nbrdf_dir)
    arch = json.loads((tmp_path / "m.json").read_text())
    arch["class_name"] = "Model"
    (tmp_path / "m.json").write_text(json.dumps(arch))
    with pytest.raises(_native.FormatError, match=r"m\.json.*Sequential"):
        _native.nbrdf_table(str(h5))


def test_missing_json_is_an_io_error_naming_it(tmp_path, merl_nbrdf_dir):
    h5 = _copy_pair(tmp_path, merl_nbrdf_dir)
    (tmp_path / "m.json").unlink()
    with pytest.raises(_native.BrdfmixIOError, match=r"m\.json"):
        _native.nbrdf_table(str(h5))


def test_path_with_spaces_and_non_ascii_characters(tmp_path, merl_nbrdf_dir):
    folder = tmp_path / "déjà vu ünïcode"
    folder.mkdir()
    h5 = _copy_pair(folder, merl_nbrdf_dir, stem="ålum brönze")
    theta = np.linspace(0, np.pi / 2, 7)
    ours = _native.nbrdf_evaluate(str(h5), theta, theta[::-1], theta)
    ref = _native.nbrdf_evaluate(str(merl_nbrdf_dir / "alum-bronze.h5"), theta, theta[::-1], theta)
    np.testing.assert_array_equal(ours, ref)
