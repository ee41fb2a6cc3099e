"""The measurement scene's EEVEE settings (render_scene.build_scene's eevee_options): what the fidelity
harness and docs/fidelity/eevee_experiment.py set reaches this Blender's scene and world, and a setting
this Blender lacks is refused by name rather than ignored."""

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
