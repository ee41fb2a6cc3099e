"""Fidelity metrics: which pixels are compared, CIEDE2000 and relative RMSE of two renders, the albedo
errors, and their summary over the light setups (bpy-free)."""

import math

import numpy as np

from .. import bridge
from ..native import native

THETA_O_MAX = 80.0
SUN_SETUPS = ("sun30", "sun75", "sun120")
ENV_SETUP = "env"
LAMP_SKY = "lamp_sky"
ALBEDO_SETUP = "white"
ALBEDO_RINGS = 24


def comparison_mask(size, margin=bridge.MARGIN):
    n, inside = bridge.sphere_normals(size, margin)
    return inside & (n[..., 2] > math.cos(math.radians(THETA_O_MAX)))


def image_metrics(test, reference, mask):
    """{delta_e: per-pixel CIEDE2000 (masked), rel_rmse} of two (h, w, >=3) linear images."""
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    s = bridge.exposure_scale(np.asarray(reference)[..., :3][mask][None])
    lab_t = native.linear_srgb_to_lab(np.clip(t * s, 0.0, 1.0))
    lab_r = native.linear_srgb_to_lab(np.clip(r * s, 0.0, 1.0))
    de = np.asarray(native.ciede2000(lab_t, lab_r))
    rel = math.sqrt(float(np.sum((t - r) ** 2)) / max(float(np.sum(r * r)), 1e-30))
    return {"delta_e": de, "rel_rmse": rel}


def albedo_error(test, reference, mask):
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    return float(np.sum(np.abs(t - r)) / max(float(np.sum(np.abs(r))), 1e-30))


def albedo_ring_error(test, reference, mask, n_rings=ALBEDO_RINGS, size=None, margin=bridge.MARGIN):
    """Relative L1 error of the directional albedo: the white-world images averaged over n_rings
    rings of equal cos(theta_o) (uniform in cos_o over the mask), pixel-count weighted."""
    size = size or np.asarray(test).shape[0]
    n, _ = bridge.sphere_normals(size, margin)
    ring = np.minimum((n[..., 2][mask] * n_rings).astype(int), n_rings - 1)
    t = np.asarray(test, dtype=float)[..., :3][mask]
    r = np.asarray(reference, dtype=float)[..., :3][mask]
    count = np.bincount(ring, minlength=n_rings).astype(float)
    err = ref = 0.0
    for c in range(3):
        tm = np.bincount(ring, t[:, c], n_rings)
        rm = np.bincount(ring, r[:, c], n_rings)
        err += float(np.sum(np.abs(tm - rm)))  # = sum_rings count * |mean_t - mean_r|
        ref += float(np.sum(np.abs(rm)))
    del count
    return err / max(ref, 1e-30)


def summarize(tests, references, mask):
    """Metrics over the four setups (three suns and the env): mean CIEDE2000 (mean of the per-setup
    means), its 95th percentile over all pixels of all setups, mean relative RMSE, the env's own
    numbers (and the lamp sky's when rendered), albedo error."""
    des, rels, per = [], [], {}
    for name in [n for n in SUN_SETUPS + (ENV_SETUP,) if n in tests]:
        m = image_metrics(tests[name], references[name], mask)
        des.append(m["delta_e"])
        rels.append(m["rel_rmse"])
        per[name] = {"delta_e_mean": float(np.mean(m["delta_e"])), "rel_rmse": m["rel_rmse"]}
    out = {
        "delta_e_mean": float(np.mean([np.mean(d) for d in des])),
        "delta_e_p95": float(np.percentile(np.concatenate(des), 95)),
        "rel_rmse": float(np.mean(rels)),
    }
    if ENV_SETUP in per:
        out.update(env_delta_e_mean=per[ENV_SETUP]["delta_e_mean"], env_rel_rmse=per[ENV_SETUP]["rel_rmse"])
    if LAMP_SKY in tests and LAMP_SKY in references:
        m = image_metrics(tests[LAMP_SKY], references[LAMP_SKY], mask)
        out.update(lamp_sky_delta_e_mean=float(np.mean(m["delta_e"])), lamp_sky_rel_rmse=m["rel_rmse"])
    out.update(
        albedo_error=albedo_error(tests[ALBEDO_SETUP], references[ALBEDO_SETUP], mask),
        albedo_ring_error=albedo_ring_error(tests[ALBEDO_SETUP], references[ALBEDO_SETUP], mask),
        per_setup=per,
    )
    return out


def _flat(summary):
    out = {k: v for k, v in summary.items() if k != "per_setup"}
    for setup, m in summary["per_setup"].items():
        if setup in SUN_SETUPS:
            out[f"{setup}_delta_e_mean"] = m["delta_e_mean"]
    return out
