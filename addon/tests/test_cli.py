"""The command line: --json output that scripts parse, one-line errors with exit status 1."""

import json
import subprocess
import sys

import numpy as np
import pytest

from brdfmix.core.native import native


def run(*args):
    return subprocess.run([sys.executable, "-m", "brdfmix", *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    rng = np.random.default_rng(5)
    for name in ("matte-grey", "shiny-red"):
        values = rng.uniform(0.01, 1.0, (3, 90, 90, 180)).astype(np.float32)
        native.write_merl(d / f"{name}.binary", values, np.ones((90, 90, 180), np.uint8))
    return d


def test_list_json(folder):
    r = run("list", folder, "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["kind"] == "merl" and data["count"] == 2
    assert [m["name"] for m in data["materials"]] == ["matte-grey", "shiny-red"]


def test_info_json(folder):
    data = json.loads(run("info", folder / "shiny-red.binary", "--json").stdout)
    values, valid = native.read_merl(folder / "shiny-red.binary")
    assert data["valid_samples"] == int(valid.sum()) == 1458000
    assert data["channels"][0]["max"] == pytest.approx(float(values[0].max()))


def test_export_and_refuse_overwrite(folder, tmp_path):
    out = tmp_path / "x.binary"
    r = run("export", folder, "matte-grey", "-o", out, "--json")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == (folder / "matte-grey.binary").read_bytes()
    r = run("export", folder, "matte-grey", "-o", out)
    assert r.returncode == 1 and "exists" in r.stderr and "Traceback" not in r.stderr


def test_slices_sheet_is_a_png_of_the_right_size(folder, tmp_path):
    out = tmp_path / "sheet.png"
    r = run("slices", folder, "-o", out, "--columns", "2", "--cell", "64", "--json", "-q")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["materials"] == ["matte-grey", "shiny-red"]
    img = native.read_image(str(out))
    assert img.shape[1] == 2 * (64 + 4) + 4 and img.shape[2] == 3
    assert img.max() > 0.2  # the slices were drawn, not left background


@pytest.mark.parametrize(
    "args, words",
    [
        (("list", "/no/such/folder"), "no such database"),
        (("export", "DB", "nope", "-o", "/tmp/x.binary"), "no material named 'nope'"),
        (("info", "/no/such/file.binary"), "no such database"),
    ],
)
def test_errors_are_one_line_without_traceback(folder, args, words):
    args = [str(folder) if a == "DB" else a for a in args]
    r = run(*args)
    assert r.returncode == 1
    assert words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_help_for_every_command():
    for cmd in ("list", "info", "export", "slices"):
        r = run(cmd, "--help")
        assert r.returncode == 0 and "--json" in r.stdout
