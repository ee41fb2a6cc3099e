"""The renderable Fresnel terms on a live material (api.set_material_fresnel, create_material(fresnel_ior=)):
turning them on resizes the LUT image to the 2K + 1 terms of lut.h and rebuilds the node group in
place (per lobe Glossy + Mix Shader(Principled), node_group.py), a t step with them only rewrites
pixels (no node rebuilt), and the updated material renders as a node group freshly built from the
baked model does, and as brdfmix's renderer of that model (bridge.render_model).

The oracle model is refitted here with core/live.py on its own sample cache. Tolerances: against the
fresh node group, the same Cycles scene, seed and sample count on the same pixels: rel RMSE < 1e-4
and dE00 max < 0.05 (an EXR read back is float32 as the in-memory image); against our renderer the
Fresnel bridge test's for one sun (rel RMSE < 2%, dE mean < 0.5, p95 < 1.5)."""

import numpy as np
import pytest

import bpy
from brdfmix.blender import api, node_group, render_scene
from brdfmix.core import bridge, live
import measure
from test_api import lut
from test_fitted_material import _compare

SIZE = 64
SUN = [((0.91, 0.34, 0.24), 3.0)]  # beside the sphere: grazing wi.h, where the Fresnel term shows
PARAMS = dict(auto=False, n_components=5, n_neighbors=10, n_clusters=8)
A, B = "yellow-phenolic", "gold-satin"
IOR = 1.5


@pytest.fixture(scope="module")
def atlas():
    return api.build_atlas(api.open_database("builtin"), method="mds", **PARAMS)


def smith():
    return bridge.smith_for_blender(bpy.app.version)


def group_of(material):
    return next(n.node_tree for n in material.node_tree.nodes if getattr(n, "node_tree", None) is not None)


def layout(group):
    """{node type: count} and the v coordinates the LUT is sampled at, sorted."""
    counts = {}
    for n in group.nodes:
        counts[n.type] = counts.get(n.type, 0) + 1
    vs = sorted(round(n.inputs["Y"].default_value, 6) for n in group.nodes if n.type == "COMBXYZ")
    return counts, vs


def expected_layout(k, fresnel):
    terms = live.n_terms(k, fresnel=fresnel)
    return (
        {
            "TEX_IMAGE": terms,
            "BSDF_GLOSSY": k,
            "BSDF_PRINCIPLED": k if fresnel else 0,
            "MIX_SHADER": k if fresnel else 0,
        },
        [round((t + 0.5) / terms, 6) for t in range(terms)],
    )


def assert_layout(material, fresnel):
    counts, vs = layout(group_of(material))
    want_counts, want_vs = expected_layout(live.N_LOBES, fresnel)
    assert {k: counts.get(k, 0) for k in want_counts} == want_counts
    assert vs == want_vs
    image = bpy.data.images[material["brdfmix_lut"]]
    assert tuple(image.size) == live.lut_size(live.N_LOBES, live.N_BINS, fresnel=fresnel)


def render(material):
    render_scene.build_scene(material, size=SIZE, lights=SUN, engine="CYCLES", samples=64, shadows=False)
    return render_scene.render_pixels()[..., :3].astype(float)


def test_toggling_fresnel_relayouts_image_and_node_group_in_place(atlas):
    material = api.create_material(atlas, A, B, 0.3, name="toggle")
    group, image = group_of(material), bpy.data.images[material["brdfmix_lut"]]
    n_groups, n_images = len(bpy.data.node_groups), len(bpy.data.images)
    assert_layout(material, fresnel=False)
    info = api.set_material_fresnel(material, IOR)
    assert_layout(material, fresnel=True)
    assert group_of(material) is group and bpy.data.images[material["brdfmix_lut"]] == image  # same datablocks
    assert (len(bpy.data.node_groups), len(bpy.data.images)) == (n_groups, n_images)  # nothing orphaned
    assert api.material_info(material)["model"]["fresnel_ior"] == IOR and info["t"] == 0.3
    assert api.material_info(material)["recipe"]["fresnel_ior"] == IOR
    principled = [n for n in group.nodes if n.type == "BSDF_PRINCIPLED"]
    rough = sorted(n.inputs["Roughness"].default_value for n in principled)  # float32 sockets
    alphas = api.material_info(material)["model"]["alphas"]
    np.testing.assert_allclose(rough, np.sqrt(sorted(alphas)), rtol=1e-6)
    api.set_material_fresnel(material, 0.0)
    assert_layout(material, fresnel=False)
    assert "fresnel_ior" not in api.material_info(material)["recipe"]


def test_fresnel_t_step_writes_pixels_only_and_renders_like_a_fresh_node_group(atlas, tmp_path):
    material = api.create_material(atlas, A, B, 0.2, name="live", fresnel_ior=IOR)
    assert_layout(material, fresnel=True)
    group = group_of(material)
    sentinel = next(n for n in group.nodes if n.type == "BSDF_PRINCIPLED")
    sentinel.label = "kept"  # a rebuilt group would not have it
    api.set_material_t(material, 0.65)
    assert any(n.label == "kept" for n in group.nodes)
    assert_layout(material, fresnel=True)

    cache = live.SampleCache()  # the oracle: the same steps on a cache of its own
    first = live.create_state(atlas, A, B, 0.2, smith_g=smith(), cache=cache, fresnel_ior=IOR)
    want = live.update_state(first.recipe, first.record, 0.65, atlas, cache=cache)
    assert want.model["fresnel"].max() > 0.05  # the terms carry something here
    np.testing.assert_allclose(lut(material), live.lut_pixels(want.model), rtol=1e-6, atol=1e-7)

    exr, side = bridge.bake(want.model, tmp_path, "fresh")
    baked = bridge.read_baked(exr, side)
    image = node_group.load_lut_image(exr, name="fresh lut")
    fresh = node_group.new_material(
        "fresh", node_group.build_node_group("fresh", image, baked["alphas"], fresnel_ior=baked["fresnel_ior"])
    )
    got, ref = render(material), render(fresh)
    mask = ref.max(axis=-1) > 0
    rel, de = _compare(got, ref, mask)
    print(f"live vs fresh node group: rel RMSE {rel:.2e}, dE max {de.max():.4f}")
    assert rel < 1e-4 and de.max() < 0.05
    rel, de_mean, de_p95 = measure.compare(got, want.model, SUN, SIZE)
    print(f"live vs our renderer: rel RMSE {rel:.4f}, dE mean {de_mean:.3f}, p95 {de_p95:.3f}")
    assert rel < 0.02 and de_mean < 0.5 and de_p95 < 1.5


def test_bad_fresnel_ior_leaves_the_material_alone(atlas):
    material = api.create_material(atlas, A, B, 0.5, name="bad")
    before = lut(material).copy()
    for bad in (0.5, 11.0, float("nan"), "1.5", True):
        with pytest.raises(api.InvalidArgument, match="fresnel_ior must be 0"):
            api.set_material_fresnel(material, bad)
        with pytest.raises(api.InvalidArgument, match="fresnel_ior must be 0"):
            api.create_material(atlas, A, B, 0.5, name="never", fresnel_ior=bad)
    np.testing.assert_array_equal(lut(material), before)
    assert "never" not in bpy.data.materials
    assert_layout(material, fresnel=False)


def test_a_live_fresnel_material_exports_to_materialx(atlas, tmp_path):
    """What the panel shows is what Export MaterialX writes: the live Fresnel fit is the exportable one,
    so the document carries one dielectric_bsdf per lobe and its LUT is the material's own."""
    material = api.create_material(atlas, A, B, 0.4, name="live mtlx", fresnel_ior=IOR)
    path = tmp_path / "live.mtlx"
    try:
        import MaterialX as mx
    except ImportError:  # Debian's Blender 3.4: no 'materialx' in its Python; the error says what to install
        from brdfmix.core import mtlx

        with pytest.raises(mtlx.MissingPackage, match="needs the Python package 'materialx'"):
            api.export_materialx(material, path)
        assert not path.exists()
        return
    api.export_materialx(material, path)
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, str(path))
    library = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), library)
    doc.setDataLibrary(library)
    assert doc.validate()[0]
    own = mx.createDocument()  # without the standard library's node graphs
    mx.readFromXmlFile(own, str(path))
    dielectric = [n for g in own.getNodeGraphs() for n in g.getNodes() if n.getCategory() == "dielectric_bsdf"]
    assert len(dielectric) == live.N_LOBES
    baked = bridge.read_baked(tmp_path / "live.exr", tmp_path / "live.json")
    shown = api.material_model(material)
    assert baked["fresnel_ior"] == IOR
    np.testing.assert_allclose(baked["fresnel"], shown["fresnel"], rtol=1e-6, atol=1e-7)


def test_fresnel_check_keeps_the_terms_only_where_the_render_check_does():
    # real MERL data (../shared/data): red-plastic gains from the terms, chrome does not (MERL-100 in
    # Cycles: 1.31 without, 1.63 with); the layout, the recipe and a t step follow the pick
    from pathlib import Path

    merl = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "merl_nbrdf"
    assert merl.is_dir(), f"test data folder {merl} is missing (expected ../shared/data beside the repo)"
    atlas = api.build_atlas(api.open_database(str(merl)), method="mds", **PARAMS)
    picks = {}
    for t in (0.0, 1.0):
        material = api.create_material(
            atlas, "chrome", "red-plastic", t, name=f"checked {t}", fresnel_ior=IOR, fresnel_check=True
        )
        info = api.material_info(material)
        choice = info["model"]["fresnel_choice"]
        kept = picks[t] = choice["picked"] == "fresnel"
        assert kept == (choice["fresnel"] < choice["ggx"])
        assert_layout(material, fresnel=kept)
        assert ("fresnel_ior" in info["recipe"]) == kept and info["model"]["fresnel_ior"] == (IOR if kept else 0.0)
        oracle = live.create_state(  # the same check without Blender, on a cache of its own
            atlas,
            "chrome",
            "red-plastic",
            t,
            smith_g=smith(),
            cache=live.SampleCache(disk=False),
            fresnel_ior=IOR,
            fresnel_check=True,
        )
        assert oracle.record["fresnel_choice"] == choice
        np.testing.assert_allclose(lut(material), live.lut_pixels(oracle.model), rtol=1e-6, atol=1e-7)
        api.set_material_t(material, 0.5)
        assert_layout(material, fresnel=kept)  # the choice is kept through t
    assert picks[1.0] and choice["ggx"] > choice["fresnel"] + 0.05  # red-plastic: a clear gain
    plain = api.create_material(atlas, "chrome", "red-plastic", 1.0, name="plain")
    info = api.set_material_fresnel(plain, IOR, check=True)
    assert info["fresnel_choice"]["picked"] == "fresnel"
    assert_layout(plain, fresnel=True)
