"""Instant creation beyond point location (tests of the LP itself: test_delaunay_lp.py): caches that outlive a
process (fit samples and computed tables on disk), builtin:N, and the bounded cluster sweep."""

import json
import subprocess
import sys

import numpy as np
import pytest

import brdfmix
from brdfmix.core import live
from brdfmix.core.atlas import Atlas
from brdfmix.core.native import native

NAMES = ["gold-satin", "red-rubber", "blue-plastic-glossy", "white-marble-polished"]


@pytest.fixture(scope="module")
def builtin_atlas(tmp_path_factory):
    db = brdfmix.open_database("builtin", cache_dir=tmp_path_factory.mktemp("slices"))
    return Atlas(method="mds", auto=False, n_components=5, n_neighbors=10, n_clusters=8).fit(db)


# --- fit samples on disk -------------------------------------------------------------------------
def test_fit_samples_are_stored_and_read_back_by_another_cache(builtin_atlas, tmp_path):
    first = live.SampleCache(disk=tmp_path)
    a = first.get(builtin_atlas, NAMES[0], 16)
    assert first.disk_hits == 0 and first.is_stored(builtin_atlas, NAMES[0], 16)
    second = live.SampleCache(disk=tmp_path)  # a new process / a reopened .blend
    assert second.is_stored(builtin_atlas, NAMES[0], 16) and not second.is_stored(builtin_atlas, NAMES[1], 16)
    b = second.get(builtin_atlas, NAMES[0], 16)
    assert second.disk_hits == 1
    # Independent of both caches: the samples of the material's table, made directly.
    want = native.make_fit_samples(*builtin_atlas._database.table(NAMES[0], cache=False), n_bins=16)
    for got in (a, b):
        np.testing.assert_array_equal(got.values, want.values)
        np.testing.assert_array_equal(got.valid, want.valid)
        np.testing.assert_array_equal(got.wi, want.wi)


def test_a_damaged_sample_file_is_recomputed(builtin_atlas, tmp_path):
    cache = live.SampleCache(disk=tmp_path)
    good = cache.get(builtin_atlas, NAMES[1], 16)
    for f in (tmp_path / "fit_samples").glob("*.rgb.npy"):
        np.save(f, np.full((3, 3), np.nan, dtype=np.float32))  # wrong shape and not finite
    again = live.SampleCache(disk=tmp_path).get(builtin_atlas, NAMES[1], 16)
    np.testing.assert_array_equal(again.values, good.values)


def test_precompute_samples_in_parallel_with_progress_and_stops_when_cancelled(builtin_atlas, tmp_path):
    cache = live.SampleCache(disk=tmp_path)
    seen = []
    n = cache.precompute(builtin_atlas, names=NAMES, n_bins=16, workers=2, progress=lambda f, s: seen.append(f))
    assert n == len(NAMES) and seen[-1] == 1.0 and sorted(seen) == seen
    assert all(live.SampleCache(disk=tmp_path).is_stored(builtin_atlas, name, 16) for name in NAMES)
    assert cache.precompute(builtin_atlas, names=NAMES, n_bins=16) == 0  # all stored: nothing to do
    other = live.SampleCache(disk=tmp_path / "other")
    assert other.precompute(builtin_atlas, names=NAMES, n_bins=16, cancelled=lambda: True) == 0
    assert not any(other.is_stored(builtin_atlas, name, 16) for name in NAMES)


def test_computed_tables_are_cached_on_disk(merl_nbrdf_dir, tmp_path):
    db = brdfmix.open_database(str(merl_nbrdf_dir), cache_dir=tmp_path)
    name = db.names[3]
    first = db.table(name)
    assert len(list((tmp_path / "tables").glob("*.rgb.npy"))) == 1
    again = brdfmix.open_database(str(merl_nbrdf_dir), cache_dir=tmp_path).table(name)
    direct = db.material(name).table()  # the network evaluated again, no cache
    for got in (first, again):
        np.testing.assert_array_equal(got[0], direct[0])
        np.testing.assert_array_equal(got[1], direct[1])
    assert again[0].flags.writeable
    db.table(db.names[4], cache=False)
    assert len(list((tmp_path / "tables").glob("*.rgb.npy"))) == 1


# --- builtin:N -----------------------------------------------------------------------------------
def test_builtin_n_is_deterministic_prefix_stable_and_physical(tmp_path):
    db = brdfmix.open_database("builtin:45", cache_dir=tmp_path)
    assert len(db) == 45 and db.kind == "builtin" and len(set(db.names)) == 45
    assert brdfmix.open_database("builtin:20", cache_dir=tmp_path).names == db.names[:20]
    families = ("metal", "paint", "plastic", "phenolic", "fabric", "rubber", "wood", "stone")
    assert all(any(f in n for f in families) for n in db.names)
    for name in db.names[:9]:  # one of each family
        values, valid = db.table(name, cache=False)
        ok = valid.astype(bool)
        assert ok.mean() > 0.5 and np.isfinite(values[:, ok]).all() and values[:, ok].min() >= 0.0
    with pytest.raises(brdfmix.InvalidArgument, match="builtin:N"):
        brdfmix.open_database("builtin:many")
    with pytest.raises(brdfmix.InvalidArgument, match="1 <= N"):
        brdfmix.open_database("builtin:0")


def test_cli_lists_builtin_1000():
    out = subprocess.run(
        [sys.executable, "-m", "brdfmix", "list", "builtin:1000", "--json"], capture_output=True, text=True, check=True
    ).stdout
    data = json.loads(out)
    assert data["count"] == 1000 and data["kind"] == "builtin"


# --- bounded cluster sweep -------------------------------------------------------------------------
def test_sweep_bound_keeps_the_thesis_sizes_whole():
    assert native.cluster_sweep_k_max(100) == 99  # MERL-100: every k, as the thesis swept
    assert native.cluster_sweep_k_max(101) == 100
    assert native.cluster_sweep_k_max(1000) == 100
    assert native.cluster_sweep_k_max(10000) == 200


def test_bounded_sweep_is_the_prefix_of_the_full_sweep():
    rng = np.random.default_rng(3)
    centres = rng.standard_normal((9, 6)) * 4
    Z = np.ascontiguousarray(centres[rng.integers(0, 9, 140)] + rng.standard_normal((140, 6)))
    bounded = native.cluster_sweep(Z)
    full = native.cluster_sweep(Z, k_max=139)
    assert list(bounded["k"]) == list(range(2, 101)) and list(full["k"]) == list(range(2, 140))
    assert bounded["silhouette_sample_size"] == 0
    for key in ("kmeans_silhouette", "kmedoids_silhouette", "kmeans_labels", "kmedoids_labels"):
        np.testing.assert_array_equal(np.asarray(bounded[key]), np.asarray(full[key])[:99])
    from sklearn.metrics import silhouette_score

    k = bounded["n_clusters"]
    assert bounded["silhouette"] == pytest.approx(silhouette_score(Z, bounded["labels"]), abs=1e-12)
    assert 7 <= k <= 100
