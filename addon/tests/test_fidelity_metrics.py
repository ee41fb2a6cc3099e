"""The directional-albedo metric of the fidelity benchmark (fidelity.albedo_ring_error) against
closed forms: it removes zero-mean pixel noise within rings of equal theta_o, keeps real errors."""

import math

import numpy as np
import pytest

from brdfmix.core import bridge, fidelity

SIZE = 64


def _white_world_image(albedo_of_cos):
    """An image whose pixels are a function of cos(theta_o) only, as a white world makes them."""
    n, _ = bridge.sphere_normals(SIZE)
    img = np.zeros((SIZE, SIZE, 4))
    img[..., :3] = albedo_of_cos(n[..., 2])[..., None] * np.array([0.9, 0.6, 0.3])
    return img


def test_ring_error_of_a_scaled_albedo_is_the_scale():
    ref = _white_world_image(lambda c: 0.5 + 0.3 * c)
    mask = fidelity.comparison_mask(SIZE)
    assert fidelity.albedo_ring_error(ref * 0.97, ref, mask) == pytest.approx(0.03, rel=1e-9)
    assert fidelity.albedo_ring_error(ref, ref, mask) == 0.0


def test_ring_error_removes_zero_mean_noise_that_the_pixel_error_counts():
    ref = _white_world_image(lambda c: 0.5 + 0.3 * c)
    mask = fidelity.comparison_mask(SIZE)
    n, _ = bridge.sphere_normals(SIZE)
    ring = np.minimum((n[..., 2] * fidelity.ALBEDO_RINGS).astype(int), fidelity.ALBEDO_RINGS - 1)
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 0.05, (SIZE, SIZE))
    # Make the noise exactly zero-mean over the masked pixels of each ring.
    for r in np.unique(ring[mask]):
        sel = mask & (ring == r)
        noise[sel] -= noise[sel].mean()
    noisy = ref.copy()
    noisy[..., :3] += noise[..., None] * 0.5  # additive: zero-mean per ring in every channel
    assert fidelity.albedo_error(noisy, ref, mask) > 0.02
    assert fidelity.albedo_ring_error(noisy, ref, mask) < 1e-12


def test_ring_error_sees_an_error_confined_to_grazing_views():
    ref = _white_world_image(lambda c: 0.5 + 0.0 * c)
    test = _white_world_image(lambda c: np.where(c < 0.5, 0.4, 0.5))
    mask = fidelity.comparison_mask(SIZE)
    n, _ = bridge.sphere_normals(SIZE)
    grazing = mask & (n[..., 2] < 0.5)
    # Rings do not straddle cos_o = 0.5 (24 rings: boundary 12/24), so the closed form is the
    # fraction of masked pixels below 0.5 times the 20% deficit.
    want = 0.2 * grazing.sum() / mask.sum()
    assert fidelity.albedo_ring_error(test, ref, mask) == pytest.approx(want, rel=1e-9)
    assert math.isclose(fidelity.albedo_error(test, ref, mask), want, rel_tol=1e-9)
