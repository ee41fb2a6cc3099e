"""The Principled-like baseline material (core/principled_fit.py) from plain nodes:
Diffuse(base) + Glossy GGX(roughness) whose colour is Schlick's Fresnel on the view angle,
F = F0 + (1 - F0) (1 - dot(Normal, Incoming))^5 (Math + Vector Math nodes). Not the Principled BSDF:
that one applies Fresnel on the half-vector angle and a retro-reflective Disney diffuse, so its
parameters would not mean what the fit means."""

import bpy

from . import compat


def new_material(name, base, f0, roughness, distribution="GGX"):
    """A material: base, f0 RGB (3,), roughness = sqrt(GGX alpha)."""
    material = bpy.data.materials.new(name)
    compat.enable_nodes(material)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    for node in list(nodes):
        nodes.remove(node)
    geometry = nodes.new("ShaderNodeNewGeometry")
    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    links.new(geometry.outputs["Normal"], dot.inputs[0])
    links.new(geometry.outputs["Incoming"], dot.inputs[1])
    one_minus = nodes.new("ShaderNodeMath")
    one_minus.operation = "SUBTRACT"
    one_minus.use_clamp = True
    one_minus.inputs[0].default_value = 1.0
    links.new(dot.outputs["Value"], one_minus.inputs[1])
    pow5 = nodes.new("ShaderNodeMath")
    pow5.operation = "POWER"
    links.new(one_minus.outputs["Value"], pow5.inputs[0])
    pow5.inputs[1].default_value = 5.0
    fresnel = nodes.new("ShaderNodeVectorMath")  # s * (1 - F0) + F0
    fresnel.operation = "MULTIPLY_ADD"
    links.new(pow5.outputs["Value"], fresnel.inputs[0])
    fresnel.inputs[1].default_value = tuple(1.0 - float(x) for x in f0)
    fresnel.inputs[2].default_value = tuple(float(x) for x in f0)
    glossy = nodes.new("ShaderNodeBsdfGlossy")
    glossy.distribution = distribution
    glossy.inputs["Roughness"].default_value = float(roughness)
    links.new(fresnel.outputs["Vector"], glossy.inputs["Color"])
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    diffuse.inputs["Color"].default_value = (*(float(x) for x in base), 1.0)
    add = nodes.new("ShaderNodeAddShader")
    links.new(diffuse.outputs["BSDF"], add.inputs[0])
    links.new(glossy.outputs["BSDF"], add.inputs[1])
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(add.outputs["Shader"], output.inputs["Surface"])
    return material
