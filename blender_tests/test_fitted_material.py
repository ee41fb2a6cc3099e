"""A real fitted material survives the bridge: gold-satin (built-in) fitted with 2 GGX lobes + Lambert,
baked to a LUT, built as the node-group material and rendered in Cycles and EEVEE, shows what
brdfmix's renderer computes for the FITTED model (bridge.render_model) with the same camera framing.

Tolerances, and why:
- Cycles: sun lamps of angle 0 are delta lights, so one lamp gives no Monte Carlo noise (measured rel
  RMSE 0.004); with L lamps Cycles 3.4 samples one lamp per path (rel RMSE 0.028 for two lamps at 64
  samples), so we render 64 L^2 samples to keep that noise under 2%. What remains is the pixel filter (Cycles' box filter over jittered sub-pixel positions vs our 3x3
  supersampling), the polygonal sphere (smooth-shaded normals of a 192-segment UV sphere) and float32
  texture filtering. Relative RMSE over the compared pixels < 2%, CIEDE2000 mean < 0.5 (invisible)
  and 95th percentile < 1.5.
- EEVEE evaluates GGX under lamps with its LTC fit instead of the BSDF, and its Lambert exactly:
  measured rel RMSE 0.022, dE mean 0.59, p95 1.15 on Blender 3.4; allowed 0.05 / 1.0 / 2.0 (dE < 1 is
  docs/BLENDER.md's 'excellent' band).
Compared pixels: those whose footprint lies on the sphere, theta_o < 80 deg, lit with cos(theta_i) > 0.05.

The sky dome (the fidelity benchmark's environment) built as a world node tree: Cycles samples it by
importance, so at 256 samples its noise is rel RMSE 0.006-0.012, dE 0.14-0.27 (measured on four MERL
fits); allowed 0.03 / 0.5 / 1.5. EEVEE lights a world with precomputed low-order diffuse and filtered
specular probes, not the BSDF (a Lambert sphere under the dome: rel RMSE 0.20 against Cycles), so
for EEVEE only the wiring is checked: the mean over the sphere within 5% of ours, which a wrongly
oriented world (the dome's up is the scene's +y) fails by far more."""

import math

import numpy as np
import pytest

import bpy
import brdfmix
from brdfmix.blender import node_group, render_scene
from brdfmix.core import bridge
from brdfmix.core.native import native

SIZE = 64
LIGHTS = {
    "one sun": [((0.34, 0.34, 0.876), 3.0)],
    "two suns": [((-0.5, 0.3, 0.81), (2.0, 1.8, 1.6)), ((0.77, 0.2, 0.6), (0.8, 1.0, 1.4))],
}
TOLERANCE = {"CYCLES": (0.02, 0.5, 1.5), "EEVEE": (0.05, 1.0, 2.0)}  # rel RMSE, dE mean, dE p95


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    values, valid = brdfmix.open_database("builtin").table("gold-satin")
    smith = bridge.smith_for_blender(bpy.app.version)
    model = bridge.fit_material(values, valid, n_lobes=2, n_bins=16, smith_g=smith)
    out = tmp_path_factory.mktemp("fitted")
    exr, side = bridge.bake(model, out, "gold-satin")
    return exr, bridge.read_baked(exr, side)


def compared_pixels(lights):
    n, inside = bridge.sphere_normals(SIZE, render_scene.MARGIN)
    mask = inside & (n[..., 2] > math.cos(math.radians(80)))
    lit = np.zeros(mask.shape, bool)
    for d, _ in lights:
        d = np.asarray(d) / np.linalg.norm(d)
        lit |= (n @ d) > 0.05
    return mask & lit


def _gold_satin_material(exr, model):
    image = node_group.load_lut_image(exr, name="gold-satin lut")
    return node_group.new_material("gold-satin", node_group.build_node_group("gold-satin", image, model["alphas"]))


def _compare(got, want, mask):
    """(rel RMSE, per-pixel CIEDE2000 after the reference's exposure) over the masked pixels."""
    g, w = got[mask].astype(float), want[mask].astype(float)
    rel_rmse = math.sqrt(np.sum((g - w) ** 2) / np.sum(w**2))
    s = bridge.exposure_scale(w[None])
    de = np.asarray(
        native.ciede2000(
            native.linear_srgb_to_lab(np.clip(g * s, 0, 1)), native.linear_srgb_to_lab(np.clip(w * s, 0, 1))
        )
    )
    return rel_rmse, de


@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
@pytest.mark.parametrize("setup", list(LIGHTS))
def test_fitted_gold_satin_matches_our_renderer_of_the_fitted_model(fitted, engine, setup):
    exr, model = fitted
    lights = LIGHTS[setup]
    render_scene.build_scene(
        _gold_satin_material(exr, model),
        size=SIZE,
        lights=lights,
        engine=engine,
        samples=64 * len(lights) ** 2,
        margin=render_scene.MARGIN,
        shadows=False,
    )
    got = render_scene.render_pixels()[..., :3].astype(float)
    want = bridge.render_model(model, size=SIZE, lights=lights, margin=render_scene.MARGIN, supersampling=3)[..., :3]
    mask = compared_pixels(lights)
    assert mask.sum() > 0.3 * SIZE * SIZE
    rel_rmse, de = _compare(got, want, mask)
    print(f"{engine} {setup}: rel RMSE {rel_rmse:.4f}, dE mean {de.mean():.3f}, p95 {np.percentile(de, 95):.3f}")
    max_rel, max_de, max_p95 = TOLERANCE[engine]
    assert rel_rmse < max_rel
    assert de.mean() < max_de
    assert np.percentile(de, 95) < max_p95


def test_camera_framing_is_the_renderers():
    """A white Lambert sphere under a frontal sun: Blender's coverage per pixel equals the analytic
    area of the unit disc inside each pixel for our framing (2% margin)."""
    mat = bpy.data.materials.new("white")
    mat.diffuse_color = (1, 1, 1, 1)
    render_scene.build_scene(
        mat,
        size=SIZE,
        lights=[((0, 0, 1), 1.0)],
        engine="CYCLES",
        samples=64,
        margin=render_scene.MARGIN,
        shadows=False,
    )
    alpha = render_scene.render_pixels()[..., 3]
    # Our renderer's coverage with 8x8 supersampling is the disc area per pixel to about 1/64.
    _, info = native.render_lobe_sphere(
        bridge.lambert_model(1.0),
        width=SIZE,
        height=SIZE,
        margin=render_scene.MARGIN,
        supersampling=8,
        return_info=True,
    )
    ours = native.render_lobe_sphere(
        bridge.lambert_model(1.0), width=SIZE, height=SIZE, margin=render_scene.MARGIN, supersampling=8
    )[..., 3]
    assert info["pixel_size"] * SIZE == pytest.approx(render_scene.ortho_scale(render_scene.MARGIN))
    assert np.abs(alpha - ours).max() < 0.12  # polygonal silhouette + 64 jittered samples
    assert abs(alpha.sum() - ours.sum()) < 0.01 * ours.sum()


def render_under_dome(material, model, engine, samples):
    """(Blender's render of `material` under the sky dome world, our renderer's of `model`, the pixels
    compared: the sphere's footprint with theta_o < 80 degrees)."""
    render_scene.build_scene(
        material,
        size=SIZE,
        engine=engine,
        samples=samples,
        margin=render_scene.MARGIN,
        shadows=False,
        dome=native.sky_dome(),
    )
    got = render_scene.render_pixels()[..., :3].astype(float)
    want = bridge.render_model(model, size=SIZE, environment="dome", env_samples=2048, margin=render_scene.MARGIN)
    n, inside = bridge.sphere_normals(SIZE, render_scene.MARGIN)
    return got, want[..., :3], inside & (n[..., 2] > math.cos(math.radians(80)))


@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
def test_fitted_gold_satin_under_the_sky_dome_world_matches_our_renderer(fitted, engine):
    exr, model = fitted
    got, want, mask = render_under_dome(
        _gold_satin_material(exr, model), model, engine, 256 if engine == "CYCLES" else 16
    )
    ratio = got[mask].mean() / want[mask].mean()
    rel_rmse, de = _compare(got, want, mask)
    print(
        f"{engine} dome: mean ratio {ratio:.4f}, rel RMSE {rel_rmse:.4f}, dE mean {de.mean():.3f}, "
        f"p95 {np.percentile(de, 95):.3f}"
    )
    assert abs(ratio - 1) < 0.05
    if engine == "CYCLES":
        assert rel_rmse < 0.03
        assert de.mean() < 0.5
        assert np.percentile(de, 95) < 1.5
