"""Coalesced live t updates for UI code (the panel's t slider): request() remembers the newest t of
each material and a Blender timer applies it once (api.set_material_t), so dragging stays smooth
however often the slider reports a value. Headless scripts call api.set_material_t directly.

    live.request(material, t)      # from a property update callback: cheap, returns at once
    live.flush()                   # apply what is pending now (the timer calls this)
    live.last_error(material)      # the brdfmix error of its last failed update, or None
    live.cancel()                  # drop pending updates and the timer (call from unregister)"""
import bpy

from ..core.errors import BrdfmixError, InvalidArgument
from . import api

DELAY = 0.02  # seconds from the last request to the update (set_material_t itself takes ~10-25 ms)

_pending = {}  # material name -> (t, atlas)
_errors = {}  # material name -> the brdfmix error of its last failed update


def request(material, t, atlas=None, delay=DELAY):
    """Schedules set_material_t(material, t, atlas) for `delay` seconds from now; a newer request for
    the same material before then replaces this one."""
    if not isinstance(material, bpy.types.Material):
        raise InvalidArgument(f"expected a bpy.types.Material, got {type(material).__name__}")
    _pending[material.name] = (t, atlas)
    if not bpy.app.timers.is_registered(_run):
        bpy.app.timers.register(_run, first_interval=float(delay))


def pending():
    """{material name: t} of the updates not applied yet."""
    return {name: t for name, (t, _) in _pending.items()}


def flush():
    """Applies every pending update now. -> {material name: set_material_t's info} of those that
    succeeded; failures are kept for last_error (the material is left as it was)."""
    done = {}
    while _pending:
        name, (t, atlas) = _pending.popitem()
        material = bpy.data.materials.get(name)
        if material is None:  # removed (or renamed) since the request
            continue
        try:
            done[name] = api.set_material_t(material, t, atlas=atlas)
            _errors.pop(name, None)
        except BrdfmixError as exc:
            _errors[name] = exc
    return done


def last_error(material):
    """The brdfmix error of the material's last failed update, or None."""
    return _errors.get(material.name)


def cancel():
    """Forgets pending updates and errors and removes the timer."""
    _pending.clear()
    _errors.clear()
    if bpy.app.timers.is_registered(_run):
        bpy.app.timers.unregister(_run)


def _run():
    flush()
    return None  # one shot: the next request registers the timer again
