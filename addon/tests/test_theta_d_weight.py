"""theta_d_weight_power: the colour solve minimises the solid-angle objective with each sample's weight
multiplied by clamp(sin(2 theta_d), theta_d_weight_floor, 1)^(-power). A fitted node against scipy's
minimisation of that weighted cube-root objective (the basis from test_fit's numpy oracle, 2 theta_d
from the angle between wi and wo), and the keywords' errors."""

import numpy as np
import pytest
from scipy.optimize import minimize

from brdfmix import _native
from conftest import nbrdf_table
from test_fit import numpy_model

ALPHAS = [0.05, 0.2, 0.7]


@pytest.fixture(scope="module")
def samples():
    v, m = nbrdf_table("red-plastic")
    return _native.make_fit_samples(v, m)


def fixed(samples, **kw):
    return _native.fit_lobes_from_samples(
        samples, n_lobes=3, initial_alphas=ALPHAS, max_evaluations=0, match_albedo=False, **kw
    )


def weighted_node_objective(samples, b, power, floor=0.1):
    """Node b's cube-root objective with the multiplied weights, as a function of its 12 colours x[c * 4 + t]
    (t: diffuse, 3 lobes)."""
    sel = (np.abs(samples.wo[:, 2] - (b + 0.5) / samples.n_bins) < 1e-9) & (samples.valid > 0)
    wi, wo = samples.wi[sel], samples.wo[sel]
    two_theta_d = np.arccos(np.clip(np.sum(wi * wo, axis=1), -1, 1))
    w = samples.weight[sel] * np.clip(np.sin(two_theta_d), floor, 1) ** -power
    y = np.cbrt(samples.values[sel].astype(float) * wi[:, 2:3])
    W = samples.n_bins
    cols = [wi[:, 2] / np.pi]
    for k in range(3):
        lobes = np.zeros((3, W, 3))
        lobes[k] = 1
        model = {"alphas": ALPHAS, "diffuse": np.zeros((W, 3)), "lobes": lobes, "smith_g": "height_correlated"}
        cols.append(numpy_model(model, wi, wo)[:, 0] * wi[:, 2])
    B = np.stack(cols, axis=1)  # (n, 4)

    def f(x):
        r = np.cbrt(np.maximum(B @ x.reshape(3, 4).T, 0)) - y
        return float(np.sum(w[:, None] * r * r))

    def grad(x):
        m = np.maximum(B @ x.reshape(3, 4).T, 1e-300)
        return (B.T @ (w[:, None] * 2 * (np.cbrt(m) - y) / (3 * np.cbrt(m) ** 2))).T.reshape(-1)

    return f, grad


def node_colours(fit, b):
    d, lobes = np.asarray(fit["diffuse"]), np.asarray(fit["lobes"])
    return np.concatenate([[d[b, c], *lobes[:, b, c]] for c in range(3)])


@pytest.mark.parametrize("power", [0.5, 1.0])
def test_minimises_the_weighted_objective(samples, power):
    fit, plain = fixed(samples, theta_d_weight_power=power), fixed(samples)
    for b in (3, 20):
        f, grad = weighted_node_objective(samples, b, power)
        x = node_colours(fit, b)
        res = minimize(f, x, jac=grad, bounds=[(0, None)] * 12, method="L-BFGS-B", options={"ftol": 1e-15})
        assert res.fun >= f(x) * (1 - 1e-6)  # scipy finds nothing better from the fit's colours
        assert f(node_colours(plain, b)) > f(x) * (1 + 1e-4)  # the solid-angle fit is worse in this measure
    # The reported objective stays the solid-angle one.
    assert fit["objective"] == pytest.approx(_native.lobe_objective(fit, samples)[0], rel=1e-12)


def test_power_zero_is_the_default(samples):
    a, b = fixed(samples), fixed(samples, theta_d_weight_power=0.0, theta_d_weight_floor=0.7)
    assert np.array_equal(a["lobes"], b["lobes"]) and a["objective"] == b["objective"]


def test_bad_values(samples):
    with pytest.raises(_native.InvalidArgument, match=r"theta_d_weight_power must be in \[0, 2\]"):
        fixed(samples, theta_d_weight_power=-1.0)
    with pytest.raises(_native.InvalidArgument, match=r"theta_d_weight_power must be in \[0, 2\]"):
        fixed(samples, theta_d_weight_power=float("nan"))
    with pytest.raises(_native.InvalidArgument, match=r"theta_d_weight_floor must be in \(0, 1\]"):
        fixed(samples, theta_d_weight_power=1.0, theta_d_weight_floor=0.0)
    with pytest.raises(TypeError):
        fixed(samples, theta_d_weight_power="strong")
