"""The render bridge inside Blender: a node group that evaluates a fitted lobe model
(docs/BLENDER.md; native/include/brdfmix/fit/lut.h for the texture layout):

    cos(theta_o) = dot(Normal, Incoming)
    colour_t     = LUT(u = cos(theta_o), v = (t + 0.5) / T)       t = 0 diffuse, 1..K lobes, K + 1 sheen
    BSDF         = Diffuse(colour_0) + sum_k Glossy_GGX(colour_k, roughness = sqrt(alpha_k))
                   [+ Velvet(colour_{K+1}, sigma)]                T = K + 1, or K + 2 with the sheen lobe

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


def build_node_group(name, image, alphas, distribution="GGX", sheen_sigma=0.0):
    """A shader node group with one output 'BSDF' for a model of len(alphas) lobes read from `image`.

    alphas: GGX alpha per lobe (Blender roughness = sqrt(alpha)); distribution: 'GGX' or 'MULTI_GGX'
    (must be the one the fit used); sheen_sigma > 0: the model's Ashikhmin velvet lobe (the LUT's last
    term), built by compat.new_velvet_bsdf for this Blender."""
    sheen_sigma = float(sheen_sigma or 0.0)
    n_terms = len(alphas) + 1 + (1 if sheen_sigma > 0 else 0)
    tree = bpy.data.node_groups.new(GROUP_PREFIX + name, "ShaderNodeTree")
    compat.new_group_socket(tree, "BSDF", "OUTPUT", "NodeSocketShader")
    nodes, links = tree.nodes, tree.links
    out = nodes.new("NodeGroupOutput")
    out.location = (900, 0)
    geometry = nodes.new("ShaderNodeNewGeometry")
    geometry.location = (-800, 0)
    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    dot.location = (-600, 0)
    links.new(geometry.outputs["Normal"], dot.inputs[0])
    links.new(geometry.outputs["Incoming"], dot.inputs[1])
    cos_theta_o = dot.outputs["Value"]

    shaders = []
    for t in range(n_terms):
        uv = nodes.new("ShaderNodeCombineXYZ")
        uv.location = (-400, -220 * t)
        links.new(cos_theta_o, uv.inputs["X"])
        uv.inputs["Y"].default_value = (t + 0.5) / n_terms  # the centre of term t's block of rows
        tex = nodes.new("ShaderNodeTexImage")
        tex.location = (-200, -220 * t)
        tex.image = image
        tex.interpolation = "Linear"
        tex.extension = "EXTEND"
        is_sheen = sheen_sigma > 0 and t == n_terms - 1
        tex.label = "diffuse colour" if t == 0 else ("sheen colour" if is_sheen else f"lobe {t} colour")
        links.new(uv.outputs["Vector"], tex.inputs["Vector"])
        if t == 0:
            bsdf = nodes.new("ShaderNodeBsdfDiffuse")
            bsdf.inputs["Roughness"].default_value = 0.0  # Lambert, as fitted (EEVEE's diffuse is Lambert)
        elif is_sheen:
            bsdf = compat.new_velvet_bsdf(nodes, sheen_sigma)
        else:
            bsdf = nodes.new("ShaderNodeBsdfGlossy")
            bsdf.distribution = distribution
            bsdf.inputs["Roughness"].default_value = math.sqrt(alphas[t - 1])
        bsdf.location = (100, -220 * t)
        links.new(tex.outputs["Color"], bsdf.inputs["Color"])
        shaders.append(bsdf.outputs["BSDF"])

    total = shaders[0]
    for k, shader in enumerate(shaders[1:]):
        add = nodes.new("ShaderNodeAddShader")
        add.location = (400 + 100 * k, -100 * k)
        links.new(total, add.inputs[0])
        links.new(shader, add.inputs[1])
        total = add.outputs["Shader"]
    links.new(total, out.inputs["BSDF"])
    return tree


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
