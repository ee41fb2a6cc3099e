"""bpy-free core of brdfmix (importable and tested with plain Python)."""
