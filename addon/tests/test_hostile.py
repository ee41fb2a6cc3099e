"""Hostile and damaged files and arguments: every one is refused with
brdfmix's typed error naming the file and the field, nothing changes on disk, and from the CLI each
gives one line and exit status 1 in a process that stays under 300 MB resident (measured with
resource.getrusage in a wrapper process; no wall-time asserts)."""

import json
import os
import signal
import stat
import subprocess
import sys

import numpy as np
import pytest

import brdfmix
from brdfmix.core import atomic
from brdfmix.core.atlas import Atlas
from hostile_files import bit_flips, hostile_atlases

RSS_LIMIT_KB = 300 * 1024
SMALL = ["alum-bronze", "blue-acrylic", "gold-paint", "nylon"]

_WRAPPER = (
    "import json, resource, subprocess, sys\n"
    "r = subprocess.run([sys.executable, '-m', 'brdfmix'] + sys.argv[1:], capture_output=True, text=True)\n"
    "print(json.dumps({'rc': r.returncode, 'out': r.stdout, 'err': r.stderr,\n"
    "                  'rss_kb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))\n"
)


def run_cli(*args, cwd=None):
    """(exit status, stdout, stderr, peak RSS in kB) of one `brdfmix ARGS` in a fresh process."""
    r = subprocess.run(
        [sys.executable, "-c", _WRAPPER, *map(str, args)], capture_output=True, text=True, cwd=cwd, check=True
    )
    d = json.loads(r.stdout)
    return d["rc"], d["out"], d["err"], d["rss_kb"]


def assert_one_line_error(args, pattern=None, cwd=None):
    rc, out, err, rss = run_cli(*args, cwd=cwd)
    lines = err.strip().splitlines()
    assert rc == 1, (rc, err)
    assert len(lines) == 1 and lines[0].startswith("brdfmix ") and ": error: " in lines[0], err
    assert "Traceback" not in err
    if pattern is not None:
        import re

        assert re.search(pattern, lines[0]), lines[0]
    assert rss < RSS_LIMIT_KB, f"{rss} kB resident"
    return lines[0]


def create_argv(atlas, db, out, *extra):
    """The command line that creates the material half-way between SMALL[0] and SMALL[1]."""
    return ["create", atlas, "--db", db, "--a", SMALL[0], "--b", SMALL[1], "--t", "0.5", "-o", out, *extra]


def snapshot(folder):
    """{relative path: (mode, size, mtime_ns)} of everything under folder (hidden entries included)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            st = os.lstat(p)
            out[os.path.relpath(p, folder)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture(scope="module")
def small_db_dir(tmp_path_factory, merl_nbrdf_dir):
    d = tmp_path_factory.mktemp("db4")
    for n in SMALL:
        for ext in (".h5", ".json"):
            os.symlink(merl_nbrdf_dir / f"{n}{ext}", d / f"{n}{ext}")
    return d


@pytest.fixture(scope="module")
def small_atlas(small_db_dir, tmp_path_factory):
    """A 4-material atlas made with the CLI's defaults (--auto): the tiny-database case."""
    from brdfmix.cli import main

    path = tmp_path_factory.mktemp("atlas") / "db4.atlas"
    assert main(["atlas", str(small_db_dir), "-q", "-o", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def bad_atlases(small_atlas, tmp_path_factory):
    d = tmp_path_factory.mktemp("bad-atlases")
    paths = {}
    for name, data in hostile_atlases(small_atlas).items():
        paths[name] = d / f"{name}.atlas"
        paths[name].write_bytes(data)
    return paths


# --- atlas loader ------------------------------------------------------------------------------
FIELDS = {  # case -> the words the message must contain (the field, or the file's problem)
    "empty": "is empty",
    "truncated": "not a brdfmix atlas",
    "not-a-zip": "not a brdfmix atlas",
    "meta-is-a-list": "metadata must be a JSON object",
    "meta-not-json": "metadata is not valid JSON",
    "unknown-param": "params.evil is unknown",
    "param-wrong-type": "params.auto must be true or false",
    "no-database": "field 'database' is missing",
    "database-not-a-dict": "database must be an object",
    "names-truncated": r"database.materials must be 3 \(the number of names\), got 4",
    "names-not-strings": r"names\[0\] must be a non-empty material name",
    "n-neighbors-1e12": "n_neighbors must be an integer",
    "n-neighbors-huge-int": "n_neighbors must be between 1 and 3",
    "n-clusters-string": "n_clusters must be an integer",
    "embedding-too-few-rows": r"array 'embedding' must have shape \(4, 3\)",
    "embedding-nan": "array 'embedding' has values that are not finite",
    "labels-all-equal": "array 'labels' uses 1 of the 2 clusters",
    "labels-out-of-range": "array 'labels' must be cluster numbers",
    "embedding-800GB-header": r"array 'embedding': array of shape \(100000000000, 1000\)",
    "embedding-object-dtype": r"array type '\|O' is not one of",
    "unlisted-member": "member 'evil' is not listed",
    "many-members": "archive has 46 members",
    "missing-labels": "array 'labels' is missing",
    "wrong-format": "is not a brdfmix atlas",
    "wrong-version": "format version 99",
}


def test_every_hostile_atlas_is_a_format_error_naming_file_and_field(bad_atlases):
    assert set(bad_atlases) == set(FIELDS)
    for name, path in bad_atlases.items():
        with pytest.raises(brdfmix.FormatError, match=FIELDS[name]) as info:
            Atlas.load(path)
        assert str(path) in str(info.value), name


def test_bit_flipped_atlases_load_or_give_format_errors(small_atlas, tmp_path):
    good = small_atlas.read_bytes()
    reference = Atlas.load(small_atlas)
    path = tmp_path / "flip.atlas"
    refused = 0
    for data in bit_flips(good, 200, seed=3):
        path.write_bytes(data)
        try:
            a = Atlas.load(path)
        except brdfmix.FormatError:
            refused += 1
            continue
        # A flip the zip format does not protect (a timestamp, an unused header field) changes nothing.
        np.testing.assert_array_equal(a.embedding_, reference.embedding_)
        np.testing.assert_array_equal(a.labels_, reference.labels_)
        assert a.names_ == reference.names_
    assert refused > 100  # CRCs and the schema catch most flips


def test_atlas_that_is_a_fifo_is_refused(tmp_path):
    fifo = tmp_path / "a.atlas"
    os.mkfifo(fifo)
    with pytest.raises(brdfmix.FormatError, match="is a FIFO, not a regular file"):
        Atlas.load(fifo)
    with pytest.raises(brdfmix.BrdfmixIOError, match="no such file"):
        Atlas.load(tmp_path / "missing.atlas")


def test_atlas_never_opens_the_database_path_it_records(small_atlas, small_db_dir, tmp_path):
    """The recorded path names a folder holding a FIFO (which hung `brdfmix create`): load does not
    open it, create asks for --db, and the given database is checked against the content hash."""
    from hostile_files import edit_meta, npz_members, write_zip

    trap = tmp_path / "trap"
    trap.mkdir()
    os.mkfifo(trap / "a.binary")
    m = edit_meta(npz_members(small_atlas), lambda meta: meta["database"].update(path=str(trap)))
    path = write_zip(tmp_path / "trap.atlas", m)
    atlas = Atlas.load(path)
    assert atlas._database is None
    with pytest.raises(brdfmix.InvalidArgument, match="needs its database.*--db PATH"):
        atlas.create(SMALL[0], SMALL[1], 0.5)
    line = assert_one_line_error(
        ["create", path, "--a", SMALL[0], "--b", SMALL[1], "--t", "0.5", "-o", tmp_path / "x.binary"],
        r"needs its database: pass --db PATH",
    )
    assert "content hash" in line
    assert not (tmp_path / "x.binary").exists()


def test_database_of_another_hash_is_refused(small_atlas, merl_nbrdf_dir, tmp_path):
    before = snapshot(tmp_path)
    with pytest.raises(brdfmix.InvalidArgument, match="is not this atlas' database"):
        Atlas.load(small_atlas, database=brdfmix.open_database(merl_nbrdf_dir))
    assert_one_line_error(
        create_argv(small_atlas, merl_nbrdf_dir, tmp_path / "x.binary"),
        "is not this atlas' database",
    )
    assert snapshot(tmp_path) == before


def test_database_that_fails_to_open_is_reported(small_atlas, tmp_path):
    assert_one_line_error(create_argv(small_atlas, tmp_path / "nowhere", tmp_path / "x.binary"))
    assert not (tmp_path / "x.binary").exists()


# One CLI process per kind of damage (file, zip, metadata, array header, array values); the API test
# above covers every case.
@pytest.mark.parametrize(
    "case", ["empty", "truncated", "meta-is-a-list", "n-neighbors-1e12", "embedding-800GB-header", "labels-all-equal"]
)
def test_cli_create_on_hostile_atlas_is_one_line(case, bad_atlases, small_db_dir, tmp_path):
    before = snapshot(tmp_path)
    assert_one_line_error(
        create_argv(bad_atlases[case], small_db_dir, tmp_path / "x.binary"),
        FIELDS[case],
    )
    assert snapshot(tmp_path) == before


def test_tiny_database_atlas_with_default_auto(small_atlas, small_db_dir, tmp_path):
    atlas = Atlas.load(small_atlas, database=brdfmix.open_database(small_db_dir))
    assert atlas.names_ == tuple(sorted(SMALL))
    assert 1 <= atlas.n_components_ <= 3 and 1 <= atlas.n_neighbors_ <= 3 and 2 <= atlas.n_clusters_ <= 3
    values, valid, info = atlas.create(SMALL[0], SMALL[1], 0.5)
    assert sum(info["weights"].values()) == pytest.approx(1.0)


# --- arguments -------------------------------------------------------------------------------
# Each command's fixed words ({db} and {atlas} filled in per run) and the name of its output.
COMMANDS = {
    "atlas": (["atlas", "{db}", "-q"], "a.atlas"),
    "slices": (["slices", "{db}", "-q"], "s.png"),
    "bake": (["bake", "{db}", SMALL[0]], "bake"),
    "sequence": (["sequence", "{atlas}", "--db", "{db}", "--a", SMALL[0], "--b", SMALL[1], "-q"], "seq"),
}


@pytest.mark.parametrize(
    "command, args, pattern",
    [
        ("atlas", ["--random-state", "-1"], r"--random-state must be between 0 and 4294967295"),
        ("atlas", ["--random-state", str(2**70)], r"--random-state must be between 0"),
        ("atlas", ["--k-min", "1"], r"--k-min must be between 2"),
        ("atlas", ["--n-clusters", "1000000"], r"--n-clusters must be between 2 and 3"),
        (
            "atlas",
            ["--no-auto", "--n-components", "1", "--n-neighbors", str(10**12)],
            r"--n-neighbors must be between 1 and 3",
        ),
        ("atlas", ["--no-auto"], r"--n-components defaults to 7.*give --n-components between 1 and 3"),
        ("atlas", ["--resolution", "uniform 100000"], "uniform slice resolution must be between 2 and 4096"),
        ("slices", ["--cell", "100000"], r"--cell must be between 8 and 1024"),
        ("slices", ["--cell", "0"], r"--cell must be between 8 and 1024"),
        ("slices", ["--columns", "1000000"], r"--columns must be between 1 and 1024"),
        ("slices", ["--columns", "0"], r"--columns must be between 1 and 1024"),
        ("bake", ["--bins", "1000000"], r"--bins must be between 2 and 256"),
        ("bake", ["--bins", "1"], r"--bins must be between 2 and 256"),
        ("bake", ["--lobes", "0"], r"--lobes must be between 1 and 8"),
        ("bake", ["--lobes", "1000"], r"--lobes must be between 1 and 8"),
        ("bake", ["--preview-size", "100000"], r"--preview-size must be between 16 and 2048"),
        # A sequence's arguments are checked before its folder is made.
        ("sequence", ["--steps", "1000000000"], r"--steps must be between 2 and 1001"),
        ("sequence", ["--steps", "1"], r"--steps must be between 2 and 1001"),
        ("sequence", ["--adaptive", "--max-rmse", "-1"], r"--max-rmse must be a finite number > 0"),
        ("sequence", ["--adaptive", "--max-rmse", "nan"], r"--max-rmse must be a finite number > 0"),
        ("sequence", ["--adaptive"], "adaptive sequences need --max-rmse > 0"),
    ],
)
def test_arguments_out_of_range_write_nothing(command, args, pattern, small_atlas, small_db_dir, tmp_path):
    words, name = COMMANDS[command]
    out = tmp_path / name
    argv = [w.format(db=small_db_dir, atlas=small_atlas) for w in words] + args + ["-o", out]
    assert_one_line_error(argv, pattern)
    assert not out.exists()


def test_slice_memory_is_estimated_before_allocating(merl_nbrdf_dir, tmp_path):
    out = tmp_path / "s.png"
    import re

    line = assert_one_line_error(
        ["slices", merl_nbrdf_dir, "--resolution", "uniform 4096", "-q", "-o", out],
        r"uniform 4096 slices of 100 materials needs [\d.]+ GB; the limit is 8 GB",
    )
    assert "choose a smaller resolution" in line
    # 100 slices of 4096^2 pixels x (3 float32 + 1 mask byte) + 2 float32 RGB work slices: 20.7 GiB.
    stated = float(re.search(r"needs ([\d.]+) GB", line).group(1))
    assert stated == pytest.approx((100 * 13 + 24) * 4096**2 / 2**30, rel=0.01)
    assert not out.exists()


def test_api_ranges_match_the_cli(small_atlas):
    atlas = Atlas.load(small_atlas)
    for kwargs, pattern in (
        (dict(random_state=-1), "random_state"),
        (dict(random_state=2**70), "random_state"),
        (dict(random_state=1.5), "random_state must be an integer"),
        (dict(max_cached_tables=0), "max_cached_tables"),
        (dict(auto="yes"), "auto must be"),
    ):
        with pytest.raises(brdfmix.InvalidArgument, match=pattern):
            Atlas(**kwargs)._check_params(10)
    with pytest.raises(brdfmix.InvalidArgument, match="steps"):
        atlas.sequence(SMALL[0], SMALL[1], steps=10**9)
    with pytest.raises(brdfmix.InvalidArgument, match="min_dt"):
        atlas.sequence(SMALL[0], SMALL[1], adaptive=True, max_rmse=0.1, min_dt=1e-9)


# --- atomic writes ------------------------------------------------------------------------------
def test_create_refuses_to_overwrite_its_input_atlas(small_atlas, small_db_dir, tmp_path):
    before = small_atlas.read_bytes()
    assert_one_line_error(
        create_argv(small_atlas, small_db_dir, small_atlas, "--force"),
        "is the input",
    )
    link = tmp_path / "link.atlas"
    os.symlink(small_atlas, link)  # the same file under another name
    assert_one_line_error(
        create_argv(small_atlas, small_db_dir, link, "--force"),
        "is the input",
    )
    assert small_atlas.read_bytes() == before


def test_outputs_follow_the_umask_and_leave_no_temp(small_atlas, small_db_dir, tmp_path):
    old = os.umask(0o022)
    try:
        rc, _, err, _ = run_cli(*create_argv(small_atlas, small_db_dir, tmp_path / "x.binary"), cwd=tmp_path)
        assert rc == 0, err
        rc, _, err, _ = run_cli("atlas", small_db_dir, "-q", "-o", tmp_path / "again.atlas")
        assert rc == 0, err
    finally:
        os.umask(old)
    for name in ("x.recipe.json", "again.atlas"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == 0o644, name
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]


def test_atomic_writer_cleans_up_on_failure_and_refuses_inputs(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            with open(tmp, "w") as f:
                f.write("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["out.json"]
    with pytest.raises(brdfmix.InvalidArgument, match="exists"):
        atomic.write_text(target, "new", overwrite=False)
    with pytest.raises(brdfmix.InvalidArgument, match="is the input"):
        atomic.write_text(target, "new", inputs=[target])
    atomic.write_text(target, "new")
    assert target.read_text() == "new" and sorted(os.listdir(tmp_path)) == ["out.json"]
    # A folder: a failure leaves nothing, not even the parents it would have created.
    with pytest.raises(RuntimeError):
        with atomic.atomic_dir(tmp_path / "a" / "b" / "lib") as d:
            with open(os.path.join(d, "f"), "w") as f:
                f.write("x")
            raise RuntimeError("boom")
    assert sorted(os.listdir(tmp_path)) == ["out.json"]


@pytest.mark.parametrize("writer", ["atomic_path", "atomic_dir"])
def test_sigterm_removes_the_temp_entry(writer, tmp_path):
    """A writer killed with SIGTERM (the CLI's handle_termination) leaves no temp entry and no target:
    a file (atlas, recipe) or a folder (a preset being built by `presets build`)."""
    code = (
        "import sys, time\nfrom brdfmix.core import atomic\natomic.handle_termination()\n"
        f"with atomic.{writer}(sys.argv[1]) as tmp:\n    print('ready', flush=True)\n    time.sleep(60)\n"
    )
    if writer == "atomic_path":
        (tmp_path / "lib").mkdir()
    with subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path / "lib" / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    ) as p:
        assert p.stdout.readline().strip() == "ready"
        assert len(os.listdir(tmp_path / "lib")) == 1  # the temp entry exists while writing
        p.send_signal(signal.SIGTERM)
        p.wait()
    assert p.returncode != 0
    assert os.listdir(tmp_path) == (["lib"] if writer == "atomic_path" else [])  # atomic_dir made 'lib': gone too
    if writer == "atomic_path":
        assert os.listdir(tmp_path / "lib") == []


# --- CLI minor items -------------------------------------------------------------------------
def test_closed_pipe_exits_quietly(merl_nbrdf_dir):
    with subprocess.Popen(
        [sys.executable, "-m", "brdfmix", "list", str(merl_nbrdf_dir), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as p:
        p.stdout.close()  # like `| head` exiting before brdfmix writes
        err = p.stderr.read().decode()
        p.wait()
    assert err == "" and p.returncode == 141


def test_other_numeric_parameters_have_ranges(monkeypatch):
    """Checked before any work (no database is opened, no Blender started)."""
    from brdfmix.core import bridge, fidelity
    from brdfmix.core.pictures import contact_sheet

    for kwargs, pattern in (
        (dict(size=10**6), r"size must be between 8 and 4096"),
        (dict(samples=0), r"samples must be between 1 and 65536"),
        (dict(eevee_samples=10**9), r"eevee_samples must be between"),
        (dict(n_lobes=100), r"n_lobes must be between 1 and 8"),
        (dict(n_bins=10**6), r"n_bins must be between 2 and 256"),
    ):
        with pytest.raises(brdfmix.InvalidArgument, match=pattern):
            fidelity.run_fidelity("/nonexistent", **kwargs)
    with pytest.raises(brdfmix.InvalidArgument, match=r"n_bins must be an integer"):
        bridge.fit_material(None, None, n_bins=2.5)
    with pytest.raises(brdfmix.InvalidArgument, match=r"cell must be between 8 and 1024"):
        contact_sheet([np.zeros((4, 4, 3))], ["x"], "/nonexistent/x.png", cell=10**5)
    monkeypatch.setenv("BRDFMIX_MEMORY_LIMIT_GB", "0.001")
    with pytest.raises(brdfmix.InvalidArgument, match=r"contact sheet of 1 x 1 cells of 1024 px needs .* the limit is"):
        contact_sheet([np.zeros((4, 4, 3))], ["x"], "/nonexistent/x.png", cell=1024)
