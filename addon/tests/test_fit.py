"""Fit of the Blender closure model (Lambert + GGX lobes with view-dependent colours) on real MERL
materials, tabulated from the published networks by conftest's independent numpy decoder."""

import json
import time

import numpy as np
import pytest

from brdfmix import _native
from conftest import nbrdf_table

MATERIALS = ["chrome-steel", "gold-metallic-paint", "blue-acrylic", "white-fabric", "black-obsidian"]


@pytest.fixture(scope="module")
def tables():
    return {name: nbrdf_table(name) for name in MATERIALS}


@pytest.fixture(scope="module")
def samples(tables):
    return {name: _native.make_fit_samples(v, m) for name, (v, m) in tables.items()}


# --- an independent numpy implementation of the model formula (Walter 2007 D, Heitz 2014 Lambda) ---
def numpy_model(model, wi, wo):
    wi = np.asarray(wi, float)
    wo = np.asarray(wo, float)
    ci, co = wi[:, 2], wo[:, 2]
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    ch = h[:, 2]
    W = model["diffuse"].shape[0]
    centres = (np.arange(W) + 0.5) / W

    def interp(col):  # (W, 3) -> (n, 3): linear between texel centres, clamped (Extend)
        return np.stack([np.interp(co, centres, col[:, c]) for c in range(3)], axis=1)

    f = interp(model["diffuse"]) / np.pi
    for k, a in enumerate(model["alphas"]):
        a2 = a * a
        D = a2 / (np.pi * (1 + (a2 - 1) * ch**2) ** 2)

        def lam(c):
            return 0.5 * (np.sqrt(1 + a2 * (1 / c**2 - 1)) - 1)

        if model.get("smith_g", "height_correlated") == "separable":
            G = 1 / ((1 + lam(ci)) * (1 + lam(co)))
        else:
            G = 1 / (1 + lam(ci) + lam(co))
        f = f + interp(model["lobes"][k]) * (D * G / (4 * ci * co))[:, None]
    return f


def _random_pairs(n, seed):
    rng = np.random.default_rng(seed)

    def hemi(m):
        z = rng.uniform(0.02, 1, m)
        p = rng.uniform(0, 2 * np.pi, m)
        r = np.sqrt(1 - z * z)
        return np.stack([r * np.cos(p), r * np.sin(p), z], axis=1)

    return hemi(n), hemi(n)


def test_evaluate_lobes_matches_independent_numpy_formula(samples):
    r = _native.fit_lobes_from_samples(samples["gold-metallic-paint"], n_lobes=2)
    wi, wo = _random_pairs(2000, 5)
    np.testing.assert_allclose(_native.evaluate_lobes(r, wi, wo), numpy_model(r, wi, wo), rtol=1e-9, atol=1e-12)
    sep = dict(r, smith_g="separable")
    np.testing.assert_allclose(_native.evaluate_lobes(sep, wi, wo), numpy_model(sep, wi, wo), rtol=1e-9, atol=1e-12)
    assert not np.allclose(numpy_model(sep, wi, wo), numpy_model(r, wi, wo))  # the two Smith forms differ


@pytest.mark.parametrize("name", MATERIALS)
def test_fit_albedo_at_most_one_and_view_table_beats_constant(samples, name):
    s = samples[name]
    for k in (1, 2):
        vd = _native.fit_lobes_from_samples(s, n_lobes=k, view_dependent=True)
        cc = _native.fit_lobes_from_samples(s, n_lobes=k, view_dependent=False)
        for r in (vd, cc):
            assert np.all(r["model_albedo"] <= np.maximum(1.0, r["measured_albedo"]) + 1e-9)
            assert np.all(r["model_albedo"] <= 1.0 + 1e-9) or r["flags"]["measured_albedo_above_one"]
            assert np.all(r["diffuse"] >= 0) and np.all(r["lobes"] >= 0)
            assert np.all((r["alphas"] >= 1e-3) & (r["alphas"] <= 1.0))
            np.testing.assert_allclose(r["roughness"] ** 2, r["alphas"], rtol=1e-12)
        # Same objective for both, evaluated by the core on the same samples.
        assert vd["objective"] < cc["objective"], (name, k, vd["objective"], cc["objective"])
        assert np.ptp(cc["lobes"], axis=1).max() == 0 and np.ptp(cc["diffuse"], axis=0).max() == 0


def test_more_lobes_never_fit_worse_and_report_k(samples, capsys):
    rows = []
    for name in MATERIALS:
        errs = []
        prev = None
        for k in (1, 2, 3):
            t = time.perf_counter()
            r = _native.fit_lobes_from_samples(samples[name], n_lobes=k)
            dt = time.perf_counter() - t
            errs.append((r["error"], dt))
            if prev is not None:
                assert r["objective"] <= prev * (1 + 1e-6), (name, k)
            prev = r["objective"]
        rows.append((name, errs))
    with capsys.disabled():
        print("\nrelative cube-root error (cold fit time) for K = 1, 2, 3:")
        for name, errs in rows:
            print(f"  {name:22s} " + "  ".join(f"{e:.4f} ({t * 1000:.0f} ms)" for e, t in errs))


def test_objective_reported_by_fit_equals_lobe_objective(samples):
    s = samples["blue-acrylic"]
    r = _native.fit_lobes_from_samples(s, n_lobes=2)
    obj, rel, per_bin = _native.lobe_objective(r, s)
    assert obj == pytest.approx(r["objective"], rel=1e-12)
    assert rel == pytest.approx(r["error"], rel=1e-12)
    np.testing.assert_allclose(per_bin, r["per_bin_error"], rtol=1e-12)


def test_combined_samples_equal_samples_of_combined_table(tables, samples):
    (va, ma), (vb, mb) = tables["chrome-steel"], tables["blue-acrylic"]
    mixed = (0.3 * va.astype(np.float64) + 0.7 * vb).astype(np.float32)
    direct = _native.make_fit_samples(mixed, ma & mb)
    combined = _native.combine_fit_samples([samples["chrome-steel"], samples["blue-acrylic"]], [0.3, 0.7])
    np.testing.assert_allclose(combined.values, direct.values, rtol=1e-5, atol=1e-7)
    np.testing.assert_array_equal(combined.valid, direct.valid)
    r1 = _native.fit_lobes_from_samples(combined, n_lobes=2)
    r2 = _native.fit_lobes_from_samples(direct, n_lobes=2)
    assert r1["objective"] == pytest.approx(r2["objective"], rel=1e-3)


def test_warm_start_matches_cold_fit_with_fewer_evaluations(samples):
    s = _native.combine_fit_samples([samples["gold-metallic-paint"], samples["white-fabric"]], [0.6, 0.4])
    cold = _native.fit_lobes_from_samples(s, n_lobes=2)
    near = _native.combine_fit_samples([samples["gold-metallic-paint"], samples["white-fabric"]], [0.62, 0.38])
    cold_near = _native.fit_lobes_from_samples(near, n_lobes=2)
    warm = _native.fit_lobes_from_samples(near, n_lobes=2, initial_alphas=list(cold["alphas"]))
    assert warm["evaluations"] < cold_near["evaluations"]
    assert warm["objective"] <= cold_near["objective"] * 1.01


def test_fit_from_table_equals_fit_from_its_samples(tables, samples):
    v, m = tables["white-fabric"]
    a = _native.fit_lobes(v, m, n_lobes=1, n_bins=32)
    b = _native.fit_lobes_from_samples(samples["white-fabric"], n_lobes=1)
    np.testing.assert_allclose(a["alphas"], b["alphas"], rtol=1e-12)
    np.testing.assert_allclose(a["lobes"], b["lobes"], rtol=1e-12)


def test_lut_round_trip_and_sidecar(tmp_path, samples):
    r = _native.fit_lobes_from_samples(samples["chrome-steel"], n_lobes=2)
    exr, js = tmp_path / "m.exr", tmp_path / "m.json"
    recipe = json.dumps({"database": "merl", "members": ["chrome-steel"], "t": 0.0})
    _native.bake_lut(r, str(exr), str(js), recipe)
    back = _native.read_lut(str(exr), str(js))
    np.testing.assert_allclose(back["diffuse"], r["diffuse"], rtol=1e-6, atol=1e-30)
    np.testing.assert_allclose(back["lobes"], r["lobes"], rtol=1e-6, atol=1e-30)
    np.testing.assert_array_equal(back["alphas"], r["alphas"])
    assert json.loads(back["recipe_json"]) == json.loads(recipe)
    side = json.loads(js.read_text())
    assert side["n_lobes"] == 2 and side["n_bins"] == 32
    np.testing.assert_allclose(np.square(side["roughness"]), r["alphas"], rtol=1e-12)
    assert side["layout"]["height"] == 3 * side["layout"]["rows_per_term"]
    assert side["fit"]["relative_error"] == pytest.approx(r["error"])
    wi, wo = _random_pairs(500, 9)
    np.testing.assert_allclose(_native.evaluate_lobes(back, wi, wo), _native.evaluate_lobes(r, wi, wo), rtol=1e-5)


def test_bad_tables_raise_invalid_argument():
    valid = np.ones((90, 90, 180), np.uint8)
    zero = np.zeros((3, 90, 90, 180), np.float32)
    with pytest.raises(_native.InvalidArgument, match="zero"):
        _native.fit_lobes(zero, valid)
    nan = zero.copy()
    nan[1, 10, 10, 10] = np.nan
    with pytest.raises(_native.InvalidArgument, match="finite"):
        _native.fit_lobes(nan, valid)
    neg = np.full_like(zero, 0.1)
    neg[0, 3, 3, 3] = -0.5
    with pytest.raises(_native.InvalidArgument, match=">= 0"):
        _native.fit_lobes(neg, valid)
    with pytest.raises(_native.InvalidArgument, match="shape"):
        _native.fit_lobes(zero[:, :10], valid)
    with pytest.raises(_native.InvalidArgument, match="none of the"):
        _native.fit_lobes(np.full_like(zero, 0.1), np.zeros_like(valid))
    with pytest.raises(_native.InvalidArgument, match="n_lobes"):
        _native.fit_lobes(np.full_like(zero, 0.1), valid, n_lobes=7)
    with pytest.raises(_native.InvalidArgument, match="smith_g"):
        _native.fit_lobes(np.full_like(zero, 0.1), valid, smith_g="beckmann")


def test_colours_only_refit_keeps_alphas_and_is_close(samples):
    members = [samples["gold-metallic-paint"], samples["white-fabric"]]
    base = _native.fit_lobes_from_samples(_native.combine_fit_samples(members, [0.6, 0.4]), n_lobes=2)
    near = _native.combine_fit_samples(members, [0.62, 0.38])
    keep = _native.fit_lobes_from_samples(near, n_lobes=2, initial_alphas=list(base["alphas"]), max_evaluations=0)
    full = _native.fit_lobes_from_samples(near, n_lobes=2)
    np.testing.assert_array_equal(keep["alphas"], np.sort(base["alphas"]))
    assert keep["evaluations"] == 0
    assert full["objective"] <= keep["objective"] <= full["objective"] * 1.05
