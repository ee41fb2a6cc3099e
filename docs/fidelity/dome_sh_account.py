#!/usr/bin/env python3
"""Why EEVEE's Lambert under the sky dome is far from the closed form: EEVEE keeps a world's diffuse
light as a first-order spherical-harmonic probe (4 coefficients per channel: HL2 in 3.4, L1 in EEVEE
Next). This projects the dome (native.sky_dome_radiance) onto spherical harmonics of order 1 and 2,
shades the calibration's Lambert sphere with the band-limited irradiance (Ramamoorthi & Hanrahan's
A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4) and compares it with the exact irradiance of our renderer
(the fidelity reference: dome quadrature at every pixel), pixels and dE00 as in the report.

    python docs/fidelity/dome_sh_account.py
"""

import numpy as np
from brdfmix.core import bridge, fidelity
from brdfmix.core.fidelity import run as frun
from brdfmix.core.native import native

SIZE = 64


def sh_basis(d):
    """Real spherical harmonics up to l = 2 at unit directions d (n, 3): (n, 9)."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    return np.stack(
        [
            0.282095 * np.ones_like(x),
            0.488603 * y,
            0.488603 * z,
            0.488603 * x,
            1.092548 * x * y,
            1.092548 * y * z,
            0.315392 * (3 * z * z - 1),
            1.092548 * x * z,
            0.546274 * (x * x - y * y),
        ],
        axis=1,
    )


def main():
    # Fibonacci sphere: 200k near-uniform directions, each of solid angle 4 pi / n
    n = 200_000
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    dirs = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    L = np.asarray(native.sky_dome_radiance(np.ascontiguousarray(dirs)))
    Y = sh_basis(dirs)
    coeff = Y.T @ L * (4 * np.pi / n)  # (9, 3)
    band = np.array([np.pi] + [2 * np.pi / 3] * 3 + [np.pi / 4] * 5)
    albedo = np.array(fidelity.CALIBRATION_ALBEDO)
    cal = bridge.lambert_model(albedo)
    ref = bridge.render_model(
        cal, size=SIZE, environment="dome", env_samples=frun.ENV_NODES_REFERENCE, margin=bridge.MARGIN
    )
    normals, inside = bridge.sphere_normals(SIZE, bridge.MARGIN)
    mask = fidelity.comparison_mask(SIZE)
    Yn = sh_basis(normals.reshape(-1, 3))
    for order, k in ((1, 4), (2, 9)):
        E = np.maximum(Yn[:, :k] @ (band[:k, None] * coeff[:k]), 0.0)
        img = np.zeros_like(ref)
        img[..., :3] = (albedo / np.pi * E).reshape(SIZE, SIZE, 3) * inside[..., None]
        m = fidelity.image_metrics(img, ref, mask)
        print(
            f"order {order} ({k} coefficients): Lambert env dE00 {np.mean(m['delta_e']):.2f}, "
            f"rel RMSE {m['rel_rmse']:.3f}"
        )


if __name__ == "__main__":
    main()
