"""The bpy-free render bridge (core/bridge.py) and `brdfmix bake`: baking is atomic and never
silently overwrites; the model renderer matches closed forms; the baked LUT is the fitted model."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import brdfmix
from brdfmix.core import bridge
from brdfmix.core.native import native

ALBEDO = np.array([0.7, 0.45, 0.2])
SIZE = 48


def own_normals(size, margin):
    """Pixel-centre normals of the unit sphere framed with `margin` (written here, not bridge's)."""
    half = 1.0 + margin
    c = -half + (np.arange(size) + 0.5) * (2 * half / size)
    x = np.tile(c, (size, 1))
    y = -x.T
    r2 = x**2 + y**2
    return np.dstack([x, y, np.sqrt(np.maximum(0.0, 1 - r2))]), r2 < 1


@pytest.fixture(scope="module")
def gold():
    db = brdfmix.open_database("builtin")
    values, valid = db.table("gold-satin")
    return values, valid


@pytest.fixture(scope="module")
def gold_fit(gold):
    return bridge.fit_material(*gold, n_lobes=2, n_bins=16)


def test_bake_refuses_overwrite_and_keeps_the_old_files(tmp_path, gold_fit):
    exr, side = bridge.bake(gold_fit, tmp_path, "gold")
    before = (Path(exr).read_bytes(), Path(side).read_bytes())
    lam = bridge.lambert_model(ALBEDO, n_bins=16)
    with pytest.raises(brdfmix.InvalidArgument, match="exists.*overwrit"):
        bridge.bake(lam, tmp_path, "gold")
    assert (Path(exr).read_bytes(), Path(side).read_bytes()) == before
    bridge.bake(lam, tmp_path, "gold", overwrite=True)
    assert Path(exr).read_bytes() != before[0]
    np.testing.assert_allclose(bridge.read_baked(exr, side)["diffuse"], np.tile(ALBEDO, (16, 1)), rtol=1e-6)


def test_bake_refuses_if_only_the_sidecar_exists(tmp_path, gold_fit):
    (tmp_path / "gold.json").write_text("{}")
    with pytest.raises(brdfmix.InvalidArgument, match="gold.json"):
        bridge.bake(gold_fit, tmp_path, "gold")
    assert sorted(os.listdir(tmp_path)) == ["gold.json"]


def test_bake_leaves_exactly_two_files_and_nothing_on_failure(tmp_path, gold_fit):
    exr, side = bridge.bake(gold_fit, tmp_path, "a", recipe={"material": "gold-satin"})
    assert sorted(os.listdir(tmp_path)) == ["a.exr", "a.json"]  # no temporary file left behind
    assert json.loads(Path(side).read_text())["recipe"] == {"material": "gold-satin"}
    with pytest.raises(brdfmix.InvalidArgument):
        bridge.bake(gold_fit, tmp_path, "b", recipe="{not json")
    assert sorted(os.listdir(tmp_path)) == ["a.exr", "a.json"]


@pytest.mark.parametrize("name", ["", "../x", "a/b", ".hidden"])
def test_bake_rejects_names_that_are_not_plain_file_names(tmp_path, gold_fit, name):
    with pytest.raises(brdfmix.InvalidArgument, match="plain file name"):
        bridge.bake(gold_fit, tmp_path, name)


def test_baked_lut_is_the_fitted_model(tmp_path, gold_fit):
    m = bridge.read_baked(*bridge.bake(gold_fit, tmp_path, "g"))
    np.testing.assert_allclose(m["alphas"], gold_fit["alphas"], rtol=1e-12)
    np.testing.assert_allclose(m["lobes"], gold_fit["lobes"], rtol=1e-6, atol=1e-7)  # float32 texture
    np.testing.assert_allclose(m["diffuse"], gold_fit["diffuse"], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("margin", [0.02, 0.25])
def test_render_model_of_lambert_is_the_closed_form(margin):
    light = np.array([0.3, 0.5, 0.81])
    light /= np.linalg.norm(light)
    img = bridge.render_model(bridge.lambert_model(ALBEDO), size=SIZE, lights=[(light, 2.5)], margin=margin)
    n, inside = own_normals(SIZE, margin)
    expected = ALBEDO / math.pi * 2.5 * np.clip(n @ light, 0, None)[..., None]
    np.testing.assert_allclose(img[..., :3][inside], expected[inside], rtol=1e-5, atol=1e-6)
    assert np.all(img[~inside] == 0)


def test_render_model_of_lambert_under_white_world_is_the_albedo():
    img = bridge.render_model(bridge.lambert_model(ALBEDO), size=SIZE, environment=1.0, env_samples=4096)
    _, inside = own_normals(SIZE, bridge.MARGIN)
    # 2 * 32^2 midpoint nodes in the half-vector warp: about 0.1% quadrature error for Lambert (sphere_renderer.h)
    np.testing.assert_allclose(img[..., :3][inside], np.broadcast_to(ALBEDO, (inside.sum(), 3)), rtol=3e-3)


def test_render_model_and_render_reference_agree_on_the_same_lambert():
    values = np.broadcast_to((ALBEDO / math.pi).astype(np.float32)[:, None, None, None], (3, 90, 90, 180)).copy()
    valid = np.ones((90, 90, 180), np.uint8)
    sky = bridge.sky_lights()
    a = bridge.render_reference(values, valid, size=SIZE, lights=sky)
    b = bridge.render_model(bridge.lambert_model(ALBEDO), size=SIZE, lights=sky)
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-7)


def _dome_formula(d):
    """The sky dome's radiance written from its documentation (sphere_renderer.h) in numpy."""
    p = native.sky_dome()
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    y = d[:, 1:2]
    y_up = np.maximum(y, 0)
    fade = np.clip(1 + p["ground_fade_rate"] * np.minimum(y, 0), 0, 1)
    g = np.asarray(p["glow_direction"]) / np.linalg.norm(p["glow_direction"])
    glow = np.maximum(d @ g, 0)[:, None] ** p["glow_exponent"]
    return ((1 - y_up) * np.asarray(p["horizon"]) + y_up * np.asarray(p["zenith"])) * fade + glow * np.asarray(
        p["glow_radiance"]
    )


def test_sky_dome_radiance_is_its_documented_formula():
    d = np.random.default_rng(3).normal(size=(500, 3)) * 2.5
    np.testing.assert_allclose(native.sky_dome_radiance(d), _dome_formula(d), rtol=1e-12, atol=1e-15)
    with pytest.raises(brdfmix.InvalidArgument, match="non-zero"):
        native.sky_dome_radiance(np.zeros((1, 3)))


def test_dome_renders_agree_between_table_and_model_and_with_a_brute_force_lambert():
    values = np.broadcast_to((ALBEDO / math.pi).astype(np.float32)[:, None, None, None], (3, 90, 90, 180)).copy()
    valid = np.ones((90, 90, 180), np.uint8)
    a = bridge.render_reference(values, valid, size=24, environment="dome", env_samples=4096)
    b = bridge.render_model(bridge.lambert_model(ALBEDO), size=24, environment="dome", env_samples=4096)
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-7)
    # Lambert irradiance at three normals by a plain latitude-longitude sum over the dome.
    th = (np.arange(360) + 0.5) * math.pi / 360
    ph = (np.arange(720) + 0.5) * math.pi / 360
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], -1).reshape(-1, 3)
    L = _dome_formula(d) * (np.sin(T).reshape(-1, 1) * (math.pi / 360) ** 2)
    n, inside = own_normals(24, bridge.MARGIN)
    for r, c in ((12, 12), (5, 16), (18, 6)):
        assert inside[r, c]
        want = ALBEDO / math.pi * (L * np.maximum(d @ n[r, c], 0)[:, None]).sum(0)
        np.testing.assert_allclose(b[r, c, :3], want, rtol=6e-3)
    with pytest.raises(brdfmix.InvalidArgument, match="env_albedo_nodes must be 0 with the sky dome"):
        bridge.render_model(bridge.lambert_model(ALBEDO), size=8, environment="dome", env_albedo_nodes=32)


def test_each_mapping_minimises_its_own_objective_on_a_real_material(gold):
    """The reported error is the cube-root measure: the cube-root fit must have the smallest; a
    linear (HDR least squares) fit must have the smallest squared error of f cos itself."""
    fs = native.make_fit_samples(*gold, n_bins=8)
    fits = {
        m: native.fit_lobes_from_samples(fs, n_lobes=1, match_albedo=False, mapping=m)
        for m in ("cbrt", "log", "linear")
    }
    assert fits["cbrt"]["error"] <= min(fits["log"]["error"], fits["linear"]["error"]) + 1e-12
    assert fits["cbrt"]["error"] < fits["linear"]["error"]  # the two objectives really differ here

    wi, wo, weight = np.asarray(fs.wi), np.asarray(fs.wo), np.asarray(fs.weight)
    values, valid = np.asarray(fs.values, dtype=float), np.asarray(fs.valid).astype(bool)

    def linear_error(model):
        f = np.asarray(native.evaluate_lobes(model, wi, wo))
        d = (f - values) * wi[:, 2:3]
        return float(np.sum(weight[valid, None] * d[valid] ** 2))

    assert linear_error(fits["linear"]) <= min(linear_error(fits["cbrt"]), linear_error(fits["log"])) * (1 + 1e-9)
    with pytest.raises(brdfmix.InvalidArgument, match="mapping must be 'cbrt' \\(default\\), 'log' or 'linear'"):
        native.fit_lobes_from_samples(fs, n_lobes=1, mapping="square")


def test_fit_beats_constant_colours_on_a_real_material(gold):
    # gold-satin's measured colour changes with the view angle (Fresnel): a per-bin table must fit
    # the cosine-weighted BRDF better than one colour per term (docs/BLENDER.md's prototype table).
    per_bin = bridge.fit_material(*gold, n_lobes=1, n_bins=16)
    const = bridge.fit_material(*gold, n_lobes=1, n_bins=16, view_dependent=False)
    assert per_bin["error"] < const["error"]
    assert np.ptp(const["diffuse"], axis=0).max() == 0  # constant really is constant over the bins


def test_light_setups_are_the_protocol():
    setups = bridge.light_setups()
    assert list(setups) == ["sun30", "sun75", "sun120", "sky"]
    for deg in (30, 75, 120):
        ((d, e),) = setups[f"sun{deg}"]
        d = np.asarray(d)
        assert math.degrees(math.asin(d[1])) == pytest.approx(20)  # raised 20 degrees
        assert math.degrees(math.atan2(d[0], d[2])) == pytest.approx(deg)  # from the view (0, 0, 1)
    assert len(setups["sky"]) == 128


def test_ortho_scale_matches_the_renderer_pixel_size():
    _, info = native.render_lobe_sphere(bridge.lambert_model(ALBEDO), width=80, height=50, return_info=True)
    assert bridge.ortho_scale(bridge.MARGIN, 80, 50) == pytest.approx(info["pixel_size"] * 80)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "brdfmix", *map(str, args)], capture_output=True, text=True)


def test_cli_bake_writes_lut_sidecar_preview_and_refuses_to_overwrite(tmp_path):
    r = run_cli("bake", "builtin", "gold-satin", "-o", tmp_path, "--lobes", "1", "--bins", "8", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert sorted(os.listdir(tmp_path)) == ["gold-satin.exr", "gold-satin.json", "gold-satin.png"]
    assert len(data["alphas"]) == 1 and 0 < data["relative_error"] < 1
    lut = native.read_image(data["exr"])
    assert lut.shape[:2] == (2 * 4, 8)  # (K + 1) terms x 4 rows, 8 bins (lut.h)
    png = native.read_image(data["preview"])
    assert png.shape[1] > 2 * 128  # measured and fitted side by side
    r2 = run_cli("bake", "builtin", "gold-satin", "-o", tmp_path)
    assert r2.returncode == 1 and "exists" in r2.stderr and "Traceback" not in r2.stderr


# --- the fidelity benchmark's bpy-free side (core/fidelity/) -------------------------------------
from brdfmix.core import fidelity  # noqa: E402


def test_fidelity_metrics_closed_forms():
    lam = bridge.lambert_model(ALBEDO)
    ref = bridge.render_model(lam, size=SIZE, lights=[((0.2, 0.3, 0.93), 3.0)])
    mask = fidelity.comparison_mask(SIZE)
    same = fidelity.image_metrics(ref, ref, mask)
    assert same["rel_rmse"] == 0 and np.all(same["delta_e"] == 0)
    brighter = fidelity.image_metrics(ref * 1.1, ref, mask)
    assert brighter["rel_rmse"] == pytest.approx(0.1, rel=1e-6)  # || 0.1 r || / || r ||
    assert brighter["delta_e"].mean() > 0.5  # 10% brighter is visible
    assert fidelity.albedo_error(ref * 0.95, ref, mask) == pytest.approx(0.05, rel=1e-6)


def test_fidelity_takes_a_python_with_bpy_for_blender(tmp_path):
    """--blender may name a Python interpreter (PyPI's bpy): it is asked for bpy's version; one
    without bpy gives a readable error, not a traceback from the job."""
    assert fidelity.run._is_bpy_python("/opt/venv/bin/python3.11") and not fidelity.run._is_bpy_python(
        "/usr/bin/blender"
    )
    with pytest.raises(brdfmix.BrdfmixError, match="could not read the version of"):
        fidelity.blender_version(sys.executable)  # this interpreter has no bpy


def test_fidelity_setups_are_the_suns_the_dome_and_the_white_world():
    setups = {s["name"]: s for s in fidelity.run._setups_for_job()}
    assert list(setups) == ["sun30", "sun75", "sun120", "env", "white"]
    assert setups["env"]["dome"] == native.sky_dome() and setups["env"]["lights"] == []
    assert setups["env"]["skip_kinds"] == ["constant", "principled"]  # their env comes from our renderer
    assert setups["white"]["world"] == 1.0
    assert all(setups[n]["sample_factors"]["CYCLES"] == fidelity.SUN_SAMPLE_FACTOR for n in fidelity.SUN_SETUPS)
    json.dumps(list(setups.values()))  # the job is JSON


def test_fidelity_mask_is_theta_o_below_80_degrees_inside_the_footprint():
    mask = fidelity.comparison_mask(SIZE)
    n, inside = own_normals(SIZE, bridge.MARGIN)
    theta_o = np.degrees(np.arccos(np.clip(n[..., 2], -1, 1)))
    assert np.all(theta_o[mask] < 80) and np.all(inside[mask])
    assert mask.sum() > 0.9 * np.sum(inside & (theta_o < 78))


def test_fidelity_rejects_unknown_engines_before_running_blender():
    with pytest.raises(brdfmix.InvalidArgument, match="unknown engine 'luxcore'"):
        fidelity.run_fidelity("builtin", engines=["cycles", "luxcore"], blender="/nonexistent/blender")
    with pytest.raises(brdfmix.InvalidArgument, match="include 'cycles'"):
        fidelity.run_fidelity("builtin", engines=["eevee"], blender="/nonexistent/blender")


def test_fidelity_names_a_missing_blender():
    with pytest.raises(brdfmix.BrdfmixError, match="not found"):
        fidelity.run_fidelity("builtin", materials=["gold-satin"], blender="/nonexistent/blender")


def test_blender_child_environment_drops_this_pythons_paths(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", "/somewhere")
    env = fidelity.blender_environment()
    assert "PYTHONPATH" not in env
    assert os.path.join(sys.prefix, "bin") not in env["PATH"].split(os.pathsep)
