"""UI check of Pick in Triangle: Debian's Blender with its interface, under Xvfb, draws the triangle
over the 3D Viewport and takes simulated clicks in it (blender_tests/ui_triangle.py). Fails on any
Python error printed while drawing, unless the screenshot shows the marker's colour at the marker,
or unless the weights follow the click and drag, are kept on release and restored on Esc."""

import re
from pathlib import Path

from test_ui_screenshot import HEIGHT, WIDTH, png_size, run_ui_script

from brdfmix.core import triangle

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "blender_tests" / "ui_triangle.py"


def test_triangle_draws_and_takes_clicks_in_the_blender_ui(tmp_path):
    out = tmp_path / "triangle.png"
    returncode, output = run_ui_script(SCRIPT, out, tmp_path)
    assert returncode == 0, output[-6000:]
    assert "Traceback (most recent call last)" not in output, output[-6000:]
    assert "brdfmix-ui: OK" in output and "brdfmix-ui: ERROR" not in output
    assert "brdfmix-ui: Pick in Triangle started" in output
    assert int(re.search(r"brdfmix-ui: triangle draws: (\d+)", output).group(1)) >= 1
    rgba = re.search(r"brdfmix-ui: marker pixel rgba \(([^)]*)\)", output).group(1)
    got = [float(c) for c in rgba.split(",")]
    assert max(abs(g - w) for g, w in zip(got[:3], triangle.MARKER[:3])) < 0.05, got  # the marker is drawn there
    assert "after click, drag and release: weights [0.2, 0.2, 0.6]" in output
    assert "sliders 0.2 0.2" in output
    assert "while pressed on A: weights [1.0, 0.0, 0.0]" in output
    assert "after Esc: weights [0.2, 0.2, 0.6]" in output
    assert png_size(out)[0] == (WIDTH, HEIGHT)
