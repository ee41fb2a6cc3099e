"""The Principled-like baseline of the fidelity benchmark: Lambert + ONE GGX lobe whose
colour is Schlick's Fresnel, fitted with the same cube-root objective and sample set as the LUT fit:

    f(wi, wo) = base / pi + F(cos_o) * GGX(wi, wo; alpha),   F(c) = F0 + (1 - F0) (1 - c)^5.

Parameters: base colour (RGB, >= 0), specular F0 (RGB, in [0, 1]), roughness r (alpha = r^2).

Convention: Schlick is evaluated on the VIEW angle, cos_o = dot(Normal, Incoming), which is what a
node setup can compute (Layer Weight / Fresnel nodes and math on Geometry > Incoming all see the
view direction only). The Principled BSDF's own Fresnel uses the half-vector angle inside the
microfacet integral and its diffuse is Disney's retro-reflective one, so it is not this model;
blender/principled_like.py builds exactly this model from Diffuse + Glossy + math nodes, and
`lobe_model` tabulates it for brdfmix's renderer (a colour table fine enough that the linear
interpolation of the Schlick curve is within 1e-3)."""

import math

import numpy as np

from .native import native

SCHLICK_BINS = 128


def sample_geometry(n_bins=32, n_theta_h=32, n_phi_h=16):
    """The fit's sample set (lobe_fit.h make_fit_sample_set), rebuilt in numpy in the same order:
    (cos_i (N,), cos_o (N,), cos_h (N,), weight (N,))."""
    cos_i, cos_o, cos_h, weight = [], [], [], []
    u = (np.arange(n_theta_h) + 0.5) / n_theta_h
    th = u * u * (math.pi / 2)
    dth = math.pi * u / n_theta_h
    ph = (np.arange(n_phi_h) + 0.5) / n_phi_h * math.pi
    dph = math.pi / n_phi_h
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    DTH = np.broadcast_to(dth[:, None], TH.shape)
    h = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1).reshape(-1, 3)
    dth_f = DTH.reshape(-1)
    th_f = TH.reshape(-1)
    for b in range(n_bins):
        co = (b + 0.5) / n_bins
        wo = np.array([math.sqrt(max(0.0, 1 - co * co)), 0.0, co])
        d = h @ wo
        wi = 2 * d[:, None] * h - wo
        keep = (d > 0) & (wi[:, 2] > 1e-9)
        cos_i.append(wi[keep, 2])
        cos_o.append(np.full(int(keep.sum()), co))
        cos_h.append(h[keep, 2])
        weight.append(2.0 * 4.0 * d[keep] * np.sin(th_f[keep]) * dth_f[keep] * dph)
    return tuple(np.concatenate(x) for x in (cos_i, cos_o, cos_h, weight))


def ggx(alpha, cos_i, cos_o, cos_h, smith_g="separable"):
    """Single-scatter GGX without Fresnel (lobe_model.h ggx_brdf), vectorised."""
    a2 = alpha * alpha
    D = a2 / (math.pi * (1 + (a2 - 1) * cos_h * cos_h) ** 2)

    def lam(c):
        t2 = np.maximum(1 - c * c, 0.0) / (c * c)
        return (np.sqrt(1 + a2 * t2) - 1) / 2

    li, lo = lam(cos_i), lam(cos_o)
    G = 1 / (1 + li + lo) if smith_g == "height_correlated" else 1 / ((1 + li) * (1 + lo))
    return D * G / (4 * cos_i * cos_o)


def schlick(f0, cos_o):
    """F0 + (1 - F0) (1 - cos_o)^5, broadcast over RGB: (..., 3)."""
    s = np.clip(1 - np.asarray(cos_o, float), 0.0, 1.0)[..., None] ** 5
    return np.asarray(f0, float) + (1 - np.asarray(f0, float)) * s


def fit_principled(samples, smith_g="separable", start=None):
    """Fits base, F0 and roughness to native FitSamples (make_fit_samples; default sample set) by
    minimising sum w (cbrt(model cos_i) - cbrt(meas cos_i))^2 over valid samples and RGB, from the
    constant-colour one-lobe fit (or `start`). Returns {base (3,), f0 (3,), alpha, roughness,
    relative_error}."""
    from scipy.optimize import least_squares

    geo = sample_geometry(samples.n_bins)
    if geo[0].size != samples.n_samples:
        raise ValueError(
            f"fit_principled: sample set has {samples.n_samples} samples, expected {geo[0].size} "
            "(only the default n_theta_h = 32, n_phi_h = 16 set is supported)"
        )
    valid = np.asarray(samples.valid).astype(bool)
    ci, co, ch, w = (x[valid] for x in geo)
    y = np.asarray(samples.values, float)[valid] * ci[:, None]
    gy = np.cbrt(y)
    sw = np.sqrt(w)[:, None]
    s5 = np.clip(1 - co, 0, 1)[:, None] ** 5
    if start is None:
        c1 = native.fit_lobes_from_samples(
            samples, n_lobes=1, view_dependent=False, smith_g=smith_g, match_albedo=False
        )
        base0 = np.asarray(c1["diffuse"])[0]
        f00 = np.clip(np.asarray(c1["lobes"])[0, 0], 1e-4, 1.0)
        a0 = float(c1["alphas"][0])
    else:
        base0, f00, a0 = np.asarray(start["base"]), np.asarray(start["f0"]), float(start["alpha"])

    n = ci.size
    floor = 1e-6 * max(float(np.mean(y)), 1e-30)

    def model(p):
        base, f0, la = p[:3], p[3:6], p[6]
        g = ggx(math.exp(la), ci, co, ch, smith_g)[:, None] * ci[:, None]
        return base * (ci[:, None] / math.pi) + (f0 + (1 - f0) * s5) * g, g

    def residual(p):
        return (sw * (np.cbrt(np.maximum(model(p)[0], 0.0)) - gy)).ravel()

    def jacobian(p):
        m, g = model(p)
        h = 1e-4  # d g / d log(alpha) by a central difference
        gp = ggx(math.exp(p[6] + h), ci, co, ch, smith_g) * ci
        gm = ggx(math.exp(p[6] - h), ci, co, ch, smith_g) * ci
        dg = ((gp - gm) / (2 * h))[:, None]
        k = sw / (3 * np.cbrt(np.maximum(m, floor)) ** 2)  # d cbrt(m) / dm, weighted
        J = np.zeros((n, 3, 7))
        for c in range(3):
            J[:, c, c] = k[:, c] * ci / math.pi
            J[:, c, 3 + c] = k[:, c] * (1 - s5[:, 0]) * g[:, 0]
            J[:, c, 6] = k[:, c] * (p[3 + c] + (1 - p[3 + c]) * s5[:, 0]) * dg[:, 0]
        return J.reshape(n * 3, 7)

    lo = np.r_[np.zeros(6), math.log(1e-3)]
    hi = np.r_[np.full(3, np.inf), np.ones(3), 0.0]
    x0 = np.clip(np.r_[base0, f00, math.log(min(max(a0, 1e-3), 1.0))], lo + 1e-9, np.minimum(hi, 1e6) - 1e-9)
    r = least_squares(residual, x0, jac=jacobian, bounds=(lo, hi), x_scale="jac", max_nfev=60)
    rel = math.sqrt(float(np.sum(r.fun**2)) / max(float(np.sum((sw * gy) ** 2)), 1e-300))
    alpha = math.exp(r.x[6])
    return {
        "base": r.x[:3].copy(),
        "f0": r.x[3:6].copy(),
        "alpha": alpha,
        "roughness": math.sqrt(alpha),
        "relative_error": rel,
    }


def lobe_model(params, smith_g="separable", n_bins=SCHLICK_BINS):
    """The Principled-like model as a lobe-model dict (one lobe, Schlick tabulated per cos_o node) for
    brdfmix's renderer."""
    c = (np.arange(n_bins) + 0.5) / n_bins
    return {
        "alphas": np.array([params["alpha"]]),
        "diffuse": np.tile(np.asarray(params["base"], float), (n_bins, 1)),
        "lobes": schlick(params["f0"], c)[None],
        "smith_g": smith_g,
    }
