"""The exported MaterialX document rendered by an independent renderer: MaterialX's own GLSL renderer
(PyPI's materialx, GenGlsl + MaterialXRenderGlsl, Mesa's OpenGL under Xvfb; mtlx_glsl_render.py),
compared by CIEDE2000 with brdfmix's renderer of the baked model, which Cycles matches to a median dE
of 0.05 (docs/FIDELITY.md, "Where it falls short").

MaterialX's GLSL multiplies every microfacet lobe by an energy compensation, 1 + F (1 - E) / E, with
F the lobe's colour and E a white GGX lobe's directional albedo at N.V (its mx_ggx_energy_compensation;
README "Two renderer differences to expect"). So the GLSL images are compared with our renderer twice:
with the baked model as Blender renders it, and with that compensation applied to its lobe colours.
E is computed here by a quadrature (GGX importance sampling of brdfmix's own lobe). The diffuse
MERL material has broad, bright lobes and shows the compensation; the metallic paint's are sharper.
The LUT reaches GLSL as a Radiance .hdr (8-bit mantissas): the tolerances allow for that."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from brdfmix.cli import main
from brdfmix.core import bridge
from brdfmix.core.fidelity.metrics import comparison_mask, image_metrics
from brdfmix.core.native import native

HERE = Path(__file__).resolve().parent
SIZE = 64
MATERIALS = ["white-fabric", "gold-metallic-paint"]
SETUPS = ("sun30", "sun75", "sun120")


def ggx_white_albedo(alpha, mu, n=192):
    """E(mu): the directional albedo of a white GGX lobe of this alpha (brdfmix's lobe, height-correlated
    Smith) at cos(theta_o) = mu, by n x n stratified GGX half-vector samples."""
    u1, u2 = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    u1, u2 = u1.ravel(), u2.ravel()
    tan2 = alpha * alpha * u1 / (1.0 - u1)
    cos_h = 1.0 / np.sqrt(1.0 + tan2)
    sin_h = np.sqrt(1.0 - cos_h**2)
    phi = 2 * np.pi * u2
    h = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], axis=1)
    wo = np.array([np.sqrt(1.0 - mu * mu), 0.0, mu])
    oh = h @ wo
    wi = 2 * oh[:, None] * h - wo
    ok = (oh > 0) & (wi[:, 2] > 1e-9)
    d = alpha * alpha / (np.pi * cos_h**4 * (alpha * alpha + tan2) ** 2)
    pdf = d * cos_h / (4 * np.where(ok, oh, 1.0))
    white = {
        "alphas": np.array([alpha]),
        "diffuse": np.zeros((4, 3)),
        "lobes": np.ones((1, 4, 3)),
        "smith_g": "height_correlated",
    }
    f = np.asarray(native.evaluate_lobes(white, wi[ok], np.broadcast_to(wo, wi[ok].shape)))[:, 0]
    return float(np.sum(f * wi[ok, 2] / pdf[ok]) / (n * n))


def compensated(model):
    """The model with MaterialX GLSL's energy compensation applied to each lobe's colour at its nodes."""
    out = dict(model)
    lobes = np.array(model["lobes"], dtype=np.float64)
    n_bins = lobes.shape[1]
    for k, alpha in enumerate(np.asarray(model["alphas"], dtype=np.float64)):
        for b in range(n_bins):
            e = ggx_white_albedo(alpha, (b + 0.5) / n_bins)
            lobes[k, b] *= 1.0 + lobes[k, b] * (1.0 - e) / e
    out["lobes"] = lobes
    return out


def test_the_albedo_quadrature_is_right_where_it_is_known():
    assert ggx_white_albedo(0.002, 0.7) == pytest.approx(1.0, abs=2e-3)  # a mirror reflects everything
    assert ggx_white_albedo(1.0, 0.5) < ggx_white_albedo(0.3, 0.5) < 1.0  # rough lobes lose energy


@pytest.fixture(scope="module")
def glsl_renders(merl_nbrdf_dir, tmp_path_factory):
    """{(name, setup): GLSL image, (name, "cycles", setup): Blender's, name: the baked model}."""
    from brdfmix.core import fidelity
    from test_mtlx import _bpy_with_osl

    xvfb = shutil.which("xvfb-run")
    assert xvfb, "xvfb-run is missing: install Debian's xvfb (tools/setup.sh does)"
    python = _bpy_with_osl()  # Cycles 4.5+: the height-correlated Smith masking the export is fitted with
    assert python, "no PyPI bpy: run BRDFMIX_BLENDER=1 tools/setup.sh (it makes build/venv-bpy-4.5)"
    out, nodes = {}, []
    for name in MATERIALS:
        folder = tmp_path_factory.mktemp(name)
        doc = folder / f"{name}.mtlx"
        assert main(["export-mtlx", str(merl_nbrdf_dir), name, "-o", str(doc)]) == 0
        model = bridge.read_baked(folder / f"{name}.exr", folder / f"{name}.json")
        nodes.append({"name": name, "exr": str(folder / f"{name}.exr"), "alphas": [float(a) for a in model["alphas"]]})
        for setup in SETUPS:
            (direction, irradiance) = bridge.light_setups()[setup][0]
            npy = folder / f"{setup}.npy"
            args = [str(doc), str(npy), str(SIZE), ",".join(map(repr, direction)), repr(float(irradiance[0]))]
            run = subprocess.run(
                [xvfb, "-a", sys.executable, str(HERE / "mtlx_glsl_render.py"), *args],
                capture_output=True,
                text=True,
                timeout=600,
                env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)),
            )
            assert run.returncode == 0, f"the GLSL render failed:\n{run.stdout}\n{run.stderr}"
            out[name, setup] = np.load(npy)
        out[name] = model
    cycles = tmp_path_factory.mktemp("cycles")
    job = {
        "size": SIZE,
        "margin": bridge.MARGIN,
        "engines": ["CYCLES"],
        "samples": {"CYCLES": 16},
        "materials": nodes,
        "out_dir": str(cycles),
        "setups": [
            {"name": k, "lights": [[list(d), list(e)] for d, e in bridge.light_setups()[k]], "world": 0.0}
            for k in SETUPS
        ],
    }
    fidelity.run_blender(job, blender=python, timeout=1800)
    for name in MATERIALS:
        for setup in SETUPS:
            out[name, "cycles", setup] = native.read_image(str(cycles / f"{name}__CYCLES__{setup}.exr"))
    return out


def mean_p95(test, ref):
    de = image_metrics(test, ref, comparison_mask(SIZE))["delta_e"]
    return float(np.mean(de)), float(np.percentile(de, 95))


@pytest.mark.parametrize("name", MATERIALS)
def test_materialx_glsl_renders_the_export_as_our_renderer_does_up_to_its_energy_compensation(glsl_renders, name):
    model = glsl_renders[name]
    with_compensation = compensated(model)
    lines, plain_sun30 = [], None
    for setup in SETUPS:
        lights = bridge.light_setups()[setup]
        plain = bridge.render_model(model, size=SIZE, lights=lights, supersampling=4)
        comp = bridge.render_model(with_compensation, size=SIZE, lights=lights, supersampling=4)
        glsl, cycles = glsl_renders[name, setup], glsl_renders[name, "cycles", setup]
        assert np.isfinite(glsl).all() and glsl[..., :3].max() > 0.05
        (p_mean, p_95), (c_mean, c_95) = mean_p95(glsl, plain), mean_p95(glsl, comp)
        (b_mean, b_95), (o_mean, _) = mean_p95(glsl, cycles), mean_p95(cycles, plain)
        plain_sun30 = p_mean if setup == "sun30" else plain_sun30
        lines.append(
            f"{name} {setup}: GLSL vs Cycles dE {b_mean:.2f} (p95 {b_95:.2f}); GLSL vs our renderer of the "
            f"baked model {p_mean:.2f} (p95 {p_95:.2f}), of it compensated {c_mean:.2f} (p95 {c_95:.2f}); "
            f"Cycles vs our renderer {o_mean:.2f}"
        )
        assert o_mean < 0.3, lines[-1]  # Blender renders the baked model (the bridge)
        assert c_mean < 0.4 and c_95 < 1.0, lines[-1]  # the .hdr's 8-bit mantissas and one sample a pixel
        assert c_mean <= p_mean + 0.05, lines[-1]  # the compensation accounts for the difference
        assert abs(b_mean - p_mean) < 0.3, lines[-1]  # so GLSL differs from Blender by that much too
    if name == "white-fabric":  # broad bright lobes: the compensation shows, and the comparison sees it
        assert plain_sun30 > 2.0, lines[0]
    print("\n".join(lines))
