"""UI check: Debian's Blender with its interface, under Xvfb, enables the
add-on, builds an atlas with the modal operator, creates a material, moves t, opens the sidebar's
brdfmix tab and takes a screenshot (blender_tests/ui_screenshot.py). Fails on any Python error
printed while drawing, and fails (does not skip) when Blender or xvfb-run is missing: tools/setup.sh
installs both with BRDFMIX_BLENDER=1 (tools/test.sh does)."""

import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import brdfmix

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "blender_tests" / "ui_screenshot.py"
WIDTH, HEIGHT = 1600, 1200


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24]), len(data)


def blender_env(site):
    """The environment for Debian's Blender: its embedded Python finds its standard library from the
    `python3` on PATH, so a virtual environment's or pyenv's interpreter first on PATH (as when
    pytest runs from one) would hide the system's numpy; those PATH entries are dropped."""

    def foreign(entry):
        path = Path(entry)
        return (path.parent / "pyvenv.cfg").is_file() or ".pyenv" in path.parts

    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith("PYENV") and k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")
    }
    env["PATH"] = os.pathsep.join(e for e in os.environ.get("PATH", "").split(os.pathsep) if e and not foreign(e))
    env["BRDFMIX_SITE"] = str(site)
    return env


def run_ui_script(script, out, tmp_path):
    """Runs a blender_tests UI script in Debian's Blender under Xvfb -> (return code, output). Blender's
    Python sees only the brdfmix package this test imported (source tree or installed). A crash
    report Blender writes (its temporary folder is tmp_path/tmp) is appended to the output."""
    blender, xvfb = shutil.which("blender"), shutil.which("xvfb-run")
    assert blender and xvfb, (
        "the UI check needs Debian's Blender and xvfb-run: BRDFMIX_BLENDER=1 bash tools/setup.sh installs them"
    )
    site = tmp_path / "site"
    site.mkdir()
    (site / "brdfmix").symlink_to(Path(brdfmix.__file__).resolve().parent, target_is_directory=True)
    env = blender_env(site)
    env.setdefault("BRDFMIX_CACHE_DIR", str(tmp_path / "cache"))
    env["TMPDIR"] = str(tmp_path / "tmp")
    (tmp_path / "tmp").mkdir()
    screen = f"-screen 0 {WIDTH}x{HEIGHT}x24"
    command = [xvfb, "-a", "-s", screen, blender, "--factory-startup", "--enable-event-simulate", "--python"]
    proc = subprocess.run([*command, str(script), "--", str(out)], capture_output=True, text=True, timeout=900, env=env)
    output = proc.stdout + proc.stderr
    for report in sorted((tmp_path / "tmp").glob("*.crash.txt")):
        output += f"\n--- {report.name} ---\n" + report.read_text(errors="replace")
    print(output[-3000:])
    return proc.returncode, output


def test_panel_draws_in_the_blender_ui_without_python_errors(tmp_path):
    out = tmp_path / "panel.png"
    returncode, output = run_ui_script(SCRIPT, out, tmp_path)
    assert returncode == 0, output[-6000:]
    assert "Traceback (most recent call last)" not in output, output[-6000:]
    assert "brdfmix-ui: OK" in output and "brdfmix-ui: ERROR" not in output
    assert "brdfmix-ui: listed 78 materials" in output
    assert "brdfmix-ui: modal Build Atlas started" in output and "brdfmix-ui: brdfmix tab shown" in output
    tags = int(re.search(r"brdfmix-ui: atlas built: (\d+) cluster tags", output).group(1))
    assert tags >= 2  # the list shows the atlas' clusters
    assert re.search(r"live t applied: t = 0\.600 applied in \d+ ms", output)
    draws = int(re.search(r"brdfmix-ui: draws of the sidebar panel: (\d+)", output).group(1))
    assert draws >= 1
    (w, h), size = png_size(out)
    shot = re.search(r"brdfmix-ui: screenshot (\d+) x (\d+) \(the 3D Viewport of a (\d+) x (\d+) window\)", output)
    assert shot, output[-3000:]
    assert (w, h) == (int(shot.group(1)), int(shot.group(2))) and (int(shot.group(3)), int(shot.group(4))) == (
        WIDTH,
        HEIGHT,
    )
    assert w > 800 and h > 600 and size > 50_000  # a real screen, not an empty image
