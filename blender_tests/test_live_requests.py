"""blender/live.py: slider-style requests coalesce to one set_material_t with the newest t; a bad t is
kept as the material's last error and changes nothing; cancel() leaves no timer behind."""
import numpy as np
import pytest

import bpy
import brdfmix
from brdfmix.blender import api, live

PARAMS = dict(auto=False, n_components=5, n_neighbors=10, n_clusters=8)


@pytest.fixture(scope="module")
def atlas():
    return api.build_atlas(api.open_database("builtin"), method="mds", **PARAMS)


@pytest.fixture(autouse=True)
def no_leftovers():
    yield
    live.cancel()
    assert not bpy.app.timers.is_registered(live._run)


def lut(material):
    image = bpy.data.images[material["brdfmix_lut"]]
    px = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    return px


def test_requests_coalesce_to_the_newest_t(atlas):
    material = api.create_material(atlas, "gold-satin", "red-rubber", 0.1, name="slider")
    for t in (0.2, 0.35, 0.6):
        live.request(material, t)
    assert live.pending() == {"slider": 0.6}
    assert bpy.app.timers.is_registered(live._run)
    done = live.flush()
    assert list(done) == ["slider"] and done["slider"]["t"] == 0.6
    assert api.material_info(material)["t"] == 0.6 and live.pending() == {}
    # The same result as one direct call at that t.
    direct = api.create_material(atlas, "gold-satin", "red-rubber", 0.1, name="direct")
    api.set_material_t(direct, 0.6)
    np.testing.assert_array_equal(lut(material), lut(direct))


def test_a_failed_request_is_reported_and_changes_nothing(atlas):
    material = api.create_material(atlas, "gold-satin", "red-rubber", 0.4, name="bad")
    before = lut(material)
    live.request(material, 3.0)
    assert live.flush() == {}
    err = live.last_error(material)
    assert isinstance(err, brdfmix.InvalidArgument) and "t must be in [0, 1]" in str(err)
    np.testing.assert_array_equal(lut(material), before)
    live.request(material, 0.5)
    live.flush()
    assert live.last_error(material) is None and api.material_info(material)["t"] == 0.5


def test_requests_for_removed_materials_are_dropped(atlas):
    material = api.create_material(atlas, "gold-satin", "red-rubber", 0.4, name="gone")
    live.request(material, 0.5)
    bpy.data.materials.remove(material)
    assert live.flush() == {}


def test_cancel_drops_pending_work_and_the_timer(atlas):
    material = api.create_material(atlas, "gold-satin", "red-rubber", 0.4, name="cancelled")
    live.request(material, 0.9)
    live.cancel()
    assert live.pending() == {} and not bpy.app.timers.is_registered(live._run)
    assert api.material_info(material)["t"] == 0.4
    with pytest.raises(brdfmix.InvalidArgument, match="bpy.types.Material"):
        live.request("cancelled", 0.5)
