"""brdfmix's native module inside Blender, next to Blender's own OpenImageIO / OpenEXR / libstdc++:
bpy is imported first (conftest), then the module. It must load the libraries its wheel carries (not
the system's), export nothing but its Python entry point (so neither side can interpose on the
other's symbols), and exchange EXR files with Blender both ways, pixel for pixel."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import bpy
from brdfmix.core.native import native


def loaded_libraries():
    """Paths of the shared objects mapped into this process (Linux: /proc/self/maps)."""
    with open("/proc/self/maps") as f:
        return {line.split()[-1] for line in f if "/" in line.split()[-1] and ".so" in line}


pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/maps (Linux)")


def test_the_module_uses_the_libraries_its_wheel_carries():
    module = os.path.realpath(native.__file__)
    libs = os.path.join(os.path.dirname(module), "libs")
    mapped = {os.path.realpath(p) for p in loaded_libraries()}
    assert module in mapped
    # auditwheel's copy (brdfmix/libs/libgmp-<hash>.so.N), whatever copy Blender has mapped itself
    ours = [p for p in mapped if os.path.dirname(p) == libs and os.path.basename(p).startswith("libgmp")]
    assert ours, f"the wheel's libgmp is not loaded; mapped: {sorted(p for p in mapped if 'gmp' in p)}"
    # libstdc++ and zlib are linked in, and HDF5 is read by brdfmix's own code: the wheel carries none
    assert not [p for p in os.listdir(libs) if p.startswith(("libstdc++", "libz-", "libz.", "libhdf5"))]


@pytest.mark.skipif(shutil.which("nm") is None, reason="needs binutils' nm")
def test_the_module_exports_only_its_python_entry_point():
    out = subprocess.run(
        ["nm", "-D", "--defined-only", os.path.realpath(native.__file__)], capture_output=True, text=True, check=True
    ).stdout
    exported = sorted(line.split()[-1] for line in out.splitlines() if line.split() and line.split()[-2] in "TDBVWiu")
    assert exported == ["PyInit__native"], exported[:20]


def test_an_exr_written_by_brdfmix_is_read_by_blender_pixel_for_pixel(tmp_path):
    h, w = 5, 7
    rng = np.random.default_rng(11)
    pixels = rng.uniform(-0.5, 40.0, (h, w, 4)).astype(np.float32)  # HDR, negative and alpha values too
    path = tmp_path / "from_brdfmix.exr"
    native.write_image(str(path), pixels)
    image = bpy.data.images.load(str(path))
    image.colorspace_settings.is_data = True  # no view transform on the values
    assert tuple(image.size) == (w, h) and image.channels == 4 and image.is_float
    got = np.array(image.pixels[:], dtype=np.float32).reshape(h, w, 4)[::-1]  # Blender: bottom row first
    bpy.data.images.remove(image)
    np.testing.assert_array_equal(got, pixels)


def test_an_exr_written_by_blender_is_read_by_brdfmix(tmp_path):
    h, w = 6, 4
    rng = np.random.default_rng(12)
    pixels = rng.uniform(0.0, 8.0, (h, w, 4)).astype(np.float32)
    image = bpy.data.images.new("from_blender", width=w, height=h, alpha=True, float_buffer=True)
    image.colorspace_settings.is_data = True
    image.pixels.foreach_set(pixels[::-1].ravel())
    path = tmp_path / "from_blender.exr"
    image.filepath_raw = str(path)
    image.file_format = "OPEN_EXR"
    image.save()
    bpy.data.images.remove(image)
    back = np.asarray(native.read_image(str(path)))
    assert back.shape == (h, w, 4)
    # Blender saves float images as half by default in some versions: compare at half precision
    np.testing.assert_allclose(back, pixels, rtol=1e-3, atol=1e-3)
    # and our own round trip of the same pixels is exact
    native.write_image(str(tmp_path / "again.exr"), back)
    np.testing.assert_array_equal(np.asarray(native.read_image(str(tmp_path / "again.exr"))), back)
