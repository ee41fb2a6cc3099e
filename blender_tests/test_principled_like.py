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
import measure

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
    rel_rmse, de_mean, de_p95 = measure.compare(got, model, lights, SIZE)
    print(f"rel RMSE {rel_rmse:.4f}, dE mean {de_mean:.3f}, p95 {de_p95:.3f}")
    assert rel_rmse < 0.02
    assert de_mean < 0.5
    assert de_p95 < 1.5
