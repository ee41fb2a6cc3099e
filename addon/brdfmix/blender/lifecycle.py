"""The add-on's timers and app handlers, registered through one registry so unregister removes every
one of them (addon.unregister calls remove_all). A leaf: it imports only bpy, so props.py,
previews.py and anything else that needs a timer or a handler can import it without importing the
add-on's registration (addon.py), which imports them."""

import bpy

_handlers = []  # (name of a bpy.app.handlers list, function)
_timers = []


def add_handler(name, fn):
    """Append `fn` to bpy.app.handlers.<name> until remove_all()."""
    getattr(bpy.app.handlers, name).append(fn)
    _handlers.append((name, fn))


def add_timer(fn, **kwargs):
    """bpy.app.timers.register(fn, **kwargs) until remove_all() (a timer that is already registered is
    left as it is, so a callback may re-arm its timer any number of times)."""
    if bpy.app.timers.is_registered(fn):
        return
    bpy.app.timers.register(fn, **kwargs)
    if fn not in _timers:
        _timers.append(fn)


def remove_all():
    """Unregisters every timer and removes every handler added through this module."""
    while _timers:
        fn = _timers.pop()
        if bpy.app.timers.is_registered(fn):
            bpy.app.timers.unregister(fn)
    while _handlers:
        name, fn = _handlers.pop()
        handlers = getattr(bpy.app.handlers, name)
        while fn in handlers:
            handlers.remove(fn)
