"""The render bridge on the bpy-free side (docs/BLENDER.md "The bridge"): fit the Blender closure model
(Lambert + K GGX lobes with colours per cos(theta_o) bin) to a measured table, bake it as a lookup
texture + JSON sidecar, and render both the measurement and the model with brdfmix's reference
renderer, so the Blender layer never calls the native module directly.

Renderer conventions (native/include/brdfmix/render/sphere_renderer.h): orthographic camera along -z, x
right, y up, z towards the camera; the unit sphere fills the shorter image side with `margin`
(fraction of the radius) on each side, so a Blender camera reproduces the framing with
ortho_scale = 2 * (1 + margin) for a square image (ortho_scale(margin) below)."""

import json
import math
import os
import re

import numpy as np

from . import limits
from .errors import KNOB, InvalidArgument, argument_error
from .native import native

MARGIN = 0.02  # the renderer's default frame border (fraction of the sphere radius)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._ -]*$")


def ortho_scale(margin=MARGIN, width=1, height=1):
    """Blender's orthographic scale (world units across the LONGER image side) for our framing:
    the shorter side spans 2 (1 + margin)."""
    return 2.0 * (1.0 + margin) * max(width, height) / min(width, height)


N_BINS = 32  # colour nodes over cos(theta_o) (the LUT width, lut.h)
N_LOBES = 3  # docs/FIDELITY.md "Choosing the fit": 3 lobes beat 2 clearly, 4 adds little at 2.5x the cost


def fit_material(
    values,
    valid,
    n_lobes=N_LOBES,
    n_bins=N_BINS,
    view_dependent=True,
    smith_g="height_correlated",
    match_albedo=True,
    mapping="cbrt",
    fresnel_ior=0.0,
    fresnel_renderable=True,
    fresnel_exportable=False,
):
    """Fits Lambert + n_lobes GGX lobes to a table (values (3, 90, 90, 180) float32 1/sr, valid
    (90, 90, 180)); colours per cos(theta_o) bin (n_bins of them) if view_dependent, else one colour per
    term repeated over the bins. smith_g: 'height_correlated' (Blender >= 3.6) or 'separable' (<= 3.5).
    match_albedo: rescale each bin's colours so the model's directional albedo equals the measured one.
    mapping: the objective's compressive mapping, 'cbrt' (default, docs/FIDELITY.md), 'log' or 'linear'.
    n_lobes: 1 .. 8; n_bins: 2 .. 256 (limits.py).
    fresnel_ior > 0 (1.01 .. 10): each lobe gets a Fresnel-weighted colour (docs/FIDELITY.md
    "Retro-reflection and Fresnel terms"); fresnel_renderable (default) keeps those colours inside
    what the Blender node group renders exactly (check_fresnel_renderable), which bake requires;
    fresnel_exportable also keeps each lobe's colour >= F0/(1 - F0) times its Fresnel colour, which
    MaterialX export requires (core/mtlx.py, FitOptions::fresnel_exportable).
    Returns the model dict (alphas, roughness, diffuse (W, 3), lobes (K, W, 3), smith_g, error, ...,
    and fresnel_ior, fresnel (K, W, 3) with Fresnel terms)."""
    n_lobes = limits.integer("n_lobes", n_lobes, *limits.LOBES)
    n_bins = limits.integer("n_bins", n_bins, *limits.LUT_BINS)
    return native.fit_lobes(
        values,
        valid,
        n_lobes=n_lobes,
        n_bins=n_bins,
        view_dependent=view_dependent,
        smith_g=smith_g,
        match_albedo=match_albedo,
        mapping=mapping,
        **fresnel_options(fresnel_ior, fresnel_renderable, fresnel_exportable),
    )


def fresnel_options(fresnel_ior=0.0, fresnel_renderable=True, fresnel_exportable=False):
    """The fit's keyword arguments for Fresnel terms of this IOR (none for 0): the one place the bridge
    and the fidelity harness turn the option into the fit's."""
    ior = float(fresnel_ior or 0.0)  # its range is the fit's to check (lobe_model.h kMinFresnelIor ..)
    if ior == 0:
        return {}
    options = {"fresnel_ior": ior, "fresnel_renderable": bool(fresnel_renderable)}
    if fresnel_exportable:
        options["fresnel_exportable"] = True
    return options


def fresnel_f0(ior):
    """F0 = F(1; ior) = ((ior - 1) / (ior + 1))^2: the dielectric Fresnel reflectance at normal incidence,
    where the Fresnel terms' interpolation S = (F - F0) / (1 - F0) starts (lobe_model.h fresnel_weight)."""
    return ((float(ior) - 1.0) / (float(ior) + 1.0)) ** 2


def smith_for_blender(version):
    """The Smith masking Cycles' GGX uses in Blender `version` ((major, minor)): separable up to 3.5."""
    return "height_correlated" if tuple(version[:2]) >= (3, 6) else "separable"


def lambert_model(albedo, n_bins=8):
    """A model with only the diffuse term (albedo (3,) or scalar) and one black lobe: a calibration
    material whose BRDF is albedo / pi exactly."""
    albedo = np.broadcast_to(np.asarray(albedo, dtype=float), (3,))
    return {
        "alphas": np.array([0.1]),
        "diffuse": np.tile(albedo, (n_bins, 1)),
        "lobes": np.zeros((1, n_bins, 3)),
        "smith_g": "height_correlated",
    }


def bake(model, out_dir, name, recipe=None, overwrite=False):
    """Writes out_dir/NAME.exr (the LUT, layout in lut.h) and out_dir/NAME.json (sidecar: alphas,
    layout, fit quality, recipe). Each file is written atomically (temporary file + rename). Refuses
    to replace existing files unless overwrite=True. Returns (exr_path, json_path)."""
    name = str(name)
    if not _NAME.match(name):
        raise InvalidArgument(f"bake: name '{name}' must be a plain file name (letters, digits, '.', '_', '-', ' ')")
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    exr = os.path.join(out_dir, name + ".exr")
    side = os.path.join(out_dir, name + ".json")
    existing = [p for p in (exr, side) if os.path.exists(p)]
    if existing and not overwrite:
        raise argument_error(f"bake: '{existing[0]}' exists; choose another name or pass {KNOB}", "overwrite", "True")
    recipe_json = "" if recipe is None else (recipe if isinstance(recipe, str) else json.dumps(recipe))
    native.bake_lut(model, exr, side, recipe_json)
    return exr, side


def read_baked(exr_path, json_path):
    """The model dict of a baked LUT (what the Blender node group evaluates)."""
    return native.read_lut(os.fspath(exr_path), os.fspath(json_path))


def _render_args(size, lights, environment, margin, env_samples, env_albedo_nodes, supersampling):
    w, h = (size, size) if np.isscalar(size) else size
    lights = [(tuple(map(float, d)), tuple(map(float, np.broadcast_to(np.asarray(e, float), (3,))))) for d, e in lights]
    return dict(
        width=int(w),
        height=int(h),
        lights=lights,
        environment=environment,
        margin=float(margin),
        env_samples=int(env_samples),
        env_albedo_nodes=int(env_albedo_nodes),
        supersampling=int(supersampling),
    )


def render_reference(
    values,
    valid,
    size=96,
    lights=(),
    environment=None,
    margin=MARGIN,
    env_samples=1024,
    env_albedo_nodes=0,
    supersampling=1,
):
    """The measured table rendered by brdfmix's renderer: (h, w, 4) float32 linear RGBA.
    lights: [(direction_to_light (3,), irradiance (scalar or RGB)), ...] in the camera frame;
    environment: None, a uniform radiance, 'sky' (sky_lights() as lamps) or 'dome' (the smooth sky world
    native.sky_dome(), integrated with env_samples quadrature nodes at every pixel)."""
    return native.render_sphere(
        values, valid, **_render_args(size, lights, environment, margin, env_samples, env_albedo_nodes, supersampling)
    )


def render_model(
    model, size=96, lights=(), environment=None, margin=MARGIN, env_samples=1024, env_albedo_nodes=0, supersampling=1
):
    """A lobe model rendered by the same renderer (same arguments as render_reference)."""
    return native.render_lobe_sphere(
        model, **_render_args(size, lights, environment, margin, env_samples, env_albedo_nodes, supersampling)
    )


def sky_lights():
    """The renderer's sky as [(direction_to_light, irradiance_rgb)] (127 directions + the sun)."""
    return native.sky_lights()


SUN_IRRADIANCE = 3.0


def light_setups():
    """The four directional setups of the fidelity protocol (docs/BLENDER.md): one sun at 30, 75 and
    120 degrees from the view direction, raised 20 degrees, and the sky as sun lamps.
    Returns {name: [(direction_to_light, irradiance_rgb), ...]}."""
    setups = {}
    e = math.radians(20.0)
    for deg in (30, 75, 120):
        a = math.radians(deg)
        d = (math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e))
        setups[f"sun{deg}"] = [(d, (SUN_IRRADIANCE,) * 3)]
    setups["sky"] = [(tuple(d), tuple(i)) for d, i in sky_lights()]
    return setups


def sphere_normals(size, margin=MARGIN):
    """Unit normals (size, size, 3) at pixel centres and a mask of pixels whose whole footprint lies on
    the sphere, in the renderer's frame (x right, y up, z to camera), top row first."""
    pixel = 2.0 * (1.0 + margin) / size
    c = (np.arange(size) + 0.5) * pixel - (1.0 + margin)
    x, y = np.meshgrid(c, -c)
    r2 = x * x + y * y
    z = np.sqrt(np.clip(1.0 - r2, 0.0, None))
    inside = np.sqrt(r2) + pixel * math.sqrt(0.5) < 1.0
    return np.stack([x, y, z], axis=-1), inside


def preview(model, values, valid, path, size=128, margin=MARGIN, title=None):
    """A PNG: the measured material and the fitted model under the sky, side by side (our renderer,
    one exposure set from the measurement). size: 16 .. 2048 pixels per sphere."""
    from .pictures import contact_sheet

    size = limits.integer("size", size, *limits.PREVIEW_SIZE)
    sky = light_setups()["sky"]
    ref = render_reference(values, valid, size=size, lights=sky, margin=margin)[..., :3]
    fit = render_model(model, size=size, lights=sky, margin=margin)[..., :3]
    scale = exposure_scale(ref)
    tm = [native.tone_map_srgb(np.ascontiguousarray(im * scale, dtype=np.float32)) for im in (ref, fit)]
    return contact_sheet(tm, ["measured", "fitted"], path, columns=2, cell=size, title=title)


def exposure_scale(reference, percentile=99.0):
    """The one exposure of a comparison: maps the reference's `percentile` of max-channel radiance
    over lit pixels to 1."""
    m = np.asarray(reference)[..., :3].max(axis=-1)
    lit = m[m > 0]
    return 1.0 / max(float(np.percentile(lit, percentile)) if lit.size else 1.0, 1e-8)
