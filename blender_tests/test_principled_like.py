"""The Principled-like baseline material (blender/principled_like.py: Diffuse + Glossy GGX with
Schlick's Fresnel on dot(Normal, Incoming) from math nodes) renders in Cycles what brdfmix's
renderer computes for the same parameters (core/principled_fit.lobe_model), with the camera and a
sun lamp of angle 0 (a delta light: no Monte Carlo noise). Tolerances as test_fitted_material.py's
Cycles ones (rel RMSE < 2%, dE mean < 0.5, p95 < 1.5): the Schlick curve is tabulated in 128 nodes
for our renderer, evaluated exactly by the nodes."""

import math

import numpy as np

import bpy
from brdfmix.blender import principled_like, render_scene
from brdfmix.core import bridge, principled_fit
from brdfmix.core.native import native

SIZE = 48


def test_principled_like_material_matches_our_renderer():
    smith = bridge.smith_for_blender(bpy.app.version)
    params = {"base": np.array([0.35, 0.2, 0.1]), "f0": np.array([0.04, 0.3, 0.6]), "alpha": 0.09}
    lights = [((0.5, 0.3, 0.81), 3.0)]
    material = principled_like.new_material("principled test", params["base"], params["f0"], math.sqrt(params["alpha"]))
    render_scene.build_scene(
        material, size=SIZE, lights=lights, engine="CYCLES", samples=64, margin=render_scene.MARGIN, shadows=False
    )
    got = render_scene.render_pixels()[..., :3].astype(float)
    model = principled_fit.lobe_model(params, smith)
    want = bridge.render_model(model, size=SIZE, lights=lights, margin=render_scene.MARGIN, supersampling=3)[..., :3]
    n, inside = bridge.sphere_normals(SIZE, render_scene.MARGIN)
    d = np.asarray(lights[0][0]) / np.linalg.norm(lights[0][0])
    mask = inside & (n[..., 2] > math.cos(math.radians(80))) & ((n @ d) > 0.05)
    assert mask.sum() > 0.3 * SIZE * SIZE
    g, w = got[mask], want[mask].astype(float)
    rel_rmse = math.sqrt(np.sum((g - w) ** 2) / np.sum(w**2))
    s = bridge.exposure_scale(w[None])
    de = np.asarray(
        native.ciede2000(
            native.linear_srgb_to_lab(np.clip(g * s, 0, 1)), native.linear_srgb_to_lab(np.clip(w * s, 0, 1))
        )
    )
    print(f"rel RMSE {rel_rmse:.4f}, dE mean {de.mean():.3f}, p95 {np.percentile(de, 95):.3f}")
    assert rel_rmse < 0.02
    assert de.mean() < 0.5
    assert np.percentile(de, 95) < 1.5
