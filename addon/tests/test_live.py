"""The bpy-free logic of live brdfmix materials (core/live.py): samples of a blend are the blend of the
members' samples, the colours-only refit is the fit at fixed alphas of the blended TABLE, the LUT
pixel array is what bake() writes, and atlases are found again from a material's recipe."""

import json

import numpy as np
import pytest

import brdfmix
from brdfmix.core import bridge, live
from brdfmix.core.atlas import Atlas
from brdfmix.core.native import native

PARAMS = dict(method="mds", auto=False, n_components=5, n_neighbors=10, n_clusters=8)
MIX = {"gold-satin": 0.5, "red-rubber": 0.3, "blue-plastic-glossy": 0.2}


@pytest.fixture(scope="module")
def db():
    return brdfmix.open_database("builtin")


@pytest.fixture(scope="module")
def atlas(db):
    return Atlas(**PARAMS).fit(db)


@pytest.fixture(scope="module")
def tables(db):
    return {n: db.table(n) for n in MIX}


def numpy_blend(tables, weights):
    """sum_i w_i table_i with the intersection of the masks, written here (not native.blend_tables)."""
    values = sum(np.float64(w) * tables[n][0].astype(np.float64) for n, w in weights.items()).astype(np.float32)
    valid = np.logical_and.reduce([tables[n][1].astype(bool) for n in weights]).astype(np.uint8)
    return values, valid


# --------------------------------------------------------------------------------------------------
# Samples of a blend
# --------------------------------------------------------------------------------------------------
def test_combined_samples_equal_sampling_the_blended_table(atlas, tables):
    cache = live.SampleCache()
    combined = cache.combined(atlas, MIX, n_bins=16)
    direct = native.make_fit_samples(*numpy_blend(tables, MIX), n_bins=16)
    assert combined.n_samples == direct.n_samples > 1000
    np.testing.assert_array_equal(combined.valid, direct.valid)
    ok = direct.valid.astype(bool)
    scale = np.abs(direct.values[ok]).max()
    np.testing.assert_allclose(combined.values[ok], direct.values[ok], rtol=1e-5, atol=1e-6 * scale)


def test_sample_cache_samples_each_material_once(atlas):
    cache = live.SampleCache(max_items=2)
    first = cache.get(atlas, "gold-satin", 16)
    assert cache.misses == 1 and cache.first_use_seconds > 0
    again = cache.get(atlas, "gold-satin", 16)
    assert again is first and cache.hits == 1 and cache.misses == 1
    cache.get(atlas, "gold-satin", 32)  # another sample set is another entry
    cache.get(atlas, "red-rubber", 16)  # evicts the least recently used (gold-satin at 16 nodes)
    assert len(cache) == 2
    cache.get(atlas, "gold-satin", 16)
    assert cache.misses == 4


def test_single_material_blend_is_its_own_samples(atlas):
    cache = live.SampleCache()
    assert cache.combined(atlas, {"gold-satin": 1.0}, 16) is cache.get(atlas, "gold-satin", 16)


# --------------------------------------------------------------------------------------------------
# Fits
# --------------------------------------------------------------------------------------------------
def test_colours_only_refit_equals_the_fixed_alpha_fit_of_the_blended_table(atlas, tables):
    cache = live.SampleCache()
    alphas = [0.02, 0.3]
    got = live.fit_blend(atlas, MIX, n_bins=16, smith_g="separable", alphas=alphas, cache=cache)
    want = native.fit_lobes(
        *numpy_blend(tables, MIX), n_lobes=2, n_bins=16, smith_g="separable", initial_alphas=alphas, max_evaluations=0
    )
    np.testing.assert_array_equal(got["alphas"], alphas)
    assert got["smith_g"] == "separable"
    scale = max(np.abs(want["lobes"]).max(), np.abs(want["diffuse"]).max())
    np.testing.assert_allclose(got["diffuse"], want["diffuse"], atol=1e-4 * scale)
    np.testing.assert_allclose(got["lobes"], want["lobes"], atol=1e-4 * scale)
    assert got["error"] == pytest.approx(want["error"], rel=1e-4)


def test_colours_only_refit_is_near_a_minimum_of_the_objective(atlas):
    """Random 2% perturbations of the refitted colours lower the objective at the same alphas by at most
    0.5%: the colour solve (projected Gauss-Newton on the cube-root objective, lobe_fit.h) stops close to,
    not exactly at, the minimum (measured: at most 0.22% over 200 perturbations)."""
    cache = live.SampleCache()
    fit = live.fit_blend(atlas, MIX, n_bins=16, alphas=[0.05, 0.5], cache=cache)
    samples = cache.combined(atlas, MIX, 16)
    best = native.lobe_objective(fit, samples)[0]
    assert best == pytest.approx(fit["objective"], rel=1e-9)
    capped = set(fit["flags"]["capped_bins"])
    rng = np.random.default_rng(1)
    for _ in range(50):
        trial = {k: np.array(fit[k], copy=True) for k in ("alphas", "diffuse", "lobes")}
        trial["smith_g"] = fit["smith_g"]
        b = int(rng.integers(16))
        if b in capped:
            continue
        trial["diffuse"][b] *= 1 + 0.02 * rng.standard_normal(3)
        trial["lobes"][:, b] *= 1 + 0.02 * rng.standard_normal((2, 3))
        assert native.lobe_objective(trial, samples)[0] >= best * (1 - 5e-3)


def test_full_fit_of_a_blend_beats_fixed_foreign_alphas(atlas):
    cache = live.SampleCache()
    free = live.fit_blend(atlas, MIX, n_bins=16, cache=cache)
    fixed = live.fit_blend(atlas, MIX, n_bins=16, alphas=[0.9, 1.0], cache=cache)
    assert free["objective"] <= fixed["objective"]


# --------------------------------------------------------------------------------------------------
# The LUT pixel array
# --------------------------------------------------------------------------------------------------
def test_lut_pixels_equal_the_baked_texture_read_back(atlas, tmp_path):
    fit = live.fit_blend(atlas, MIX, n_bins=16, cache=live.SampleCache())
    exr, _ = bridge.bake(fit, tmp_path, "mix")
    file_pixels = np.asarray(native.read_image(exr))  # top row first, as in the file
    ours = live.lut_pixels(fit)
    assert ours.shape == ((live.N_LOBES + 1) * live.ROWS_PER_TERM, 16, 4) == file_pixels.shape[:2] + (4,)
    np.testing.assert_allclose(ours[::-1, :, :3], file_pixels[..., :3], rtol=1e-6, atol=1e-7)
    assert np.all(ours[..., 3] == 1.0)


def test_lut_pixel_layout_by_hand():
    """Row 0 is Blender's bottom row = diffuse; rows [P (k+1), P (k+2)) are lobe k; columns are nodes."""
    W, K, P = 5, 2, live.ROWS_PER_TERM
    diffuse = np.arange(W * 3, dtype=float).reshape(W, 3)
    lobes = 100 + np.arange(K * W * 3, dtype=float).reshape(K, W, 3)
    px = live.lut_pixels({"alphas": [0.1, 0.2], "diffuse": diffuse, "lobes": lobes})
    assert px.shape == (3 * P, W, 4) and px.dtype == np.float32
    for row in range(P):
        np.testing.assert_array_equal(px[row, :, :3], diffuse)
        np.testing.assert_array_equal(px[P + row, :, :3], lobes[0])
        np.testing.assert_array_equal(px[2 * P + row, :, :3], lobes[1])
    back = live.model_from_lut_pixels(px, [0.1, 0.2], "separable")
    np.testing.assert_array_equal(back["diffuse"], diffuse)
    np.testing.assert_array_equal(back["lobes"], lobes)
    assert live.lut_size(K, W) == (W, 3 * P)


def test_lut_pixels_reject_bad_models():
    with pytest.raises(brdfmix.InvalidArgument, match="diffuse must be"):
        live.lut_pixels({"diffuse": np.zeros(5), "lobes": np.zeros((1, 5, 3))})
    with pytest.raises(brdfmix.InvalidArgument, match=r"lobes must be \(K, 5, 3\)"):
        live.lut_pixels({"diffuse": np.zeros((5, 3)), "lobes": np.zeros((1, 4, 3))})
    with pytest.raises(brdfmix.FormatError, match="LUT image is 5x7x4; expected 5x12"):
        live.model_from_lut_pixels(np.zeros((7, 5, 4)), [0.1, 0.2], "separable")


def test_lut_pixels_whose_term_rows_differ_are_refused():
    """The native decoder's check: every row of a term's block holds the same colours."""
    px = live.lut_pixels({"alphas": [0.1], "diffuse": np.full((5, 3), 0.2), "lobes": np.full((1, 5, 3), 0.5)})
    px[live.ROWS_PER_TERM + 1, 3, 0] = 0.7  # one texel of lobe 0's second row, Blender's order
    with pytest.raises(brdfmix.FormatError, match="differs from the other rows of term 1 at column 3"):
        live.model_from_lut_pixels(px, [0.1], "separable")


# --------------------------------------------------------------------------------------------------
# States: create and move along t
# --------------------------------------------------------------------------------------------------
def test_weights_at_reproduce_the_point_on_the_segment(atlas):
    a, b = {"gold-satin": 0.5, "red-rubber": 0.5}, "white-marble-polished"
    idx = {n: i for i, n in enumerate(atlas.names_)}
    p = 0.5 * atlas.embedding_[idx["gold-satin"]] + 0.5 * atlas.embedding_[idx["red-rubber"]]
    q = atlas.embedding_[idx[b]]
    for t in (0.0, 0.2, 0.55, 1.0):
        _, w = live.weights_at(atlas, a, b, t)
        assert sum(w.values()) == pytest.approx(1.0, abs=1e-12) and min(w.values()) > 0
        point = sum(x * atlas.embedding_[idx[n]] for n, x in w.items())
        np.testing.assert_allclose(point, (1 - t) * p + t * q, atol=1e-9 * np.abs(atlas.embedding_).max())


def test_update_state_keeps_alphas_moves_t_and_matches_a_fixed_alpha_fit(atlas, tables, db):
    cache = live.SampleCache()
    state = live.create_state(atlas, "gold-satin", "red-rubber", 0.2, n_bins=16, smith_g="separable", cache=cache)
    assert state.recipe["t"] == 0.2 and state.record["smith_g"] == "separable" and state.record["n_bins"] == 16
    moved = live.update_state(state.recipe, state.record, 0.7, atlas, cache=cache)
    assert moved.record["alphas"] == state.record["alphas"]
    assert moved.recipe["t"] == 0.7 and moved.recipe["interest_points"] == state.recipe["interest_points"]
    _, w = live.weights_at(atlas, "gold-satin", "red-rubber", 0.7)
    assert moved.record["weights"] == pytest.approx(dict(w))
    blend = numpy_blend({n: db.table(n) for n in w}, w)
    want = native.fit_lobes(
        *blend,
        n_lobes=len(state.record["alphas"]),
        n_bins=16,
        smith_g="separable",
        initial_alphas=state.record["alphas"],
        max_evaluations=0,
    )
    scale = np.abs(want["lobes"]).max()
    np.testing.assert_allclose(moved.model["lobes"], want["lobes"], atol=1e-4 * scale)
    assert moved.info() == {
        "t": 0.7,
        "weights": moved.record["weights"],
        "simplex": moved.record["simplex"],
        "fit_error": moved.record["fit_error"],
    }
    json.dumps(moved.record), json.dumps(moved.recipe)  # both are stored as JSON custom properties


def test_update_state_with_refit_alphas_is_no_worse(atlas):
    cache = live.SampleCache()
    state = live.create_state(atlas, "gold-satin", "red-rubber", 0.0, n_bins=16, cache=cache)
    kept = live.update_state(state.recipe, state.record, 0.9, atlas, cache=cache)
    refit = live.update_state(state.recipe, state.record, 0.9, atlas, cache=cache, refit_alphas=True)
    assert refit.model["objective"] <= kept.model["objective"] * (1 + 1e-9)
    assert refit.record["alphas"] != state.record["alphas"]


@pytest.mark.parametrize("t", [-0.1, 1.5, float("nan"), "x"])
def test_bad_t_is_refused(atlas, t):
    with pytest.raises(brdfmix.InvalidArgument, match="t must be"):
        live.create_state(atlas, "gold-satin", "red-rubber", t, n_bins=16)


def test_unknown_material_is_refused_with_a_suggestion(atlas):
    with pytest.raises(brdfmix.InvalidArgument, match="unknown material 'gold-satn'.*gold-satin"):
        live.create_state(atlas, "gold-satn", "red-rubber", 0.5, n_bins=16)


def test_model_record_is_json_and_complete(atlas):
    fit = live.fit_blend(atlas, {"gold-satin": 1.0}, n_bins=16, smith_g="separable", cache=live.SampleCache())
    rec = json.loads(json.dumps(live.model_record(fit, {"gold-satin": 1.0}, 4)))
    assert rec["alphas"] == pytest.approx(list(fit["alphas"]))
    assert rec["roughness"] == pytest.approx(list(np.sqrt(fit["alphas"])))
    assert rec["n_bins"] == 16 and rec["smith_g"] == "separable" and rec["distribution"] == "GGX"
    assert rec["fit_error"] == pytest.approx(fit["error"]) and rec["weights"] == {"gold-satin": 1.0}
    assert rec["simplex"] == [4]


# --------------------------------------------------------------------------------------------------
# Atlases by recipe
# --------------------------------------------------------------------------------------------------
def test_registry_finds_a_registered_atlas_by_recipe(atlas):
    reg = live.AtlasRegistry()
    recipe = atlas.recipe("gold-satin", "red-rubber", 0.3)
    assert reg.lookup(recipe) is None
    reg.register(atlas)
    assert reg.lookup(json.loads(json.dumps(recipe))) is atlas
    other = dict(recipe, atlas=dict(recipe["atlas"], n_components=4))
    assert reg.lookup(other) is None


def test_registry_rederives_once_from_the_recipes_database(atlas):
    reg = live.AtlasRegistry()
    recipe = json.loads(json.dumps(atlas.recipe("gold-satin", "red-rubber", 0.3)))
    again = reg.for_recipe(recipe)  # opens 'builtin' from the recorded identity and refits
    assert again is not atlas
    np.testing.assert_allclose(again.embedding_, atlas.embedding_, atol=1e-9)
    assert reg.for_recipe(recipe) is again  # cached: no second fit
    # the same simplex and weights; the refit embedding may differ in the last bits (on an AMD EPYC
    # one refit gave 0.7000000000000001 / 0.3 where the first had 0.7 / 0.30000000000000004)
    (s1, w1), (s0, w0) = (live.weights_at(x, "gold-satin", "red-rubber", 0.3) for x in (again, atlas))
    assert s1 == s0 and list(w1) == list(w0)
    np.testing.assert_allclose(list(w1.values()), list(w0.values()), rtol=0, atol=1e-12)


def test_registry_says_what_to_do_when_the_database_is_gone(atlas, tmp_path):
    recipe = atlas.recipe("gold-satin", "red-rubber", 0.3)
    recipe["database"] = dict(recipe["database"], kind="merl", path=str(tmp_path / "moved-away"))
    with pytest.raises(brdfmix.BrdfmixIOError, match="cannot be opened.*api.open_database.*atlas="):
        live.AtlasRegistry().for_recipe(recipe)


def test_registry_refuses_a_database_with_other_content(atlas, merl_nbrdf_dir):
    recipe = atlas.recipe("gold-satin", "red-rubber", 0.3)
    with pytest.raises(brdfmix.InvalidArgument, match="hash"):
        live.AtlasRegistry().for_recipe(recipe, database=brdfmix.open_database(merl_nbrdf_dir))


@pytest.mark.parametrize(
    "bad",
    [
        None,
        {},
        {"format": "brdfmix-recipe", "version": 1},
        {"format": "other", "version": 1, "database": {}, "atlas": {}, "interest_points": {}, "t": 0},
    ],
)
def test_bad_recipes_are_refused(bad):
    with pytest.raises(brdfmix.InvalidArgument, match="recipe"):
        live.check_recipe(bad)


def test_atlas_without_database_explains_how_to_attach(atlas, tmp_path):
    path = atlas.save(tmp_path / "a.atlas")
    bare = Atlas.load(path)
    bare._database = None
    with pytest.raises(brdfmix.InvalidArgument, match="attach"):
        live.SampleCache(disk=False).get(bare, "gold-satin")  # (a disk hit needs no database)
