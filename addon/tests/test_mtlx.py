"""MaterialX + USD export (core/mtlx.py, `brdfmix export-mtlx`), checked by MaterialX's and USD's own
tools: the document validates against MaterialX's standard libraries, GenGlsl and GenOsl generate
code, the OSL compiles (Cycles' OSL compiler in PyPI's bpy: Debian 12 has no `oslc`) and renders in
Cycles' OSL shading system like Blender's own node group and brdfmix's renderer, and usd-core reads
the stage back with the sphere bound to the material. The same for a model with Fresnel terms (each
lobe a generalized_schlick_bsdf + dielectric_bsdf), whose split is also checked against MaterialX's
dielectric Fresnel formula; and the refusals (a split with a negative Schlick colour, a sheen lobe)."""

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

mx = pytest.importorskip("MaterialX")  # tools/requirements-dev.txt installs it; absent only outside setup.sh
from pxr import Usd, UsdGeom, UsdShade  # noqa: E402

from brdfmix.cli import main  # noqa: E402
from brdfmix.core import bridge, mtlx  # noqa: E402
from test_fit import _random_pairs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MATERIAL = "gold-metallic-paint"  # coloured metallic flakes: three lobes of different colours and widths


@pytest.fixture(scope="module")
def exported(merl_nbrdf_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("mtlx")
    assert (
        main(
            [
                "export-mtlx",
                str(merl_nbrdf_dir),
                MATERIAL,
                "-o",
                str(out / "gold.mtlx"),
                "--usd",
                str(out / "gold.usda"),
                "--json",
            ]
        )
        == 0
    )
    return out


def _read(path):
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, str(path))
    return doc


def test_document_validates_and_is_the_fitted_model(exported):
    doc = _read(exported / "gold.mtlx")
    assert doc.getVersionString() == "1.39"
    ok, message = mtlx.check_document(doc)
    assert ok, message
    side = json.loads((exported / "gold.json").read_text())
    model = bridge.read_baked(exported / "gold.exr", exported / "gold.json")
    graph = doc.getNodeGraph("NG_gold")
    lobes = [n for n in graph.getNodes() if n.getCategory() == "generalized_schlick_bsdf"]
    assert len(lobes) == len(model["alphas"]) == 3
    for lobe, alpha in zip(lobes, model["alphas"]):
        # Fresnel-free: both ends of the Schlick curve are the same LUT colour, no F82 dip
        assert lobe.getInput("color0").getNodeName() == lobe.getInput("color90").getNodeName()
        assert tuple(lobe.getInputValue("color82")) == (1.0, 1.0, 1.0)
        r = lobe.getInputValue("roughness")
        assert r[0] == r[1] == pytest.approx(alpha, rel=1e-5)  # MaterialX roughness = GGX alpha
        assert lobe.getInputValue("scatter_mode") == "R"
    diffuse = [n for n in graph.getNodes() if n.getCategory() == "oren_nayar_diffuse_bsdf"]
    assert len(diffuse) == 1 and diffuse[0].getInputValue("roughness") == 0.0  # Lambert
    assert sorted(n.getCategory() for n in graph.getNodes() if n.getType() == "BSDF").count("add") == 3
    images = [n for n in graph.getNodes() if n.getCategory() == "image"]
    assert {n.getInputValue("file") for n in images} == {"gold.exr"}
    vs = sorted(n.getInput("texcoord").getConnectedNode().getInputValue("in2") for n in images)
    assert vs == pytest.approx([(t + 0.5) / 4 for t in range(4)])  # term blocks' centres (lut.h)
    cos = images[0].getInput("texcoord").getConnectedNode().getInput("in1").getConnectedNode()
    dot = cos.getInput("in").getConnectedNode()
    assert cos.getCategory() == "absval" and dot.getCategory() == "dotproduct"
    assert {dot.getInput(k).getConnectedNode().getCategory() for k in ("in1", "in2")} == {"normal", "normalize"}
    assert side["alphas"] == pytest.approx(list(model["alphas"]))


def test_lut_is_what_bake_writes(exported, merl_nbrdf_dir, tmp_path):
    assert main(["bake", str(merl_nbrdf_dir), MATERIAL, "-o", str(tmp_path)]) == 0
    baked = bridge.read_baked(tmp_path / f"{MATERIAL}.exr", tmp_path / f"{MATERIAL}.json")
    ours = bridge.read_baked(exported / "gold.exr", exported / "gold.json")
    np.testing.assert_array_equal(ours["alphas"], baked["alphas"])
    np.testing.assert_array_equal(ours["lobes"], baked["lobes"])
    np.testing.assert_array_equal(ours["diffuse"], baked["diffuse"])


@pytest.mark.parametrize("target", ["genglsl", "genosl", "genmdl", "genmsl"])
def test_shader_generators_make_code(exported, target):
    code = mtlx.shader_code(exported / "gold.mtlx", target)
    pixel = code["pixel"]
    for k in (1, 2, 3):  # every lobe reaches the generalized Schlick BSDF with its own roughness
        assert re.search(rf"mx_generalized_schlick_bsdf\([^\n]*lobe{k}_roughness", pixel), (target, k)
    assert re.search(r"mx_oren_nayar_diffuse_bsdf|oren_nayar_diffuse_bsdf\(", pixel)
    if target == "genosl":
        assert re.search(r"^shader gold\b", pixel, flags=re.M)
        assert "generalized_schlick_bsdf(N, U" in pixel  # OSL's MaterialX closure, evaluated by the renderer
        assert len(re.findall(r"^\s+mx_generalized_schlick_bsdf\(", pixel, flags=re.M)) == 3
    if target in ("genglsl", "genmsl"):
        assert "vertex" in code


def test_usd_stage_binds_the_sphere_to_the_referenced_material(exported):
    stage = Usd.Stage.Open(str(exported / "gold.usda"))
    # PyPI's usd-core has no usdMtlx file-format plugin: the reference to the .mtlx is its only complaint
    # (with usdMtlx, as in Houdini or Omniverse, the reference composes the document's material)
    errors = [str(e) for e in stage.GetCompositionErrors()]
    assert all("gold.mtlx" in e and "Cannot determine file format" in e for e in errors), errors
    sphere = stage.GetPrimAtPath("/World/sphere")
    assert sphere.IsA(UsdGeom.Sphere)
    material, _ = UsdShade.MaterialBindingAPI(sphere).ComputeBoundMaterial()
    assert material and material.GetPath() == "/World/Looks/gold"
    refs = material.GetPrim().GetMetadata("references")
    items = list(refs.prependedItems) + list(refs.explicitItems)
    assert len(items) == 1
    assert items[0].assetPath == "./gold.mtlx" and str(items[0].primPath) == "/MaterialX/Materials/gold"
    assert (exported / items[0].assetPath).is_file()
    assert _read(exported / "gold.mtlx").getChild("gold").getCategory() == "surfacematerial"
    source = material.ComputeSurfaceSource()[0]
    assert source.GetIdAttr().Get() == "UsdPreviewSurface"  # the fallback for viewers without usdMtlx


def test_refuses_to_overwrite_and_names_the_file(exported, merl_nbrdf_dir, capsys):
    assert main(["export-mtlx", str(merl_nbrdf_dir), MATERIAL, "-o", str(exported / "gold.mtlx")]) == 1
    err = capsys.readouterr().err
    assert "gold.mtlx' exists" in err and "--force" in err
    assert main(["export-mtlx", str(merl_nbrdf_dir), "gold-metalic-paint", "-o", str(exported / "x.mtlx")]) == 1
    assert "did you mean" in capsys.readouterr().err
    assert main(["export-mtlx", str(merl_nbrdf_dir), MATERIAL, "-o", str(exported / "x.txt")]) == 1
    assert "must end in .mtlx" in capsys.readouterr().err
    assert not (exported / "x.exr").exists()


def test_recipe_of_create_exports_the_blend(tmp_path, capsys):
    atlas = tmp_path / "builtin.atlas.npz"
    assert (
        main(
            [
                "atlas",
                "builtin",
                "--no-auto",
                "--n-components",
                "3",
                "--n-neighbors",
                "15",
                "--n-clusters",
                "5",
                "-q",
                "-o",
                str(atlas),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "create",
                str(atlas),
                "--db",
                "builtin",
                "--a",
                "gold-polished",
                "--b",
                "red-fabric-velvet",
                "--t",
                "0.4",
                "-o",
                str(tmp_path / "mix.binary"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    recipe = tmp_path / "mix.recipe.json"
    assert (
        main(["export-mtlx", "builtin", str(recipe), "--atlas", str(atlas), "-o", str(tmp_path / "mix.mtlx"), "--json"])
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["material"] == "mix" and len(out["alphas"]) == 3
    side = json.loads((tmp_path / "mix.json").read_text())
    assert side["recipe"]["t"] == 0.4 and side["recipe"]["interest_points"]["a"] == {"gold-polished": 1.0}
    assert mtlx.check_document(_read(tmp_path / "mix.mtlx"))[0]


# --------------------------------------------------------------------------------------------------
# Compiled and rendered: Cycles' OSL (PyPI bpy) against Blender's node group and brdfmix's renderer
# --------------------------------------------------------------------------------------------------
def _bpy_with_osl():
    """A Python with PyPI's bpy (its Cycles has OSL): $BRDFMIX_OSL_BPY or setup.sh's build/venv-bpy-*."""
    candidates = [os.environ.get("BRDFMIX_OSL_BPY")] + [
        str(ROOT / "build" / f"venv-bpy-{v}" / "bin" / "python") for v in ("4.5", "5.0")
    ]
    return next((c for c in candidates if c and os.path.isfile(c)), None)


def _render_osl_and_nodes(folder, stem, tmp_path_factory):
    """Renders the exported document FOLDER/STEM.mtlx through GenOsl in Cycles' OSL (a Script node) and
    the same LUT through Blender's node group, 64 px, three suns and a white world, in PyPI's bpy; and
    the model in brdfmix's renderer. -> (images {(kind, setup): image}, size, setups)"""
    from brdfmix.core import fidelity

    python = _bpy_with_osl()
    if python is None:
        pytest.skip("no PyPI bpy (with Cycles OSL) found: run BRDFMIX_BLENDER=1 tools/setup.sh or set BRDFMIX_OSL_BPY")
    work = tmp_path_factory.mktemp("osl")
    doc_osl = work / f"{stem}.osl"
    doc_osl.write_text(mtlx.shader_code(folder / f"{stem}.mtlx", "genosl")["pixel"])
    lut = str(folder / f"{stem}.exr")
    graph = _read(folder / f"{stem}.mtlx").getNodeGraphs()[0]
    files = {f"{n.getName()}_file": lut for n in graph.getNodes() if n.getCategory() == "image"}
    model = bridge.read_baked(folder / f"{stem}.exr", folder / f"{stem}.json")
    size, setups = 64, {k: v for k, v in bridge.light_setups().items() if k.startswith("sun")}
    setups["white"] = []  # a uniform white world: the image is the directional albedo (BSDF sampling)
    nodes = {"name": f"{stem}-nodes", "exr": lut, "alphas": [float(a) for a in model["alphas"]]}
    if model.get("fresnel_ior"):
        nodes["fresnel_ior"] = float(model["fresnel_ior"])
    jobs = {
        "osl": {"name": f"{stem}-osl", "osl": str(doc_osl), "include_dirs": mtlx.osl_include_dirs(), "files": files},
        "nodes": nodes,
    }
    images = {}
    for kind, material in jobs.items():
        out = work / kind
        fidelity.run_blender(
            {
                "size": size,
                "margin": bridge.MARGIN,
                "engines": ["CYCLES"],
                "samples": {"CYCLES": 16},
                "materials": [material],
                "out_dir": str(out),
                "setups": [
                    {
                        "name": k,
                        "lights": [[list(d), list(e)] for d, e in v],
                        "world": 1.0 if k == "white" else 0.0,
                        "sample_factor": 4 if k == "white" else 1,
                    }
                    for k, v in setups.items()
                ],
            },
            blender=python,
            timeout=1800,
        )
        for setup in setups:
            images[kind, setup] = bridge.native.read_image(str(out / f"{material['name']}__CYCLES__{setup}.exr"))
    for setup, lights in setups.items():
        images["ours", setup] = bridge.render_model(
            model, size=size, lights=lights, supersampling=2, environment=1.0 if setup == "white" else None
        )
    return images, size, setups


@pytest.fixture(scope="module")
def renders(exported, tmp_path_factory):
    return _render_osl_and_nodes(exported, "gold", tmp_path_factory)


def _mean_delta_e(images, size, setups, test, reference):
    from brdfmix.core import fidelity

    mask = fidelity.comparison_mask(size)
    return {
        s: float(np.mean(fidelity.image_metrics(images[test, s], images[reference, s], mask)["delta_e"]))
        for s in setups
    }


def test_generated_osl_renders_like_blenders_node_group(renders):
    images, size, setups = renders
    de = _mean_delta_e(images, size, setups, "osl", "nodes")
    print("mean dE00, Cycles OSL (MaterialX) vs Cycles nodes:", {k: f"{v:.2g}" for k, v in de.items()})
    assert max(de.values()) < 0.1, de  # measured about 1e-5: the same microfacet evaluation


def test_generated_osl_renders_like_brdfmix_renderer(renders):
    images, size, setups = renders
    from brdfmix.core import fidelity

    de = _mean_delta_e(images, size, setups, "osl", "ours")
    print("mean dE00, Cycles OSL (MaterialX) vs brdfmix renderer:", {k: f"{v:.2g}" for k, v in de.items()})
    assert max(v for k, v in de.items() if k != "white") < 0.2, de  # measured 0.016-0.027 (= Cycles' nodes)
    # the white world: 64 samples of Monte Carlo noise per pixel (dE00 0.24), but the albedo matches
    mask = fidelity.comparison_mask(size)
    assert de["white"] < 0.5, de
    assert fidelity.albedo_ring_error(images["osl", "white"], images["ours", "white"], mask) < 0.01


# --------------------------------------------------------------------------------------------------
# Fresnel terms: each lobe as generalized_schlick_bsdf + dielectric_bsdf (core/mtlx.py)
# --------------------------------------------------------------------------------------------------
FRESNEL_MATERIAL = "black-soft-plastic"  # a dielectric whose grazing rise the Fresnel terms carry
FRESNEL_IOR = 1.5


def _dielectric_f0(ior):
    """Normal-incidence reflectance from the s and p amplitudes (Fresnel's equations at theta = 0)."""
    rs = (1.0 - ior) / (1.0 + ior)  # (n1 cos_i - n2 cos_t) / (n1 cos_i + n2 cos_t) at cos = 1
    rp = (ior - 1.0) / (ior + 1.0)
    return 0.5 * (rs * rs + rp * rp)


@pytest.fixture(scope="module")
def exported_fresnel(merl_nbrdf_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("mtlx_fresnel")
    args = [str(merl_nbrdf_dir), FRESNEL_MATERIAL, "-o", str(out / "plastic.mtlx"), "--usd", str(out / "plastic.usda")]
    assert main(["export-mtlx", *args, "--fresnel-ior", str(FRESNEL_IOR), "--json"]) == 0
    return out


def _upstream(node, port):
    return node.getInput(port).getConnectedNode()


def test_fresnel_document_validates_and_splits_each_lobe_exactly(exported_fresnel):
    doc = _read(exported_fresnel / "plastic.mtlx")
    ok, message = mtlx.check_document(doc)
    assert ok, message
    model = bridge.read_baked(exported_fresnel / "plastic.exr", exported_fresnel / "plastic.json")
    assert model["fresnel_ior"] == FRESNEL_IOR
    k_lobes = len(model["alphas"])
    n_terms = 2 * k_lobes + 1  # lut.h: diffuse, K lobes, K Fresnel terms
    graph = doc.getNodeGraph("NG_plastic")
    f0 = _dielectric_f0(FRESNEL_IOR)
    v_of = lambda image: _upstream(image, "texcoord").getInputValue("in2")  # noqa: E731
    schlick = {n.getName(): n for n in graph.getNodes() if n.getCategory() == "generalized_schlick_bsdf"}
    dielectric = {n.getName(): n for n in graph.getNodes() if n.getCategory() == "dielectric_bsdf"}
    assert len(schlick) == len(dielectric) == k_lobes == 3
    for k, alpha in enumerate(model["alphas"], start=1):
        plain, fres = schlick[f"lobe{k}"], dielectric[f"lobe{k}_fresnel"]
        # Schlick colour c_k - r c_fk, r = F0 / (1 - F0), on both ends, no F82 dip
        colour = _upstream(plain, "color0")
        assert colour is _upstream(plain, "color90") or colour.getName() == _upstream(plain, "color90").getName()
        assert colour.getCategory() == "subtract" and tuple(plain.getInputValue("color82")) == (1.0, 1.0, 1.0)
        c_k, minus = _upstream(colour, "in1"), _upstream(colour, "in2")
        assert c_k.getCategory() == "image" and v_of(c_k) == pytest.approx((k + 0.5) / n_terms, rel=1e-5)
        assert minus.getCategory() == "multiply" and minus.getInputValue("in2") == pytest.approx(
            f0 / (1 - f0), rel=1e-5
        )
        c_f = _upstream(minus, "in1")
        assert c_f.getCategory() == "image" and v_of(c_f) == pytest.approx((k_lobes + k + 0.5) / n_terms, rel=1e-5)
        # dielectric_bsdf: tint c_fk / (1 - F0), the fit's ior, the lobe's alpha, reflection only
        tint = _upstream(fres, "tint")
        assert tint.getCategory() == "multiply" and tint.getInputValue("in2") == pytest.approx(1 / (1 - f0), rel=1e-5)
        assert _upstream(tint, "in1").getName() == c_f.getName()
        assert fres.getInputValue("ior") == pytest.approx(FRESNEL_IOR)
        for bsdf in (plain, fres):
            r = bsdf.getInputValue("roughness")
            assert r[0] == r[1] == pytest.approx(alpha, rel=1e-5)
            assert bsdf.getInputValue("scatter_mode") == "R"
        # the split needs a non-negative Schlick colour everywhere: what the exportable fit guarantees
        assert np.all(model["lobes"][k - 1] >= f0 / (1 - f0) * model["fresnel"][k - 1] - 1e-6)
    assert [n.getCategory() for n in graph.getNodes() if n.getType() == "BSDF"].count("add") == 2 * k_lobes
    assert {n.getInputValue("file") for n in graph.getNodes() if n.getCategory() == "image"} == {"plastic.exr"}


def _mx_fresnel_dielectric(cos_theta, ior):
    """mx_fresnel_dielectric of MaterialX 1.39.5 (libraries/pbrlib/genglsl/lib/mx_microfacet_specular.glsl)."""
    c = cos_theta
    g = np.sqrt(ior * ior + c * c - 1.0)
    return 0.5 * ((g - c) / (g + c)) ** 2 * (1.0 + (((g + c) * c - 1.0) / ((g - c) * c + 1.0)) ** 2)


def test_fresnel_split_is_the_models_brdf(exported_fresnel):
    """The document's sum, generalized_schlick(c_k - r c_fk) GGX + dielectric(c_fk / (1 - F0)) F GGX with
    MaterialX's own dielectric Fresnel, is brdfmix's model (c_k GGX + c_fk S GGX) at random directions."""
    model = bridge.read_baked(exported_fresnel / "plastic.exr", exported_fresnel / "plastic.json")
    f0 = _dielectric_f0(FRESNEL_IOR)
    wi, wo = _random_pairs(4000, 7)
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    fresnel = _mx_fresnel_dielectric(np.sum(wo * h, axis=1), FRESNEL_IOR)  # v.h, as the BSDFs take it
    plain = {k: model[k] for k in ("alphas", "diffuse", "lobes", "smith_g")}
    schlick = model["lobes"] - f0 / (1 - f0) * model["fresnel"]
    assert schlick.min() > -1e-6  # float32 rounding of the LUT at most (the evaluator takes colours >= 0)
    plain["lobes"] = np.maximum(schlick, 0.0)
    split = bridge.native.evaluate_lobes(plain, wi, wo)
    for k in range(len(model["alphas"])):
        lobe = dict(plain, diffuse=np.zeros_like(model["diffuse"]), lobes=np.zeros_like(model["lobes"]))
        lobe["lobes"][k] = model["fresnel"][k] / (1 - f0)
        split += bridge.native.evaluate_lobes(lobe, wi, wo) * fresnel[:, None]
    expected = bridge.native.evaluate_lobes(model, wi, wo)
    assert np.all(model["fresnel"].max(axis=(1, 2)) > 0.05)  # every lobe has a Fresnel term to split
    np.testing.assert_allclose(split, expected, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("target", ["genglsl", "genosl", "genmdl", "genmsl"])
def test_fresnel_shader_generators_make_code(exported_fresnel, target):
    pixel = mtlx.shader_code(exported_fresnel / "plastic.mtlx", target)["pixel"]
    for k in (1, 2, 3):
        assert re.search(rf"mx_generalized_schlick_bsdf\([^\n]*lobe{k}_roughness", pixel), (target, k)
        assert re.search(rf"mx_dielectric_bsdf\([^\n]*lobe{k}_fresnel_roughness", pixel), (target, k)
    if target == "genosl":
        assert "dielectric_bsdf(N, U, reflection_tint" in pixel  # OSL's MaterialX closure: Cycles evaluates it
        assert len(re.findall(r"^\s+mx_dielectric_bsdf\(", pixel, flags=re.M)) == 3


def test_fresnel_usd_stage_binds_the_sphere(exported_fresnel):
    stage = Usd.Stage.Open(str(exported_fresnel / "plastic.usda"))
    material, _ = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath("/World/sphere")).ComputeBoundMaterial()
    assert material and material.GetPath() == "/World/Looks/plastic"
    refs = material.GetPrim().GetMetadata("references")
    items = list(refs.prependedItems) + list(refs.explicitItems)
    assert [(i.assetPath, str(i.primPath)) for i in items] == [("./plastic.mtlx", "/MaterialX/Materials/plastic")]


def test_refuses_fresnel_models_the_split_cannot_carry_and_sheen(tmp_path):
    f0 = _dielectric_f0(1.5)
    model = {
        "alphas": np.array([0.1]),
        "diffuse": np.full((4, 3), 0.2),
        "lobes": np.full((1, 4, 3), 0.01),
        "smith_g": "height_correlated",
        "fresnel_ior": 1.5,
        "fresnel": np.full((1, 4, 3), 0.5),
    }
    assert 0.01 < f0 / (1 - f0) * 0.5  # a Schlick colour c_k - r c_f below 0
    with pytest.raises(mtlx.InvalidArgument, match=r"lobe 1's colour at node 0 .* fresnel_exportable=True"):
        mtlx.export(model, tmp_path / "bad.mtlx")
    model["lobes"][:] = f0 / (1 - f0) * 0.5  # on the boundary: exported
    assert mtlx.export(model, tmp_path / "edge.mtlx")["material"] == "edge"
    sheen = dict(bridge.lambert_model(0.5), sheen_sigma=0.3, sheen=np.zeros((8, 3)))
    with pytest.raises(mtlx.InvalidArgument, match="sheen lobe .*Ashikhmin velvet.* without sheen"):
        mtlx.export(sheen, tmp_path / "sheen.mtlx")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["edge.exr", "edge.json", "edge.mtlx"]


def test_a_file_that_is_not_a_recipe_is_refused(tmp_path, capsys):
    recipe = tmp_path / "r.recipe.json"
    recipe.write_text("{}")
    assert main(["export-mtlx", "builtin", str(recipe), "-o", str(tmp_path / "r.mtlx"), "--fresnel-ior", "1.5"]) == 1
    assert "not a brdfmix recipe" in capsys.readouterr().err
    assert not (tmp_path / "r.mtlx").exists()


@pytest.fixture(scope="module")
def fresnel_renders(exported_fresnel, tmp_path_factory):
    return _render_osl_and_nodes(exported_fresnel, "plastic", tmp_path_factory)


def test_fresnel_osl_renders_like_blenders_node_group(fresnel_renders):
    images, size, setups = fresnel_renders
    de = _mean_delta_e(images, size, setups, "osl", "nodes")
    print("Fresnel: mean dE00, Cycles OSL (MaterialX) vs Cycles nodes:", {k: f"{v:.2g}" for k, v in de.items()})
    assert max(de.values()) < 0.1, de  # measured 1e-5 to 1e-4 under the suns, 3e-3 (noise) in the white world


def test_fresnel_osl_renders_like_brdfmix_renderer(fresnel_renders):
    from brdfmix.core import fidelity

    images, size, setups = fresnel_renders
    de = _mean_delta_e(images, size, setups, "osl", "ours")
    nodes = _mean_delta_e(images, size, setups, "nodes", "ours")
    print("Fresnel: mean dE00, Cycles OSL (MaterialX) vs brdfmix renderer:", {k: f"{v:.2g}" for k, v in de.items()})
    print("Fresnel: mean dE00, Cycles nodes vs brdfmix renderer:", {k: f"{v:.2g}" for k, v in nodes.items()})
    assert max(v for k, v in de.items() if k != "white") < 0.2, de  # measured 0.019-0.034
    # the white world is Monte Carlo noise on a black plastic (dE00 about 0.45, as Blender's own node group
    # against our renderer), but the albedo matches
    assert de["white"] < nodes["white"] + 0.05, (de, nodes)
    mask = fidelity.comparison_mask(size)
    ring = fidelity.albedo_ring_error(images["osl", "white"], images["ours", "white"], mask)
    print("Fresnel: albedo ring error, Cycles OSL vs brdfmix renderer:", f"{ring:.2g}")
    assert ring < 0.01
