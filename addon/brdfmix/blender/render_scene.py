"""The one home of Blender scene set-up: spheres, cameras, sun lamps, worlds and render settings
(api.py's strip and sequence spheres, the Blender tests, the fidelity benchmark and docs/headless_example.py
build their scenes from these), and the measurement scene built from them (docs/BLENDER.md,
"Measuring fidelity fairly"): a smooth unit sphere, an orthographic camera looking down -z, sun lamps
of angle 0 (exact directional light, irradiance = strength), a black or uniform world, box filter, no
denoiser, Standard view transform, float EXR output read back as linear pixels."""

import os
import tempfile

import bpy
import numpy as np
from mathutils import Vector

from . import compat

MARGIN = 0.02  # frame border beyond the sphere (fraction of its radius): brdfmix's renderer's default


def ortho_scale(margin=MARGIN):
    """The shorter (square: every) image side spans 2 (1 + margin), as in sphere_renderer.h."""
    return 2.0 * (1.0 + margin)


def reset_scene():
    """An empty scene (factory startup leaves a cube, a light and a camera)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def remove_objects(scene=None):
    """Removes every object of `scene` (default: the current one), e.g. factory startup's cube,
    light and camera."""
    scene = scene or bpy.context.scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj, do_unlink=True)


def add_sphere(name, material, collection, location=(0.0, 0.0, 0.0), segments=64):
    """A smooth UV sphere of radius 1 (`segments` around, half as many rings) with `material`, linked
    into `collection` (no operator, so it works in any context). -> the object"""
    import bmesh

    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    try:
        # what bpy.ops.mesh.primitive_uv_sphere_add builds, without the operator's context
        bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=segments // 2, radius=1.0, calc_uvs=True)
        bm.to_mesh(mesh)
    finally:
        bm.free()
    for poly in mesh.polygons:
        poly.use_smooth = True
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    collection.objects.link(obj)
    return obj


def add_camera(scene, name, ortho_scale, location, rotation_euler=(0.0, 0.0, 0.0)):
    """An orthographic camera linked into `scene` and made its camera (the default orientation looks
    down -z with image y up). -> the object"""
    data = bpy.data.cameras.new(name)
    data.type = "ORTHO"
    data.ortho_scale = ortho_scale
    cam = bpy.data.objects.new(name, data)
    cam.location = location
    cam.rotation_euler = rotation_euler
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam


def add_sun(scene, name, energy, angle=0.0, color=(1.0, 1.0, 1.0), direction=None, rotation_euler=None):
    """A sun lamp linked into `scene`, shining from `direction` (a vector towards the light) or
    turned by `rotation_euler`; strength `energy` (W/m^2 = irradiance), disc `angle` (radians). -> the object"""
    data = bpy.data.lights.new(name, "SUN")
    data.energy = energy
    data.color = color
    data.angle = angle
    obj = bpy.data.objects.new(name, data)
    if direction is not None:
        # A sun shines along its local -z: rotate +z onto the direction towards the light.
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = Vector((0, 0, 1)).rotation_difference(Vector(direction).normalized())
    elif rotation_euler is not None:
        obj.rotation_euler = rotation_euler
    scene.collection.objects.link(obj)
    return obj


def set_render(scene, engine, width, height, samples, file_format="OPEN_EXR", color_mode="RGBA", transparent=True):
    """The render settings every brdfmix render shares: `engine` ('CYCLES' or 'EEVEE') with `samples`,
    width x height at 100 %, Standard view transform; Cycles on the CPU without denoising (Debian's
    Blender has no OpenImageDenoise)."""
    render = scene.render
    render.engine = compat.eevee_engine_id() if engine == "EEVEE" else "CYCLES"
    render.resolution_x, render.resolution_y = width, height
    render.resolution_percentage = 100
    render.film_transparent = transparent
    render.image_settings.file_format = file_format
    render.image_settings.color_mode = color_mode
    scene.view_settings.view_transform = "Standard"
    if render.engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False
        if hasattr(scene.cycles, "use_preview_denoising"):
            scene.cycles.use_preview_denoising = False
    else:
        scene.eevee.taa_render_samples = samples
    return render


def build_scene(
    material,
    size=64,
    lights=(),
    world_strength=0.0,
    engine="CYCLES",
    samples=32,
    segments=192,
    margin=MARGIN,
    shadows=True,
    dome=None,
    eevee_options=None,
):
    """Sphere with `material`, camera and lights [(direction_to_light (3,), irradiance (scalar or RGB))]
    in the camera frame (x right, y up, z towards the camera; the scene's world frame is that frame).
    shadows=False turns lamp shadows off (a convex sphere casts none on itself; the BSDF's own cosine
    handles the terminator). dome: the renderer's sky dome parameters (native.sky_dome()) for the
    world instead of a uniform world of radiance world_strength. eevee_options: EEVEE settings to try,
    {"scene": {path: value}, "world": {path: value}} set on scene.eevee and on the world (a path may be
    dotted: "ray_tracing_options.trace_max_roughness"); an attribute this Blender lacks is an error.
    Its "volume_probe": {"resolution": n, "half_size": h, "probe": {path: value}} adds an irradiance
    volume of n^3 samples filling the cube [-h, h]^3 around the sphere, with those settings on its
    light probe data, and bakes it with `material` on the sphere (bake_light_probes again after
    changing the material). Without one, EEVEE Legacy's baked light cache is dropped."""
    scene = bpy.context.scene
    remove_objects(scene)
    add_sphere("brdfmix sphere", material, scene.collection, segments=segments)
    add_camera(scene, "brdfmix camera", ortho_scale(margin), (0.0, 0.0, 10.0))

    for k, (direction, irradiance) in enumerate(lights):
        rgb = np.broadcast_to(np.asarray(irradiance, dtype=float), (3,))
        peak = float(rgb.max())
        # strength = irradiance; colour carries the RGB ratios
        obj = add_sun(
            scene,
            f"brdfmix sun {k}",
            peak,
            color=tuple(rgb / peak) if peak > 0 else (1.0, 1.0, 1.0),
            direction=direction,
        )
        sun = obj.data
        if not shadows:
            sun.use_shadow = False
            if hasattr(sun, "cycles") and hasattr(sun.cycles, "cast_shadow"):
                sun.cycles.cast_shadow = False
        if hasattr(sun, "cycles") and hasattr(sun.cycles, "max_bounces"):
            sun.cycles.max_bounces = 0

    world = bpy.data.worlds.new("brdfmix world")
    compat.enable_nodes(world)
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = float(world_strength)
    if dome is not None:
        background.inputs["Strength"].default_value = 1.0
        world.node_tree.links.new(dome_radiance_nodes(world.node_tree, dome), background.inputs["Color"])
    scene.world = world
    lit_by_world = dome is not None or world_strength != 0

    render = set_render(scene, engine, size, size, samples)
    render.image_settings.color_depth = "32"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    if render.engine == "CYCLES":
        scene.cycles.pixel_filter_type = "BOX"
        scene.cycles.max_bounces = 1 if lit_by_world else 0
        if hasattr(scene.cycles, "use_adaptive_sampling"):
            scene.cycles.use_adaptive_sampling = False
        scene.cycles.seed = 0
        # Cycles' default light threshold (0.01) terminates weak light samples at random: dark
        # materials (black-obsidian) came out speckled. Measurement wants every light sample.
        scene.cycles.light_sampling_threshold = 0.0
    else:
        render.filter_size = 0.0 if hasattr(render, "filter_size") else None
        options = eevee_options or {}
        unknown = set(options) - {"scene", "world", "volume_probe"}
        if unknown:
            raise RuntimeError(f"unknown eevee_options keys {sorted(unknown)}: use scene, world, volume_probe")
        for target, settings in ((scene.eevee, options.get("scene", {})), (world, options.get("world", {}))):
            for path, value in settings.items():
                _set_path(target, path, value)
        if "volume_probe" in options:
            add_volume_probe(scene, "brdfmix volume probe", **options["volume_probe"])
            bake_light_probes()
        else:
            compat.free_light_cache()
    return scene


def add_volume_probe(scene, name, resolution, half_size, probe=None):
    """An irradiance volume (a grid of resolution^3 diffuse light samples) filling the cube
    [-half_size, half_size]^3 about the origin, linked into `scene`; probe: {path: value} set on its
    light probe data (refused by name where this Blender lacks one). -> the object"""
    data = bpy.data.lightprobes.new(name, compat.volume_probe_type())
    compat.set_volume_resolution(data, resolution)
    for path, value in (probe or {}).items():
        _set_path(data, path, value)
    obj = bpy.data.objects.new(name, data)
    obj.scale = (half_size,) * 3  # the volume spans its object's local [-1, 1]^3
    scene.collection.objects.link(obj)
    return obj


def bake_light_probes():
    """Bakes the scene's light probes with what the scene holds now (the sphere's current material)."""
    compat.bake_light_probes()


def _set_path(obj, path, value):
    """obj.a.b = value for path "a.b"; RuntimeError naming the attribute when this Blender lacks it."""
    *parents, last = path.split(".")
    for part in parents:
        obj = getattr(obj, part)
    if not hasattr(obj, last):
        raise RuntimeError(f"Blender {bpy.app.version_string} has no EEVEE setting '{path}' on {type(obj).__name__}")
    setattr(obj, last, value)


def dome_radiance_nodes(tree, dome):
    """Shader math nodes computing the sky dome's radiance (sphere_renderer.h, SkyDome) from the world
    direction; returns the output socket (a vector used as the colour). Inputs are addressed by
    index: their names differ between Blender versions, their order does not."""
    nodes, links = tree.nodes, tree.links

    def math(op, a, b=None, clamp=False):
        node = nodes.new("ShaderNodeMath")
        node.operation = op
        node.use_clamp = clamp
        for k, v in enumerate((a, b) if b is not None else (a,)):
            if isinstance(v, (int, float)):
                node.inputs[k].default_value = float(v)
            else:
                links.new(v, node.inputs[k])
        return node.outputs[0]

    def vmath(op, a, b=None, scale=None):
        node = nodes.new("ShaderNodeVectorMath")
        node.operation = op
        for k, v in ((0, a), (1, b)):
            if v is None:
                continue
            if isinstance(v, (tuple, list)):
                node.inputs[k].default_value = tuple(float(x) for x in v)
            else:
                links.new(v, node.inputs[k])
        if scale is not None:
            links.new(scale, node.inputs[3])  # SCALE's "Scale" input
        return node.outputs["Value"] if op == "DOT_PRODUCT" else node.outputs["Vector"]

    coords = nodes.new("ShaderNodeTexCoord")  # in a world, Generated is the ray direction
    d = vmath("NORMALIZE", coords.outputs["Generated"])
    xyz = nodes.new("ShaderNodeSeparateXYZ")
    links.new(d, xyz.inputs[0])
    y = xyz.outputs[1]
    y_up = math("MAXIMUM", y, 0.0)
    fade = math("MULTIPLY_ADD", math("MINIMUM", y, 0.0), float(dome["ground_fade_rate"]), clamp=True)
    fade.node.inputs[2].default_value = 1.0
    gradient = tuple(z - h for z, h in zip(dome["zenith"], dome["horizon"]))
    sky = vmath("ADD", vmath("SCALE", gradient, scale=y_up), tuple(dome["horizon"]))
    sky = vmath("SCALE", sky, scale=fade)
    g = np.asarray(dome["glow_direction"], dtype=float)
    cos_glow = vmath("DOT_PRODUCT", d, tuple(g / np.linalg.norm(g)))
    glow = math("POWER", math("MAXIMUM", cos_glow, 0.0), float(dome["glow_exponent"]))
    return vmath("ADD", sky, vmath("SCALE", tuple(dome["glow_radiance"]), scale=glow))


def render_pixels(scene=None):
    """Renders and returns the linear float RGBA pixels, (height, width, 4), top row first."""
    scene = scene or bpy.context.scene
    fd, path = tempfile.mkstemp(suffix=".exr", prefix="brdfmix-render-")
    os.close(fd)
    try:
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(path, check_existing=False)
        w, h = image.size
        pixels = np.empty(w * h * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
        return pixels.reshape(h, w, 4)[::-1].copy()  # Blender stores the bottom row first
    finally:
        os.unlink(path)


def pixel_normals(size, margin=MARGIN):
    """Unit normals (h, w, 3) of the sphere at pixel centres and the coverage mask, in the camera
    frame (x right, y up, z towards the camera) — the same frame as brdfmix's renderer."""
    scale = ortho_scale(margin)
    c = (np.arange(size) + 0.5) / size * scale - scale / 2
    x, y = np.meshgrid(c, -c)
    r2 = x * x + y * y
    inside = r2 < 1.0
    z = np.sqrt(np.clip(1.0 - r2, 0.0, None))
    return np.stack([x, y, z], axis=-1), inside
