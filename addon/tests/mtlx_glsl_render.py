"""Renders an exported MaterialX document with MaterialX's own GLSL renderer (PyPI's materialx:
GenGlsl + MaterialXRenderGlsl, an OpenGL context through GLX, so run it under `xvfb-run -a`): a unit
sphere (a 128 x 256 UV mesh written here) seen along -z by an orthographic camera 1000 units away
(MaterialX's view vector is the direction to the camera's position; from that far it is the
orthographic one to 0.06 degrees), framed as brdfmix's renderer frames it, lit by one
directional_light and no environment.

    xvfb-run -a python mtlx_glsl_render.py DOC.mtlx OUT.npy SIZE DX,DY,DZ IRRADIANCE

DX,DY,DZ: the direction to the light in the camera frame (+z towards the viewer). OUT.npy: (SIZE, SIZE,
4) float32 linear RGBA, top row first. MaterialX's stb image loader has no EXR reader, so each LUT is
written beside the document as a Radiance .hdr (RGBE: a shared 8-bit mantissa) and the document's
image nodes point to it. Its rows are written bottom row first: stb hands rows to OpenGL in file order
and OpenGL puts the first at v = 0, the bottom the document addresses (MaterialX's hosts flip on
load). A test helper (addon/tests/test_mtlx_glsl.py runs it), not part of the add-on."""

import math
import os
import sys

import numpy as np

import MaterialX as mx
from MaterialX import PyMaterialXGenGlsl as mx_gen_glsl
from MaterialX import PyMaterialXGenShader as mx_gen_shader
from MaterialX import PyMaterialXRender as mx_render
from MaterialX import PyMaterialXRenderGlsl as mx_render_glsl

MARGIN = 0.02  # bridge.MARGIN: the frame's border, a fraction of the radius
CAMERA_DISTANCE = 1000.0


def write_sphere_obj(path, n_lat=128, n_lon=256):
    """A unit UV sphere with per-vertex normals (= positions) and texture coordinates."""
    rows = []
    for i in range(n_lat + 1):
        theta = math.pi * i / n_lat
        for j in range(n_lon + 1):
            phi = 2 * math.pi * j / n_lon
            rows.append((math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi), j, i))
    with open(path, "w", encoding="ascii") as f:
        f.writelines("v %.7f %.7f %.7f\n" % r[:3] for r in rows)
        f.writelines("vt %.7f %.7f\n" % (r[3] / n_lon, 1 - r[4] / n_lat) for r in rows)
        f.writelines("vn %.7f %.7f %.7f\n" % r[:3] for r in rows)
        for i in range(n_lat):
            for j in range(n_lon):
                a, b = i * (n_lon + 1) + j + 1, (i + 1) * (n_lon + 1) + j + 1
                f.write(f"f {a}/{a}/{a} {b}/{b}/{b} {b + 1}/{b + 1}/{b + 1}\n")
                f.write(f"f {a}/{a}/{a} {b + 1}/{b + 1}/{b + 1} {a + 1}/{a + 1}/{a + 1}\n")


def write_hdr(path, rgb):
    """rgb (h, w, 3) >= 0 as an uncompressed Radiance RGBE file, rows in the array's order."""
    h, w, _ = rgb.shape
    peak = np.max(rgb, axis=2)
    lit = peak > 1e-30
    exponent = np.where(lit, np.floor(np.log2(np.where(lit, peak, 1.0))) + 1, 0)
    out = np.zeros((h, w, 4), np.uint8)
    out[..., :3] = np.clip(np.floor(rgb * np.where(lit, 256.0 / np.exp2(exponent), 0.0)[..., None]), 0, 255)
    out[..., 3] = np.where(lit, exponent + 128, 0)
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {h} +X {w}\n".encode("ascii"))
        f.write(out.tobytes())


def read_exr_rgb(path):
    """The LUT's pixels, top row first (brdfmix's reader, so the EXR is read as the add-on reads it)."""
    from brdfmix.core.native import native

    return np.asarray(native.read_image(path), dtype=np.float64)[..., :3]


def render(doc_path, size, direction, irradiance):
    folder = os.path.dirname(os.path.abspath(doc_path))
    search = mx.getDefaultDataSearchPath()
    search.append(mx.FilePath(folder))
    library = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), search, library)
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, doc_path)
    for graph in doc.getNodeGraphs():  # the document's own graphs, before the library is imported
        for node in graph.getNodes():
            if node.getCategory() == "image" and node.getInput("file").getValueString().endswith(".exr"):
                exr = os.path.join(folder, node.getInput("file").getValueString())
                hdr = exr[:-4] + ".glsl.hdr"
                write_hdr(hdr, read_exr_rgb(exr)[::-1])
                node.setInputValue("file", os.path.basename(hdr), "filename")
    doc.importLibrary(library)

    lights = mx.createDocument()
    lights.importLibrary(library)
    sun = lights.addNode("directional_light", "sun", "lightshader")
    d = np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction)
    sun.setInputValue("direction", mx.Vector3(*(-d)))  # the direction the light travels
    sun.setInputValue("color", mx.Color3(1.0, 1.0, 1.0))
    sun.setInputValue("intensity", float(irradiance))

    generator = mx_gen_glsl.GlslShaderGenerator.create()
    context = mx_gen_shader.GenContext(generator)
    context.registerSourceCodeSearchPath(search)
    options = context.getOptions()
    options.hwMaxActiveLightSources = 1
    options.hwShadowMap = False
    options.fileTextureVerticalFlip = False
    options.targetColorSpaceOverride = "lin_rec709"
    light_handler = mx_render.LightHandler.create()
    light_handler.registerLights(lights, [sun], context)
    light_handler.setLightSources([sun])
    light_handler.setIndirectLighting(False)  # else a default environment lights the sphere too
    material = doc.getMaterialNodes()[0]
    shader = generator.generate(material.getName(), material, context)

    renderer = mx_render_glsl.GlslRenderer.create(size, size, mx_render.BaseType.FLOAT)
    renderer.initialize()
    images = mx_render_glsl.GLTextureHandler.create(mx_render.StbImageLoader.create())
    images.setSearchPath(search)
    renderer.setImageHandler(images)
    renderer.setLightHandler(light_handler)
    mesh = os.path.join(folder, "glsl_sphere.obj")
    write_sphere_obj(mesh)
    geometry = renderer.getGeometryHandler()
    geometry.addLoader(mx_render.TinyObjLoader.create())
    geometry.clearGeometry()
    if not geometry.loadGeometry(mx.FilePath(mesh), False):
        raise RuntimeError(f"MaterialX could not load {mesh}")
    camera = renderer.getCamera()
    camera.setViewMatrix(mx.Matrix44.createTranslation(mx.Vector3(0.0, 0.0, -CAMERA_DISTANCE)))
    s = 1.0 + MARGIN
    camera.setProjectionMatrix(
        mx_render.Camera.createOrthographicMatrix(-s, s, -s, s, CAMERA_DISTANCE - 10, CAMERA_DISTANCE + 10)
    )
    renderer.createProgram(shader)
    renderer.validateInputs()
    renderer.render()
    image = renderer.captureImage(None)
    w, h = image.getWidth(), image.getHeight()
    pixels = np.array([[list(image.getTexelColor(x, y)) for x in range(w)] for y in range(h)], dtype=np.float32)
    return pixels[::-1]  # OpenGL's rows start at the bottom


def main(argv):
    doc_path, out, size, direction, irradiance = argv
    pixels = render(doc_path, int(size), [float(x) for x in direction.split(",")], float(irradiance))
    np.save(out, pixels)


if __name__ == "__main__":
    main(sys.argv[1:])
