"""Presets in Blender (presets_blender.py, presets_ui.py) with the shipped library (presets/library):
preset -> material -> preset gives the same files, a preset applied without the database renders the
pixels of the live material, the Asset Browser library has every asset with its preview and catalog,
and a damaged preset is refused without changing the file."""

import os
import shutil
from pathlib import Path

import bpy
import numpy as np
import pytest

import brdfmix
from brdfmix.blender import addon, api, compat, presets_blender as pb, presets_ui, render_scene
from brdfmix.core import presets
from brdfmix.core.errors import FormatError, InvalidArgument
from brdfmix.core.native import native

LIBRARY = Path(__file__).resolve().parents[1] / "presets" / "library"
SIZE = 32
SUN = [((0.34, 0.34, 0.876), 3.0)]


def snapshot(folder):
    folder = Path(folder)
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def data_state():
    return {kind: sorted(b.name for b in getattr(bpy.data, kind)) for kind in ("materials", "images", "node_groups")}


def mesh_object(name="target"):
    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def same_pixels(a, b):
    """Equal up to float32 rounding per pixel (rendering one material twice is not bit-identical:
    threaded accumulation; measured up to ~1e-6 relative), far below any material difference (a change
    of t by 0.01 moves pixels by percent)."""
    return bool(np.all(np.abs(a - b) <= 1e-5 * np.maximum(np.abs(a), np.abs(b)) + 1e-6))


def render_pair(first, second, engine="CYCLES"):
    """Both materials rendered on ONE scene (the sphere's material swapped): rebuilding the scene moves
    a polished highlight by ~1e-3 of its value, which would hide what we compare."""
    render_scene.build_scene(first, size=SIZE, lights=SUN, engine=engine, samples=8, segments=64, shadows=False)
    a = render_scene.render_pixels()
    sphere = next(o for o in bpy.context.scene.objects if o.type == "MESH")
    sphere.material_slots[0].material = second
    return a, render_scene.render_pixels()


@pytest.fixture(scope="module")
def atlas():
    return api.build_atlas(api.open_database("builtin"), method="mds", auto=True)


def test_the_shipped_library_is_there():
    assert len(presets.list_presets(LIBRARY)) >= 24


def test_the_add_on_finds_the_shipped_library_in_its_package():
    """An installed brdfmix (wheel, add-on zip) carries presets/library as brdfmix/presets; the source
    tree (developer builds) falls back to presets/library."""
    package = Path(brdfmix.__file__).resolve().parent
    found = Path(presets_ui.shipped_library())
    in_source_tree = package == LIBRARY.parents[1] / "addon" / "brdfmix"
    assert found == (LIBRARY if in_source_tree else package / "presets")
    assert sorted(p.name for p in found.iterdir()) == sorted(p.name for p in LIBRARY.iterdir())


def test_preset_to_material_to_preset_is_identical(tmp_path):
    original = presets.load_preset(LIBRARY / "rose-gold")
    obj = mesh_object()
    material = pb.apply_preset(original, [obj])
    assert obj.material_slots[0].material == material
    info = api.material_info(material)
    assert info["recipe"] == original.recipe and info["weights"] == original.meta["weights"]

    saved = pb.save_preset(material, tmp_path / "lib")
    smith = pb.smith_g()
    assert saved.smith_variants == [smith]  # this Blender's bake; the other one needs the database
    for name in ("thumbnail.png", f"lut-{smith}.exr", f"lut-{smith}.json"):
        assert (saved.path / name).read_bytes() == (original.path / name).read_bytes(), name
    want = dict(
        original.meta,
        bakes={smith: original.meta["bakes"][smith]},
        files={k: v for k, v in original.meta["files"].items() if smith in k or k == "thumbnail.png"},
    )
    assert saved.meta == want

    # and a preset saved from Blender survives the round trip byte for byte
    again = pb.save_preset(pb.apply_preset(saved, [obj]), tmp_path / "lib2")
    assert snapshot(again.path) == snapshot(saved.path)


def test_preset_without_database_renders_the_live_materials_pixels(atlas):
    p = presets.load_preset(LIBRARY / "rose-gold")
    recipe = p.recipe
    live = api.create_material(
        atlas, recipe["interest_points"]["a"], recipe["interest_points"]["b"], recipe["t"], name="live"
    )
    applied = pb.material_from_preset(p)
    m_live, m_applied = api.material_model(live), api.material_model(applied)
    # The live material is fitted on this CPU, the preset where the library was built: equal in the
    # units that matter (core/presets/compare.py: alphas and LUT texels to 1e-3 relative, else our
    # renderer's CIEDE2000 < 0.05), and Blender's renders of the two within CIEDE2000 0.05 at every pixel.
    check = presets.compare_models(m_applied, m_live)
    assert check.matches, check.describe()
    for engine in ("CYCLES", compat.eevee_engine_id()):
        a, b = render_pair(live, applied, engine)
        assert a[..., 3].sum() > 0.5 * SIZE * SIZE  # the sphere was rendered
        assert a[..., :3].max() > 0.05
        sphere = (a[..., 3] > 0.999) & (b[..., 3] > 0.999)
        de = presets.compare.delta_e_max(presets.compare.display(a), presets.compare.display(b), sphere)
        assert de < presets.DELTA_E_MAX, (engine, de, check.describe())


def test_applied_preset_is_live_with_its_database(atlas):
    p = presets.load_preset(LIBRARY / "gold-to-copper-2-5")
    material = pb.material_from_preset(p)
    info = api.set_material_t(material, 0.75, atlas=atlas)
    assert info["t"] == 0.75
    assert set(info["weights"]) <= {"gold-polished", "copper-polished"} | set(atlas.names_)
    assert info["weights"] != p.meta["weights"]


def test_applied_preset_among_three_points_moves_its_weights(atlas):
    p = presets.load_preset(LIBRARY / "white-gold")
    material = pb.material_from_preset(p)
    assert api.material_info(material)["point_weights"] == p.recipe["interest_points"]["weights"]
    info = api.set_material_weights(material, [0.1, 0.1, 0.8], atlas=atlas)
    assert info["point_weights"] == pytest.approx([0.1, 0.1, 0.8])
    points = p.recipe["interest_points"]["points"]
    assert info["weights"] == pytest.approx(atlas.create_among(points, [0.1, 0.1, 0.8])[2]["weights"])
    assert info["weights"] != p.meta["weights"]


def test_apply_skips_objects_without_materials_and_adds_a_slot():
    mesh = mesh_object()
    empty = bpy.data.objects.new("empty", None)
    bpy.context.scene.collection.objects.link(empty)
    material = pb.apply_preset(LIBRARY / "black-rubber", [empty, mesh])
    assert [s.material for s in mesh.material_slots] == [material]
    with pytest.raises(InvalidArgument, match="none of the selected objects can hold a material"):
        pb.apply_preset(LIBRARY / "black-rubber", [empty])


def test_saving_a_plain_material_is_refused(tmp_path):
    with pytest.raises(InvalidArgument, match="not a brdfmix material"):
        pb.save_preset(bpy.data.materials.new("plain"), tmp_path)
    assert not tmp_path.joinpath("plain").exists()


def test_corrupt_preset_gives_a_clear_error_and_changes_nothing(tmp_path):
    dst = tmp_path / "lib" / "red-velvet"
    shutil.copytree(LIBRARY / "red-velvet", dst)
    lut = dst / f"lut-{pb.smith_g()}.exr"
    lut.write_bytes(lut.read_bytes()[:-4] + b"\0\0\0\0")
    obj = mesh_object()
    before = data_state()
    with pytest.raises(FormatError, match="does not match its checksum"):
        pb.apply_preset(dst, [obj])
    assert data_state() == before and len(obj.material_slots) == 0
    with pytest.raises(FormatError, match="red-velvet"):
        pb.write_asset_library(tmp_path / "lib", tmp_path / "assets" / "lib.blend")
    assert not (tmp_path / "assets").exists() and data_state() == before


def test_asset_library_has_every_preset_with_preview_and_catalog(tmp_path):
    found = presets.list_presets(LIBRARY)
    before = data_state()
    out = pb.write_asset_library(
        LIBRARY, tmp_path / "assets" / "brdfmix.blend", register=True, library_name="brdfmix test presets"
    )
    assert data_state() == before  # the current file is left as it was

    libs = {lib.name: os.path.normpath(lib.path) for lib in bpy.context.preferences.filepaths.asset_libraries}
    assert libs["brdfmix test presets"] == str(tmp_path / "assets")

    cats = pb.read_catalogs(tmp_path / "assets")
    want_paths = {pb.catalog_path(p.category) for p in found}
    assert {path for path, _ in cats.values()} == want_paths
    assert "brdfmix/Metallic Paints" in want_paths and "brdfmix/Transitions" in want_paths

    with bpy.data.libraries.load(out["blend"], assets_only=True) as (src, dst):
        assert sorted(src.materials) == sorted(p.name for p in found)
        dst.materials = list(src.materials)
    by_name = {m.name: m for m in dst.materials}
    for p in found:
        m = by_name[p.name]
        assert m.asset_data is not None
        assert cats[m.asset_data.catalog_id][0] == pb.catalog_path(p.category)
        assert sorted(t.name for t in m.asset_data.tags) == p.tags
        assert m.asset_data.description == p.description
        assert tuple(m.preview.image_size) == (96, 96)
        px = np.empty(96 * 96 * 4, np.float32)
        m.preview.image_pixels_float.foreach_get(px)
        thumb = native.read_image(str(p.thumbnail))[::-1].reshape(-1)
        assert np.abs(px - thumb).max() < 0.5 / 255 + 1e-6  # our thumbnail, 8 bits
        image = bpy.data.images[m[api.LUT_KEY]]
        assert image.packed_file is not None  # renders without the preset folder
        assert api.material_info(m)["recipe"] == p.recipe


def test_an_asset_renders_like_the_applied_preset(tmp_path):
    out = pb.write_asset_library(LIBRARY, tmp_path / "lib.blend")
    with bpy.data.libraries.load(out["blend"], assets_only=True) as (src, dst):
        dst.materials = ["Satin Copper"]
    asset = dst.materials[0]
    applied = pb.material_from_preset(LIBRARY / "satin-copper", name="applied")
    for engine in ("CYCLES", compat.eevee_engine_id()):
        a, b = render_pair(asset, applied, engine)
        assert a[..., :3].max() > 0.05
        assert same_pixels(a, b), (engine, np.abs(a - b).max())


def test_catalog_file_keeps_other_catalogs(tmp_path):
    folder = tmp_path / "assets"
    folder.mkdir()
    (folder / pb.CATALOG_FILE).write_text("VERSION 1\n\n11111111-2222-3333-4444-555555555555:mine/Wood:mine-Wood\n")
    pb.write_asset_library(LIBRARY, folder / "lib.blend")
    cats = pb.read_catalogs(folder)
    assert cats["11111111-2222-3333-4444-555555555555"] == ("mine/Wood", "mine-Wood")
    assert pb.catalog_uuid("brdfmix/Woods") in cats
    with pytest.raises(InvalidArgument, match="exists"):
        pb.write_asset_library(LIBRARY, folder / "lib.blend")


@pytest.fixture()
def shipped(monkeypatch):
    """The browser offers the repository's library whether brdfmix runs from the source tree or is
    installed (an installed add-on carries it as brdfmix/presets when packaged with it)."""
    monkeypatch.setattr(presets_ui, "shipped_library", lambda: str(LIBRARY))


def test_the_panel_and_operators_register_and_apply(tmp_path, shipped):
    addon.unregister()
    try:
        brdfmix.register()
        assert bpy.types.BRDFMIX_PT_presets.is_registered
        wm = bpy.context.window_manager
        items = presets_ui._preset_items(wm.brdfmix_presets, bpy.context)
        assert len(items) == len(presets.list_presets(LIBRARY))
        wm.brdfmix_presets.search = "transition gold"
        items = presets_ui._preset_items(wm.brdfmix_presets, bpy.context)
        assert [i[1] for i in items] == [f"Gold to Copper {k}/5" for k in range(1, 6)]
        obj = mesh_object()
        for o in bpy.context.scene.objects:
            o.select_set(o == obj)
        bpy.context.view_layer.objects.active = obj
        with (
            bpy.context.temp_override(selected_objects=[obj])
            if hasattr(bpy.context, "temp_override")
            else _nullcontext()
        ):
            result = bpy.ops.brdfmix.preset_apply(preset=str(LIBRARY / "green-jade"))
        assert result == {"FINISHED"}
        assert obj.active_material is not None and obj.active_material.name.startswith("Green Jade")
        icons = set(bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys())
        assert {
            "VIEWZOOM",
            "FILE_REFRESH",
            "MATERIAL",
            "BOOKMARKS",
            "INFO",
            "ERROR",
            "FILE_NEW",
            "IMPORT",
            "EXPORT",
            "ASSET_MANAGER",
        } <= icons  # every icon the panel draws exists in this Blender
    finally:
        addon.unregister()
    assert not hasattr(bpy.types.WindowManager, "brdfmix_presets")


class _nullcontext:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class RecordingLayout:
    """Stands in for bpy's UILayout (a headless Blender has no region to draw into): records every
    prop / operator / label the panel asks for."""

    def __init__(self, log):
        self.log = log

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.log.append((name, args, kwargs))
            return self

        return call


def test_the_panel_draws_only_what_exists(shipped):
    addon.unregister()
    try:
        brdfmix.register()
        log = []
        panel = type("P", (), {"layout": RecordingLayout(log)})()
        wm = bpy.context.window_manager
        wm.brdfmix_presets.search = ""
        presets_ui._preset_items(wm.brdfmix_presets, bpy.context)
        presets_ui.BRDFMIX_PT_presets.draw(panel, bpy.context)
        ops = {a[0] for name, a, _ in log if name == "operator"}
        assert ops == {
            "brdfmix.preset_refresh",
            "brdfmix.preset_apply",
            "brdfmix.preset_save",
            "brdfmix.preset_import",
            "brdfmix.preset_export",
            "brdfmix.preset_asset_library",
        }
        for idname in ops:
            group, op = idname.split(".")
            assert getattr(getattr(bpy.ops, group), op).idname() == "BRDFMIX_OT_" + op
        props = {a[1] for name, a, _ in log if name in ("prop", "template_icon_view")}
        assert props <= set(presets_ui.BRDFMIX_PG_presets.__annotations__)
        icons = set(bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys())
        assert {kw["icon"] for _, _, kw in log if "icon" in kw} <= icons
    finally:
        addon.unregister()


def test_the_headless_command_writes_the_library_and_fails_in_one_line(tmp_path, capsys):
    assert pb.main([str(LIBRARY), str(tmp_path / "a" / "lib.blend")]) == 0
    found = presets.list_presets(LIBRARY)
    n_catalogs = len({pb.catalog_path(p.category) for p in found})
    assert f"wrote {len(found)} material assets in {n_catalogs} catalogs" in capsys.readouterr().out
    assert (tmp_path / "a" / pb.CATALOG_FILE).is_file()
    assert pb.main([str(LIBRARY), str(tmp_path / "a" / "lib.blend")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("write_asset_library: error: ") and "exists" in err and err.count("\n") == 1
    assert "pass --force" in err  # the script's flag, not the API's overwrite=True
