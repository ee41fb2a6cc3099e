"""Fresnel terms on the bridge's bpy-free side: bake and read back a Blender-renderable model, the
refusal of one that is not (and of the MaterialX export), and the fit / fidelity plumbing of
fresnel_ior. The renderable model is made here, independently of the fit's own renderable option: a
fit with the Fresnel colours bounded at 1, clipped at 1 after match_albedo, and the lobe colours
raised to w - c_f."""

import numpy as np
import pytest

from brdfmix import _native
from brdfmix.cli import main
from brdfmix.core import bridge, mtlx
from brdfmix.core.errors import InvalidArgument
from conftest import nbrdf_table
from test_fit import _random_pairs


@pytest.fixture(scope="module")
def fits():
    v, m = nbrdf_table("gold-metallic-paint")
    s = _native.make_fit_samples(v, m, n_bins=16)
    free = _native.fit_lobes_from_samples(s, n_lobes=2, fresnel_ior=1.5)
    bounded = _native.fit_lobes_from_samples(s, n_lobes=2, fresnel_ior=1.5, fresnel_max=1.0)
    cf = np.minimum(bounded["fresnel"], 1.0)  # match_albedo's rescaling may lift a bounded colour past 1
    renderable = dict(bounded, fresnel=cf, lobes=np.maximum(bounded["lobes"], cf.max(axis=2, keepdims=True) - cf))
    return free, renderable


def test_a_renderable_model_bakes_and_reads_back_as_the_same_brdf(fits, tmp_path):
    _, model = fits
    assert model["fresnel"].max() > 0.1  # the paint uses its Fresnel terms
    exr, side = bridge.bake(model, tmp_path, "paint")
    back = bridge.read_baked(exr, side)
    assert back["fresnel_ior"] == 1.5 and back["fresnel"].shape == (2, 16, 3)
    wi, wo = _random_pairs(3000, 7)
    a, b = _native.evaluate_lobes(model, wi, wo), _native.evaluate_lobes(back, wi, wo)
    np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-9)  # float32 texture
    ggx_only = {k: back[k] for k in ("alphas", "diffuse", "lobes", "smith_g")}
    assert np.abs(_native.evaluate_lobes(ggx_only, wi, wo) - a).max() > 1e-2  # the Fresnel rows matter


def test_a_model_beyond_the_renderable_set_is_refused_by_bake_naming_the_lobe(fits, tmp_path):
    free, _ = fits
    assert free["fresnel"].max() > 1.0
    with pytest.raises(_native.InvalidArgument, match=r"lobe \d, node \d+ .*not Blender-renderable"):
        bridge.bake(free, tmp_path, "free")
    assert list(tmp_path.iterdir()) == []


def test_materialx_export_refuses_fresnel_terms_it_cannot_split_with_what_to_do(fits, tmp_path):
    _, model = fits
    r = 0.04 / 0.96  # F0 / (1 - F0) at ior 1.5
    assert (r * model["fresnel"] - model["lobes"]).max() > 1e-3  # a plain colour below r c_f somewhere
    with pytest.raises(InvalidArgument, match=r"below F0/\(1 - F0\) .* fresnel_exportable=True"):
        mtlx.export(model, tmp_path / "paint.mtlx")
    assert list(tmp_path.iterdir()) == []


def test_fit_material_passes_fresnel_options_to_the_fit(monkeypatch):
    calls = []
    monkeypatch.setattr(bridge.native, "fit_lobes", lambda *a, **kw: calls.append(kw) or {})
    values, valid = np.zeros((3, 90, 90, 180), np.float32), np.ones((90, 90, 180), bool)
    bridge.fit_material(values, valid)
    bridge.fit_material(values, valid, fresnel_ior=1.5)
    bridge.fit_material(values, valid, fresnel_ior=2.0, fresnel_renderable=False)
    bridge.fit_material(values, valid, fresnel_ior=1.5, fresnel_exportable=True)
    assert "fresnel_ior" not in calls[0] and "fresnel_renderable" not in calls[0]  # the default model
    assert (calls[1]["fresnel_ior"], calls[1]["fresnel_renderable"]) == (1.5, True)
    assert (calls[2]["fresnel_ior"], calls[2]["fresnel_renderable"]) == (2.0, False)
    assert "fresnel_exportable" not in calls[1] and calls[3]["fresnel_exportable"] is True


def test_fidelity_cli_passes_fresnel_ior(monkeypatch, capsys):
    from brdfmix.core import fidelity

    seen = {}

    def fake_run(database, **kw):
        seen.update(kw)
        raise SystemExit(0)

    monkeypatch.setattr(fidelity, "run_fidelity", fake_run)
    with pytest.raises(SystemExit):
        main(["fidelity", "builtin", "--materials", "gold-satin", "--fresnel-ior", "1.5", "-q"])
    assert seen["fresnel_ior"] == 1.5 and seen["fresnel_exportable"] is False
    with pytest.raises(SystemExit):
        main(["fidelity", "builtin", "--materials", "gold-satin", "--fresnel-ior", "1.5", "--fresnel-exportable", "-q"])
    assert seen["fresnel_exportable"] is True


@pytest.mark.parametrize("exportable", [False, True])
def test_fidelity_fits_the_terms_it_was_asked_for(monkeypatch, tmp_path, exportable):
    """run_fidelity's LUT fit (a) gets the renderable terms, and the exportable ones with
    fresnel_exportable (the add-on's live Fresnel fit): the fit's own keywords, seen at the first fit."""
    from brdfmix.core.fidelity import run as fidelity_run

    class Stop(Exception):
        pass

    seen = []

    def first_fit(samples, **kw):
        seen.append(kw)
        raise Stop

    monkeypatch.setattr(fidelity_run, "blender_version", lambda blender="blender": (3, 4))
    monkeypatch.setattr(fidelity_run.native, "fit_lobes_from_samples", first_fit)
    with pytest.raises(Stop):
        fidelity_run.run_fidelity(
            "builtin",
            materials=["gold-satin"],
            engines=["cycles"],
            work_dir=str(tmp_path),
            fresnel_ior=1.5,
            fresnel_exportable=exportable,
        )
    assert (seen[0]["fresnel_ior"], seen[0]["fresnel_renderable"]) == (1.5, True)
    assert seen[0].get("fresnel_exportable", False) is exportable
