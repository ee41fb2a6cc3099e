"""The bpy layer of brdfmix (needs Blender's `bpy`). Everything here calls brdfmix.core, never the
native module directly; version differences live in compat.py."""
