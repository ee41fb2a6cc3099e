"""The renderable Fresnel terms through the live path (core/live.py): the option travels in the recipe
and the record, a refit at a new t keeps it, a recipe or a preset with it re-derives the model
bridge.fit_material gives on the same blended table, the LUT carries the K extra terms in lut.h's
layout, and bad values are refused with messages that say what to do."""

import json
import math

import numpy as np
import pytest

import brdfmix
from brdfmix.core import bridge, live, presets
from brdfmix.core.atlas import Atlas
from brdfmix.core.errors import FormatError
from brdfmix.core.native import native

PARAMS = dict(method="mds", auto=False, n_components=5, n_neighbors=10, n_clusters=8)
IOR = 1.5
A, B = "gold-satin", "red-rubber"


# A recipes file for presets.build_library (core/presets/library.py read_recipes)
PRESET_RECIPES = {
    "format": "brdfmix-recipes",
    "version": 1,
    "atlas": {"method": "mds", "auto": True},
    "presets": [
        {"name": "Satin Gold", "material": A, "category": "metals"},
        {"name": "Gold Rubber", "a": A, "b": B, "t": 0.4, "category": "blends"},
    ],
}


@pytest.fixture(scope="module")
def db():
    return brdfmix.open_database("builtin")


@pytest.fixture(scope="module")
def atlas(db):
    return Atlas(**PARAMS).fit(db)


def numpy_blend(db, weights):
    """sum_i w_i table_i with the intersection of the masks, computed here (not native.blend_tables)."""
    tables = {n: db.table(n) for n in weights}
    values = sum(np.float64(w) * tables[n][0].astype(np.float64) for n, w in weights.items()).astype(np.float32)
    valid = np.logical_and.reduce([tables[n][1].astype(bool) for n in weights]).astype(np.uint8)
    return values, valid


def colour_scale(model):
    return max(np.abs(model[k]).max() for k in ("diffuse", "lobes", "fresnel"))


# --------------------------------------------------------------------------------------------------
# The option in the state, the record and the recipe
# --------------------------------------------------------------------------------------------------
def test_state_record_and_recipe_carry_fresnel_through_json_and_a_t_step(atlas):
    cache = live.SampleCache()
    state = live.create_state(atlas, A, B, 0.2, n_bins=16, smith_g="separable", cache=cache, fresnel_ior=IOR)
    recipe, record = json.loads(json.dumps(state.recipe)), json.loads(json.dumps(state.record))
    assert recipe["fresnel_ior"] == IOR and record["fresnel_ior"] == IOR
    assert state.model["fresnel_ior"] == IOR and state.model["fresnel"].shape == (live.N_LOBES, 16, 3)
    assert np.abs(state.model["fresnel"]).max() > 0  # the terms carry something on gold

    moved = live.update_state(recipe, record, 0.7, atlas, cache=cache)
    assert moved.recipe["fresnel_ior"] == IOR and moved.record["fresnel_ior"] == IOR
    assert moved.record["alphas"] == record["alphas"] and moved.recipe["t"] == 0.7
    # the refit is the fixed-alpha Fresnel fit of that blend (computed without the live path)
    want = native.fit_lobes_from_samples(
        cache.combined(atlas, moved.record["weights"], 16),
        n_lobes=live.N_LOBES,
        smith_g="separable",
        initial_alphas=record["alphas"],
        max_evaluations=0,
        fresnel_ior=IOR,
        fresnel_renderable=True,
        fresnel_exportable=True,
    )
    for key in ("diffuse", "lobes", "fresnel"):
        np.testing.assert_array_equal(moved.model[key], want[key])

    off = live.refresnel_state(moved.recipe, moved.record, 0.0, atlas, cache=cache)
    assert "fresnel_ior" not in off.recipe and off.record["fresnel_ior"] == 0.0 and "fresnel" not in off.model
    plain = live.update_state(moved.recipe, dict(moved.record, fresnel_ior=0.0), 0.7, atlas, cache=cache)
    np.testing.assert_array_equal(off.model["lobes"], plain.model["lobes"])  # off = the plain refit there
    on_again = live.refresnel_state(off.recipe, off.record, IOR, atlas, cache=cache)
    np.testing.assert_array_equal(on_again.model["fresnel"], moved.model["fresnel"])


def test_recipes_and_records_without_the_option_read_as_off(atlas):
    cache = live.SampleCache()
    state = live.create_state(atlas, A, B, 0.4, n_bins=16, cache=cache)
    assert "fresnel_ior" not in state.recipe and state.record["fresnel_ior"] == 0.0
    old_record = {k: v for k, v in state.record.items() if k != "fresnel_ior"}  # as written before the option
    assert live.recipe_fresnel_ior(state.recipe) == 0.0 and live.record_fresnel_ior(old_record) == 0.0
    moved = live.update_state(state.recipe, old_record, 0.6, atlas, cache=cache)
    assert "fresnel" not in moved.model and "fresnel_ior" not in moved.recipe
    assert "fresnel" not in live.state_from_recipe(atlas, state.recipe, n_bins=16, cache=cache).model


def test_points_state_carries_fresnel(atlas):
    cache = live.SampleCache()
    points = [A, B, "blue-plastic-glossy"]
    state = live.create_points_state(atlas, points, [0.5, 0.3, 0.2], n_bins=16, cache=cache, fresnel_ior=IOR)
    assert state.recipe["fresnel_ior"] == IOR
    moved = live.update_points_state(state.recipe, state.record, [0.2, 0.3, 0.5], atlas, cache=cache)
    assert moved.recipe["fresnel_ior"] == IOR and moved.model["fresnel_ior"] == IOR


def test_live_fresnel_models_are_what_materialx_exports(atlas):
    """The panel's Export MaterialX takes the material the panel shows: every live Fresnel model meets
    the split of core/mtlx.py (c_k >= F0/(1 - F0) c_fk, checked here with F0 from its closed form),
    where the merely renderable fit of the same blend breaks it."""
    from brdfmix.core import mtlx

    cache = live.SampleCache()
    r = ((IOR - 1) / (IOR + 1)) ** 2 / (1 - ((IOR - 1) / (IOR + 1)) ** 2)
    state = live.create_state(atlas, A, B, 0.0, n_bins=16, cache=cache, fresnel_ior=IOR)
    broken = 0
    for t in (0.0, 0.3, 0.7, 1.0):
        moved = live.update_state(state.recipe, state.record, t, atlas, cache=cache)
        model = moved.model
        assert (np.asarray(model["lobes"]) - r * np.asarray(model["fresnel"])).min() >= -1e-9, t
        assert mtlx.fresnel_split(model)[0] == IOR
        renderable = native.fit_lobes_from_samples(
            cache.combined(atlas, moved.record["weights"], 16),
            n_lobes=live.N_LOBES,
            smith_g=moved.record["smith_g"],
            initial_alphas=state.record["alphas"],
            max_evaluations=0,
            fresnel_ior=IOR,
            fresnel_renderable=True,
        )
        broken += (np.asarray(renderable["lobes"]) - r * np.asarray(renderable["fresnel"])).min() < -1e-6
    assert broken > 0  # the constraint is doing something on this pair


# --------------------------------------------------------------------------------------------------
# Re-derivation: recipe and preset against bridge.fit_material on the blended table
# --------------------------------------------------------------------------------------------------
def test_recipe_with_fresnel_rederives_bridge_fit_material_of_the_blend(atlas, db):
    """At t = 0 the blend is one database material: the live samples are that table's own, so the
    re-derived model is bridge.fit_material's bit for bit. Within a simplex the blended samples
    differ from sampling the blended table by float32 rounding (test_live.py), and the fit (alpha
    search included) follows within 1e-3 relative."""
    cache = live.SampleCache()
    for t, rtol in ((0.0, 0.0), (0.45, 1e-3)):
        recipe = json.loads(json.dumps(live.with_fresnel(atlas.recipe(A, B, t), IOR)))
        got = live.state_from_recipe(atlas, recipe, n_bins=16, smith_g="separable", cache=cache)
        _, weights = live.weights_at(atlas, A, B, t)
        weights = {n: w for n, w in weights.items() if w > 0}
        want = bridge.fit_material(
            *numpy_blend(db, weights), n_bins=16, smith_g="separable", fresnel_ior=IOR, fresnel_exportable=True
        )
        assert got.model["fresnel_ior"] == want["fresnel_ior"] == IOR
        np.testing.assert_allclose(got.model["alphas"], want["alphas"], rtol=rtol)
        scale = colour_scale(want)
        for key in ("diffuse", "lobes", "fresnel"):
            np.testing.assert_allclose(got.model[key], want[key], rtol=0, atol=rtol * scale)


def test_preset_with_fresnel_rederives_and_verifies(atlas, db, tmp_path):
    recipe = live.with_fresnel(atlas.recipe(A, B, 0.0), IOR)
    deriver = presets.Deriver(db)
    fit = {"n_lobes": live.N_LOBES, "n_bins": 16}
    models, weights, simplex = deriver.models(recipe, fit, ("separable",))
    preset = presets.write_preset(
        tmp_path, "Fresnel Gold", models, recipe=recipe, weights=weights, simplex=simplex, fit=fit
    )
    loaded = presets.load_preset(preset.path)
    assert loaded.meta["recipe"]["fresnel_ior"] == IOR
    baked = loaded.model("separable")  # the EXR (float32) and its sidecar
    want = bridge.fit_material(*db.table(A), n_bins=16, smith_g="separable", fresnel_ior=IOR, fresnel_exportable=True)
    assert baked["fresnel_ior"] == IOR
    np.testing.assert_allclose(baked["alphas"], want["alphas"], rtol=1e-12)
    scale = colour_scale(want)
    for key in ("diffuse", "lobes", "fresnel"):
        np.testing.assert_allclose(baked[key], want[key], rtol=1e-6, atol=1e-7 * scale)
    check = presets.verify(loaded, db, deriver)
    assert check.identical, check.describe()  # the same CPU refits to the same bytes


# --------------------------------------------------------------------------------------------------
# The LUT with Fresnel terms
# --------------------------------------------------------------------------------------------------
def test_lut_pixels_with_fresnel_equal_the_baked_texture_and_read_back(atlas, tmp_path):
    fit = live.fit_blend(atlas, {A: 1.0}, n_bins=16, cache=live.SampleCache(), fresnel_ior=IOR)
    px = live.lut_pixels(fit)
    assert px.shape == ((2 * live.N_LOBES + 1) * live.ROWS_PER_TERM, 16, 4)
    assert live.lut_size(live.N_LOBES, 16, fresnel=True) == (px.shape[1], px.shape[0])
    exr, _ = bridge.bake(fit, tmp_path, "gold")  # the C++ writer's layout (lut.h)
    file_pixels = np.asarray(native.read_image(exr))
    np.testing.assert_allclose(px[::-1, :, :3], file_pixels[..., :3], rtol=1e-6, atol=1e-7)
    back = live.model_from_lut_pixels(px, fit["alphas"], fit["smith_g"], fresnel_ior=IOR)
    for key in ("diffuse", "lobes", "fresnel"):
        np.testing.assert_allclose(back[key], fit[key], rtol=1e-6, atol=1e-7)
    with pytest.raises(brdfmix.FormatError, match="LUT image is 16x28x4; expected 16x16"):  # read as plain
        live.model_from_lut_pixels(px, fit["alphas"], fit["smith_g"])


# --------------------------------------------------------------------------------------------------
# Bad values
# --------------------------------------------------------------------------------------------------
BAD_IORS = [0.5, 1.0, 10.5, -1.5, float("nan"), float("inf"), "1.5", True, None, [1.5]]


@pytest.mark.parametrize("bad", BAD_IORS)
def test_bad_fresnel_ior_in_a_recipe_is_refused(atlas, bad):
    recipe = dict(atlas.recipe(A, B, 0.3), fresnel_ior=bad)
    with pytest.raises(
        brdfmix.InvalidArgument, match=r"fresnel_ior must be 0 \(no Fresnel terms\) or an IOR between 1.01 and 10"
    ):
        live.check_recipe(recipe)
    with pytest.raises(brdfmix.InvalidArgument, match="fresnel_ior must be 0"):
        live.state_from_recipe(atlas, recipe, n_bins=16)


@pytest.mark.parametrize("bad", BAD_IORS)
def test_bad_fresnel_ior_for_a_new_state_or_record_is_refused(atlas, bad):
    with pytest.raises(brdfmix.InvalidArgument, match="fresnel_ior must be 0"):
        live.create_state(atlas, A, B, 0.3, n_bins=16, fresnel_ior=bad)
    with pytest.raises(brdfmix.InvalidArgument, match="model record: fresnel_ior must be 0.*recreate"):
        live.record_fresnel_ior({"fresnel_ior": bad})


@pytest.mark.parametrize("bad", [0.5, 10.5, "1.5", True, None, float("nan")])
def test_preset_json_with_a_bad_fresnel_ior_is_refused(atlas, db, tmp_path, bad):
    recipe = live.with_fresnel(atlas.recipe(A, B, 0.0), IOR)
    fit = {"n_lobes": 1, "n_bins": 8}
    models, weights, simplex = presets.Deriver(db).models(recipe, fit, ("separable",))
    preset = presets.write_preset(tmp_path, "Bad", models, recipe=recipe, weights=weights, simplex=simplex, fit=fit)
    path = preset.path / presets.PRESET_FILE
    meta = json.loads(path.read_text())
    meta["recipe"]["fresnel_ior"] = bad
    path.write_text(json.dumps(meta))  # NaN is written as the non-standard NaN token
    expected = "recipe.fresnel_ior" if not (isinstance(bad, float) and math.isnan(bad)) else "NaN|recipe.fresnel_ior"
    with pytest.raises(brdfmix.FormatError, match=expected):
        presets.load_preset(preset.path)


@pytest.mark.parametrize(
    "recipes, words",
    [
        ({"fresnel_ior": 11.0}, "recipes: fresnel_ior must be 0"),
        ({"presets": [{"name": "x", "material": A, "fresnel_ior": 0.5}]}, r"preset 0 \('x'\): fresnel_ior must be 0"),
        ({"presets": [{"name": "x", "material": A, "fresnel_ior": "1.5"}]}, "fresnel_ior must be 0"),
        ({"presets": [{"name": "x", "material": A, "fresnel_ior": float("nan")}]}, "fresnel_ior must be 0"),
    ],
)
def test_bad_fresnel_ior_in_a_recipes_file_is_refused(recipes, words):
    with pytest.raises(FormatError, match=words):
        presets.read_recipes(dict(PRESET_RECIPES, **recipes))


def test_recipes_ask_for_fresnel_terms_per_file_and_per_preset(db, tmp_path):
    """A recipes file's fresnel_ior (0 = none) reaches every preset, a preset's own overrides it, and
    the preset is what the add-on's Fresnel option makes: its recipe carries the IOR, its LUTs the K
    Fresnel terms, and re-deriving it from the database gives the same bytes."""
    recipes = dict(
        PRESET_RECIPES,
        fresnel_ior=1.5,
        presets=[
            dict(PRESET_RECIPES["presets"][1]),  # the file's 1.5
            dict(PRESET_RECIPES["presets"][0], fresnel_ior=0),  # its own: none
            dict(PRESET_RECIPES["presets"][1], name="Gold Rubber 1.3", fresnel_ior=1.3),
        ],
    )
    built = presets.build_library(db, recipes, tmp_path)
    assert [p.recipe.get("fresnel_ior") for p in built] == [1.5, None, 1.3]
    for p, ior in zip(built, (1.5, 0.0, 1.3)):
        for smith in p.smith_variants:
            model = p.model(smith)
            assert float(model.get("fresnel_ior") or 0.0) == ior
            assert ("fresnel" in model) == (ior > 0)
            if ior > 0:
                assert np.asarray(model["fresnel"]).shape == np.asarray(model["lobes"]).shape
                assert np.asarray(model["fresnel"]).max() > 0
    plain = presets.build_library(db, dict(PRESET_RECIPES, presets=[PRESET_RECIPES["presets"][1]]), tmp_path / "plain")[
        0
    ]
    assert "fresnel_ior" not in plain.recipe and "fresnel" not in plain.model()
    check = presets.verify(built[0], db)
    assert check.identical and check.matches, check.files
