"""The opt-in per-material choice between the GGX-only fit and the exportable Fresnel fit
(core/fresnel_choice.py: fit_material), on real MERL data, checked against
a brute-force evaluation written here: the three suns of the fidelity protocol shaded pixel by pixel in
numpy at 64 px with 4 x 4 supersampling (the model by evaluate_lobes, the measurement by the table
lookup, not brdfmix's renderer), compared by CIEDE2000 with the protocol's exposure."""

import numpy as np
import pytest

from brdfmix import _native
from brdfmix.core import bridge, fresnel_choice
from brdfmix.core.database import open_database
from brdfmix.core.errors import InvalidArgument
from brdfmix.core.fidelity.metrics import comparison_mask, image_metrics

SIZE, SUPER = 64, 4
FIT = dict(smith_g="separable", fresnel_ior=1.5, fresnel_exportable=True)


def shade_suns(brdf, size=SIZE, supersampling=SUPER):
    """{sun: (size, size, 3) image}: the box-filtered radiance f(wi, wo) cos_i E of the unit sphere seen
    along -z (the renderer's framing), brdf(wi, wo) on local directions (n, 3)."""
    pixel = 2.0 * (1.0 + bridge.MARGIN) / size
    sub = (np.arange(size * supersampling) + 0.5) * pixel / supersampling - (1.0 + bridge.MARGIN)
    x, y = np.meshgrid(sub, -sub)
    on = x * x + y * y < 1.0
    n = np.stack([x[on], y[on], np.sqrt(1.0 - x[on] ** 2 - y[on] ** 2)], axis=1)
    t = np.cross(n, [0.0, 1.0, 0.0])  # any tangent: the BRDF is isotropic
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(n, t)

    def local(d):
        return np.stack([np.sum(t * d, 1), np.sum(b * d, 1), np.sum(n * d, 1)], axis=1)

    wo = local(np.broadcast_to([0.0, 0.0, 1.0], n.shape))
    out = {}
    for name in ("sun30", "sun75", "sun120"):
        (direction, irradiance) = bridge.light_setups()[name][0]
        wi = local(np.broadcast_to(direction, n.shape))
        lit = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        radiance = np.zeros((on.sum(), 3))
        radiance[lit] = brdf(wi[lit], wo[lit]) * wi[lit, 2:3] * np.asarray(irradiance)
        fine = np.zeros(on.shape + (3,))
        fine[on] = radiance
        out[name] = fine.reshape(size, supersampling, size, supersampling, 3).mean(axis=(1, 3))
    return out


def brute_force_delta_e(model, values, valid):
    """The mean over the three suns of the model's mean CIEDE2000 against the table."""
    mask = comparison_mask(SIZE)

    def table(wi, wo):
        v, ok = _native.lookup_table(values, valid, wi, wo)
        return np.where(np.asarray(ok)[:, None] > 0, np.asarray(v, dtype=float), 0.0)

    ref = shade_suns(table)
    ours = shade_suns(lambda wi, wo: np.asarray(_native.evaluate_lobes(model, wi, wo)))
    return float(np.mean([np.mean(image_metrics(ours[s], ref[s], mask)["delta_e"]) for s in ref]))


@pytest.fixture(scope="module")
def merl(merl_nbrdf_dir):
    return open_database(str(merl_nbrdf_dir))


@pytest.mark.parametrize("name", ["chrome", "red-plastic"])
def test_auto_keeps_the_fit_the_brute_force_render_prefers(merl, name):
    # chrome: the Fresnel fit's worst regression (MERL-100 dE 1.31 -> 1.63); red-plastic: a clear gain
    values, valid = merl.table(name)
    plain = bridge.fit_material(values, valid, smith_g="separable")
    fresnel = bridge.fit_material(values, valid, **FIT)
    chosen = fresnel_choice.fit_material(values, valid, **FIT)
    brute = {"ggx": brute_force_delta_e(plain, values, valid), "fresnel": brute_force_delta_e(fresnel, values, valid)}
    want = min(brute, key=brute.get)
    assert abs(brute["ggx"] - brute["fresnel"]) > 0.05  # a clear case, not a tie the check may miss
    assert chosen["fresnel_choice"]["picked"] == want
    expected = fresnel if want == "fresnel" else plain
    assert ("fresnel" in chosen) == (want == "fresnel")
    for key in ("alphas", "diffuse", "lobes") + (("fresnel",) if want == "fresnel" else ()):
        np.testing.assert_array_equal(chosen[key], expected[key])  # the pick is the fit itself
    assert (chosen["fresnel_choice"]["fresnel"] < chosen["fresnel_choice"]["ggx"]) == (want == "fresnel")


def test_auto_without_an_ior_is_refused_with_what_to_pass(merl):
    values, valid = merl.table("red-plastic")
    with pytest.raises(InvalidArgument, match=r"pass fresnel_ior=1.5"):
        fresnel_choice.fit_material(values, valid, fresnel_ior=0)


@pytest.mark.parametrize("name, want", [("chrome", "ggx"), ("red-plastic", "fresnel")])
def test_export_mtlx_fresnel_check_writes_the_fit_it_keeps(merl, merl_nbrdf_dir, name, want, tmp_path, capsys):
    # The picks the brute-force test above confirms (and MERL-100 through Blender: chrome 1.31 without
    # the terms, 1.63 with them); here with export-mtlx's own fit settings (height-correlated Smith).
    import json

    from brdfmix.cli import main

    values, valid = merl.table(name)
    direct = fresnel_choice.fit_material(values, valid, fresnel_ior=1.5)["fresnel_choice"]
    out = tmp_path / "m.mtlx"
    args = ["export-mtlx", str(merl_nbrdf_dir), name, "-o", str(out), "--fresnel-ior", "1.5", "--fresnel-check"]
    assert main([*args, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["fresnel_choice"]["picked"] == direct["picked"] == want
    assert data["fresnel_choice"]["ggx"] == pytest.approx(direct["ggx"], abs=1e-9)
    baked = bridge.read_baked(tmp_path / "m.exr", tmp_path / "m.json")
    assert (float(baked.get("fresnel_ior") or 0.0) == 1.5) == (want == "fresnel")
    assert ("dielectric_bsdf" in out.read_text()) == (want == "fresnel")
    assert ("fresnel_ior" in data) == (want == "fresnel")
    assert main(["export-mtlx", str(merl_nbrdf_dir), name, "-o", str(tmp_path / "x.mtlx"), "--fresnel-check"]) == 1
    assert "pass --fresnel-ior 1.5" in capsys.readouterr().err  # the check needs an IOR: the error says which
    # bake (the LUT for Blender) keeps the same fit, with bake's Smith masking
    separable = fresnel_choice.fit_material(values, valid, fresnel_ior=1.5, smith_g="separable")["fresnel_choice"]
    bake = ["bake", str(merl_nbrdf_dir), name, "-o", str(tmp_path / "lut"), "--smith-g", "separable"]
    assert main([*bake, "--fresnel-ior", "1.5", "--fresnel-check", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["fresnel_choice"] == separable and separable["picked"] == want
    baked = bridge.read_baked(tmp_path / "lut" / f"{name}.exr", tmp_path / "lut" / f"{name}.json")
    assert (float(baked.get("fresnel_ior") or 0.0) == 1.5) == (want == "fresnel")
    assert json.loads((tmp_path / "lut" / f"{name}.json").read_text())["recipe"].get("fresnel_ior", 0) == (
        1.5 if want == "fresnel" else 0
    )
