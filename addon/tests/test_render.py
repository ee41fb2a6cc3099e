"""The native reference sphere renderer against numpy written here: the Lambert closed form, an
independent per-pixel evaluation of real NBRDF-tabulated materials (own half/difference angles and
trilinear lookup), the white furnace, the sky light set, and the colour/tone-map helpers."""

import numpy as np
import pytest

from brdfmix import _native
from conftest import load_nbrdf_weights, merl_bin_angles, nbrdf_forward

MARGIN = 0.02


def pixel_normals(width, height, margin=MARGIN):
    """(H, W, 3) normals at pixel centres and the (H, W) inside mask, per the documented camera:
    orthographic along -z, x right, y up, top row first, the shorter side spans 2 (1 + margin)."""
    ps = 2 * (1 + margin) / min(width, height)
    x = (np.arange(width) + 0.5 - width / 2) * ps
    y = (height / 2 - np.arange(height) - 0.5) * ps
    X, Y = np.meshgrid(x, y)
    r2 = X**2 + Y**2
    inside = r2 < 1
    Z = np.sqrt(np.clip(1 - r2, 0, None))
    return np.stack([X, Y, Z], axis=-1), inside


def lambert_table(rho):
    values = np.empty((3, 90, 90, 180), np.float32)
    for c in range(3):
        values[c] = rho[c] / np.pi
    return values, np.ones((90, 90, 180), np.uint8)


LIGHTS = [
    ((0.3, 0.5, 0.81), (2.0, 1.5, 0.75)),
    ((-0.8, 0.2, 0.4), (0.5, 1.0, 2.0)),
    ((0.1, -0.6, 0.7), (1.0, 1.0, 1.0)),
]


def test_lambert_table_matches_closed_form():
    rho = (0.8, 0.5, 0.2)
    values, valid = lambert_table(rho)
    w, h = 72, 48
    img = _native.render_sphere(values, valid, w, h, lights=LIGHTS)
    assert img.shape == (h, w, 4) and img.dtype == np.float32
    n, inside = pixel_normals(w, h)
    expected = np.zeros((h, w, 3))
    for d, e in LIGHTS:
        d = np.asarray(d) / np.linalg.norm(d)
        cos = np.where(inside, np.maximum(n @ d, 0), 0)
        expected += np.asarray(rho) / np.pi * np.asarray(e) * cos[..., None]
    np.testing.assert_allclose(img[..., :3], expected, rtol=1e-6, atol=1e-12)
    np.testing.assert_array_equal(img[..., 3], inside.astype(np.float32))


def test_white_furnace_on_lambert_table_is_albedo():
    rho = (0.7, 0.4, 0.9)
    values, valid = lambert_table(rho)
    img, info = _native.render_sphere(values, valid, 48, 48, environment=(1.0, 2.0, 0.5), return_info=True)
    mask = info["mask"].astype(bool)
    assert info["env_samples_used"] == 968 and info["invalid_evaluations"] == 0
    rel = img[mask, :3] / (np.asarray(rho) * np.array([1.0, 2.0, 0.5])) - 1
    assert np.abs(rel).max() < 5e-3


def tabulate_nbrdf(weights):
    """(3, 90, 90, 180) float32 table of a network on the MERL grid (negative outputs -> 0, valid)."""
    th, td, pd = merl_bin_angles()
    table = np.empty((3, 90, 90, 180), np.float32)
    for i in range(90):  # one theta_h slab at a time keeps memory small
        v = nbrdf_forward(weights, th[i], td[:, None], pd[None, :])  # (90, 180, 3)
        table[:, i] = np.moveaxis(np.maximum(v, 0.0), -1, 0)
    return table


def half_diff(wi, wo):
    """Rusinkiewicz angles from the geometric definition: theta_h, theta_d from dot products, phi_d
    as the azimuth of wi about h in the frame (t_h, b_h, h), b_h = z x h / |z x h|, t_h = b_h x h."""
    h = wi + wo
    h /= np.linalg.norm(h)
    theta_h = np.arccos(np.clip(h[2], -1, 1))
    theta_d = np.arccos(np.clip(wi @ h, -1, 1))
    b = np.array([-h[1], h[0], 0.0])
    b /= np.linalg.norm(b)
    t = np.cross(b, h)
    phi_d = np.arctan2(wi @ b, wi @ t)
    return theta_h, theta_d, phi_d


def trilinear(table, valid, theta_h, theta_d, phi_d):
    """Trilinear interpolation between bin starts (theta clamped to the last bin, phi_d wraps with
    period pi), skipping invalid corners and renormalising the weights."""
    x = min(max(np.sqrt(theta_h / (np.pi / 2)) * 90, 0.0), 89.0)
    y = min(max(theta_d / (np.pi / 2) * 90, 0.0), 89.0)
    z = np.mod(phi_d, np.pi) / np.pi * 180
    i0, j0, k0 = min(int(x), 88), min(int(y), 88), min(int(z), 179)
    fx, fy, fz = x - i0, y - j0, z - k0
    acc, wsum = np.zeros(3), 0.0
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                w = (fx if a else 1 - fx) * (fy if b else 1 - fy) * (fz if c else 1 - fz)
                k = (k0 + c) % 180
                if w <= 0 or not valid[i0 + a, j0 + b, k]:
                    continue
                acc += w * table[:, i0 + a, j0 + b, k].astype(np.float64)
                wsum += w
    return acc / wsum


def local_frame(n):
    """An orthonormal frame (t, b, n) built from the world x axis (the renderer uses y: an
    isotropic BRDF must not care)."""
    t = np.array([1.0, 0, 0]) - n[0] * n
    t /= np.linalg.norm(t)
    return t, np.cross(n, t), n


@pytest.mark.parametrize("name", ["alum-bronze", "blue-acrylic"])
def test_pixels_of_a_tabulated_nbrdf_match_numpy(merl_nbrdf_dir, name):
    table = tabulate_nbrdf(load_nbrdf_weights(merl_nbrdf_dir / f"{name}.h5"))
    valid = np.ones((90, 90, 180), np.uint8)
    w = h = 64
    img = _native.render_sphere(table, valid, w, h, lights=LIGHTS)
    normals, inside = pixel_normals(w, h)
    wo_world = np.array([0.0, 0.0, 1.0])
    checked = 0
    for row, col in [(32, 32), (20, 40), (40, 20), (10, 30), (50, 45), (28, 8), (33, 55), (15, 17)]:
        assert inside[row, col]
        n = normals[row, col]
        t, b, nn = local_frame(n)
        to_local = np.stack([t, b, nn])
        wo = to_local @ wo_world
        expected = np.zeros(3)
        for d, e in LIGHTS:
            wi = to_local @ (np.asarray(d) / np.linalg.norm(d))
            if wi[2] <= 0:
                continue
            f = trilinear(table, valid, *half_diff(wi, wo))
            expected += f * wi[2] * np.asarray(e)
        assert expected.max() > 0
        np.testing.assert_allclose(img[row, col, :3], expected, rtol=1e-5, err_msg=f"{name} pixel {row},{col}")
        checked += 1
    assert checked == 8


def test_invalid_samples_contribute_zero_and_are_counted():
    values, valid = lambert_table((0.5, 0.5, 0.5))
    valid[:] = 0
    img, info = _native.render_sphere(values, valid, 32, 32, lights=LIGHTS[:1], return_info=True)
    assert info["evaluations"] > 300
    assert info["invalid_evaluations"] == info["evaluations"]
    assert np.all(img[..., :3] == 0)


def test_sky_environment_equals_its_light_list():
    values, valid = lambert_table((0.6, 0.6, 0.6))
    sky = _native.sky_lights()
    assert len(sky) == 128
    dirs = np.array([d for d, _ in sky])
    assert np.all(dirs[:, 1] > 0)
    a = _native.render_sphere(values, valid, 40, 40, environment="sky")
    b = _native.render_sphere(values, valid, 40, 40, lights=sky)
    np.testing.assert_array_equal(a, b)


def test_bad_arguments_raise_invalid_argument():
    values, valid = lambert_table((0.5, 0.5, 0.5))
    with pytest.raises(_native.InvalidArgument, match=r"\(3, 90, 90, 180\)"):
        _native.render_sphere(values[:2], valid)
    with pytest.raises(_native.InvalidArgument, match=r"\(90, 90, 180\)"):
        _native.render_sphere(values, valid[:, :, :10])
    with pytest.raises(_native.InvalidArgument, match="unknown environment"):
        _native.render_sphere(values, valid, 8, 8, environment="studio")
    with pytest.raises(_native.InvalidArgument, match="light 0 has direction"):
        _native.render_sphere(values, valid, 8, 8, lights=[((0, 0, 0), (1, 1, 1))])
    with pytest.raises(_native.InvalidArgument, match="image size"):
        _native.render_sphere(values, valid, 0, 8)


def test_tone_map_matches_srgb_formula_and_keeps_alpha():
    rng = np.random.default_rng(0)
    img = rng.uniform(-0.2, 1.5, (5, 7, 4)).astype(np.float32)
    out = _native.tone_map_srgb(img, 0.5)
    v = np.clip(img[..., :3].astype(np.float64) * 2**0.5, 0, 1)
    ref = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(out[..., :3], ref, atol=2e-7)
    np.testing.assert_array_equal(out[..., 3], img[..., 3])
    flat = _native.tone_map_srgb(np.array([0.0, 1.0, 4.0], np.float32), 0.0)
    np.testing.assert_allclose(flat, [0.0, 1.0, 1.0], atol=1e-7)


def test_lab_and_ciede2000():
    rng = np.random.default_rng(1)
    rgb = rng.uniform(0, 1, (50, 3))
    m = np.array(
        [[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750], [0.0193339, 0.1191920, 0.9503041]]
    )
    xyz = rgb @ m.T / m.sum(axis=1)
    f = np.where(xyz > 216 / 24389, np.cbrt(xyz), (24389 / 27 * xyz + 16) / 116)
    lab = np.stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])], axis=1)
    np.testing.assert_allclose(_native.linear_srgb_to_lab(rgb), lab, atol=1e-9)
    # Sharma, Wu, Dalal (2005) pairs 1, 17, 25, 34.
    lab1 = np.array([[50, 2.6772, -79.7751], [50, 2.5, 0], [60.2574, -34.0099, 36.2677], [2.0776, 0.0795, -1.1350]])
    lab2 = np.array([[50, 0, -82.7485], [73, 25, -18], [60.4626, -34.1751, 39.4387], [0.9033, -0.0636, -0.5514]])
    np.testing.assert_allclose(_native.ciede2000(lab1, lab2), [2.0425, 27.1492, 1.2644, 0.9082], atol=5e-5)
    with pytest.raises(_native.InvalidArgument, match="same number of rows"):
        _native.ciede2000(lab1, lab2[:2])


def test_env_albedo_nodes_agree_with_per_pixel_quadrature_on_real_material(merl_nbrdf_dir):
    """The isotropic shortcut against the per-pixel quadrature on a measured metal (theta_o < 80)."""
    table = tabulate_nbrdf(load_nbrdf_weights(merl_nbrdf_dir / "alum-bronze.h5"))
    valid = np.ones((90, 90, 180), np.uint8)
    per_pixel = _native.render_sphere(table, valid, 32, 32, environment=1.0)
    fast = _native.render_sphere(table, valid, 32, 32, environment=1.0, env_albedo_nodes=256)
    n, inside = pixel_normals(32, 32)
    sel = inside & (n[..., 2] > np.cos(np.radians(80)))
    rel = np.abs(fast[sel, :3] / per_pixel[sel, :3] - 1)
    assert rel.max() < 5e-3
    # Physically a passive surface: directional albedo below 1.
    assert per_pixel[sel, :3].max() < 1.0
