"""brdfmix as a Blender extension. The add-on's code is the brdfmix package that Blender installs from
./wheels; this module only hands it the name Blender knows the extension by (its __package__, e.g.
'bl_ext.user_default.brdfmix'), which the preferences need as their bl_idname."""

from brdfmix import register as _register
from brdfmix import unregister as _unregister


def register():
    _register(addon_name=__package__)


def unregister():
    _unregister()
