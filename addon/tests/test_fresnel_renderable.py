"""fresnel_renderable=True: the Fresnel terms fitted within what one Principled closure per lobe can
render (Glossy(g) + w Principled(C): w = max_c c_f <= 1, c_k >= w - c_f). The constraint checked here by
its own code, the fitted node against an independent solve of the same constrained problem (scipy's
SLSQP on the cube-root objective, the basis from test_fit's and test_retro_fresnel's numpy oracles), and
the kwarg's errors."""

import numpy as np
import pytest
from scipy.optimize import minimize

from brdfmix import _native
from conftest import nbrdf_table
from test_fit import numpy_model
from test_retro_fresnel import numpy_fresnel_weight

ALPHAS = [0.05, 0.3, 0.8]


def violation(fit):
    """The largest violation of the renderable constraint (<= 0 when renderable)."""
    c, f = np.asarray(fit["lobes"]), np.asarray(fit["fresnel"])
    w = f.max(axis=2, keepdims=True)
    return max(float((w - 1).max()), float((-f).max()), float((w - f - c).max()))


@pytest.fixture(scope="module")
def samples():
    v, m = nbrdf_table("gold-metallic-paint")
    return _native.make_fit_samples(v, m)


def fixed(samples, **kw):
    return _native.fit_lobes_from_samples(
        samples, n_lobes=3, fresnel_ior=1.5, initial_alphas=ALPHAS, max_evaluations=0, match_albedo=False, **kw
    )


def node_problem(samples, b, alphas):
    """The cube-root objective of node b as a function of its 21 colours x[c * 7 + t] (t: diffuse, 3
    lobes, 3 Fresnel terms), with its gradient, built from the numpy oracles."""
    wo_all = samples.wo
    sel = (np.abs(wo_all[:, 2] - (b + 0.5) / samples.n_bins) < 1e-9) & (samples.valid > 0) & (samples.wi[:, 2] > 0)
    wi, wo, w = samples.wi[sel], wo_all[sel], samples.weight[sel]
    y = np.cbrt(samples.values[sel].astype(float) * wi[:, 2:3])
    W = samples.n_bins
    cols = [wi[:, 2] / np.pi]
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    s = numpy_fresnel_weight(np.sum(wi * h, axis=1), 1.5)
    ggx = []
    for k in range(3):
        lobes = np.zeros((3, W, 3))
        lobes[k] = 1
        model = {"alphas": alphas, "diffuse": np.zeros((W, 3)), "lobes": lobes, "smith_g": "height_correlated"}
        ggx.append(numpy_model(model, wi, wo)[:, 0] * wi[:, 2])
    B = np.stack(cols + ggx + [g * s for g in ggx], axis=1)  # (n, 7)

    def f(x):
        m = B @ x.reshape(3, 7).T  # (n, 3)
        r = np.cbrt(np.maximum(m, 0)) - y
        return float(np.sum(w[:, None] * r * r))

    def grad(x):
        m = np.maximum(B @ x.reshape(3, 7).T, 1e-300)
        r = np.cbrt(m) - y
        d = w[:, None] * 2 * r / (3 * np.cbrt(m) ** 2)
        return (B.T @ d).T.reshape(-1)

    return f, grad


def constraints(split_ratio=0.0):
    """A x >= b for x[c * 7 + t]: colours >= 0, Fresnel <= 1, c_k,c + c_f,c - c_f,c' >= 0; with
    split_ratio r > 0 also c_k,c - r c_f,c >= 0 (fresnel_exportable)."""
    rows, rhs = [], []
    for i in range(21):
        e = np.zeros(21)
        e[i] = 1
        rows.append(e)
        rhs.append(0.0)
    for k in range(3):
        for c in range(3):
            e = np.zeros(21)
            e[c * 7 + 4 + k] = -1
            rows.append(e)
            rhs.append(-1.0)
            for c2 in range(3):
                if c2 != c:
                    e = np.zeros(21)
                    e[c * 7 + 1 + k] += 1
                    e[c * 7 + 4 + k] += 1
                    e[c2 * 7 + 4 + k] -= 1
                    rows.append(e)
                    rhs.append(0.0)
            if split_ratio > 0:
                e = np.zeros(21)
                e[c * 7 + 1 + k] = 1
                e[c * 7 + 4 + k] = -split_ratio
                rows.append(e)
                rhs.append(0.0)
    return np.array(rows), np.array(rhs)


F0 = 0.04  # ((1.5 - 1) / (1.5 + 1))^2
SPLIT = F0 / (1 - F0)  # MaterialX's split needs c_k >= SPLIT c_f (core/mtlx.py)


def split_violation(fit):
    return float((SPLIT * np.asarray(fit["fresnel"]) - np.asarray(fit["lobes"])).max())


def node_colours(fit, b):
    x = np.zeros((3, 7))
    x[:, 0] = fit["diffuse"][b]
    x[:, 1:4] = fit["lobes"][:, b].T
    x[:, 4:7] = fit["fresnel"][:, b].T
    return x.reshape(-1)


def test_renderable_fit_is_renderable_and_the_free_one_is_not(samples):
    free = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5)
    assert violation(free) > 0.5  # Fresnel colours far above 1
    r = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5, fresnel_renderable=True)
    assert violation(r) <= 0  # exactly, in floating point
    assert r["fresnel"].max() > 0.1
    assert free["objective"] < r["objective"]
    # match_albedo's per-channel factors broke the constraint somewhere; the lowering is reported
    flags = r["flags"]
    assert len(flags["fresnel_lowered_bins"]) == len(flags["fresnel_lower_factors"]) > 0
    assert all(0 < f < 1 for f in flags["fresnel_lower_factors"])


@pytest.mark.parametrize("b", [8, 20])
def test_fitted_node_matches_an_independent_constrained_solve(samples, b):
    r = fixed(samples, fresnel_renderable=True)
    free = fixed(samples)
    x_free = node_colours(free, b)
    A, lo = constraints()
    assert (A @ x_free - lo).min() < -1e-3  # the constraint is active at this node
    f, grad = node_problem(samples, b, ALPHAS)
    x_cpp = node_colours(r, b)
    assert (A @ x_cpp - lo).min() >= -1e-12
    # The C++ objective of the node, recomputed independently, agrees with its own report.
    per_bin = _native.lobe_objective(r, samples)[2]
    ref = f(np.zeros(21))  # sum w cbrt(y)^2 of the node
    np.testing.assert_allclose(np.sqrt(f(x_cpp) / ref), per_bin[b], rtol=1e-6)
    cons = [{"type": "ineq", "fun": lambda x: A @ x - lo, "jac": lambda x: A}]
    starts = [x_cpp, np.where(np.arange(21) % 7 == 0, 0.3, 0.1)]  # the C++ colours, and a neutral start
    found = []
    for x0 in starts:
        res = minimize(f, x0, jac=grad, constraints=cons, method="SLSQP", options={"maxiter": 500, "ftol": 1e-14})
        assert (A @ res.x - lo).min() >= -1e-7
        found.append(res.fun)
    # scipy does not improve on the C++ node, and from the neutral start it reaches the same value.
    assert min(found) >= f(x_cpp) * (1 - 1e-6)
    assert found[1] <= f(x_cpp) * (1 + 1e-3)


def test_exportable_fit_keeps_the_materialx_split_where_the_renderable_one_does_not(samples):
    r = _native.fit_lobes_from_samples(samples, n_lobes=3, fresnel_ior=1.5, fresnel_renderable=True)
    e = _native.fit_lobes_from_samples(
        samples, n_lobes=3, fresnel_ior=1.5, fresnel_renderable=True, fresnel_exportable=True
    )
    assert split_violation(r) > 1e-3  # the renderable fit leaves c_k below r c_f somewhere
    assert split_violation(e) <= 1e-12 and violation(e) <= 0  # both constraint sets, in floating point
    assert e["fresnel"].max() > 0.1
    # at the same alphas (the alpha search is not convex), the smaller feasible set fits no better
    assert fixed(samples, fresnel_renderable=True, fresnel_exportable=True)["objective"] >= fixed(
        samples, fresnel_renderable=True
    )["objective"] * (1 - 1e-9)


@pytest.mark.parametrize("b", [8, 20])
def test_exportable_node_matches_an_independent_constrained_solve(samples, b):
    e = fixed(samples, fresnel_renderable=True, fresnel_exportable=True)
    A, lo = constraints(SPLIT)
    x_cpp = node_colours(e, b)
    assert (A @ x_cpp - lo).min() >= -1e-12
    assert (A @ node_colours(fixed(samples, fresnel_renderable=True), b) - lo).min() < -1e-4  # active here
    f, grad = node_problem(samples, b, ALPHAS)
    cons = [{"type": "ineq", "fun": lambda x: A @ x - lo, "jac": lambda x: A}]
    found = []
    for x0 in [x_cpp, np.where(np.arange(21) % 7 == 0, 0.3, 0.1)]:
        res = minimize(f, x0, jac=grad, constraints=cons, method="SLSQP", options={"maxiter": 500, "ftol": 1e-14})
        assert (A @ res.x - lo).min() >= -1e-7
        found.append(res.fun)
    assert min(found) >= f(x_cpp) * (1 - 1e-6)
    assert found[1] <= f(x_cpp) * (1 + 1e-3)


def test_bad_options(samples):
    with pytest.raises(_native.InvalidArgument, match="fresnel_exportable constrains the renderable"):
        _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_ior=1.5, fresnel_exportable=True)
    with pytest.raises(_native.InvalidArgument, match="fresnel_max and fresnel_renderable"):
        _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_ior=1.5, fresnel_max=1.0, fresnel_renderable=True)
    with pytest.raises(TypeError):
        _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_ior=1.5, fresnel_renderable="yes please")
    # without Fresnel terms there is nothing to constrain: the GGX-only fit
    plain = _native.fit_lobes_from_samples(samples, n_lobes=1, fresnel_renderable=True)
    assert "fresnel" not in plain
