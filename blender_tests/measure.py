"""How the Blender tests measure a render of the measurement scene (render_scene.build_scene): against
brdfmix's own renderer of the lobe model the material evaluates, on the pixels both light well."""

import math

import numpy as np

from brdfmix.blender import render_scene
from brdfmix.core import bridge
from brdfmix.core.native import native


def compare(got, model, lights, size):
    """(relative RMSE, CIEDE2000 mean, CIEDE2000 95th percentile) of a Blender render `got` (size x size
    linear RGB) lit by the first of `lights`, against bridge.render_model of `model`, over the sphere's
    pixels within 80 deg of the view and facing that light."""
    want = bridge.render_model(model, size=size, lights=lights, margin=render_scene.MARGIN, supersampling=3)[..., :3]
    n, inside = bridge.sphere_normals(size, render_scene.MARGIN)
    d = np.asarray(lights[0][0]) / np.linalg.norm(lights[0][0])
    mask = inside & (n[..., 2] > math.cos(math.radians(80))) & ((n @ d) > 0.05)
    assert mask.sum() > 0.3 * size * size
    g, w = got[mask], want[mask].astype(float)
    rel = math.sqrt(np.sum((g - w) ** 2) / np.sum(w**2))
    s = bridge.exposure_scale(w[None])
    de = np.asarray(
        native.ciede2000(
            native.linear_srgb_to_lab(np.clip(g * s, 0, 1)), native.linear_srgb_to_lab(np.clip(w * s, 0, 1))
        )
    )
    return rel, float(de.mean()), float(np.percentile(de, 95))
