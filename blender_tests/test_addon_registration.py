"""Enabling, disabling and re-enabling the add-on: classes come and go, nothing is left behind, and a
missing native module degrades to the preferences (with the reason) instead of an error."""

import sys

import addon_utils
import bpy
import pytest

import brdfmix
from brdfmix.blender import addon, preferences

EXTENSION_NAME = "bl_ext.user_default.brdfmix"


def handler_counts():
    return {
        name: len(getattr(bpy.app.handlers, name))
        for name in dir(bpy.app.handlers)
        if isinstance(getattr(bpy.app.handlers, name), list)
    }


def registered_type(name):
    """The registered class called `name` (operators and property groups are looked up in bpy.types;
    AddonPreferences are not listed there, so they are checked through is_registered), else None."""
    cls = getattr(preferences, name, None) or getattr(bpy.types, name, None)
    return cls if cls is not None and cls.is_registered else None


@pytest.fixture(autouse=True)
def clean_addon():
    addon.unregister()
    yield
    addon.unregister()


def test_register_unregister_twenty_times_leaves_nothing_behind():
    before = handler_counts()
    assert len(before) > 5  # the handler lists exist in this Blender (load_post, depsgraph_update_post, ...)
    for _ in range(20):
        brdfmix.register()
        assert registered_type("BRDFMIX_AddonPreferences") is not None
        assert registered_type("BRDFMIX_OT_source_add") is not None
        assert bpy.ops.brdfmix.source_add.idname() == "BRDFMIX_OT_source_add"
        brdfmix.register()  # idempotent: a second register must not raise "already registered"
        brdfmix.unregister()
        assert registered_type("BRDFMIX_AddonPreferences") is None
        assert registered_type("BRDFMIX_PG_source") is None
        brdfmix.unregister()  # and unregistering twice is harmless
    assert handler_counts() == before


def test_unregister_removes_handlers_and_timers_added_while_registered():
    before = handler_counts()
    calls = []

    def on_load(*_args):
        calls.append("load")

    def tick():
        calls.append("tick")
        return 10.0

    brdfmix.register()
    addon.add_handler("load_post", on_load)
    addon.add_timer(tick, first_interval=5.0)
    assert on_load in bpy.app.handlers.load_post
    assert bpy.app.timers.is_registered(tick)
    brdfmix.unregister()
    assert on_load not in bpy.app.handlers.load_post
    assert not bpy.app.timers.is_registered(tick)
    assert handler_counts() == before


def test_preferences_bl_idname_follows_the_runtime_module_name():
    brdfmix.register()
    assert registered_type("BRDFMIX_AddonPreferences").bl_idname == "brdfmix"
    brdfmix.register(EXTENSION_NAME)
    assert registered_type("BRDFMIX_AddonPreferences").bl_idname == EXTENSION_NAME
    assert preferences.state["addon_name"] == EXTENSION_NAME


def test_native_module_loaded_is_reported():
    brdfmix.register()
    assert preferences.state["native_ok"] is True
    assert "loaded" in preferences.state["native_message"]


def test_missing_native_module_registers_only_the_preferences(monkeypatch):
    preferences_only = {cls.__name__ for cls in preferences.classes}
    monkeypatch.setattr(
        addon,
        "feature_classes",
        probe := (
            type(
                "BRDFMIX_OT_probe",
                (bpy.types.Operator,),
                {"bl_idname": "brdfmix.probe", "bl_label": "Probe", "execute": lambda self, context: {"FINISHED"}},
            ),
        ),
    )
    monkeypatch.setitem(sys.modules, "brdfmix.core.native", None)  # importing it now raises ImportError
    brdfmix.register()
    assert preferences.state["native_ok"] is False
    message = preferences.state["native_message"]
    assert "import of brdfmix.core.native halted" in message, message
    assert (
        message.startswith("brdfmix's native module is not usable: ")
        and "Install the brdfmix build made for Python" in message
    )
    assert {cls.__name__ for cls in addon._registered} == preferences_only
    assert registered_type("BRDFMIX_AddonPreferences") is not None
    assert not probe[0].is_registered
    brdfmix.unregister()
    monkeypatch.delitem(sys.modules, "brdfmix.core.native")
    brdfmix.register()  # with the module back, the feature classes come too
    assert preferences.state["native_ok"] is True
    assert probe[0].is_registered


def test_enable_through_addon_utils_and_edit_sources(tmp_path):
    """The legacy path Blender itself takes: import 'brdfmix', register(), preferences under that name."""
    folder_a, folder_b = tmp_path / "merl", tmp_path / "nbrdf"
    folder_a.mkdir()
    folder_b.mkdir()
    mod = addon_utils.enable("brdfmix", default_set=True)
    try:
        assert mod is brdfmix
        prefs = bpy.context.preferences.addons["brdfmix"].preferences
        assert isinstance(prefs, registered_type("BRDFMIX_AddonPreferences"))
        assert prefs.cache_dir == str(brdfmix.core.cache.default_cache_dir())
        assert preferences.database_sources(prefs) == ["builtin"]
        assert bpy.ops.brdfmix.source_add(directory=str(folder_a)) == {"FINISHED"}
        assert bpy.ops.brdfmix.source_add(directory=str(folder_b)) == {"FINISHED"}
        assert bpy.ops.brdfmix.source_add(directory=str(folder_a) + "/") == {"CANCELLED"}  # no duplicates
        assert preferences.database_sources(prefs) == ["builtin", str(folder_a), str(folder_b)]
        prefs.sources[1].enabled = False
        assert preferences.database_sources(prefs) == ["builtin", str(folder_a)]
        assert bpy.ops.brdfmix.source_remove(index=0) == {"FINISHED"}
        assert [s.path for s in prefs.sources] == [str(folder_b)]
        with pytest.raises(RuntimeError, match="no database folder number 5 \\(there are 1\\)"):
            bpy.ops.brdfmix.source_remove(index=5)
    finally:
        addon_utils.disable("brdfmix", default_set=True)
    assert "brdfmix" not in bpy.context.preferences.addons
    assert registered_type("BRDFMIX_AddonPreferences") is None


def test_a_class_that_fails_to_register_leaves_nothing_registered(monkeypatch):
    bad = type("BRDFMIX_OT_bad", (bpy.types.Operator,), {"bl_label": "no bl_idname"})
    monkeypatch.setattr(addon, "feature_classes", (bad,))
    monkeypatch.setattr(addon, "native_status", lambda: (True, "pretend loaded"))
    with pytest.raises(RuntimeError, match="BRDFMIX_OT_bad"):  # Blender's own message, passed on
        brdfmix.register()
    assert not addon.is_registered()
    assert registered_type("BRDFMIX_AddonPreferences") is None
    assert registered_type("BRDFMIX_PG_source") is None
