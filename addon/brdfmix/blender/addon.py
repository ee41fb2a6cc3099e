"""Registration of the add-on's Blender classes, idempotent and leaving nothing behind.

register() checks the native module first: without a usable one only the preferences (which say why)
are registered, so enabling the add-on never fails. Handlers and timers added by the add-on go
through lifecycle.add_handler() / add_timer() (re-exported here) so unregister() can remove every one
of them. This module collects the classes of every feature (props, operators, panels, presets).
register_hooks are (register, unregister) pairs run after the classes (e.g. the Scene.brdfmix
pointer, the preview collection) and undone before them; each unregister must be harmless when its register did not run."""

import bpy

from ..core.native_status import native_status
from . import lifecycle, operators, panel, preferences, presets_ui, props, triangle_ui
from .lifecycle import add_handler, add_timer

# Classes that need the native core (properties, operators, panels), in registration order: the
# property groups first (the panels' and operators' properties point at them).
feature_classes = props.classes + operators.classes + triangle_ui.classes + panel.classes + presets_ui.classes
register_hooks = [(props.register, props.unregister)]

_registered = []  # classes in registration order
_hooks = []  # unregister callables of the hooks that ran


def register(addon_name):
    """Register under `addon_name` (the add-on's module name). Calling it again re-registers cleanly."""
    unregister()
    ok, message = native_status()
    preferences.state.update(addon_name=addon_name, native_ok=ok, native_message=message)
    preferences.BRDFMIX_AddonPreferences.bl_idname = addon_name
    try:
        for cls in preferences.classes + (feature_classes if ok else ()):
            bpy.utils.register_class(cls)
            _registered.append(cls)
        if ok:
            for hook_register, hook_unregister in register_hooks:
                _hooks.append(hook_unregister)
                hook_register()
    except Exception:
        unregister()  # a clash with another add-on's class must not leave half of brdfmix registered
        raise
    if not ok:
        print(f"brdfmix: {message}")


def unregister():
    while _hooks:
        _hooks.pop()()
    lifecycle.remove_all()
    while _registered:
        cls = _registered.pop()
        if getattr(cls, "is_registered", True):
            bpy.utils.unregister_class(cls)


def is_registered():
    return bool(_registered)


__all__ = ["add_handler", "add_timer", "feature_classes", "is_registered", "register", "register_hooks", "unregister"]
