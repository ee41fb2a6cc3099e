"""Every Blender-version difference brdfmix depends on, in one place (3.4 through 5.2).
Feature-detect rather than compare version numbers where the API allows it.

5.1 / 5.2 (checked on PyPI bpy 5.2.4 against 5.0.1 by diffing the RNA of every type brdfmix touches,
and by the whole blender_tests suite):
- Python 3.13 (5.0 ran 3.11): the extension zip carries a cp313 wheel next to the cp311 one
  (tools/build_addon.py); nothing to do at run time.
- SceneEEVEE.fast_gi_thickness_far removed, direct/indirect_light_intensity added: brdfmix sets
  neither (render_scene sets only taa_render_samples).
- RenderSettings.use_texture_cache (on by default) and use_auto_generate_texture_cache (off): Cycles
  uses .tx caches only where they exist, so the LUT EXRs are still read as written.
- UserAssetLibrary.enabled (default True): register_asset_library's new entries are enabled.
- ImageFormatSettings gains AVIF and the HTJ2K EXR codec; UILayout.prop gains text_align: optional,
  unused here.
"""

import bpy


def blender_version():
    return tuple(bpy.app.version[:2])


def new_group_socket(tree, name, in_out, socket_type):
    """A node-group interface socket: tree.inputs/outputs.new (3.x) or tree.interface.new_socket (4.0+)."""
    if hasattr(tree, "interface"):
        return tree.interface.new_socket(name=name, in_out=in_out, socket_type=socket_type)
    sockets = tree.inputs if in_out == "INPUT" else tree.outputs
    return sockets.new(socket_type, name)


def new_velvet_bsdf(nodes, sigma):
    """Cycles' Ashikhmin velvet closure (bsdf_ashikhmin_velvet.h) with this sigma: the Velvet BSDF
    (Sigma) before 4.0, the Sheen BSDF with distribution Ashikhmin (Roughness, which Cycles passes as
    sigma) from 4.0, where Velvet was renamed. Feature-detected by the node type."""
    if hasattr(bpy.types, "ShaderNodeBsdfSheen"):
        node = nodes.new("ShaderNodeBsdfSheen")
        node.distribution = "ASHIKHMIN"
        node.inputs["Roughness"].default_value = sigma
    else:
        node = nodes.new("ShaderNodeBsdfVelvet")
        node.inputs["Sigma"].default_value = sigma
    return node


def new_fresnel_principled(nodes, ior, roughness, distribution="GGX"):
    """A Principled BSDF whose closure is mix(C, 1, S(L.H; ior)) GGX(roughness^2), C a colour in [0, 1]
    fed by the caller, and nothing else (docs/FIDELITY.md "Retro-reflection and Fresnel terms", read
    in each version's svm/closure.h and closure/bsdf_microfacet.h). Returns (node, socket, scale): link
    C * scale to socket.
    - 3.x: Metallic 1 (no diffuse, sheen or transmission: their weights carry 1 - metallic), so
      cspec0 = Base Color (saturated) and F = interpolate_fresnel_color = cspec0 (1 - FH) + FH, with
      the IOR from Specular: ior = 2 / (1 - sqrt(0.08 Specular)) - 1, i.e. Specular = F0(ior) / 0.08.
    - 4.x/5.x (feature-detected by the Specular IOR Level socket): Metallic 0, Base Color black (the
      diffuse under the specular layer is black), IOR = ior, Specular IOR Level 0.5 (no F0 rescale),
      f0 = F0(ior) Specular Tint (saturated), f90 = 1, exponent -ior: the generalized Schlick closure
      on the real dielectric Fresnel, s = (F - F0) / (1 - F0). So Specular Tint = C / F0(ior).
    Both: coat/clearcoat, sheen, transmission, subsurface and emission off; distribution GGX gives the
    single-scatter closure (MULTI_GGX adds energy compensation the fit does not model)."""
    node = nodes.new("ShaderNodeBsdfPrincipled")
    node.distribution = distribution
    inputs = node.inputs
    f0 = ((ior - 1.0) / (ior + 1.0)) ** 2

    def put(name, value):
        if name in inputs:
            inputs[name].default_value = value

    for name in (
        "Subsurface",
        "Subsurface Weight",
        "Sheen",
        "Sheen Weight",
        "Clearcoat",
        "Coat Weight",
        "Transmission",
        "Transmission Weight",
        "Emission Strength",
        "Anisotropic",
        "Thin Film Thickness",
    ):
        put(name, 0.0)
    put("Roughness", roughness)
    put("Alpha", 1.0)
    if "Specular IOR Level" in inputs:
        put("Metallic", 0.0)
        put("Base Color", (0.0, 0.0, 0.0, 1.0))
        put("IOR", ior)
        put("Specular IOR Level", 0.5)
        return node, inputs["Specular Tint"], 1.0 / f0
    put("Metallic", 1.0)
    put("Specular Tint", 0.0)
    put("Specular", f0 / 0.08)
    if abs(inputs["Specular"].default_value - f0 / 0.08) > 1e-6:  # beyond the socket's range: a Value node
        value = nodes.new("ShaderNodeValue")
        value.outputs[0].default_value = f0 / 0.08
        node.id_data.links.new(value.outputs[0], inputs["Specular"])
    return node, inputs["Base Color"], 1.0


def engine_ids():
    return {item.identifier for item in bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items}


def eevee_engine_id():
    """BLENDER_EEVEE (3.x, 5.0) or BLENDER_EEVEE_NEXT (4.2-4.5), read from the enum, not hard-coded."""
    ids = engine_ids()
    for candidate in ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE"):
        if candidate in ids:
            return candidate
    raise RuntimeError(f"this Blender has no EEVEE engine (engines: {sorted(ids)})")


def volume_probe_type():
    """The light probe type of an irradiance volume: GRID up to 4.0, VOLUME from 4.1."""
    items = {item.identifier for item in bpy.types.LightProbe.bl_rna.properties["type"].enum_items}
    return "VOLUME" if "VOLUME" in items else "GRID"


def set_volume_resolution(data, resolution):
    """resolution^3 samples: grid_resolution_x/y/z up to 4.1, resolution_x/y/z from 4.2."""
    prefix = "resolution_" if hasattr(data, "resolution_x") else "grid_resolution_"
    for axis in "xyz":
        setattr(data, prefix + axis, int(resolution))


def bake_light_probes():
    """Bakes the scene's light probes, synchronously (also in background mode): EEVEE Legacy's light
    cache (the world and every irradiance volume), EEVEE Next's volume probes (4.2+; its world probe
    needs no bake)."""
    if bpy.app.version >= (4, 2, 0):
        result = bpy.ops.object.lightprobe_cache_bake(subset="ALL")
    else:
        result = bpy.ops.scene.light_cache_bake()
    if "FINISHED" not in result:
        raise RuntimeError(f"Blender {bpy.app.version_string} did not bake the light probes: {result}")


def free_light_cache():
    """Drops EEVEE Legacy's baked light cache (it belongs to the scene, so it outlives the objects it
    was baked from); EEVEE Next keeps its bakes on the probe objects, so there is nothing to drop."""
    if bpy.app.version < (4, 2, 0) and bpy.ops.scene.light_cache_free.poll():
        bpy.ops.scene.light_cache_free()


def enable_nodes(id_block):
    """Material/World .use_nodes is needed before 5.0 and deprecated (always on) from 5.0."""
    if blender_version() < (5, 0) or id_block.node_tree is None:
        id_block.use_nodes = True


def non_color_space():
    return "Non-Color"


def set_preview_pixels(id_block, width, height, rgba):
    """Sets an ID's preview image from float RGBA pixels (bottom row first, flattened). The same calls
    from 3.4 to 5.0; background Blender cannot render previews, so we provide them."""
    preview = id_block.preview_ensure()
    preview.image_size = (int(width), int(height))
    preview.image_pixels_float.foreach_set(rgba)
    return preview


def register_asset_library(name, directory):
    """Adds (or renames) an entry in Preferences > File Paths > Asset Libraries for `directory`:
    asset_libraries.new() from 3.5 on, the preferences.asset_library_add operator before."""
    import os

    libs = bpy.context.preferences.filepaths.asset_libraries
    directory = os.path.normpath(directory)
    for lib in libs:
        if os.path.normpath(bpy.path.abspath(lib.path)) == directory:
            lib.name = name
            return lib
    if hasattr(libs, "new"):
        return libs.new(name=name, directory=directory)
    bpy.ops.preferences.asset_library_add(directory=directory)
    for lib in libs:
        if os.path.normpath(bpy.path.abspath(lib.path)) == directory:
            lib.name = name
            return lib
    raise RuntimeError(f"Blender did not add the asset library '{directory}'")


def progress_bar(layout, fraction, text):
    """A progress bar (UILayout.progress, 4.0+) or, before 4.0, a label with the percentage."""
    if "progress" in bpy.types.UILayout.bl_rna.functions:
        layout.progress(factor=float(fraction), type="BAR", text=text)
    else:
        layout.label(text=f"{100.0 * float(fraction):.0f}%  {text}", icon="TIME")


def uniform_color_shader_name():
    """The built-in 2-D uniform-colour shader: '2D_UNIFORM_COLOR' before 4.0 (the prefixed names were
    removed in 4.0), 'UNIFORM_COLOR' from 4.0. Not feature-detected: background Blender up to 5.0
    refuses every gpu.shader call, so the name cannot be probed there (3.4 is checked in its UI under
    Xvfb, ui_tests/test_ui_triangle.py; 5.2 offscreen, blender_tests/test_triangle_ui.py)."""
    return "2D_UNIFORM_COLOR" if blender_version() < (4, 0) else "UNIFORM_COLOR"


def blf_size(font_id, size):
    """blf.size(font, size, dpi) up to 3.x (dpi 72), blf.size(font, size) from 4.0 (dpi removed)."""
    import blf

    if blender_version() < (4, 0):
        blf.size(font_id, int(size), 72)
    else:
        blf.size(font_id, size)


def draw_handler_space(space):
    """The Space subclass whose draw_handler_add draws over `space` (context.space_data): its own type
    (SpaceView3D, SpaceProperties, ...), the same from 3.4 to 5.x."""
    return type(space)
