"""A model with Fresnel terms survives the bridge: baked to a LUT, built as the node group (per lobe
Glossy(g) + Mix Shader(w, nothing, Principled(C)), node_group.py) and rendered in Cycles, it shows
what brdfmix's renderer computes for the same baked model (bridge.render_model), which evaluates
c_k GGX + c_fk S(wi.h; ior) GGX directly (lobe_model.h).

Two models, both inside the renderable set (check_fresnel_renderable):
- a synthetic one whose red channel is the Fresnel term alone (through the Principled's S part and
  the Mix factor; compared on its own, so a wrong IOR, Principled input or factor cannot pass), while
  green and blue also go through the Principled's F0 part, the Glossy and the diffuse;
- yellow-phenolic (built-in) fitted with Fresnel IOR 1.5 by the renderable fit (fresnel_renderable):
  what `brdfmix fidelity --fresnel-ior` and bridge.fit_material bake. (The metallic paints put theirs on a lobe of alpha 0.003, whose one-pixel
  highlight the two pixel filters render differently: measured rel RMSE 0.32 under sun120, as
  docs/FIDELITY.md reports for such lobes without Fresnel terms.)
Tolerances are test_fitted_material's for Cycles (rel RMSE < 2%, dE00 mean < 0.5, p95 < 1.5), for the
same reasons (one delta sun, no noise; the pixel filter and the polygonal sphere remain). One sun
fixes wi.h over the image (orthographic camera), so the sky dome adds every half-angle (its
tolerances are the dome test's: Cycles noise at 256 samples).
EEVEE approximates the Principled and the Glossy differently (split sum, LTC): only that it compiles
and renders a finite, lit image is checked."""

import numpy as np
import pytest

import bpy
import brdfmix
from brdfmix.blender import node_group, render_scene
from brdfmix.core import bridge
from brdfmix.core.native import native
from test_fitted_material import SIZE, TOLERANCE, _compare, compared_pixels, render_under_dome

IOR = 1.5
SETUPS = {  # direction to the sun, irradiance: beside and behind the sphere (grazing wi.h: S large)
    "sun75": [((0.91, 0.34, 0.24), 3.0)],
    "sun120": [((0.81, 0.34, -0.47), 3.0)],
}


def _synthetic(smith):
    """Red is pure Fresnel: the broad lobe's Fresnel colour has its largest channel in red (C_R = 0,
    so the Principled gives w S GGX there and the Glossy g_R = 0), and no other term has any red. Green
    and blue go through the Principled's F0 part, the Glossy and the diffuse."""
    n_bins = 8
    cf = np.zeros((2, n_bins, 3))
    cf[1] = np.linspace([0.95, 0.55, 0.15], [0.7, 0.35, 0.1], n_bins)
    lobes = np.zeros((2, n_bins, 3))
    lobes[0] = [0.0, 0.3, 0.3]
    lobes[1] = cf[1].max(axis=1, keepdims=True) - cf[1] + [0.0, 0.05, 0.05]
    return {
        "alphas": np.array([0.08, 0.45]),
        "diffuse": np.tile([0.0, 0.05, 0.08], (n_bins, 1)),
        "lobes": lobes,
        "smith_g": smith,
        "fresnel_ior": IOR,
        "fresnel": cf,
    }


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    smith = bridge.smith_for_blender(bpy.app.version)
    values, valid = brdfmix.open_database("builtin").table("yellow-phenolic")
    fit = native.fit_lobes(values, valid, n_lobes=2, n_bins=16, smith_g=smith, fresnel_ior=IOR, fresnel_renderable=True)
    assert np.asarray(fit["fresnel"]).max() > 0.05  # the fit uses the term, so the test exercises it
    out = tmp_path_factory.mktemp("fresnel")
    baked = {}
    for name, model in (("synthetic", _synthetic(smith)), ("yellow-phenolic", fit)):
        exr, side = bridge.bake(model, out, name)
        baked[name] = (exr, bridge.read_baked(exr, side))
    return baked


def _material(name, exr, model):
    image = node_group.load_lut_image(exr, name=name + " lut")
    group = node_group.build_node_group(name, image, model["alphas"], fresnel_ior=model["fresnel_ior"])
    return node_group.new_material(name, group)


def _render(name, exr, model, lights, engine, samples):
    render_scene.build_scene(
        _material(name, exr, model),
        size=SIZE,
        lights=lights,
        engine=engine,
        samples=samples,
        margin=render_scene.MARGIN,
        shadows=False,
    )
    return render_scene.render_pixels()[..., :3].astype(float)


@pytest.mark.parametrize("setup", list(SETUPS))
@pytest.mark.parametrize("name", ["synthetic", "yellow-phenolic"])
def test_cycles_renders_the_fresnel_model_like_our_renderer(models, name, setup):
    exr, model = models[name]
    assert model["fresnel_ior"] == IOR and model["fresnel"].max() > 0.1
    lights = SETUPS[setup]
    got = _render(name, exr, model, lights, "CYCLES", 64)
    want = bridge.render_model(model, size=SIZE, lights=lights, margin=render_scene.MARGIN, supersampling=3)[..., :3]
    mask = compared_pixels(lights)
    assert mask.sum() > 0.1 * SIZE * SIZE
    rel_rmse, de = _compare(got, want, mask)
    no_fresnel = dict(model, fresnel=np.zeros_like(model["fresnel"]))
    without = bridge.render_model(no_fresnel, size=SIZE, lights=lights, margin=render_scene.MARGIN, supersampling=3)
    rel_without, de_without = _compare(without[..., :3], want, mask)
    r_got, r_want = got[..., 0][mask], want[..., 0][mask]
    rel_red = float(np.sqrt(np.sum((r_got - r_want) ** 2) / max(np.sum(r_want**2), 1e-30)))
    print(
        f"bridge dE {name} {setup} Blender {bpy.app.version_string}: rel RMSE {rel_rmse:.4f}, dE mean "
        f"{de.mean():.3f}, p95 {np.percentile(de, 95):.3f}, red rel RMSE {rel_red:.4f} (ours without the Fresnel terms: rel RMSE "
        f"{rel_without:.4f}, dE mean {de_without.mean():.3f})"
    )
    max_rel, max_de, max_p95 = TOLERANCE["CYCLES"]
    # yellow-phenolic's highlight (alpha 0.039) peaks at ~70 where most pixels are < 1: the pixel filters'
    # sampling of that one peak decides its rel RMSE (Blender 5.0, sun120: 0.025 at 64 samples, 0.020 at
    # 256, mean ratio 1.0015), so it gets 3%; dE (after exposure) is unaffected.
    assert rel_rmse < (max_rel if name == "synthetic" else 0.03)
    assert de.mean() < max_de
    assert np.percentile(de, 95) < max_p95
    if name == "synthetic":  # red is the Fresnel term alone, through the Principled and the Mix factor
        assert want[..., 0][mask].max() > 1e-3 and without[..., 0].max() == 0
        assert rel_red < max_rel


def test_the_node_group_has_one_mix_and_principled_per_lobe(models):
    exr, model = models["synthetic"]
    _material("wiring", exr, model)
    nodes = bpy.data.node_groups[node_group.GROUP_PREFIX + "wiring"].nodes
    kinds = [n.bl_idname for n in nodes]
    assert kinds.count("ShaderNodeBsdfPrincipled") == 2 and kinds.count("ShaderNodeMixShader") == 2
    glossy = sum(k in ("ShaderNodeBsdfGlossy", "ShaderNodeBsdfAnisotropic") for k in kinds)  # 4.0+: one node
    assert glossy == 2 and kinds.count("ShaderNodeTexImage") == 5
    for mix in (n for n in nodes if n.bl_idname == "ShaderNodeMixShader"):
        assert not mix.inputs[1].is_linked and mix.inputs[2].is_linked and mix.inputs["Fac"].is_linked
    for p in (n for n in nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"):
        assert p.distribution == "GGX"


def test_eevee_compiles_and_renders_the_fresnel_model(models):
    exr, model = models["yellow-phenolic"]
    lights = SETUPS["sun75"]
    got = _render("eevee", exr, model, lights, "EEVEE", 4)
    mask = compared_pixels(lights)
    assert np.all(np.isfinite(got))
    want = bridge.render_model(model, size=SIZE, lights=lights, margin=render_scene.MARGIN)[..., :3]
    ratio = got[mask].mean() / want[mask].mean()
    print(f"EEVEE / ours mean ratio {ratio:.3f}")
    assert 0.5 < ratio < 2.0  # lit, at the brightness of the model (EEVEE approximates both closures)


@pytest.mark.parametrize("name", ["synthetic", "yellow-phenolic"])
def test_cycles_under_the_sky_dome_renders_the_fresnel_model_like_our_renderer(models, name):
    """The dome lights every half-angle, grazing ones included (S near 1), which one sun cannot.
    Tolerances: test_fitted_material's dome test (Cycles noise at 256 samples)."""
    exr, model = models[name]
    got, want, mask = render_under_dome(_material(name + " dome", exr, model), model, "CYCLES", 256)
    rel_rmse, de = _compare(got, want, mask)
    print(f"bridge dE {name} dome Blender {bpy.app.version_string}: rel RMSE {rel_rmse:.4f}, dE mean {de.mean():.3f}")
    assert rel_rmse < 0.03
    assert de.mean() < 0.5
    assert np.percentile(de, 95) < 1.5
