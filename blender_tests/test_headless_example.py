"""docs/headless_example.py (the README's Blender demo) at small sizes: its functions and its main()
write a strip of the right size, readable MERL files equal to the steps' blended tables, and a
.blend that reopens with the transition's materials and spheres."""

import importlib.util
import os

import numpy as np
import pytest

import bpy
from brdfmix.blender import api
from brdfmix.core.native import native

EXAMPLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "headless_example.py")


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("headless_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_functions_write_strip_binaries_and_blend(example, tmp_path):
    _, atlas = example.build("builtin")
    material, sequence = example.make_materials(atlas, "gold-polished", "red-fabric-velvet", steps=3)
    assert api.material_info(material)["t"] == 0.25
    assert [api.material_info(m)["t"] for m in sequence] == pytest.approx([0.0, 0.5, 1.0])
    paths = example.write_outputs(material, sequence, str(tmp_path), size=16, samples=1)
    strip = bpy.data.images.load(paths["strip"])
    assert tuple(strip.size) == (48, 16)
    assert len(paths["steps"]) == 3
    for m, path in zip(sequence, paths["steps"]):
        values, valid = native.read_merl(path)
        want, want_valid, _ = atlas.recreate(api.material_info(m)["recipe"])
        ok = valid.astype(bool) & want_valid.astype(bool)
        np.testing.assert_allclose(values[:, ok], want[:, ok], rtol=1e-5, atol=1e-7)
    assert os.path.getsize(paths["material"]) > 0
    bpy.ops.wm.open_mainfile(filepath=paths["blend"])
    names = {m.name for m in bpy.data.materials}
    assert {"brdfmix example", "transition 00", "transition 01", "transition 02"} <= names
    spheres = [o for o in bpy.data.collections["transition"].objects]
    assert sorted(o.active_material.name for o in spheres) == ["transition 00", "transition 01", "transition 02"]


def test_main_end_to_end(example, tmp_path, capsys):
    paths = example.main([str(tmp_path / "out"), "--steps", "2", "--size", "16", "--samples", "1"])
    printed = capsys.readouterr().out
    for key in ("strip", "blend", "material"):
        assert os.path.isfile(paths[key]) and paths[key] in printed
    assert sorted(os.listdir(tmp_path / "out" / "binary")) == ["transition_00.binary", "transition_01.binary"]


def test_bad_interest_point_is_a_clear_error(example, tmp_path):
    import brdfmix

    with pytest.raises(brdfmix.InvalidArgument, match="unknown material 'gold-polishd'.*gold-polished"):
        example.main([str(tmp_path), "--a", "gold-polishd", "--steps", "2", "--size", "16", "--samples", "1"])
    assert not os.path.exists(tmp_path / "demo.blend")
