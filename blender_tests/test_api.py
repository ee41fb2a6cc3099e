"""The headless API (blender/api.py) inside Blender: a created material renders in Cycles and EEVEE
like brdfmix's renderer of the fitted model; changing t rewrites the LUT pixels and changes the
render; a saved .blend reopens with a packed LUT and keeps editing; bad input leaves nothing behind.

The oracle model is fitted in the test with core/live.py on its own sample cache (not the API's),
rendered by bridge.render_model; tolerances are test_fitted_material.py's (one sun lamp: no Monte
Carlo noise in Cycles; EEVEE's LTC GGX is an approximation)."""

import json
import math
import os

import numpy as np
import pytest

import bpy
import brdfmix
from brdfmix.blender import api, render_scene
from brdfmix.core import bridge, live
from brdfmix.core.native import native
import measure

SIZE = 64
SUN = [((0.34, 0.34, 0.876), 3.0)]
TOLERANCE = {"CYCLES": (0.02, 0.5, 1.5), "EEVEE": (0.05, 1.0, 2.0)}  # rel RMSE, dE mean, dE p95
PARAMS = dict(auto=False, n_components=5, n_neighbors=10, n_clusters=8)
A, B = "gold-satin", "red-rubber"


@pytest.fixture(scope="module")
def atlas():
    return api.build_atlas(api.open_database("builtin"), method="mds", **PARAMS)


def smith():
    return bridge.smith_for_blender(bpy.app.version)


def oracle_state(atlas, t, alphas=None):
    """The model the API should produce, fitted here on a separate sample cache."""
    cache = live.SampleCache()
    state = live.create_state(atlas, A, B, t, smith_g=smith(), cache=cache)
    if alphas is None:
        return state
    return live.update_state(state.recipe, dict(state.record, alphas=list(alphas)), t, atlas, cache=cache)


def lut(material):
    image = bpy.data.images[material["brdfmix_lut"]]
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    return px.reshape(h, w, 4)


def render(material, engine):
    render_scene.build_scene(material, size=SIZE, lights=SUN, engine=engine, samples=64, shadows=False)
    return render_scene.render_pixels()[..., :3].astype(float)


def data_counts():
    return {
        k: len(getattr(bpy.data, k))
        for k in ("materials", "images", "node_groups", "objects", "meshes", "collections", "scenes")
    }


# --------------------------------------------------------------------------------------------------
# Create and render
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
def test_created_material_renders_like_our_renderer_of_the_fitted_model(atlas, engine):
    material = api.create_material(atlas, A, B, 0.4, name="mix")
    want = oracle_state(atlas, 0.4)
    info = api.material_info(material)
    assert info["model"]["smith_g"] == smith() and info["model"]["n_bins"] == live.N_BINS
    assert info["model"]["alphas"] == pytest.approx(want.record["alphas"], rel=1e-9)
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)
    rel, de_mean, de_p95 = measure.compare(render(material, engine), want.model, SUN, SIZE)
    print(f"{engine}: rel RMSE {rel:.4f}, dE mean {de_mean:.3f}, p95 {de_p95:.3f}")
    max_rel, max_de, max_p95 = TOLERANCE[engine]
    assert rel < max_rel and de_mean < max_de and de_p95 < max_p95


def test_material_records_its_recipe_and_lut(atlas):
    material = api.create_material(atlas, {"gold-satin": 0.5, "white-marble-polished": 0.5}, B, 0.25)
    assert api.is_brdfmix_material(material)
    info = api.material_info(material)
    recipe = json.loads(material["brdfmix_recipe"])
    assert recipe == info["recipe"] and recipe["t"] == 0.25 == info["t"]
    assert recipe["interest_points"]["a"] == {"gold-satin": 0.5, "white-marble-polished": 0.5}
    assert recipe["database"]["content_hash"] == atlas.database_identity_["content_hash"]
    assert sum(info["weights"].values()) == pytest.approx(1.0)
    image = bpy.data.images[info["lut"]]
    assert image.packed_file is not None and image.is_float
    assert image.colorspace_settings.name == "Non-Color"
    assert tuple(image.size) == live.lut_size(live.N_LOBES, live.N_BINS)
    assert material.name.startswith("gold-satin=0.5,white-marble-polished=0.5 to red-rubber t=0.250")
    assert not api.is_brdfmix_material(bpy.data.materials.new("plain"))
    assert api.material_info(bpy.data.materials.new("plain2")) is None


# --------------------------------------------------------------------------------------------------
# Three or more weighted interest points
# --------------------------------------------------------------------------------------------------
POINTS = [A, B, "blue-plastic-glossy"]


def test_material_of_three_points_renders_and_moves_live(atlas):
    material = api.create_material(atlas, points=POINTS, weights=[2, 1, 1], name="tri")
    cache = live.SampleCache()
    want = live.create_points_state(atlas, POINTS, [0.5, 0.25, 0.25], smith_g=smith(), cache=cache)
    info = api.material_info(material)
    assert info["t"] is None and info["points"] == [{n: 1.0} for n in POINTS]
    assert info["point_weights"] == [0.5, 0.25, 0.25] and info["recipe"] == want.recipe
    assert info["weights"] == pytest.approx(want.record["weights"])
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)
    rel, de_mean, de_p95 = measure.compare(render(material, "CYCLES"), want.model, SUN, SIZE)
    max_rel, max_de, max_p95 = TOLERANCE["CYCLES"]
    assert rel < max_rel and de_mean < max_de and de_p95 < max_p95
    before = lut(material)
    moved = api.set_material_weights(material, [0.1, 0.1, 0.8])
    want = live.update_points_state(want.recipe, want.record, [0.1, 0.1, 0.8], atlas, cache=cache)
    assert moved["point_weights"] == pytest.approx([0.1, 0.1, 0.8])
    assert moved["weights"] == pytest.approx(want.record["weights"])
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)
    assert np.abs(lut(material) - before).max() > 0.01
    with pytest.raises(brdfmix.InvalidArgument, match="set_material_weights"):
        api.set_material_t(material, 0.5)
    with pytest.raises(brdfmix.InvalidArgument, match="set_material_t"):
        api.set_material_weights(api.create_material(atlas, A, B, 0.5, name="pair"), [0.5, 0.5])


@pytest.mark.parametrize(
    "kwargs,words",
    [
        (dict(points=POINTS, weights=[1, -1, 1]), "weight 2 is -1.0; weights must be finite and >= 0"),
        (dict(points=POINTS, weights=[1, float("nan"), 1]), "weight 2 is nan"),
        (dict(points=POINTS, weights=[0, 0, 0]), "the weights sum to 0"),
        (dict(points=POINTS, weights=[1, 1]), "3 interest points but 2 weights"),
        (dict(points=[A, A], weights=[1, 1]), "at least 2 distinct interest points"),
        (dict(points=POINTS), "points and weights go together"),
        (dict(a=A, points=POINTS, weights=[1, 1, 1]), "not both"),
        (dict(points=POINTS, weights=[1, 1, 1], route="path"), "route apply to a, b and t"),
    ],
)
def test_bad_points_or_weights_leave_nothing_behind(atlas, kwargs, words):
    counts = data_counts()
    with pytest.raises(brdfmix.InvalidArgument, match=words):
        api.create_material(atlas, **kwargs)
    assert data_counts() == counts


# --------------------------------------------------------------------------------------------------
# Live t
# --------------------------------------------------------------------------------------------------
def test_set_material_t_rewrites_the_lut_and_changes_the_render(atlas):
    material = api.create_material(atlas, A, B, 0.1, name="live")
    image_name = material["brdfmix_lut"]
    before_lut = lut(material)
    before = render(material, "CYCLES")
    alphas = api.material_info(material)["model"]["alphas"]
    info = api.set_material_t(material, 0.9)
    want = oracle_state(atlas, 0.9, alphas=alphas)
    assert info["t"] == 0.9 and info["weights"] == pytest.approx(want.record["weights"])
    assert info["fit_error"] == pytest.approx(want.record["fit_error"], rel=1e-6)
    assert material["brdfmix_lut"] == image_name and len(bpy.data.images) == len({*bpy.data.images.keys()})
    after_lut = lut(material)
    assert np.abs(after_lut - before_lut).max() > 0.01
    np.testing.assert_allclose(after_lut, live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)
    assert api.material_info(material)["model"]["alphas"] == alphas  # colours-only refit
    assert api.material_info(material)["recipe"]["t"] == 0.9
    after = render(material, "CYCLES")
    assert np.abs(after - before).max() > 0.05
    rel, de_mean, de_p95 = measure.compare(after, want.model, SUN, SIZE)
    assert rel < 0.02 and de_mean < 0.5 and de_p95 < 1.5


def test_refit_alphas_updates_the_node_group_roughness(atlas):
    material = api.create_material(atlas, A, B, 0.0, name="refit")
    start = oracle_state(atlas, 0.0)
    api.set_material_t(material, 1.0, refit_alphas=True)
    want = live.update_state(start.recipe, start.record, 1.0, atlas, cache=live.SampleCache(), refit_alphas=True)
    alphas = api.material_info(material)["model"]["alphas"]
    assert alphas == pytest.approx(want.record["alphas"], rel=1e-9) and alphas != start.record["alphas"]
    group = next(n.node_tree for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeGroup")
    rough = sorted(n.inputs["Roughness"].default_value for n in group.nodes if n.type == "BSDF_GLOSSY")
    assert rough == pytest.approx(sorted(math.sqrt(a) for a in alphas), abs=1e-6)
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)


def test_save_reopen_and_keep_editing(atlas, tmp_path):
    material = api.create_material(atlas, A, B, 0.3, name="saved")
    alphas = api.material_info(material)["model"]["alphas"]
    saved_lut = lut(material)
    path = str(tmp_path / "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    api.clear_caches()  # as in a new Blender session: the atlas must be re-derived from the recipe
    bpy.ops.wm.open_mainfile(filepath=path)
    material = bpy.data.materials["saved"]
    image = bpy.data.images[material["brdfmix_lut"]]
    assert image.packed_file is not None
    np.testing.assert_array_equal(lut(material), saved_lut)
    info = api.set_material_t(material, 0.8)
    assert api.cache_stats()["atlases"] >= 1
    want = oracle_state(atlas, 0.8, alphas=alphas)
    assert info["weights"] == pytest.approx(want.record["weights"])
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)
    edited = lut(material)
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    material = bpy.data.materials["saved"]
    np.testing.assert_array_equal(lut(material), edited)  # the re-packed pixels were saved
    assert api.material_info(material)["t"] == 0.8


# --------------------------------------------------------------------------------------------------
# Models, sequences, export, strip
# --------------------------------------------------------------------------------------------------
def test_material_from_model_without_recipe(atlas):
    values, valid = api.open_database("builtin").table("gold-satin")
    model = bridge.fit_material(values, valid, n_lobes=2, n_bins=16, smith_g=smith())
    material = api.material_from_model(model, "preset gold")
    info = api.material_info(material)
    assert info["recipe"] is None and info["t"] is None and info["model"]["n_bins"] == 16
    back = api.material_model(material)
    np.testing.assert_allclose(back["diffuse"], model["diffuse"], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(back["lobes"], model["lobes"], rtol=1e-6, atol=1e-7)
    counts = data_counts()
    with pytest.raises(brdfmix.InvalidArgument, match="no brdfmix recipe.*create_material"):
        api.set_material_t(material, 0.5)
    with pytest.raises(brdfmix.InvalidArgument, match="no brdfmix recipe"):
        api.export_binary(material, "/tmp/never.binary")
    assert data_counts() == counts


def test_material_from_model_with_a_recipe_can_move(atlas):
    state = oracle_state(atlas, 0.5)
    material = api.material_from_model(
        dict(state.model, weights=state.record["weights"]), "with recipe", recipe=json.dumps(state.recipe)
    )
    assert api.material_info(material)["weights"] == pytest.approx(state.record["weights"])
    assert api.set_material_t(material, 0.6, atlas=atlas)["t"] == 0.6


def test_create_sequence_with_spheres(atlas):
    materials = api.create_sequence(atlas, A, B, steps=3, name="seq", spheres=True)
    assert [m.name for m in materials] == ["seq 00", "seq 01", "seq 02"]
    ts = [api.material_info(m)["t"] for m in materials]
    assert ts == pytest.approx([0.0, 0.5, 1.0])
    assert api.material_info(materials[0])["weights"] == {A: 1.0}
    assert api.material_info(materials[-1])["weights"] == {B: 1.0}
    collection = bpy.data.collections["seq"]
    assert collection.name in bpy.context.scene.collection.children
    spheres = sorted(collection.objects, key=lambda o: o.location.x)
    assert [o.active_material for o in spheres] == materials
    assert np.diff([o.location.x for o in spheres]) == pytest.approx([2.5, 2.5])


def test_create_sequence_reports_progress_and_a_cancel_creates_nothing(atlas):
    seen = []
    materials = api.create_sequence(atlas, A, B, steps=3, name="prog", progress=lambda f, s: seen.append((f, s)))
    assert len(materials) == 3
    assert [f for f, _ in seen] == pytest.approx([1 / 3, 2 / 3, 1.0]) and seen[-1][1] == "fitted 3 of 3"
    n_materials, n_images = len(bpy.data.materials), len(bpy.data.images)
    with pytest.raises(api.Cancelled, match="nothing was created"):
        api.create_sequence(atlas, A, B, steps=3, name="stopped", progress=lambda f, s: f < 0.5)
    assert (len(bpy.data.materials), len(bpy.data.images)) == (n_materials, n_images)


def test_export_binary_is_the_blended_table(atlas, tmp_path):
    material = api.create_material(atlas, A, B, 0.35, name="export")
    path = api.export_binary(material, tmp_path / "m.binary")
    values, valid = native.read_merl(str(path))
    want, want_valid, _ = atlas.recreate(api.material_info(material)["recipe"])
    ok = want_valid.astype(bool) & valid.astype(bool)
    assert ok.sum() > 0.7 * ok.size
    np.testing.assert_allclose(values[:, ok], want[:, ok], rtol=1e-5, atol=1e-7)
    with pytest.raises(brdfmix.InvalidArgument, match="exists.*overwrite=True"):
        api.export_binary(material, path)
    api.export_binary(material, path, overwrite=True)


def test_render_strip_leaves_the_scene_alone(atlas, tmp_path):
    materials = api.create_sequence(atlas, A, B, steps=2, name="strip")
    counts = data_counts()
    scene = bpy.context.scene
    path = api.render_strip(materials, tmp_path / "strip.png", size=24, samples=2)
    assert data_counts() == counts and bpy.context.scene == scene
    image = bpy.data.images.load(str(path))
    assert tuple(image.size) == (48, 24)
    px = np.empty(48 * 24 * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(24, 48, 4)[..., :3]
    assert np.abs(px[:, :24].mean((0, 1)) - px[:, 24:].mean((0, 1))).max() > 0.02  # gold vs red sphere
    assert sorted(os.listdir(tmp_path)) == ["strip.png"]


# --------------------------------------------------------------------------------------------------
# Bad input: a clear error and nothing half-created
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(a=A, b=B, t=1.5), "t must be in"),
        (dict(a=A, b=B, t="half"), "t must be a number"),
        (dict(a="gold-satn", b=B, t=0.5), "unknown material 'gold-satn'.*did you mean 'gold-satin'"),
        (dict(a={A: 0.5, B: 0.6}, b=B, t=0.5), "sum to 1.1"),
        (dict(a=A, b=B, t=0.5, n_lobes=7), "n_lobes must be in 0..4"),
        (dict(a=A, b=B, t=0.5, name=""), "non-empty string"),
    ],
)
def test_bad_create_material_input_leaves_nothing(atlas, kwargs, match):
    counts = data_counts()
    with pytest.raises(brdfmix.InvalidArgument, match=match):
        api.create_material(atlas, **kwargs)
    assert data_counts() == counts


def test_failure_while_building_nodes_rolls_back(atlas, monkeypatch):
    from brdfmix.blender import node_group

    counts = data_counts()

    def broken(name, group):
        raise RuntimeError("simulated failure")

    monkeypatch.setattr(node_group, "new_material", broken)
    with pytest.raises(RuntimeError, match="simulated"):
        api.create_material(atlas, A, B, 0.5)
    assert data_counts() == counts


def test_failure_inside_a_sequence_rolls_back(atlas, monkeypatch):
    counts = data_counts()
    real = render_scene.add_sphere
    calls = []

    def flaky(*args):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("simulated failure")
        return real(*args)

    monkeypatch.setattr(render_scene, "add_sphere", flaky)
    with pytest.raises(RuntimeError, match="simulated"):
        api.create_sequence(atlas, A, B, steps=4, name="broken", spheres=True)
    assert data_counts() == counts


def test_set_material_t_on_other_materials_and_bad_t(atlas):
    plain = bpy.data.materials.new("plain")
    with pytest.raises(brdfmix.InvalidArgument, match="'plain' is not a brdfmix material"):
        api.set_material_t(plain, 0.5)
    with pytest.raises(brdfmix.InvalidArgument, match="bpy.types.Material"):
        api.set_material_t("plain", 0.5)
    material = api.create_material(atlas, A, B, 0.5, name="stays")
    before, props = lut(material), dict(material.items())
    for bad in (-0.5, 2.0, float("nan")):
        with pytest.raises(brdfmix.InvalidArgument, match="t must be"):
            api.set_material_t(material, bad)
    assert dict(material.items()) == props
    np.testing.assert_array_equal(lut(material), before)


def test_missing_database_on_rederive_says_what_to_do(atlas, tmp_path):
    material = api.create_material(atlas, A, B, 0.5, name="orphan")
    recipe = json.loads(material["brdfmix_recipe"])
    recipe["database"] = dict(recipe["database"], kind="merl", path=str(tmp_path / "gone"))
    material["brdfmix_recipe"] = json.dumps(recipe)
    before, props = lut(material), dict(material.items())
    api.clear_caches()
    try:
        with pytest.raises(brdfmix.BrdfmixIOError, match="cannot be opened.*api.open_database.*atlas="):
            api.set_material_t(material, 0.7)
        assert dict(material.items()) == props
        np.testing.assert_array_equal(lut(material), before)
        # The user's way out: an atlas of the database where it is now.
        assert api.set_material_t(material, 0.7, atlas=atlas)["t"] == 0.7
    finally:
        api.clear_caches()


def test_atlas_of_another_database_is_refused(atlas, tmp_path):
    material = api.create_material(atlas, A, B, 0.5, name="foreign")
    other = brdfmix.Atlas(method="mds", **PARAMS)
    other._set_fitted(
        atlas.names_,
        atlas.labels_,
        atlas.n_clusters_,
        atlas.cluster_algorithm_,
        {},
        atlas.embedding_,
        atlas.n_components_,
        atlas.n_neighbors_,
        {},
        dict(atlas.database_identity_, content_hash="0" * 32),
        None,
    )
    with pytest.raises(brdfmix.InvalidArgument, match="pass an atlas built from the material's database"):
        api.set_material_t(material, 0.7, atlas=other)


def test_build_atlas_rejects_unknown_parameters_and_cancels():
    db = api.open_database("builtin")
    with pytest.raises(brdfmix.InvalidArgument, match="unknown parameter.*n_component\\b"):
        api.build_atlas(db, n_component=4)
    with pytest.raises(brdfmix.Cancelled):
        api.build_atlas(db, progress=lambda f, s: f < 0.5, **PARAMS)
