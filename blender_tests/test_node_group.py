"""The LUT node group renders what the model says, in Cycles and EEVEE.

Expected pixels come from closed forms written here (Lambert; GGX with height-correlated Smith
masking, Walter et al. 2007; Ashikhmin velvet as Cycles states it), not from brdfmix: they check
Blender's side of the bridge."""

import math
import os

import numpy as np
import pytest

import bpy
from brdfmix.blender import compat, node_group, render_scene
from brdfmix.core.native import native

SIZE = 64
P = 4  # rows per term


def write_lut(path, colours, n_bins=8):
    """colours: (K+1, 3) constant colours per term -> EXR in the lut.h layout."""
    n_terms = len(colours)
    img = np.zeros((n_terms * P, n_bins, 3), np.float32)
    for t, c in enumerate(colours):
        img[(n_terms - 1 - t) * P : (n_terms - t) * P, :, :] = c  # file rows top first; term 0 at the bottom
    native.write_image(str(path), img)


def ggx_model(n, wo, l, alpha):
    """f * cos(theta_i) of a GGX lobe (no Fresnel), height-correlated Smith G2."""
    h = l + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    cos_i, cos_o, cos_h = (np.sum(n * v, axis=-1) for v in (np.broadcast_to(l, n.shape), wo, h))
    a2 = alpha * alpha
    d = a2 / (math.pi * (cos_h**2 * (a2 - 1) + 1) ** 2)

    def lam(c):
        c = np.clip(c, 1e-6, 1)
        t2 = (1 - c * c) / (c * c)
        return (-1 + np.sqrt(1 + a2 * t2)) / 2

    g2 = 1 / (1 + lam(cos_i) + lam(cos_o))
    f = d * g2 / (4 * np.clip(cos_i, 1e-6, None) * np.clip(cos_o, 1e-6, None))
    return np.where((cos_i > 0) & (cos_o > 0), f * cos_i, 0.0)


def velvet_model(n, wo, l, sigma):
    """f * cos(theta_i) of an Ashikhmin velvet lobe: D = exp(-cot^2 theta_h / s^2) / (pi s^2 sin^4 theta_h),
    G = min(1, 2 cos_h cos_i / cos_d, 2 cos_h cos_o / cos_d), f = D G / (4 cos_i cos_o)."""
    h = l + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    cos_i, cos_o, cos_h = (np.sum(n * v, axis=-1) for v in (np.broadcast_to(l, n.shape), wo, h))
    cos_d = np.sum(np.broadcast_to(l, n.shape) * h, axis=-1)
    s2 = sigma * sigma
    sin2 = np.clip(1 - cos_h**2, 1e-9, None)
    d = np.exp(-(cos_h**2) / sin2 / s2) / (math.pi * s2 * sin2**2)
    k = 2 * cos_h / np.clip(cos_d, 1e-6, None)
    g = np.minimum(1, np.minimum(k * cos_i, k * cos_o))
    f = d * g / (4 * np.clip(cos_i, 1e-6, None) * np.clip(cos_o, 1e-6, None))
    return np.where((cos_i > 0) & (cos_o > 0), f * cos_i, 0.0)


def make_material(tmp_path, colours, alphas, sheen_sigma=0.0):
    path = tmp_path / "lut.exr"
    write_lut(path, colours)
    image = node_group.load_lut_image(path, name="test lut")
    group = node_group.build_node_group("test", image, alphas, sheen_sigma=sheen_sigma)
    return node_group.new_material("test material", group)


LIGHT = np.array([0.4, 0.5, 0.768])
LIGHT = LIGHT / np.linalg.norm(LIGHT)
E = 3.0


def expected_and_mask(model):
    n, inside = render_scene.pixel_normals(SIZE)
    wo = np.broadcast_to(np.array([0.0, 0.0, 1.0]), n.shape)
    value = model(n, wo)
    r = np.linalg.norm(n[..., :2], axis=-1)
    mask = inside & (r < 0.9) & (np.sum(n * LIGHT, axis=-1) > 0.25)
    return value, mask


@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
def test_lambert_calibration(tmp_path, engine):
    albedo = np.array([0.6, 0.4, 0.2])
    material = make_material(tmp_path, [albedo, [0, 0, 0]], [0.1])
    render_scene.build_scene(material, size=SIZE, lights=[(LIGHT, E)], engine=engine, samples=16)
    for obj in bpy.context.scene.objects:
        if obj.type == "LIGHT":
            obj.data.use_shadow = False
    pixels = render_scene.render_pixels()
    expected, mask = expected_and_mask(lambda n, wo: albedo * E / math.pi * np.clip(n @ LIGHT, 0, None)[..., None])
    rel = np.abs(pixels[..., :3] - expected) / expected.clip(1e-3)
    assert np.median(rel[mask]) < 0.01, np.median(rel[mask])
    assert np.percentile(rel[mask], 95) < 0.03


@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
def test_glossy_lobe_is_ggx_with_alpha_roughness_squared(tmp_path, engine):
    alpha = 0.3
    colour = np.array([0.9, 0.7, 0.5])
    material = make_material(tmp_path, [[0, 0, 0], colour], [alpha])
    render_scene.build_scene(material, size=SIZE, lights=[(LIGHT, E)], engine=engine, samples=32)
    for obj in bpy.context.scene.objects:
        if obj.type == "LIGHT":
            obj.data.use_shadow = False
    pixels = render_scene.render_pixels()
    expected, mask = expected_and_mask(lambda n, wo: colour * E * ggx_model(n, wo, LIGHT, alpha)[..., None])
    mask &= expected[..., 1] > 0.05 * expected[..., 1].max()
    rel = np.abs(pixels[..., :3] - expected) / expected.clip(1e-3)
    tolerance = 0.03 if engine == "CYCLES" else 0.10  # EEVEE's GGX uses a split-sum approximation
    assert np.median(rel[mask]) < tolerance, np.median(rel[mask])


def test_sheen_lobe_is_cycles_ashikhmin_velvet(tmp_path):
    """The node group's sheen term is the velvet closure of this Blender (Velvet BSDF before 4.0, Sheen
    BSDF with the Ashikhmin distribution from 4.0) reading the LUT's last term. Cycles only: EEVEE
    shades both as a diffuse closure."""
    sigma = 0.4
    colour = np.array([0.8, 0.5, 0.9])
    material = make_material(tmp_path, [[0, 0, 0], [0, 0, 0], colour], [0.2], sheen_sigma=sigma)
    kinds = {n.bl_idname for n in bpy.data.node_groups["brdfmix test"].nodes}
    assert ("ShaderNodeBsdfSheen" if compat.blender_version() >= (4, 0) else "ShaderNodeBsdfVelvet") in kinds
    render_scene.build_scene(material, size=SIZE, lights=[(LIGHT, E)], engine="CYCLES", samples=64)
    for obj in bpy.context.scene.objects:
        if obj.type == "LIGHT":
            obj.data.use_shadow = False
    pixels = render_scene.render_pixels()
    expected, mask = expected_and_mask(lambda n, wo: colour * E * velvet_model(n, wo, LIGHT, sigma)[..., None])
    mask &= expected[..., 0] > 0.05 * expected[..., 0].max()
    assert mask.sum() > 200
    rel = np.abs(pixels[..., :3] - expected) / expected.clip(1e-3)
    assert np.median(rel[mask]) < 0.03, np.median(rel[mask])
    # Not the diffuse or GGX shape: the same colour as a Lambert would be off by far more.
    lam = colour * E / math.pi * np.clip(render_scene.pixel_normals(SIZE)[0] @ LIGHT, 0, None)[..., None]
    assert np.median((np.abs(lam - expected) / expected.clip(1e-3))[mask]) > 0.2


def test_packed_lut_survives_save_and_reload(tmp_path):
    material = make_material(tmp_path, [[0.5, 0.5, 0.5], [0.1, 0.1, 0.1]], [0.2])
    os.unlink(tmp_path / "lut.exr")  # the .blend must not need the file
    blend = tmp_path / "scene.blend"
    render_scene.build_scene(material, size=16)
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    image = bpy.data.images["test lut"]
    assert image.packed_file is not None
    pixels = np.empty(len(image.pixels), np.float32)
    image.pixels.foreach_get(pixels)
    np.testing.assert_allclose(np.unique(pixels.reshape(-1, 4)[:, 0]), [0.1, 0.5], rtol=1e-6)


def test_eevee_engine_id_is_detected():
    ids = compat.engine_ids()
    assert compat.eevee_engine_id() in ids
