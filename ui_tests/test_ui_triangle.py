"""UI check of Pick in Triangle: Debian's Blender with its interface, under Xvfb, draws the triangle
over the 3D Viewport and takes simulated clicks in it (blender_tests/ui_triangle.py). Fails on any
Python error printed while drawing, unless the screenshot shows the marker's colour at the marker,
or unless the weights follow the click and drag, are kept on release and restored on Esc."""

import re
import shutil
import subprocess
from pathlib import Path

import brdfmix
from test_ui_screenshot import HEIGHT, WIDTH, blender_env, png_size

from brdfmix.core import triangle

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "blender_tests" / "ui_triangle.py"


def test_triangle_draws_and_takes_clicks_in_the_blender_ui(tmp_path):
    blender, xvfb = shutil.which("blender"), shutil.which("xvfb-run")
    assert blender and xvfb, "the UI check needs Debian's Blender and xvfb-run: BRDFMIX_BLENDER=1 bash tools/setup.sh"
    site = tmp_path / "site"
    site.mkdir()
    (site / "brdfmix").symlink_to(Path(brdfmix.__file__).resolve().parent, target_is_directory=True)
    out = tmp_path / "triangle.png"
    env = blender_env(site)
    env.setdefault("BRDFMIX_CACHE_DIR", str(tmp_path / "cache"))
    screen = f"-screen 0 {WIDTH}x{HEIGHT}x24"
    command = [xvfb, "-a", "-s", screen, blender, "--factory-startup", "--enable-event-simulate", "--python"]
    proc = subprocess.run([*command, str(SCRIPT), "--", str(out)], capture_output=True, text=True, timeout=900, env=env)
    output = proc.stdout + proc.stderr
    print(output[-3000:])
    assert proc.returncode == 0, output[-6000:]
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
