"""The sheen (Ashikhmin velvet) lobe of the closure model from Python: the native evaluation against
an independent numpy velvet (Cycles' bsdf_ashikhmin_velvet.h formulas) on top of test_fit's GGX
oracle, the fit on a retro-reflective MERL material, and the LUT round trip that carries the lobe to
Blender."""

import json

import numpy as np
import pytest

from brdfmix import _native
from conftest import nbrdf_table
from test_fit import _random_pairs, numpy_model


def numpy_velvet(sigma, wi, wo):
    """Velvet f (1/sr) at unit directions (n, 3), written from Ashikhmin's inverted Gaussian in angles."""
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    th = np.arccos(np.clip(h[:, 2], -1, 1))
    td = np.arccos(np.clip(np.sum(wi * h, axis=1), -1, 1))
    s2 = max(sigma, 0.01) ** 2
    D = np.exp(-1 / (s2 * np.tan(th) ** 2)) / (np.pi * s2 * np.sin(th) ** 4)
    k = 2 * np.cos(th) / np.cos(td)
    G = np.minimum(1, np.minimum(k * wi[:, 2], k * wo[:, 2]))
    return D * G / (4 * wi[:, 2] * wo[:, 2])


@pytest.fixture(scope="module")
def nylon_samples():
    v, m = nbrdf_table("nylon")
    return _native.make_fit_samples(v, m)


def test_sheen_model_matches_numpy_ggx_plus_velvet(nylon_samples):
    r = _native.fit_lobes_from_samples(nylon_samples, n_lobes=2, sheen=True, sheen_sigma=0.4)
    assert r["sheen_sigma"] == 0.4 and r["sheen"].shape == (32, 3)
    assert r["sheen"].max() > 0  # nylon uses the lobe
    wi, wo = _random_pairs(2000, 9)
    centres = (np.arange(32) + 0.5) / 32
    sheen = np.stack([np.interp(wo[:, 2], centres, r["sheen"][:, c]) for c in range(3)], axis=1)
    expected = numpy_model(r, wi, wo) + sheen * numpy_velvet(0.4, wi, wo)[:, None]
    np.testing.assert_allclose(_native.evaluate_lobes(r, wi, wo), expected, rtol=1e-8, atol=1e-12)


def test_sheen_fit_improves_nylon_and_keeps_energy(nylon_samples):
    ggx = _native.fit_lobes_from_samples(nylon_samples, n_lobes=3)
    sheen = _native.fit_lobes_from_samples(nylon_samples, n_lobes=3, sheen=True)
    assert 0.05 <= sheen["sheen_sigma"] <= 1.0
    assert sheen["objective"] < ggx["objective"]
    assert np.all(sheen["model_albedo"] <= np.maximum(1.0, sheen["measured_albedo"]) + 1e-9)
    # The live refit keeps both the alphas and the sigma it is given.
    live = _native.fit_lobes_from_samples(
        nylon_samples,
        n_lobes=3,
        sheen=True,
        sheen_sigma=sheen["sheen_sigma"],
        initial_alphas=list(sheen["alphas"]),
        max_evaluations=0,
    )
    np.testing.assert_array_equal(live["alphas"], sheen["alphas"])
    assert live["sheen_sigma"] == sheen["sheen_sigma"]


def test_sheen_lut_round_trip(tmp_path, nylon_samples):
    r = _native.fit_lobes_from_samples(nylon_samples, n_lobes=3, sheen=True, sheen_sigma=0.3)
    exr, side = str(tmp_path / "n.exr"), str(tmp_path / "n.json")
    _native.bake_lut(r, exr, side, "")
    with open(side) as f:
        meta = json.load(f)
    assert meta["sheen_sigma"] == 0.3
    assert meta["layout"]["terms"][-1] == "sheen" and meta["layout"]["height"] == 5 * meta["layout"]["rows_per_term"]
    back = _native.read_lut(exr, side)
    assert back["sheen_sigma"] == 0.3
    np.testing.assert_allclose(back["sheen"], r["sheen"], rtol=1e-6)
    np.testing.assert_allclose(back["lobes"], r["lobes"], rtol=1e-6)
    # A sidecar whose sigma is out of range is a format error, not a clamp.
    meta["sheen_sigma"] = 3.0
    with open(side, "w") as f:
        json.dump(meta, f)
    with pytest.raises(_native.FormatError, match="sheen_sigma"):
        _native.read_lut(exr, side)
    with pytest.raises(_native.InvalidArgument, match="sheen_sigma"):
        _native.fit_lobes_from_samples(nylon_samples, n_lobes=1, sheen=True, sheen_sigma=1.5)
