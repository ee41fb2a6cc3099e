"""The Fresnel render check on a live blend (core/live.py fresnel_check, core/fresnel_choice.py
ReferenceCache), on real MERL data: the blend's reference is the blend of its members' cached
renders (checked against a render of the blended table computed here in numpy), the live pick is the
pick of the table check on that blended table, the recipe keeps the Fresnel terms only when they are
kept, a t step keeps the choice, and the cache on disk survives a new process and damage."""

import json

import numpy as np
import pytest

import brdfmix
from brdfmix.core import fresnel_choice, live
from brdfmix.core.atlas import Atlas
from brdfmix.core.errors import InvalidArgument
from brdfmix.core.fidelity.metrics import comparison_mask, image_metrics

PARAMS = dict(method="mds", auto=False, n_components=5, n_neighbors=10, n_clusters=8)
IOR = 1.5
FIT = dict(n_bins=16, smith_g="separable")
# chrome: the Fresnel fit's worst regression on MERL-100 (dE 1.31 -> 1.63 in Cycles); red-plastic: a gain
MIX = {"chrome": 0.6, "red-plastic": 0.25, "gold-metallic-paint": 0.15}


@pytest.fixture(scope="module")
def db(merl_nbrdf_dir):
    return brdfmix.open_database(merl_nbrdf_dir)


@pytest.fixture(scope="module")
def atlas(db):
    return Atlas(**PARAMS).fit(db)


def numpy_blend(db, weights):
    """sum_i w_i table_i with the intersection of the masks, computed here (not native.blend_tables)."""
    tables = {n: db.table(n, cache=False) for n in weights}
    values = sum(np.float64(w) * tables[n][0].astype(np.float64) for n, w in weights.items()).astype(np.float32)
    valid = np.logical_and.reduce([tables[n][1].astype(bool) for n in weights]).astype(np.uint8)
    return values, valid


def mean_delta_e(a, b):
    mask = comparison_mask(a.shape[0])
    return float(np.mean(image_metrics(a, b, mask)["delta_e"]))


def test_the_blend_of_member_references_is_the_render_of_the_blended_table(atlas, db, tmp_path):
    cache = fresnel_choice.ReferenceCache(disk=tmp_path)
    blended = cache.blend(atlas, MIX, lambda n: db.table(n, cache=False))
    assert blended is not None  # MERL's NBRDF tables share one mask: the blend is exact
    direct = fresnel_choice.reference_renders(*numpy_blend(db, MIX))
    for setup in fresnel_choice.CHECK_SETUPS:
        scale = float(direct[setup][..., :3].max())
        assert scale > 0.01
        np.testing.assert_allclose(blended[setup], direct[setup], rtol=0, atol=2e-5 * scale)
        assert mean_delta_e(blended[setup], direct[setup]) < 1e-3
    # and the members matter: one member's render alone is far from the blend's
    chrome = cache.get(atlas, "chrome", None)[0]
    assert mean_delta_e(chrome["sun75"], direct["sun75"]) > 1.0


def test_references_come_back_from_disk_without_the_table_and_damage_is_rerendered(atlas, db, tmp_path):
    table = lambda n: db.table(n, cache=False)  # noqa: E731
    first = fresnel_choice.ReferenceCache(disk=tmp_path).get(atlas, "red-plastic", table)

    def no_table(name):
        raise AssertionError(f"the table of {name} was loaded although its references are on disk")

    again = fresnel_choice.ReferenceCache(disk=tmp_path).get(atlas, "red-plastic", no_table)
    assert again[1] == first[1]
    for setup in fresnel_choice.CHECK_SETUPS:
        np.testing.assert_array_equal(again[0][setup], first[0][setup])
    stored = list((tmp_path / "fresnel_check").glob("*.rgb.npy"))
    assert len(stored) == 1
    stored[0].write_bytes(stored[0].read_bytes()[:200])  # truncated
    calls = []
    fresh = fresnel_choice.ReferenceCache(disk=tmp_path).get(
        atlas, "red-plastic", lambda n: calls.append(n) or table(n)
    )
    assert calls == ["red-plastic"]
    np.testing.assert_array_equal(fresh[0]["env"], first[0]["env"])
    for foreign in (
        np.zeros((4, 24, 24, 4)),
        np.full((4, 24, 24, 4), np.nan, np.float32),
        np.zeros((9, 9), np.float32),
    ):
        np.save(stored[0], foreign)  # wrong dtype, NaNs, wrong shape: each rendered again
        calls.clear()
        fresh = fresnel_choice.ReferenceCache(disk=tmp_path).get(
            atlas, "red-plastic", lambda n: calls.append(n) or table(n)
        )
        assert calls == ["red-plastic"]
        np.testing.assert_array_equal(fresh[0]["sun30"], first[0]["sun30"])


def test_blends_that_would_not_be_exact_are_refused(atlas, db, tmp_path):
    cache = fresnel_choice.ReferenceCache(disk=False)
    table = lambda n: db.table(n, cache=False)  # noqa: E731
    assert cache.blend(atlas, {"chrome": 1.4, "red-plastic": -0.4}, table) is None  # extrapolation
    images, _ = cache.get(atlas, "red-plastic", table)
    cache._items[cache._key(atlas, "red-plastic")] = (images, "another mask")
    assert cache.blend(atlas, {"chrome": 0.5, "red-plastic": 0.5}, table) is None


def independent_pick(atlas, db, weights):
    """The two live fits of the blend and the table check's scores on the blended table (numpy)."""
    cache = live.SampleCache(disk=False)
    ggx = live.fit_blend(atlas, weights, cache=cache, **FIT)
    fresnel = live.fit_blend(atlas, weights, cache=cache, fresnel_ior=IOR, **FIT)
    values, valid = numpy_blend(db, weights)
    return ggx, fresnel, fresnel_choice.render_scores(values, valid, [ggx, fresnel])


@pytest.mark.parametrize("weights", [{"chrome": 1.0}, {"red-plastic": 1.0}, MIX])
def test_the_live_pick_is_the_table_checks_pick_on_the_blended_table(atlas, db, weights, tmp_path):
    ggx, fresnel, scores = independent_pick(atlas, db, weights)
    cache = live.SampleCache(disk=tmp_path)
    model = live.fit_blend(atlas, weights, cache=cache, fresnel_ior=IOR, fresnel_check=True, **FIT)
    choice = model["fresnel_choice"]
    assert choice["ggx"] == pytest.approx(scores[0], abs=2e-3)
    assert choice["fresnel"] == pytest.approx(scores[1], abs=2e-3)
    want = "fresnel" if scores[1] < scores[0] else "ggx"
    assert choice["picked"] == want
    expected = fresnel if want == "fresnel" else ggx
    assert live.model_fresnel_ior(model) == live.model_fresnel_ior(expected)
    for key in ("alphas", "diffuse", "lobes") + (("fresnel",) if want == "fresnel" else ()):
        np.testing.assert_array_equal(model[key], expected[key])  # the pick is the fit itself


def test_chrome_drops_the_terms_and_red_plastic_keeps_them(atlas):
    # the clear cases of the table check (test_fresnel_choice.py, against a brute-force shading)
    cache = live.SampleCache(disk=False)
    picks = {
        n: live.fit_blend(atlas, {n: 1.0}, cache=cache, fresnel_ior=IOR, fresnel_check=True, **FIT)["fresnel_choice"]
        for n in ("chrome", "red-plastic")
    }
    assert picks["chrome"]["picked"] == "ggx"  # by less on this 16-node fit than at bake (1.04 vs 1.03)
    assert picks["red-plastic"]["picked"] == "fresnel"
    assert picks["red-plastic"]["ggx"] > picks["red-plastic"]["fresnel"] + 0.05


def test_recipe_record_and_a_t_step_keep_the_checked_choice(atlas, tmp_path):
    cache = live.SampleCache(disk=tmp_path)
    for t in (0.0, 1.0):  # the pure ends: chrome (GGX only) and red-plastic (Fresnel)
        state = live.create_state(
            atlas, "chrome", "red-plastic", t, cache=cache, fresnel_ior=IOR, fresnel_check=True, **FIT
        )
        recipe, record = json.loads(json.dumps(state.recipe)), json.loads(json.dumps(state.record))
        kept = record["fresnel_choice"]["picked"] == "fresnel"
        assert kept == (t == 1.0)
        assert record["fresnel_ior"] == (IOR if kept else 0.0)
        assert ("fresnel_ior" in recipe) == kept  # a preset re-derives the same kind of model
        moved = live.update_state(recipe, record, 0.5, atlas, cache=cache)
        assert live.model_fresnel_ior(moved.model) == (IOR if kept else 0.0)
        assert "fresnel_choice" not in moved.record  # the scores were for the blend at creation
        again = live.state_from_recipe(atlas, recipe, cache=cache, **FIT)
        assert live.model_fresnel_ior(again.model) == (IOR if kept else 0.0)
    # refresnel_state with the check re-decides at the record's blend
    state = live.create_state(atlas, "chrome", "red-plastic", 1.0, cache=cache, **FIT)
    checked = live.refresnel_state(state.recipe, state.record, IOR, atlas, cache=cache, fresnel_check=True)
    assert checked.record["fresnel_choice"]["picked"] == "fresnel" and checked.recipe["fresnel_ior"] == IOR


def test_a_material_of_three_points_is_checked_and_keeps_its_choice_as_its_weights_move(atlas, db, tmp_path):
    cache = live.SampleCache(disk=tmp_path)
    points = ["chrome", "red-plastic", "gold-metallic-paint"]
    state = live.create_points_state(
        atlas, points, [0.6, 0.25, 0.15], cache=cache, fresnel_ior=IOR, fresnel_check=True, **FIT
    )
    choice = state.record["fresnel_choice"]
    kept = choice["picked"] == "fresnel"
    # the same pick as the table check on the blended table (numpy), at the blend the weights give
    ggx, fresnel, scores = independent_pick(atlas, db, state.record["weights"])
    assert choice["ggx"] == pytest.approx(scores[0], abs=2e-3) and choice["fresnel"] == pytest.approx(
        scores[1], abs=2e-3
    )
    assert kept == (scores[1] < scores[0])
    assert ("fresnel_ior" in state.recipe) == kept
    moved = live.update_points_state(state.recipe, state.record, [0.2, 0.5, 0.3], atlas, cache=cache)
    assert live.model_fresnel_ior(moved.model) == (IOR if kept else 0.0)
    assert ("fresnel_ior" in moved.recipe) == kept and "fresnel_choice" not in moved.record


def test_a_check_renders_each_member_once_per_machine(atlas, tmp_path):
    weights = {"chrome": 0.5, "red-plastic": 0.5}
    first = live.SampleCache(disk=tmp_path)
    first.precompute(atlas, names=list(weights), workers=1)
    assert not any(first.references.is_stored(atlas, n) for n in weights)  # precompute does not render
    model = live.fit_blend(atlas, weights, cache=first, fresnel_ior=IOR, fresnel_check=True, **FIT)
    assert all(first.references.is_stored(atlas, n) for n in weights)
    assert len(list((tmp_path / "fresnel_check").glob("*.rgb.npy"))) == 2
    second = live.SampleCache(disk=tmp_path)  # another process: samples and references from disk
    second.references.store_table = None  # a render would call it
    again = live.fit_blend(atlas, weights, cache=second, fresnel_ior=IOR, fresnel_check=True, **FIT)
    assert again["fresnel_choice"] == model["fresnel_choice"]
    assert second.disk_hits == 2


@pytest.mark.parametrize("t, want", [(0.0, "ggx"), (1.0, "fresnel")])
def test_export_mtlx_of_a_recipe_with_the_check_writes_the_live_pick(atlas, merl_nbrdf_dir, t, want, tmp_path, capsys):
    from brdfmix.cli import main

    recipe = atlas.recipe("chrome", "red-plastic", t)
    path = tmp_path / "m.recipe.json"
    path.write_text(json.dumps(recipe))
    out = tmp_path / "m.mtlx"
    args = ["export-mtlx", str(merl_nbrdf_dir), str(path), "-o", str(out), "--fresnel-ior", "1.5", "--fresnel-check"]
    assert main([*args, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    oracle = live.state_from_recipe(
        atlas, live.with_fresnel(recipe, IOR), cache=live.SampleCache(disk=False), fresnel_check=True
    )
    assert data["fresnel_choice"] == oracle.record["fresnel_choice"] and data["fresnel_choice"]["picked"] == want
    assert ("dielectric_bsdf" in out.read_text()) == (want == "fresnel")
    assert main(["export-mtlx", str(merl_nbrdf_dir), str(path), "-o", str(tmp_path / "x.mtlx"), "--fresnel-check"]) == 1
    assert "pass --fresnel-ior 1.5" in capsys.readouterr().err and not (tmp_path / "x.mtlx").exists()


def test_a_check_without_an_ior_says_what_to_pass(atlas):
    with pytest.raises(InvalidArgument, match=r"pass fresnel_ior=1.5"):
        live.fit_blend(atlas, {"chrome": 1.0}, cache=live.SampleCache(disk=False), fresnel_check=True, **FIT)
