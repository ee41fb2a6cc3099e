"""The Principled-like baseline (core/principled_fit.py) and the fit's match_albedo option, against
independent oracles: closed-form quadrature sums, a BRDF synthesised inside the model family from
formulas written here, brute-force albedo of real MERL materials."""

import math
import types

import numpy as np
import pytest

from brdfmix import _native
from brdfmix.core import principled_fit as pf
from conftest import nbrdf_table


def ggx_angles(alpha, theta_i, theta_o, cos_h):
    """Separable-Smith GGX from the formulas (Walter 2007 D, Heitz 2014 Lambda), in angles."""
    a2 = alpha * alpha
    D = a2 / (math.pi * (cos_h**2 * (a2 - 1) + 1) ** 2)
    lam = lambda t: (np.sqrt(1 + a2 * np.tan(t) ** 2) - 1) / 2  # noqa: E731
    return D / ((1 + lam(theta_i)) * (1 + lam(theta_o))) / (4 * np.cos(theta_i) * np.cos(theta_o))


def test_sample_geometry_is_the_native_sample_set_and_integrates_the_cosine():
    v = np.full((3, 90, 90, 180), 0.1, np.float32)
    s = _native.make_fit_samples(v, np.ones((90, 90, 180), np.uint8), n_bins=8)
    ci, co, ch, w = pf.sample_geometry(8)
    assert ci.size == s.n_samples
    for c in np.unique(co):
        # Lambert closed form: integral of cos_i over the hemisphere = pi.
        assert np.sum(w[co == c] * ci[co == c]) == pytest.approx(math.pi, rel=0.02)
    assert np.all((ci > 0) & (ci <= 1) & (ch > 0) & (ch <= 1))


def test_principled_fit_recovers_a_brdf_inside_its_family():
    base, f0, alpha = np.array([0.3, 0.2, 0.1]), np.array([0.04, 0.5, 0.9]), 0.08
    ci, co, ch, _ = pf.sample_geometry(32)
    s5 = (1 - co) ** 5
    spec = ggx_angles(alpha, np.arccos(ci), np.arccos(co), ch)
    values = base / math.pi + (f0 + (1 - f0) * s5[:, None]) * spec[:, None]
    samples = types.SimpleNamespace(n_bins=32, n_samples=ci.size, values=values, valid=np.ones(ci.size, np.uint8))
    start = {"base": base * 1.3, "f0": np.clip(f0 * 0.7, 0.01, 1), "alpha": alpha * 1.5}
    r = pf.fit_principled(samples, "separable", start=start)
    np.testing.assert_allclose(r["base"], base, atol=1e-4)
    np.testing.assert_allclose(r["f0"], f0, atol=1e-4)
    assert r["alpha"] == pytest.approx(alpha, rel=1e-4)
    assert r["relative_error"] < 1e-5


def test_principled_lobe_model_evaluates_the_schlick_formula():
    p = {"base": np.array([0.2, 0.3, 0.4]), "f0": np.array([0.05, 0.5, 0.95]), "alpha": 0.2}
    m = pf.lobe_model(p, "separable")
    th_i, th_o = math.radians(35.0), math.radians(55.0)
    wi = np.array([[-math.sin(th_i), 0.0, math.cos(th_i)]])
    wo = np.array([[math.sin(th_o), 0.0, math.cos(th_o)]])
    h = (wi + wo) / np.linalg.norm(wi + wo)
    got = np.asarray(_native.evaluate_lobes(m, wi, wo))[0]
    c = math.cos(th_o)
    want = p["base"] / math.pi + (p["f0"] + (1 - p["f0"]) * (1 - c) ** 5) * ggx_angles(0.2, th_i, th_o, h[0, 2])
    np.testing.assert_allclose(got, want, rtol=2e-3)  # the Schlick curve is tabulated in 128 nodes


def _brute_force_albedo(values, cos_o, n_theta=3000, n_phi=360):
    """Directional albedo of a (3, 90, 90, 180) table at view cos_o by midpoint quadrature over the
    half vector (uniform theta_h, phi_h: a different grid from the fit's), d(omega_i) =
    4 (wo.h) d(omega_h), with a nearest-bin table lookup written here (Rusinkiewicz 1998)."""
    so = math.sqrt(1 - cos_o * cos_o)
    wo = np.array([so, 0.0, cos_o])
    t = (np.arange(n_theta) + 0.5) / n_theta * (math.pi / 2)
    p = (np.arange(n_phi) + 0.5) / n_phi * 2 * math.pi
    T, P = np.meshgrid(t, p, indexing="ij")
    h = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    d = h @ wo
    wi = 2 * d[..., None] * h - wo
    ok = (d > 0) & (wi[..., 2] > 0)
    # d = wi rotated by -phi_h about z, then by -theta_h about y.
    cp, sp = np.cos(-P), np.sin(-P)
    x = wi[..., 0] * cp - wi[..., 1] * sp
    y = wi[..., 0] * sp + wi[..., 1] * cp
    z = wi[..., 2]
    ct, st = np.cos(-T), np.sin(-T)
    dx, dz = x * ct + z * st, -x * st + z * ct
    theta_d = np.arccos(np.clip(dz, -1, 1))
    phi_d = np.mod(np.arctan2(y, dx), math.pi)
    i = np.clip((np.sqrt(T / (math.pi / 2)) * 90).astype(int), 0, 89)
    j = np.clip((theta_d / (math.pi / 2) * 90).astype(int), 0, 89)
    k = np.clip((phi_d / math.pi * 180).astype(int), 0, 179)
    f = values[:, i, j, k]
    dw = 4 * d * np.sin(T) * (math.pi / 2 / n_theta) * (2 * math.pi / n_phi) * wi[..., 2] * ok
    return np.sum(f * dw[None], axis=(1, 2))


@pytest.mark.parametrize("name", ["gold-metallic-paint", "white-fabric"])
def test_match_albedo_gives_the_measured_directional_albedo_of_real_materials(name):
    values, valid = nbrdf_table(name)
    fit = _native.fit_lobes(values, valid, n_lobes=3, n_bins=8, smith_g="separable", match_albedo=True)
    plain = _native.fit_lobes(values, valid, n_lobes=3, n_bins=8, smith_g="separable", match_albedo=False)
    errs, plain_errs = [], []
    for b in (2, 4, 6):  # cos_o = 0.3125, 0.5625, 0.8125
        oracle = _brute_force_albedo(values, (b + 0.5) / 8)
        assert np.all(oracle < 1.0)
        model = np.asarray(fit["model_albedo"])[b]
        assert np.all(model <= 1.0)
        errs.append(np.max(np.abs(model / oracle - 1)))
        plain_errs.append(np.max(np.abs(np.asarray(plain["model_albedo"])[b] / oracle - 1)))
    # The brute force uses MERL's reference nearest-bin (floor) lookup, the fit a trilinear one: they
    # differ by up to ~4% for these lobes (alpha >= 0.2) and by 5-20% on sharp metals (nickel,
    # chrome-steel), so sharp metals are checked in C++ against an analytic peak instead
    # (lobe_fit_test.cpp MatchAlbedoReproducesBruteForceAlbedoOfASharpPeak).
    assert max(errs) < 0.05
    assert max(errs) <= max(plain_errs) + 1e-9
