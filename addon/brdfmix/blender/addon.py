"""Registration of the add-on's Blender classes, idempotent and leaving nothing behind.

register() checks the native module first: without a usable one only the preferences (which say why)
are registered, so enabling the add-on never fails. Handlers and timers added by the add-on go
through add_handler() / add_timer() so unregister() can remove every one of them. register_hooks are
(register, unregister) pairs run after the classes (e.g. the Scene.brdfmix pointer, the preview
collection) and undone before them; each unregister must be harmless when its register did not run."""
import bpy

from ..core.native_status import native_status
from . import panel, preferences, presets_ui

# Classes that need the native core (operators, panels): each feature appends its tuple here.
feature_classes = panel.classes + presets_ui.classes
register_hooks = [panel.hooks]

_registered = []  # classes in registration order
_handlers = []  # (name of a bpy.app.handlers list, function)
_timers = []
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
    while _timers:
        fn = _timers.pop()
        if bpy.app.timers.is_registered(fn):
            bpy.app.timers.unregister(fn)
    while _handlers:
        name, fn = _handlers.pop()
        handlers = getattr(bpy.app.handlers, name)
        while fn in handlers:
            handlers.remove(fn)
    while _registered:
        cls = _registered.pop()
        if getattr(cls, "is_registered", True):
            bpy.utils.unregister_class(cls)


def is_registered():
    return bool(_registered)


def add_handler(name, fn):
    """Append `fn` to bpy.app.handlers.<name> until unregister()."""
    getattr(bpy.app.handlers, name).append(fn)
    _handlers.append((name, fn))


def add_timer(fn, **kwargs):
    """bpy.app.timers.register(fn, **kwargs) until unregister() (a timer that is already registered is
    left as it is, so a callback may re-arm its timer any number of times)."""
    if bpy.app.timers.is_registered(fn):
        return
    bpy.app.timers.register(fn, **kwargs)
    if fn not in _timers:
        _timers.append(fn)
