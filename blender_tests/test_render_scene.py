"""The measurement scene's EEVEE settings (render_scene.build_scene's eevee_options): what the fidelity
harness and docs/fidelity/eevee_experiment.py set reaches this Blender's scene and world, and a setting
this Blender lacks is refused by name rather than ignored; an irradiance volume is placed and baked."""

import bpy
import pytest

from brdfmix.blender import render_scene

NEXT = bpy.app.version >= (4, 2, 0)  # EEVEE Next: world probe and sun extraction, ray tracing options


def _material():
    mat = bpy.data.materials.new("white")
    mat.diffuse_color = (1, 1, 1, 1)
    return mat


def test_eevee_options_reach_the_scene_and_the_world():
    if NEXT:
        options = {
            "scene": {"use_raytracing": True, "ray_tracing_options.trace_max_roughness": 0.9},
            "world": {"probe_resolution": "2048", "sun_threshold": 2.5},
        }
    else:
        options = {"scene": {"gi_cubemap_resolution": "2048", "gi_filter_quality": 6.0}, "world": {}}
    scene = render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1, eevee_options=options)
    if NEXT:
        assert scene.eevee.use_raytracing is True
        assert scene.eevee.ray_tracing_options.trace_max_roughness == pytest.approx(0.9)
        assert scene.world.probe_resolution == "2048"
        assert scene.world.sun_threshold == pytest.approx(2.5)
    else:
        assert scene.eevee.gi_cubemap_resolution == "2048"
        assert scene.eevee.gi_filter_quality == pytest.approx(6.0)


def test_without_options_the_scene_keeps_blenders_defaults():
    scene = render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1)
    if NEXT:
        assert scene.world.sun_threshold == pytest.approx(10.0)
        assert scene.eevee.use_raytracing is False
    else:
        assert scene.eevee.gi_cubemap_resolution == "512"


@pytest.mark.parametrize("where", ["scene", "world"])
def test_a_setting_this_blender_lacks_is_refused_by_name(where):
    with pytest.raises(RuntimeError, match="no_such_setting"):
        render_scene.build_scene(
            _material(), size=8, engine="EEVEE", samples=1, eevee_options={where: {"no_such_setting": 1}}
        )


def test_a_volume_probe_is_placed_around_the_sphere_and_baked():
    probe = {"capture_world": True} if NEXT else {"visibility_blur": 0.5}
    options = {"volume_probe": {"resolution": 3, "half_size": 1.5, "probe": probe}}
    scene = render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1, eevee_options=options)
    (obj,) = [o for o in scene.objects if o.type == "LIGHT_PROBE"]
    assert tuple(obj.scale) == pytest.approx((1.5, 1.5, 1.5))
    prefix = "resolution_" if NEXT else "grid_resolution_"
    assert [getattr(obj.data, prefix + a) for a in "xyz"] == [3, 3, 3]
    if NEXT:
        assert obj.data.type == "VOLUME" and obj.data.capture_world is True
        # 4.5 exposes no bake result in RNA: compat.bake_light_probes raises unless the operator finished
    else:
        assert obj.data.type == "GRID" and obj.data.visibility_blur == pytest.approx(0.5)
        assert "27 Irr. Samples" in scene.eevee.gi_cache_info  # 3^3: the volume was baked into the cache


@pytest.mark.skipif(NEXT, reason="EEVEE Next keeps its bakes on the probe objects, not in the scene")
def test_without_a_volume_probe_the_legacy_light_cache_is_dropped():
    options = {"volume_probe": {"resolution": 2, "half_size": 1.5}}
    render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1, eevee_options=options)
    assert "Irr. Samples" in bpy.context.scene.eevee.gi_cache_info
    scene = render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1)
    assert "Irr. Samples" not in scene.eevee.gi_cache_info


def test_a_probe_setting_or_an_options_key_this_blender_lacks_is_refused_by_name():
    bad_probe = {"volume_probe": {"resolution": 2, "half_size": 1.5, "probe": {"no_such_setting": 1}}}
    with pytest.raises(RuntimeError, match="no_such_setting"):
        render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1, eevee_options=bad_probe)
    with pytest.raises(RuntimeError, match="no_such_key"):
        render_scene.build_scene(_material(), size=8, engine="EEVEE", samples=1, eevee_options={"no_such_key": {}})
