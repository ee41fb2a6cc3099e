"""A fitted material as a MaterialX 1.39 document (and a USD stage that references it), for studio
pipelines: Houdini/Karma, Omniverse, Maya/Arnold, any renderer with MaterialX.

What is written (the model of bridge.py / lut.h: Lambert + K GGX lobes whose colours come from a
cos(theta_o) lookup texture; without Fresnel terms):

    cos_theta_o = |dot(normal(world), normalize(viewdirection(world)))|
    colour_t    = image(LUT.exr, texcoord = (cos_theta_o, (t + 0.5) / (K + 1)), linear, clamp)
    bsdf        = oren_nayar_diffuse_bsdf(colour_0, roughness 0)
                + sum_k generalized_schlick_bsdf(color0 = color90 = colour_k, color82 = 1,
                                                 roughness = (alpha_k, alpha_k), scatter_mode R)
    material    = surfacematerial(surface(bsdf))

A model with Fresnel terms (bridge.fit_material(..., fresnel_ior=ior), lobe k = c_k GGX_k + c_fk S GGX_k,
S = (F - F0) / (1 - F0), F Cycles' exact unpolarised dielectric Fresnel, F0 = F(1; ior)) writes each lobe as

    generalized_schlick_bsdf(color0 = color90 = c_k - r c_fk, ...)  +  dielectric_bsdf(tint = c_fk / (1 - F0),
                                                                     ior, roughness = (alpha_k, alpha_k), R)
    r = F0 / (1 - F0),  c_k, c_fk = the LUT's rows of lobe k and of its Fresnel term (lut.h)

since c_fk S = c_fk F / (1 - F0) - r c_fk. The LUT stays the one `bake` writes (it re-imports into
Blender as the same model): the two colours are read from it and combined with `multiply` / `subtract`,
which is exact because the linear filter blends both rows with the same weights. It needs c_k >= r c_fk
in every node and channel (the Schlick colour is >= 0). The renderable fit does not keep that (its plain
lobe only carries the F0 part w - c_fk of a Principled closure), so export-mtlx --fresnel-ior fits with
fresnel_exportable (lobe_fit.h), and any other Fresnel model below it is refused, naming the node.
The LUT then has T = 2K + 1 terms (t = K + k the Fresnel colour of lobe k), read at v = (t + 0.5) / T.
Measured in Cycles' OSL against Blender's node group for the same model: mean dE00 <= 1.2e-4 under the
suns (README "MaterialX and USD"). GenGlsl's energy compensation (below) is applied per BSDF, so a GLSL
viewer brightens the two parts of a rough lobe by their own factors: not exact there either.

The absolute value: MaterialX's viewdirection points from the camera to the surface (GenGlsl:
P - camera; GenOsl: the OSL global I, which the OSL spec defines the same way), but Cycles' OSL sets
I towards the camera (Blender's Incoming), so -dot(N, V) read the LUT at cos_theta_o < 0 there (the
first bin everywhere, measured: mean dE00 2.9 under the 30-degree sun). |dot(N, V)| is cos(theta_o)
under either convention.

The LUT is the EXR `brdfmix bake` writes (same layout, same JSON sidecar), written beside the document.
MaterialX's texture space has v = 0 at the image's bottom row, as Blender's does, so the v of a term's
block of rows is the one the Blender node group uses (node_group.py).

Why generalized_schlick_bsdf (checked against the 1.39.5 wheel's GenGlsl source,
libraries/pbrlib/genglsl/mx_generalized_schlick_bsdf.glsl and lib/mx_microfacet_specular.glsl, and
its GenOsl implementation, which calls OSL's generalized_schlick_bsdf closure):
- Blender's Glossy BSDF (distribution GGX) is f = colour * D(h) G2(l, v) / (4 cos_i cos_o), no
  Fresnel factor. generalized_schlick_bsdf is f = F(v.h) D G2 / (4 cos_i cos_o) with
  F = mix(color0, color90, (1 - v.h)^exponent) - a (v.h) (1 - v.h)^6 and
  a = mix(color0, color90, (6/7)^exponent) (1 - color82) * const (Hoffman's F82 term). With
  color0 = color90 = c and color82 = (1, 1, 1): a = 0 and F = c for every v.h. The lobe colour times
  the microfacet term, exactly.
- dielectric_bsdf (scatter_mode R, tint c) is c * F_dielectric(v.h, ior) D G2 / (4 cos_i cos_o): the
  dielectric Fresnel is < 1 for every finite ior and varies with v.h, so no ior makes it Fresnel-free;
  conductor_bsdf likewise. Neither reproduces Glossy.
- But that is the Fresnel term's shape: GenGlsl's mx_dielectric_bsdf (pbrlib/genglsl/mx_dielectric_bsdf.glsl)
  takes F = mx_compute_fresnel(v.h) = mx_fresnel_dielectric(v.h, ior) without a thin film, the exact
  unpolarised dielectric reflectance in its g = sqrt(ior^2 + c^2 - 1) form (Cycles' fresnel_dielectric_cos
  is the same function), with the same D, G2 and energy compensation as generalized_schlick_bsdf. GenOsl's
  mx_dielectric_bsdf.osl calls OSL's dielectric_bsdf(N, U, reflection_tint = tint, transmission_tint = 0,
  alpha_x, alpha_y, ior, "ggx", thin film 0); Cycles (osl/closures_setup.h,
  osl_closure_dielectric_bsdf_setup) makes it a reflection-only single-scatter GGX microfacet with
  Fresnel tint reflection_tint * fresnel_dielectric(wi.h, ior) (energy preservation only for "multi_ggx").
  Reflection has v.h = l.h, so this is the S(l.h) of the fit. Blender's node group renders the same term
  with a Principled BSDF whose generalized Schlick closure has a negative exponent (mix(F0 C, 1, S),
  compat.new_fresnel_principled), i.e. on the same exact Fresnel.
- D: mx_ggx_NDF(H, alpha) = 1 / (pi ax ay (hx^2/ax^2 + hy^2/ay^2 + hz^2)^2), the GGX NDF with the
  `roughness` vector2 used as alpha directly (clamped to [eps, 1]). MaterialX's perceptual roughness
  enters only through roughness_anisotropy (mx_roughness_anisotropy: alpha = roughness^2), the same
  mapping as Blender's (alpha = roughness^2). So the document sets roughness = (alpha_k, alpha_k) =
  (r_k^2, r_k^2) with r_k Blender's roughness. Lobe alphas are fitted inside (0, 1], so the clamp
  never bites.
- G2: mx_ggx_smith_G2 is the height-correlated Smith term 2 cos_i cos_o / (cos_o L(l) + cos_i L(v)),
  L(x) = sqrt(alpha^2 + (1 - alpha^2) cos^2), which is Cycles' GGX masking since Blender 3.6. The
  export therefore fits with smith_g='height_correlated' (bridge.fit_material's default); a material
  fitted for Blender <= 3.5 (separable Smith) exports as fitted and differs at grazing angles only.
- Not exact, and no option of MaterialX 1.39 turns it off: GenGlsl multiplies each microfacet lobe by
  an energy-compensation factor 1 + F (1 - E(cos_o)) / E(cos_o) (E the single-scatter GGX albedo): a
  GLSL viewer shows rough lobes brighter than Blender's single-scatter GGX (closer to Blender's
  Multiscatter GGX). GenOsl hands the closure to the renderer, which decides (Cycles' OSL renders it
  single-scatter; README "MaterialX and USD" says what was measured).
- The diffuse term: oren_nayar_diffuse_bsdf with roughness 0 is Lambert (colour / pi), as fitted and
  as Blender's Diffuse BSDF with roughness 0.
- Lobes are summed with `add` (a BSDF sum, like Blender's Add Shader), not `layer`/`mix`, which would
  weight lobes by each other's albedo.

The USD stage (usd-core): /World/Looks/NAME is a UsdShade Material that references the document's
material (`@NAME.mtlx@</MaterialX/Materials/NAME>`, composed by USD's usdMtlx file-format plugin where
a pipeline has it: Houdini, Omniverse, usdview builds with MaterialX) and has a UsdPreviewSurface
fallback (mean diffuse colour, the lobes' colours at normal view incidence, the strongest lobe's
roughness) for viewers without it;
/World/sphere is a unit sphere bound to it."""

import os

import numpy as np

from . import atomic
from .errors import KNOB, BrdfmixError, InvalidArgument, argument_error

MATERIALX_VERSION = "1.39"
MTLX_ROOT = "/MaterialX/Materials"  # where usdMtlx puts a document's materials


class MissingPackage(BrdfmixError):
    """An optional Python package (materialx, usd-core) is not installed."""


def _materialx():
    try:
        import MaterialX as mx
    except ImportError:
        raise MissingPackage(
            "MaterialX export needs the Python package 'materialx' (pip install 'materialx>=1.39,<1.40'; "
            "tools/setup.sh installs it into .venv)"
        ) from None
    return mx


def _usd():
    try:
        from pxr import Sdf, Usd, UsdGeom, UsdShade
    except ImportError:
        raise MissingPackage(
            "USD export needs the Python package 'usd-core' (pip install usd-core; tools/setup.sh "
            "installs it into .venv)"
        ) from None
    return Sdf, Usd, UsdGeom, UsdShade


_LIBRARY = None


def standard_libraries():
    """MaterialX's data libraries (stdlib, pbrlib, ...) of the installed wheel, loaded once."""
    global _LIBRARY
    if _LIBRARY is None:
        mx = _materialx()
        library = mx.createDocument()
        mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), library)
        _LIBRARY = library
    return _LIBRARY


def element_name(name):
    """`name` as a valid MaterialX element name (letters, digits, '_'; not starting with a digit)."""
    out = "".join(c if c.isalnum() and c.isascii() else "_" for c in str(name)) or "material"
    return out if not out[0].isdigit() else "m_" + out


# How far below r c_f a plain lobe colour may lie (FRESNEL_SPLIT below): lobe_model.h's
# kFresnelRenderableTolerance, the same float32-rounding margin the renderable check allows
SPLIT_TOLERANCE = 1e-6


def _model_arrays(model):
    # The document carries Lambert + GGX lobes, each with its Fresnel term if the model has them
    # (fresnel_split). The sheen lobe (Cycles' Ashikhmin velvet) is not sheen_bsdf's (Conty-Kulla /
    # Zeltner): refuse rather than export a different material.
    if float(model.get("sheen_sigma") or 0.0) > 0:
        raise InvalidArgument(
            "export-mtlx: this model has a sheen lobe (Cycles' Ashikhmin velvet), which MaterialX's sheen_bsdf "
            "does not compute; fit the material without sheen to export it"
        )
    alphas = np.asarray(model["alphas"], dtype=np.float64).reshape(-1)
    diffuse = np.asarray(model["diffuse"], dtype=np.float64)
    lobes = np.asarray(model["lobes"], dtype=np.float64)
    k = alphas.size
    if diffuse.ndim != 2 or diffuse.shape[1] != 3 or lobes.shape != (k,) + diffuse.shape:
        raise InvalidArgument(
            f"a lobe model needs diffuse (W, 3) and lobes (K, W, 3) with K = {k} alphas; got "
            f"diffuse {diffuse.shape}, lobes {lobes.shape}"
        )
    if not np.all(np.isfinite(alphas)) or np.any(alphas <= 0) or np.any(alphas > 1):
        raise InvalidArgument(f"lobe alphas must lie in (0, 1] (GGX alpha = roughness^2), got {alphas.tolist()}")
    return alphas, diffuse, lobes


def fresnel_split(model):
    """None for a model without Fresnel terms; else (ior, r, tint_scale): lobe k's
    c_k GGX + c_fk S GGX is generalized_schlick(c_k - r c_fk) + dielectric_bsdf(tint c_fk tint_scale, ior),
    r = F0 / (1 - F0), tint_scale = 1 / (1 - F0) (the module docstring). Raises InvalidArgument, naming
    the lobe, node and channel, where c_k < r c_fk: the Schlick lobe's colour would be negative."""
    _, _, lobes = _model_arrays(model)
    ior = float(model.get("fresnel_ior") or 0.0)
    if ior <= 0:
        return None
    from . import bridge

    fresnel = np.asarray(model["fresnel"], dtype=np.float64)
    if fresnel.shape != lobes.shape:
        raise InvalidArgument(f"a Fresnel model needs fresnel {lobes.shape} like its lobes; got {fresnel.shape}")
    f0 = bridge.fresnel_f0(ior)
    r = f0 / (1.0 - f0)
    slack = lobes - r * fresnel
    if np.any(slack < -SPLIT_TOLERANCE):
        k, b, c = np.unravel_index(int(np.argmin(slack)), slack.shape)
        raise InvalidArgument(
            f"export-mtlx: lobe {k + 1}'s colour at node {b} ({'RGB'[c]} {lobes[k, b, c]:.4g}) is below "
            f"F0/(1 - F0) = {r:.4g} times its Fresnel colour ({fresnel[k, b, c]:.4g}), so MaterialX's "
            f"dielectric_bsdf cannot carry its Fresnel term (ior {ior:g}); fit it for export "
            "(bridge.fit_material(..., fresnel_ior=..., fresnel_exportable=True), or export-mtlx --fresnel-ior)"
        )
    return ior, r, 1.0 / (1.0 - f0)


def build_document(model, name, lut_file):
    """The MaterialX document (not validated here; see check_document) of a lobe model whose LUT is
    the image file `lut_file` (written into the document as given: relative to the document)."""
    mx = _materialx()
    alphas, _, _ = _model_arrays(model)
    split = fresnel_split(model)
    n_lobes = alphas.size
    n_terms = n_lobes + 1 + (n_lobes if split else 0)  # lut.h: diffuse, K lobes, then K Fresnel terms
    base = element_name(name)
    doc = mx.createDocument()
    doc.setVersionString(MATERIALX_VERSION)
    if split:
        doc.setDocString(
            f"brdfmix fitted material '{name}': Lambert + {n_lobes} GGX lobes, each with a Fresnel term of "
            f"ior {split[0]:g} (Blender's Glossy GGX + Principled specular), colours from a cos(theta_o) lookup "
            f"texture; smith_g {model.get('smith_g', 'height_correlated')}"
        )
    else:
        doc.setDocString(
            f"brdfmix fitted material '{name}': Lambert + {n_lobes} Fresnel-free GGX lobes (Blender's "
            f"Glossy GGX), colours from a cos(theta_o) lookup texture; smith_g "
            f"{model.get('smith_g', 'height_correlated')}"
        )
    graph = doc.addNodeGraph("NG_" + base)

    normal = graph.addNode("normal", "N_world", "vector3")
    normal.setInputValue("space", "world")
    view = graph.addNode("viewdirection", "view_world", "vector3")
    view.setInputValue("space", "world")
    view_unit = graph.addNode("normalize", "view_unit", "vector3")
    view_unit.setConnectedNode("in", view)
    dot = graph.addNode("dotproduct", "N_dot_view", "float")
    dot.setConnectedNode("in1", normal)
    dot.setConnectedNode("in2", view_unit)
    cos_o = graph.addNode("absval", "cos_theta_o", "float")  # |.|: the view vector's sign differs by renderer
    cos_o.setConnectedNode("in", dot)

    def lookup(t, node_name):
        """The colour of LUT term t at cos(theta_o): an image node at v = the centre of t's block of rows."""
        uv = graph.addNode("combine2", f"lut_uv_{t}", "vector2")
        uv.setConnectedNode("in1", cos_o)
        uv.setInputValue("in2", (t + 0.5) / n_terms)
        image = graph.addNode("image", node_name, "color3")
        image.setInputValue("file", str(lut_file), "filename")
        image.setConnectedNode("texcoord", uv)
        image.setInputValue("filtertype", "linear")
        image.setInputValue("uaddressmode", "clamp")
        image.setInputValue("vaddressmode", "clamp")
        return image

    def scaled(colour, factor, node_name):
        node = graph.addNode("multiply", node_name, "color3")
        node.setConnectedNode("in1", colour)
        node.setInputValue("in2", float(factor))
        return node

    def schlick_lobe(k, colour, a):
        bsdf = graph.addNode("generalized_schlick_bsdf", f"lobe{k}", "BSDF")
        bsdf.setConnectedNode("color0", colour)
        bsdf.setConnectedNode("color90", colour)
        bsdf.setInputValue("color82", mx.Color3(1.0, 1.0, 1.0))
        bsdf.setInputValue("roughness", mx.Vector2(a, a))  # GGX alpha = Blender roughness^2
        bsdf.setInputValue("scatter_mode", "R")
        bsdf.setDocString(f"Blender Glossy GGX, roughness {np.sqrt(a):.6g} (alpha {a:.6g})")
        return bsdf

    diffuse_colour = lookup(0, "diffuse_colour")
    diffuse = graph.addNode("oren_nayar_diffuse_bsdf", "diffuse", "BSDF")
    diffuse.setConnectedNode("color", diffuse_colour)
    diffuse.setInputValue("roughness", 0.0)
    bsdfs = [diffuse]
    for k in range(1, n_lobes + 1):
        a = float(alphas[k - 1])
        colour = lookup(k, f"lobe{k}_colour")
        if not split:
            bsdfs.append(schlick_lobe(k, colour, a))
            continue
        # c_k GGX + c_fk S GGX = (c_k - r c_fk) GGX + (c_fk / (1 - F0)) F GGX: the two LUT reads
        # combined per texel are the same expression of the bilinear blend, so this is exact
        ior, r, tint_scale = split
        fresnel_colour = lookup(n_lobes + k, f"lobe{k}_fresnel_colour")
        plain = graph.addNode("subtract", f"lobe{k}_schlick_colour", "color3")
        plain.setConnectedNode("in1", colour)
        plain.setConnectedNode("in2", scaled(fresnel_colour, r, f"lobe{k}_fresnel_f0_part"))
        bsdfs.append(schlick_lobe(k, plain, a))
        dielectric = graph.addNode("dielectric_bsdf", f"lobe{k}_fresnel", "BSDF")
        dielectric.setConnectedNode("tint", scaled(fresnel_colour, tint_scale, f"lobe{k}_fresnel_tint"))
        dielectric.setInputValue("ior", ior)
        dielectric.setInputValue("roughness", mx.Vector2(a, a))
        dielectric.setInputValue("scatter_mode", "R")
        dielectric.setDocString(f"Blender Principled specular (Fresnel term) of lobe {k}, ior {ior:g}")
        bsdfs.append(dielectric)
    total = bsdfs[0]
    for k, bsdf in enumerate(bsdfs[1:], start=1):
        add = graph.addNode("add", f"sum_{k}", "BSDF")
        add.setConnectedNode("in1", total)
        add.setConnectedNode("in2", bsdf)
        total = add
    out = graph.addOutput("out", "BSDF")
    out.setConnectedNode(total)

    surface = doc.addNode("surface", "SR_" + base, "surfaceshader")
    surface.addInput("bsdf", "BSDF").setConnectedOutput(out)
    material = doc.addMaterialNode(base, surface)
    material.setDocString(f"brdfmix material '{name}'")
    return doc


def check_document(doc):
    """(ok, message) of MaterialX's validate() with the standard libraries attached."""
    doc.setDataLibrary(standard_libraries())
    ok, message = doc.validate()
    return bool(ok), message


def _write_atomically(path, write):
    """write(temporary path in the same folder, with the target's extension: the USD and MaterialX
    writers choose the format by it), then rename it onto `path` (core/atomic.py)."""
    with atomic.atomic_path(path, suffix=".tmp" + os.path.splitext(path)[1]) as tmp:
        write(tmp)


def _write_text(path, text):
    atomic.write_text(path, text)


def output_paths(mtlx_path, usd_path=None):
    """The files export() writes: (document, LUT .exr, LUT sidecar .json, USD stage or None)."""
    mtlx_path = os.path.abspath(os.fspath(mtlx_path))
    stem = mtlx_path[:-5] if mtlx_path.lower().endswith(".mtlx") else mtlx_path
    return (
        mtlx_path,
        stem + ".exr",
        stem + ".json",
        None if usd_path is None else os.path.abspath(os.fspath(usd_path)),
    )


def export(model, mtlx_path, name=None, usd_path=None, recipe=None, overwrite=False):
    """Writes the MaterialX document `mtlx_path` of a lobe model (bridge.fit_material / bake's model dict),
    its LUT beside it (STEM.exr + STEM.json, as `brdfmix bake` writes them; STEM the document's file
    name without .mtlx) and, with usd_path, a USD stage (.usda/.usdc/.usd) that references the document
    and binds it to a sphere. Every file is written atomically; existing files are kept unless overwrite.
    name: the material's name in the document (default STEM). -> {mtlx, lut, sidecar, usd, material}"""
    from . import bridge

    fresnel_split(model)  # a model the document cannot carry is refused before anything else
    mx = _materialx()
    mtlx_path = os.path.abspath(os.fspath(mtlx_path))
    if not mtlx_path.lower().endswith(".mtlx"):
        raise InvalidArgument(f"export-mtlx: output '{mtlx_path}' must end in .mtlx")
    folder, stem = os.path.dirname(mtlx_path), os.path.basename(mtlx_path)[:-5]
    if not os.path.isdir(folder):
        raise InvalidArgument(f"export-mtlx: folder '{folder}' does not exist; create it first")
    if not bridge._NAME.match(stem):
        raise InvalidArgument(
            f"export-mtlx: file name '{stem}.mtlx' must be plain (letters, digits, '.', '_', '-', "
            f"' '): the LUT is written beside it as '{stem}.exr'"
        )
    if usd_path is not None:
        usd_path = os.path.abspath(os.fspath(usd_path))
        if os.path.splitext(usd_path)[1].lower() not in (".usda", ".usdc", ".usd"):
            raise argument_error(f"export-mtlx: {KNOB} '{usd_path}' must end in .usda, .usdc or .usd", "usd_path")
        if not os.path.isdir(os.path.dirname(usd_path)):
            raise InvalidArgument(f"export-mtlx: folder '{os.path.dirname(usd_path)}' does not exist; create it first")
        _usd()
    _, lut, sidecar, _ = paths = output_paths(mtlx_path, usd_path)
    existing = [p for p in paths if p is not None and os.path.exists(p)]
    if existing and not overwrite:
        raise argument_error(
            f"export-mtlx: '{existing[0]}' exists; choose another name or pass {KNOB}", "overwrite", "True"
        )
    material = element_name(name if name is not None else stem)
    doc = build_document(model, material, os.path.basename(lut))
    ok, message = check_document(doc)
    if not ok:  # a bug of this module, never the user's input
        raise BrdfmixError(f"export-mtlx: the MaterialX document does not validate: {message.strip()}")
    bridge.bake(model, folder, stem, recipe=recipe, overwrite=overwrite)
    _write_text(mtlx_path, mx.writeToXmlString(doc))
    if usd_path is not None:
        write_usd(usd_path, mtlx_path, material, model)
    return {"mtlx": mtlx_path, "lut": lut, "sidecar": sidecar, "usd": usd_path, "material": material}


def write_usd(usd_path, mtlx_path, material, model):
    """A USD stage: /World/Looks/MATERIAL referencing the MaterialX document's material, a
    UsdPreviewSurface fallback, and /World/sphere bound to it. Written atomically."""
    Sdf, Usd, UsdGeom, UsdShade = _usd()
    alphas, diffuse, lobes = _model_arrays(model)
    stage = Usd.Stage.CreateInMemory()
    stage.SetMetadata("comment", f"brdfmix material '{material}' (MaterialX document {os.path.basename(mtlx_path)})")
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    UsdGeom.Scope.Define(stage, "/World/Looks")
    look = UsdShade.Material.Define(stage, f"/World/Looks/{material}")
    preview = UsdShade.Shader.Define(stage, f"/World/Looks/{material}/PreviewSurface")
    preview.CreateIdAttr("UsdPreviewSurface")
    # the fallback: mean diffuse colour; specular colour = the lobes' colours summed at normal view
    # incidence; roughness = Blender roughness (sqrt alpha) of the strongest lobe
    strongest = int(np.argmax(lobes.mean(axis=(1, 2))))
    rgb = lambda a: tuple(float(x) for x in np.clip(a, 0.0, 1.0))  # noqa: E731
    preview.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(rgb(diffuse.mean(axis=0)))
    preview.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(rgb(lobes[:, -1].sum(axis=0)))
    preview.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(float(np.sqrt(alphas[strongest])))
    preview.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
    look.CreateSurfaceOutput().ConnectToSource(preview.ConnectableAPI(), "surface")
    sphere = UsdGeom.Sphere.Define(stage, "/World/sphere")
    sphere.CreateRadiusAttr(1.0)
    UsdShade.MaterialBindingAPI.Apply(sphere.GetPrim()).Bind(look)
    # The reference is authored on a detached copy of the layer: on the open stage it would be composed
    # at once, and usd-core (no usdMtlx plugin) would warn that it cannot read .mtlx files.
    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.ImportFromString(stage.GetRootLayer().ExportToString())
    rel = os.path.relpath(mtlx_path, os.path.dirname(usd_path)).replace(os.sep, "/")
    layer.GetPrimAtPath(look.GetPath()).referenceList.Prepend(
        Sdf.Reference(rel if rel.startswith(".") else "./" + rel, Sdf.Path(f"{MTLX_ROOT}/{material}"))
    )

    def export_layer(tmp):  # the extension picks the format (.usda text, .usdc/.usd crate)
        if not layer.Export(tmp):
            raise BrdfmixError(f"export-mtlx: USD could not write '{usd_path}'")

    _write_atomically(usd_path, export_layer)
    return usd_path


# MaterialX's shader generators in the PyPI wheel: GLSL (viewers, Maya's and Houdini's viewports), OSL
# (Karma, Arnold, Cycles, RenderMan), MDL (Omniverse RTX, V-Ray), Metal (Apple viewports)
GENERATORS = {
    "genglsl": ("PyMaterialXGenGlsl", "GlslShaderGenerator"),
    "genosl": ("PyMaterialXGenOsl", "OslShaderGenerator"),
    "genmdl": ("PyMaterialXGenMdl", "MdlShaderGenerator"),
    "genmsl": ("PyMaterialXGenMsl", "MslShaderGenerator"),
}


def shader_code(mtlx_path, target="genosl", vertical_flip=None):
    """Source code that MaterialX's shader generator `target` (a key of GENERATORS) makes for the
    document's material: {stage name: source}. vertical_flip: GenOptions.fileTextureVerticalFlip
    (default: True for OSL, whose texture lookups have t = 0 at the image's top, False for GLSL).
    Raises BrdfmixError when the document does not validate or the generator fails."""
    mx = _materialx()
    import MaterialX.PyMaterialXGenShader as mx_gen_shader

    import importlib

    if target not in GENERATORS:
        raise InvalidArgument(f"shader_code: target must be one of {', '.join(GENERATORS)}, got {target!r}")
    module, cls = GENERATORS[target]
    generator = getattr(importlib.import_module("MaterialX." + module), cls).create()
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, os.fspath(mtlx_path))
    materials = doc.getMaterialNodes()  # the document's own (before the libraries are attached)
    ok, message = check_document(doc)
    if not ok:
        raise BrdfmixError(f"'{mtlx_path}' does not validate: {message.strip()}")
    if len(materials) != 1:
        raise BrdfmixError(f"'{mtlx_path}' has {len(materials)} materials; expected one")
    context = mx_gen_shader.GenContext(generator)
    context.registerSourceCodeSearchPath(mx.getDefaultDataSearchPath())
    context.getOptions().fileTextureVerticalFlip = (
        (target == "genosl") if vertical_flip is None else bool(vertical_flip)
    )
    try:
        shader = generator.generate(materials[0].getName(), materials[0], context)
    except Exception as exc:  # noqa: BLE001 (MaterialX raises its own ExceptionShaderGenError)
        raise BrdfmixError(f"{target} could not generate code for '{mtlx_path}': {exc}") from None
    return {shader.getStage(i).getName(): shader.getStage(i).getSourceCode() for i in range(shader.numStages())}


def osl_include_dirs():
    """The folders an OSL compiler needs for GenOsl's code (#include of MaterialX's genosl headers)."""
    mx = _materialx()
    root = mx.getDefaultDataSearchPath().find("libraries")
    return [os.path.join(root.asString(), "stdlib", "genosl", "include")]
