"""The render bridge inside Blender: a node group that evaluates a fitted lobe model
(docs/BLENDER.md; native/include/brdfmix/fit/lut.h for the texture layout):

    cos(theta_o) = dot(Normal, Incoming)
    colour_t     = LUT(u = cos(theta_o), v = (t + 0.5) / T)       t = 0 diffuse, 1..K lobes, then the
                                                                  sheen lobe, then K Fresnel terms
    BSDF         = Diffuse(colour_0) + sum_k Glossy_GGX(colour_k, roughness = sqrt(alpha_k))
                   [+ Velvet(colour_sheen, sigma)]

With Fresnel terms (c_fk multiplying GGX_k S(L.H; ior), renderable: check_fresnel_renderable) lobe k
becomes, with w = max channel of c_fk, C = 1 - c_fk / w and g = c_k - (w - c_fk),

    Glossy_GGX(g) + Mix Shader(fac w, nothing, Principled(C))   (Principled = mix(C, 1, S) GGX_k)
    = (g + w C) GGX_k + w (1 - C) S GGX_k = c_k GGX_k + c_fk S GGX_k

(the Mix Shader scales its one linked closure by the saturated factor: svm_node_mix_closure).

The LUT image (float EXR, Non-Color, Linear filter, Extend) is packed into the .blend so a saved file
renders without the texture file."""

import math

import bpy

from . import compat

GROUP_PREFIX = "brdfmix "


def load_lut_image(exr_path, name=None, pack=True):
    """Loads (or reloads) the LUT as a Non-Color float image and packs it."""
    image = bpy.data.images.load(str(exr_path), check_existing=False)
    if name:
        image.name = name
    image.colorspace_settings.name = compat.non_color_space()
    image.alpha_mode = "NONE"
    if pack:
        image.pack()
    return image


# Fresnel colours below this count as zero: C = 1 - c_f / max(w, W_FLOOR) stays finite (EEVEE's GLSL
# has no safe division) and the Mix factor w is then below any visible contribution.
W_FLOOR = 1e-6


def build_node_group(name, image, alphas, distribution="GGX", sheen_sigma=0.0, fresnel_ior=0.0):
    """A shader node group with one output 'BSDF' for a model of len(alphas) lobes read from `image`.

    alphas: GGX alpha per lobe (Blender roughness = sqrt(alpha)); distribution: 'GGX' or 'MULTI_GGX'
    (must be the one the fit used); sheen_sigma > 0: the model's Ashikhmin velvet lobe, built by
    compat.new_velvet_bsdf for this Blender; fresnel_ior > 0: the model's K Fresnel terms (the LUT's
    last K terms), each as a Mix Shader of compat.new_fresnel_principled."""
    tree = bpy.data.node_groups.new(GROUP_PREFIX + name, "ShaderNodeTree")
    compat.new_group_socket(tree, "BSDF", "OUTPUT", "NodeSocketShader")
    _fill(tree, image, alphas, distribution, sheen_sigma, fresnel_ior)
    return tree


def rebuild_node_group(tree, image, alphas, distribution="GGX", sheen_sigma=0.0, fresnel_ior=0.0):
    """Replaces the nodes of a group made by build_node_group with those of another model layout
    (lobe count, sheen, Fresnel terms): the same datablock, so every material using it follows; its
    'BSDF' output stays."""
    tree.nodes.clear()
    _fill(tree, image, alphas, distribution, sheen_sigma, fresnel_ior)
    return tree


def _fill(tree, image, alphas, distribution, sheen_sigma, fresnel_ior):
    """The nodes of build_node_group in an empty tree that has its 'BSDF' output."""
    sheen_sigma = float(sheen_sigma or 0.0)
    fresnel_ior = float(fresnel_ior or 0.0)
    n_lobes = len(alphas)
    n_terms = n_lobes + 1 + (1 if sheen_sigma > 0 else 0) + (n_lobes if fresnel_ior > 0 else 0)
    nodes, links = tree.nodes, tree.links
    out = nodes.new("NodeGroupOutput")
    out.location = (1500, 0)
    geometry = nodes.new("ShaderNodeNewGeometry")
    geometry.location = (-800, 0)
    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    dot.location = (-600, 0)
    links.new(geometry.outputs["Normal"], dot.inputs[0])
    links.new(geometry.outputs["Incoming"], dot.inputs[1])
    cos_theta_o = dot.outputs["Value"]

    def lookup(t, label):
        """The colour of term t at cos(theta_o): an Image Texture at v = the centre of t's rows."""
        uv = nodes.new("ShaderNodeCombineXYZ")
        uv.location = (-400, -220 * t)
        links.new(cos_theta_o, uv.inputs["X"])
        uv.inputs["Y"].default_value = (t + 0.5) / n_terms
        tex = nodes.new("ShaderNodeTexImage")
        tex.location = (-200, -220 * t)
        tex.image = image
        tex.interpolation = "Linear"
        tex.extension = "EXTEND"
        tex.label = label
        links.new(uv.outputs["Vector"], tex.inputs["Vector"])
        return tex.outputs["Color"]

    def op_node(op, a, b, y, vector=False):
        node = nodes.new("ShaderNodeVectorMath" if vector else "ShaderNodeMath")
        node.operation = op
        node.location = (300, y)
        for socket, value in zip(node.inputs, (a, b)):
            if isinstance(value, (int, float, tuple)):
                socket.default_value = value
            else:
                links.new(value, socket)
        return node.outputs["Vector" if vector else "Value"]

    def glossy(colour, alpha, y):
        bsdf = nodes.new("ShaderNodeBsdfGlossy")
        bsdf.distribution = distribution
        bsdf.inputs["Roughness"].default_value = math.sqrt(alpha)
        bsdf.location = (700, y)
        links.new(colour, bsdf.inputs["Color"])
        return bsdf.outputs["BSDF"]

    def fresnel_lobe(colour, fresnel, alpha, y):
        """Glossy(g) + Mix(w, nothing, Principled(C)): c_k GGX + c_f S GGX (module docstring)."""
        sep = nodes.new("ShaderNodeSeparateColor")
        sep.location = (100, y)
        links.new(fresnel, sep.inputs["Color"])
        w = op_node("MAXIMUM", op_node("MAXIMUM", sep.outputs[0], sep.outputs[1], y), sep.outputs[2], y)
        ratio = op_node("DIVIDE", fresnel, op_node("MAXIMUM", w, W_FLOOR, y), y, vector=True)
        c = op_node("SUBTRACT", (1.0, 1.0, 1.0), ratio, y, vector=True)
        g = op_node("SUBTRACT", op_node("ADD", colour, fresnel, y, vector=True), w, y, vector=True)
        g = op_node("MAXIMUM", g, (0.0, 0.0, 0.0), y, vector=True)  # >= 0 up to the check's tolerance
        principled, socket, scale = compat.new_fresnel_principled(nodes, fresnel_ior, math.sqrt(alpha), distribution)
        principled.location = (700, y - 110)
        if scale != 1.0:
            scaled = nodes.new("ShaderNodeVectorMath")
            scaled.operation = "SCALE"
            scaled.location = (500, y - 110)
            links.new(c, scaled.inputs[0])
            scaled.inputs["Scale"].default_value = scale
            c = scaled.outputs["Vector"]
        links.new(c, socket)
        mix = nodes.new("ShaderNodeMixShader")
        mix.location = (1000, y)
        links.new(w, mix.inputs["Fac"])
        links.new(principled.outputs["BSDF"], mix.inputs[2])  # inputs[1] unlinked: no closure
        add = nodes.new("ShaderNodeAddShader")
        add.location = (1100, y)
        links.new(glossy(g, alpha, y), add.inputs[0])
        links.new(mix.outputs["Shader"], add.inputs[1])
        return add.outputs["Shader"]

    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert, as fitted (EEVEE's diffuse is Lambert)
    diffuse.location = (700, 0)
    links.new(lookup(0, "diffuse colour"), diffuse.inputs["Color"])
    shaders = [diffuse.outputs["BSDF"]]
    fresnel0 = n_lobes + 1 + (1 if sheen_sigma > 0 else 0)  # the first Fresnel term's index
    for k in range(n_lobes):
        colour = lookup(k + 1, f"lobe {k + 1} colour")
        if fresnel_ior > 0:
            fresnel = lookup(fresnel0 + k, f"lobe {k + 1} Fresnel colour")
            shaders.append(fresnel_lobe(colour, fresnel, alphas[k], -220 * (k + 1)))
        else:
            shaders.append(glossy(colour, alphas[k], -220 * (k + 1)))
    if sheen_sigma > 0:
        bsdf = compat.new_velvet_bsdf(nodes, sheen_sigma)
        bsdf.location = (700, -220 * (n_lobes + 1))
        links.new(lookup(n_lobes + 1, "sheen colour"), bsdf.inputs["Color"])
        shaders.append(bsdf.outputs["BSDF"])

    total = shaders[0]
    for k, shader in enumerate(shaders[1:]):
        add = nodes.new("ShaderNodeAddShader")
        add.location = (1200 + 30 * k, -100 * k)
        links.new(total, add.inputs[0])
        links.new(shader, add.inputs[1])
        total = add.outputs["Shader"]
    links.new(total, out.inputs["BSDF"])


def surface_material(name, node_type):
    """A new material whose surface is one new node of `node_type` -> (material, that node); the node's
    first output is linked to the Material Output's Surface once it has one (see link_surface)."""
    material = bpy.data.materials.new(name)
    compat.enable_nodes(material)
    nodes = material.node_tree.nodes
    for node in list(nodes):
        nodes.remove(node)
    node = nodes.new(node_type)
    node.location = (0, 0)
    output = nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    link_surface(material, node)
    return material, node


def link_surface(material, node):
    """Links the node's first output (if any) to the material's output Surface."""
    output = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    if node.outputs:
        material.node_tree.links.new(node.outputs[0], output.inputs["Surface"])


def new_material(name, group):
    """A material whose surface is the node group."""
    material, group_node = surface_material(name, "ShaderNodeGroup")
    group_node.node_tree = group
    link_surface(material, group_node)
    return material
