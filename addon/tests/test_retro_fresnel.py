"""The retro (Oren-Nayar) and Fresnel terms of the closure model from Python (measured fit options, off
by default): the native evaluation against an independent numpy formula on top of test_fit's GGX oracle
(Fujii's Oren-Nayar in angles; the Fresnel equations in their s/p-polarised form), the fit on a MERL
material, the model dict round trip, and the LUT's refusal of the retro term (no node-group layout)."""

import numpy as np
import pytest

from brdfmix import _native
from conftest import nbrdf_table
from test_fit import _random_pairs, numpy_model


def numpy_oren_nayar_1(wi, wo):
    """Fujii's Oren-Nayar, roughness 1, written in angles: A + B s / t."""
    a = 1 / (np.pi + (np.pi / 2 - 2 / 3))
    ti, to = np.arccos(wi[:, 2]), np.arccos(wo[:, 2])
    dphi = np.arctan2(wi[:, 1], wi[:, 0]) - np.arctan2(wo[:, 1], wo[:, 0])
    s = np.sin(ti) * np.sin(to) * np.cos(dphi)
    return a + a * s / np.where(s > 0, np.maximum(wi[:, 2], wo[:, 2]), 1.0)


def numpy_fresnel_weight(cos_d, eta):
    """(F - F0) / (1 - F0) with F the unpolarised dielectric reflectance from the s/p amplitudes."""

    def f(c):
        ct = np.sqrt(1 - (1 - c * c) / eta**2)
        rs = (c - eta * ct) / (c + eta * ct)
        rp = (eta * c - ct) / (eta * c + ct)
        return 0.5 * (rs * rs + rp * rp)

    f0 = f(np.ones(1))
    return (f(cos_d) - f0) / (1 - f0)


@pytest.fixture(scope="module")
def samples():
    v, m = nbrdf_table("gold-metallic-paint")
    return _native.make_fit_samples(v, m)


def test_terms_match_numpy_oracle(samples):
    r = _native.fit_lobes_from_samples(samples, n_lobes=2, retro=True, fresnel_ior=1.5)
    assert r["retro"].shape == (32, 3) and r["fresnel"].shape == (2, 32, 3) and r["fresnel_ior"] == 1.5
    assert r["fresnel"].max() > 0  # the paint uses the Fresnel terms
    wi, wo = _random_pairs(2000, 4)
    centres = (np.arange(32) + 0.5) / 32

    def at(table):
        return np.stack([np.interp(wo[:, 2], centres, table[:, c]) for c in range(3)], axis=1)

    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    s = numpy_fresnel_weight(np.sum(wi * h, axis=1), 1.5)
    base = {k: r[k] for k in ("alphas", "diffuse", "lobes", "smith_g")}
    expected = numpy_model(base, wi, wo) + at(r["retro"]) * numpy_oren_nayar_1(wi, wo)[:, None]
    for k in range(2):
        lobe_only = dict(base, diffuse=np.zeros_like(r["diffuse"]), lobes=np.zeros_like(r["lobes"]))
        lobe_only["lobes"][k] = r["fresnel"][k]
        expected += numpy_model(lobe_only, wi, wo) * s[:, None]
    np.testing.assert_allclose(_native.evaluate_lobes(r, wi, wo), expected, rtol=1e-8, atol=1e-12)


def test_fresnel_fit_lowers_the_objective_keeps_energy_and_the_live_refit_keeps_alphas(samples):
    ggx = _native.fit_lobes_from_samples(samples, n_lobes=3)
    fres = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5)
    assert fres["objective"] < 0.9 * ggx["objective"]
    assert np.all(fres["model_albedo"] <= np.maximum(1.0, fres["measured_albedo"]) + 1e-9)
    live = _native.fit_lobes_from_samples(
        samples, n_lobes=3, fresnel_ior=1.5, initial_alphas=list(fres["alphas"]), max_evaluations=0
    )
    np.testing.assert_array_equal(live["alphas"], fres["alphas"])
    assert "retro" not in ggx and "fresnel" not in ggx  # default off: the dict is the GGX-only one


def test_bad_options_and_the_lut_refusal(samples, tmp_path):
    with pytest.raises(_native.InvalidArgument, match="fresnel_ior"):
        _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_ior=0.5)
    r = _native.fit_lobes_from_samples(samples, n_lobes=1, retro=True)
    with pytest.raises(_native.InvalidArgument, match="retro term"):
        _native.bake_lut(r, str(tmp_path / "a.exr"), str(tmp_path / "a.json"), "")
    assert not (tmp_path / "a.exr").exists()
    bad = dict(r, retro=np.zeros((31, 3)))
    with pytest.raises(_native.InvalidArgument, match="retro"):
        _native.evaluate_lobes(bad, *_random_pairs(4, 1))


def test_fresnel_max_bounds_the_fitted_colours(samples):
    free = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5, match_albedo=False)
    bounded = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5, fresnel_max=1.0, match_albedo=False)
    assert free["fresnel"].max() > 1.0  # the bound is active on this paint
    assert bounded["fresnel"].max() <= 1.0 + 1e-12
    with pytest.raises(_native.InvalidArgument, match="fresnel_max"):
        _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_ior=1.5, fresnel_max=-1.0)
