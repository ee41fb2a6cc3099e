"""MaterialX + USD export (core/mtlx.py, `brdfmix export-mtlx`), checked by MaterialX's and USD's own
tools: the document validates against MaterialX's standard libraries, GenGlsl and GenOsl generate
code, the OSL compiles (Cycles' OSL compiler in PyPI's bpy: Debian 12 has no `oslc`) and renders in
Cycles' OSL shading system like Blender's own node group and brdfmix's renderer, and usd-core reads
the stage back with the sphere bound to the material."""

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


@pytest.fixture(scope="module")
def renders(exported, tmp_path_factory):
    from brdfmix.core import fidelity

    python = _bpy_with_osl()
    if python is None:
        pytest.skip("no PyPI bpy (with Cycles OSL) found: run BRDFMIX_BLENDER=1 tools/setup.sh or set BRDFMIX_OSL_BPY")
    work = tmp_path_factory.mktemp("osl")
    doc_osl = work / "gold.osl"
    doc_osl.write_text(mtlx.shader_code(exported / "gold.mtlx", "genosl")["pixel"])
    lut = str(exported / "gold.exr")
    files = {f"{n}_file": lut for n in ("diffuse_colour", "lobe1_colour", "lobe2_colour", "lobe3_colour")}
    model = bridge.read_baked(exported / "gold.exr", exported / "gold.json")
    size, setups = 64, {k: v for k, v in bridge.light_setups().items() if k.startswith("sun")}
    setups["white"] = []  # a uniform white world: the image is the directional albedo (BSDF sampling)
    jobs = {
        "osl": {"name": "gold-osl", "osl": str(doc_osl), "include_dirs": mtlx.osl_include_dirs(), "files": files},
        "nodes": {"name": "gold-nodes", "exr": lut, "alphas": [float(a) for a in model["alphas"]]},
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
