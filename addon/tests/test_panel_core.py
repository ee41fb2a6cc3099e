"""The bpy-free parts of the add-on's panel: the worker-thread job behind 'Build atlas' (progress,
cancel, no half result, the UI thread never stalled), the coalescing of t updates, the thumbnail
cache (closed-form Lambert pixels, keyed by database identity, atomic) and the panel's model."""

import math
import threading
import time

import numpy as np
import pytest

import brdfmix
from brdfmix.core import panel_model, thumbnails
from brdfmix.core.coalesce import Coalescer
from brdfmix.core.errors import Cancelled, InvalidArgument
from brdfmix.core.jobs import CANCELLED, FAILED, FINISHED, BackgroundJob
from brdfmix.core.native import native


@pytest.fixture(scope="module")
def builtin():
    return brdfmix.open_database("builtin")


def wait(job, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not job.poll().done:
        assert time.monotonic() < deadline, "job did not end"
        time.sleep(0.01)
    return job.poll()


# --------------------------------------------------------------------------------------------------
# BackgroundJob
# --------------------------------------------------------------------------------------------------
def test_job_reports_progress_and_publishes_the_result_only_at_the_end():
    gate = threading.Event()
    seen = []

    def work(progress):
        progress(0.25, "first")
        seen.append("reported")
        gate.wait(5)
        progress(0.75, "second")
        return "result"

    job = BackgroundJob(work).start()
    while not seen:
        time.sleep(0.001)
    snap = job.poll()
    assert (snap.state, snap.fraction, snap.status, snap.result) == ("running", 0.25, "first", None)
    gate.set()
    snap = wait(job)
    assert (snap.state, snap.fraction, snap.status, snap.result, snap.error) == (
        FINISHED,
        1.0,
        "second",
        "result",
        None,
    )
    with pytest.raises(RuntimeError, match="already started"):
        job.start()


def test_job_progress_never_runs_backwards_and_clamps():
    job = BackgroundJob(lambda progress: None)
    job.progress(0.6, "a")
    job.progress(0.2, "b")
    assert job.poll().fraction == 0.6 and job.poll().status == "b"
    job.progress(7.0)
    assert job.poll().fraction == 1.0


def test_job_failure_keeps_the_exception_and_no_result():
    def work(progress):
        raise InvalidArgument("n_clusters must be between 2 and 77")

    snap = wait(BackgroundJob(work, cancelled_types=(Cancelled,)).start())
    assert snap.state == FAILED and snap.result is None
    assert isinstance(snap.error, InvalidArgument) and "n_clusters" in str(snap.error)


def test_at_exit_running_jobs_are_cancelled_and_waited_for():
    """Blender aborts at quit ("terminate called without an active exception") when a daemon worker is
    still inside native code while the process tears down: the exit hook cancels every running job and
    waits for it. Here the hook is called directly on a job that runs until cancelled."""
    from brdfmix.core import jobs

    entered, finished = threading.Event(), threading.Event()

    def work(progress):
        entered.set()
        while progress(0.5, "working"):
            time.sleep(0.005)
        finished.set()
        raise Cancelled()

    job = BackgroundJob(work, cancelled_types=(Cancelled,)).start()
    done = BackgroundJob(lambda progress: 1).start()
    assert entered.wait(30) and done.join(30)
    jobs._stop_at_exit()
    assert finished.is_set() and job.poll().state == CANCELLED
    assert done.poll().state == FINISHED  # a job that had ended is left as it was


def test_any_running_is_true_until_the_last_worker_thread_has_ended():
    """Scripts that call drawing operators in Blender 3.4 wait for any_running() to be False (docs/BLENDER.md,
    "Python threads"): it must stay True while a worker thread is alive, even after its job has finished
    and only its thread's last bytecodes run, and turn False once every thread has ended."""
    from brdfmix.core import jobs

    deadline = time.monotonic() + 120
    while jobs.any_running() and time.monotonic() < deadline:  # a job an earlier test left to end on its own
        time.sleep(0.05)
    assert not jobs.any_running(), "a worker thread of an earlier test never ended"
    release = threading.Event()
    job = BackgroundJob(lambda progress: release.wait(30)).start()
    ended = BackgroundJob(lambda progress: 1).start()
    assert ended.join(30)
    assert jobs.any_running()  # `job` still waits
    release.set()
    assert job.join(30) and job.poll().state == FINISHED
    assert not jobs.any_running()


def test_cancelling_a_real_atlas_fit_raises_cancelled_in_the_worker_and_leaves_no_atlas(builtin):
    calls = []

    def work(progress):
        atlas = brdfmix.Atlas(method="mds", auto=True)

        def watched(fraction, status=""):
            calls.append(fraction)
            return progress(fraction, status)

        return atlas.fit(builtin, progress=watched)

    job = BackgroundJob(work, cancelled_types=(Cancelled,))
    job.cancel()  # asked before the first progress call: the fit stops at its first report
    snap = wait(job.start())
    assert snap.state == CANCELLED and snap.result is None and snap.error is None
    assert calls == [0.0]


def native_calls_seen_by_a_ui_loop(monkeypatch, work):
    """Runs work() in a worker while a 'UI' loop ticks on this thread, with every function of the native
    module wrapped: -> [(name, seconds in the call, UI ticks during the call)], snapshot."""
    ticks = [0]
    calls = []

    def wrap(name, fn):
        def wrapped(*args, **kwargs):
            if threading.current_thread() is threading.main_thread():
                return fn(*args, **kwargs)
            before, start = ticks[0], time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                calls.append((name, time.perf_counter() - start, ticks[0] - before))

        return wrapped

    for name in dir(native):
        fn = getattr(native, name)
        if type(fn).__name__ == "builtin_function_or_method":
            monkeypatch.setattr(native, name, wrap(name, fn))
    job = BackgroundJob(work, cancelled_types=(Cancelled,)).start()
    while not job.poll().done:
        ticks[0] += 1
        time.sleep(0.001)
    return calls, job.poll()


@pytest.mark.parametrize("method", ["isomap", "mds"])
def test_a_worker_atlas_fit_leaves_the_ui_thread_running_in_every_native_step(builtin, method, monkeypatch):
    """The native steps release the GIL: a UI loop on this thread keeps ticking inside every native
    call of a full fit of the built-in database (auto sweep) in the worker. The behaviour, not a wall
    time: a call that held the GIL would see no UI tick at all however long it ran. Calls that lasted
    >= 50 ms are judged (a shorter one may end before the UI thread is scheduled on a loaded machine);
    which calls last that long depends on the CPU, so the sweeps, the longest steps, are also judged on
    their own below, on an input large enough to last on any machine. Time only selects; nothing
    asserts a duration."""
    calls, snap = native_calls_seen_by_a_ui_loop(
        monkeypatch, lambda progress: brdfmix.Atlas(method=method, auto=True).fit(builtin, progress=progress)
    )
    assert snap.state == FINISHED, snap.error
    assert len(snap.result.names_) == len(builtin.names)
    assert {"cluster_sweep", "reduction_sweep"} <= {name for name, _, _ in calls}
    long_calls = [(name, seconds, seen) for name, seconds, seen in calls if seconds >= 0.05]
    print(
        f"{method}: native calls {[c[0] for c in calls]}; >= 50 ms: "
        + ", ".join(f"{name} {1000 * seconds:.0f} ms ({seen} UI ticks)" for name, seconds, seen in long_calls)
    )
    assert [c for c in long_calls if c[2] == 0] == []


def sweep_features(builtin, copies):
    """The built-in database's slice features, repeated with a small deterministic jitter: an input on
    which each sweep does enough work (hundreds of ms here) to be seen by a UI loop on any machine."""
    X = np.asarray(builtin.slices("native").X, dtype=np.float64)
    rng = np.random.default_rng(7)
    return np.vstack([X * (1.0 + 0.01 * rng.standard_normal(X.shape)) for _ in range(copies)])


@pytest.mark.parametrize("sweep", ["cluster_sweep", "reduction_sweep"])
def test_the_sweeps_release_the_gil_for_a_ui_loop(builtin, sweep, monkeypatch):
    """Each sweep, the longest native step of an atlas fit, lets a UI loop on this thread tick while it
    runs in a worker. The input repeats the built-in slices three times (234 rows), so the call lasts
    far longer than the UI loop's 1 ms tick; the duration is printed, not asserted."""
    X = sweep_features(builtin, copies=3)
    if sweep == "cluster_sweep":
        work = lambda progress: native.cluster_sweep(X, k_min=2, random_state=0, progress=progress)  # noqa: E731
    else:
        work = lambda progress: native.reduction_sweep(X, methods=["isomap"], progress=progress)  # noqa: E731
    calls, snap = native_calls_seen_by_a_ui_loop(monkeypatch, work)
    assert snap.state == FINISHED, snap.error
    (name, seconds, seen) = next(c for c in calls if c[0] == sweep)
    print(f"{sweep}: {1000 * seconds:.0f} ms, {seen} UI ticks")
    assert seen > 0


# --------------------------------------------------------------------------------------------------
# Coalescer
# --------------------------------------------------------------------------------------------------
class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_coalescer_applies_only_the_latest_value_and_paces_calls():
    clock = FakeClock()
    applied = []

    def apply(key, value):
        applied.append((key, value))
        clock.now += 0.05  # the refit takes 50 ms

    live = Coalescer(apply, min_interval=0.03, clock=clock)
    assert live.pump() is None  # idle
    for t in (0.1, 0.2, 0.3):
        live.submit("Mat", t)
    assert live.pump() is None and applied == [("Mat", 0.3)]  # one call with the latest value
    live.submit("Mat", 0.4)
    live.submit("Mat", 0.5)
    # The last call took 50 ms, so the next waits 50 ms (not only 30): half the time stays with the UI.
    assert live.pump() == pytest.approx(0.05)
    assert applied == [("Mat", 0.3)]
    clock.now += 0.049
    assert live.pump() == pytest.approx(0.001)
    clock.now += 0.001
    assert live.pump() is None and applied == [("Mat", 0.3), ("Mat", 0.5)]
    assert (live.submitted, live.applied) == (5, 2)


def test_coalescer_never_reenters_apply():
    clock = FakeClock()
    depth, log = [0], []
    live = None

    def apply(key, value):
        depth[0] += 1
        log.append(depth[0])
        live.submit(key, value + 1)  # an update triggered while applying (e.g. a property write)
        assert live.pump() == live.min_interval  # busy: it only records
        depth[0] -= 1

    live = Coalescer(apply, clock=clock)
    live.submit("Mat", 0)
    live.pump()
    assert log == [1] and live.pending == {"Mat": 1}


def test_coalescer_keeps_keys_apart_and_records_errors():
    clock = FakeClock()
    applied = []

    def apply(key, value):
        if key == "bad":
            raise InvalidArgument("not a brdfmix material")
        applied.append((key, value))

    live = Coalescer(apply, min_interval=0.0, clock=clock)
    live.submit("bad", 0.5)
    live.submit("good", 0.7)
    live.flush()
    assert applied == [("good", 0.7)]
    assert live.last_error is None  # the later good call clears it
    live.submit("bad", 0.1)
    live.flush()
    key, value, exc = live.last_error
    assert (key, value) == ("bad", 0.1) and "not a brdfmix material" in str(exc)
    live.submit("good", 0.2)
    live.discard("good")
    assert live.pump() is None and applied == [("good", 0.7)]


# --------------------------------------------------------------------------------------------------
# Thumbnails
# --------------------------------------------------------------------------------------------------
def own_srgb(x):
    x = np.clip(x, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def test_thumbnail_of_a_lambert_table_is_the_closed_form():
    albedo = np.array([0.8, 0.5, 0.1])
    values = np.broadcast_to((albedo / math.pi).astype(np.float32)[:, None, None, None], (3, 90, 90, 180)).copy()
    valid = np.ones((90, 90, 180), np.uint8)
    size = 40
    px = thumbnails.render_thumbnail(values, valid, size=size)
    assert px.shape == (size, size, 4) and px.dtype == np.uint8
    # Independent geometry: pixel-centre normals of the unit sphere with the renderer's 2% margin.
    half = 1.02
    c = -half + (np.arange(size) + 0.5) * (2 * half / size)
    x, y = np.meshgrid(c, -c)
    r2 = x**2 + y**2
    n = np.dstack([x, y, np.sqrt(np.maximum(0, 1 - r2))])
    inside = np.sqrt(r2) + (2 * half / size) * math.sqrt(0.5) < 1
    radiance = np.broadcast_to(albedo * thumbnails.AMBIENT, (size, size, 3)).copy()  # uniform ambient: albedo * L
    for d, e in thumbnails.three_lights():
        radiance += albedo / math.pi * np.asarray(e) * np.clip(n @ np.asarray(d), 0, None)[..., None]
    expected = np.round(own_srgb(1 - np.exp(-radiance)) * 255)
    error = np.abs(px[..., :3][inside].astype(int) - expected[inside])
    # The lights are exact; the ambient term is a 64-sample quadrature (ENV_SAMPLES), ~1% of it.
    print(f"Lambert thumbnail vs closed form: max {error.max()} / 255, mean {error.mean():.3f}")
    assert error.max() <= 3 and error.mean() <= 0.6
    assert np.all(px[..., 3][inside] == 255) and np.all(px[0, 0] == 0)  # transparent corner


def test_icon_is_the_alpha_weighted_block_mean():
    rng = np.random.default_rng(3)
    rgba = rng.integers(0, 256, (96, 96, 4)).astype(np.uint8)
    rgba[..., 3] = 255
    small = thumbnails.icon(rgba, 32)
    brute = np.array(
        [[rgba[3 * i : 3 * i + 3, 3 * j : 3 * j + 3].reshape(-1, 4).mean(0) for j in range(32)] for i in range(32)]
    )
    assert small.shape == (32, 32, 4) and np.abs(small.astype(float) - brute).max() <= 0.5
    rgba[:3, :3] = 0  # a transparent black block next to an opaque white one
    rgba[:3, 3:6] = 255
    rgba[0, 0] = (255, 255, 255, 255)  # one opaque white pixel in the transparent block
    small = thumbnails.icon(rgba, 32)
    assert tuple(small[0, 0]) == (255, 255, 255, round(255 / 9))  # colour of the opaque pixels only
    with pytest.raises(InvalidArgument, match="icon size 7 does not divide the thumbnail's 96 x 96"):
        thumbnails.icon(rgba, 7)


def test_thumbnail_lights_are_unit_key_fill_rim():
    lights = thumbnails.three_lights()
    assert len(lights) == 3
    for d, e in lights:
        assert np.linalg.norm(d) == pytest.approx(1.0)
    (key, ek), (fill, ef), (rim, er) = lights
    assert key[2] > 0 and fill[2] > 0 and rim[2] < 0  # rim light comes from behind the sphere
    assert ek[0] > ef[0]


def test_brighter_material_gives_brighter_thumbnail(builtin):
    cache = thumbnails.ThumbnailCache(root=None, size=32)
    white = thumbnails.render_thumbnail(*builtin.table("white-acrylic-paint"), size=32)
    black = thumbnails.render_thumbnail(*builtin.table("black-rubber"), size=32)
    inside = white[..., 3] == 255
    assert white[..., :3][inside].mean() > black[..., :3][inside].mean() + 60
    assert cache.size == 32


def test_preview_pixels_are_bottom_row_first_floats():
    rgba = np.zeros((2, 3, 4), np.uint8)
    rgba[0, 0] = (255, 0, 0, 255)  # top-left red
    flat = thumbnails.preview_pixels(rgba)
    assert flat.dtype == np.float32 and flat.shape == (24,)
    # Bottom row first: the top-left pixel is the first pixel of the second (last) row.
    np.testing.assert_array_equal(flat[12:16], [1, 0, 0, 1])
    assert flat[:12].sum() == 0


def test_thumbnail_cache_renders_once_then_reads_the_disk(builtin, tmp_path, monkeypatch):
    cache = thumbnails.ThumbnailCache(tmp_path, size=24)
    first = cache.get(builtin, "gold-rough")
    identity = builtin.identity()
    path = cache.path(identity, "gold-rough")
    assert path.is_file() and identity["content_hash"] in str(path)
    assert not list(path.parent.glob("*.tmp"))  # atomic write left no temporary
    monkeypatch.setattr(thumbnails, "render_thumbnail", lambda *a, **k: pytest.fail("rendered again"))
    again = thumbnails.ThumbnailCache(tmp_path, size=24).get(builtin, "gold-rough")
    np.testing.assert_array_equal(first, again)


def test_thumbnail_cache_key_follows_database_identity_size_and_name(tmp_path):
    cache = thumbnails.ThumbnailCache(tmp_path, size=24)
    a = {"content_hash": "a" * 32}
    b = {"content_hash": "b" * 32}
    paths = {
        cache.path(a, "x"),
        cache.path(b, "x"),
        cache.path(a, "y"),
        thumbnails.ThumbnailCache(tmp_path, size=48).path(a, "x"),
    }
    assert len(paths) == 4


def test_corrupt_or_wrong_shaped_cache_entry_is_rendered_again(builtin, tmp_path):
    cache = thumbnails.ThumbnailCache(tmp_path, size=24)
    identity = builtin.identity()
    path = cache.path(identity, "red-rubber")
    path.parent.mkdir(parents=True)
    path.write_bytes(b"not a numpy file")
    assert cache.load(identity, "red-rubber") is None
    good = cache.get(builtin, "red-rubber")
    assert good.shape == (24, 24, 4)
    np.save(path, np.zeros((5, 5, 4), np.uint8))
    assert cache.load(identity, "red-rubber") is None


def test_unwritable_cache_still_gives_thumbnails(builtin, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder should be")
    px = thumbnails.ThumbnailCache(blocker, size=16).get(builtin, "gold-rough")
    assert px.shape == (16, 16, 4)


def test_render_all_streams_and_cancels(builtin, tmp_path):
    cache = thumbnails.ThumbnailCache(tmp_path, size=16)
    names = list(builtin.names[:4])
    streamed = []
    out = thumbnails.render_all(builtin, cache, names=names, on_thumbnail=lambda n, p: streamed.append(n))
    assert list(out) == names == streamed
    stops = []

    def progress(f, status):
        stops.append(status)
        return len(stops) < 3

    with pytest.raises(Cancelled):
        thumbnails.render_all(builtin, cache, names=names, progress=progress)
    assert stops == [f"thumbnail {n}" for n in names[:3]]


def test_bad_thumbnail_size_is_a_clear_error():
    with pytest.raises(InvalidArgument, match="thumbnail size must be between 8 and 1024 pixels, got 4"):
        thumbnails.ThumbnailCache(size=4)


# --------------------------------------------------------------------------------------------------
# Panel model
# --------------------------------------------------------------------------------------------------
def test_interest_spec_normalises_merges_and_drops_zeros():
    spec = panel_model.interest_spec([("a", 2.0), ("b", 1.0), ("a", 1.0), ("c", 0.0)])
    assert list(spec.items()) == [("a", 0.75), ("b", 0.25)]
    assert panel_model.shares([("a", 3.0), ("b", 1.0)]) == [0.75, 0.25]
    assert panel_model.shares([("a", 0.0)]) == [0.0]


@pytest.mark.parametrize(
    "entries, message",
    [
        ([], "interest point B is empty: select a material in the list and press 'Add to B'"),
        ([("a", 0.0), ("b", 0.0)], "interest point B: all weights are 0; give at least one entry a weight above 0"),
        ([("a", 1.0), ("b", -0.5)], "interest point B: the weight of 'b' is negative"),
        ([("a", 1.0), ("", 1.0)], "interest point B, entry 2 has no material"),
    ],
)
def test_unfinished_interest_points_say_what_to_do(entries, message):
    with pytest.raises(panel_model.InterestError) as err:
        panel_model.interest_spec(entries, "B")
    assert message in str(err.value)


def test_interest_spec_is_accepted_by_the_atlas(builtin):
    spec = panel_model.interest_spec([("gold-rough", 3.0), ("red-rubber", 1.0)])
    from brdfmix.core.atlas import parse_interest

    assert parse_interest(spec, builtin.names) == spec


def test_default_material_names_fit_blender_and_name_the_mix():
    assert (
        panel_model.material_name({"gold-polished": 1.0}, {"red-rubber": 1.0}, 0.3)
        == "gold-polished to red-rubber t=0.30"
    )
    mixed = panel_model.material_name(
        {"gold-polished": 1.0}, {"blue-plastic-glossy": 0.25, "red-plastic-glossy": 0.75}, 0.35
    )
    assert mixed == "gold-polished to red-plastic-glossy+1 t=0.35"
    long = panel_model.material_name({"a" * 80: 1.0}, {"b" * 80: 0.5, "c": 0.5}, 1.0)
    assert len(long.encode("utf-8")) <= 63 and long.endswith(" t=1.00") and " to " in long


def test_search_filter_words_all_match_case_insensitively(builtin):
    assert panel_model.filter_names(builtin.names, "") == list(builtin.names)
    found = panel_model.filter_names(builtin.names, "GOLD  rough")
    brute = [n for n in builtin.names if "gold" in n.lower() and "rough" in n.lower()]
    assert found == brute and "gold-rough" in found
    assert panel_model.filter_names(builtin.names, "no-such-material") == []


def test_cluster_icons_cycle_through_twenty_colour_sets():
    assert panel_model.cluster_icon(None) == "BLANK1"
    assert panel_model.cluster_icon(0) == "COLORSET_01_VEC"
    assert panel_model.cluster_icon(19) == "COLORSET_20_VEC"
    assert panel_model.cluster_icon(20) == "COLORSET_01_VEC"


def test_read_out_lines():
    assert panel_model.weight_lines({"b": 0.25, "a": 0.75}) == ["a  75.0 %", "b  25.0 %"]
    many = {f"m{i}": 0.1 for i in range(10)}
    lines = panel_model.weight_lines(many, limit=8)
    assert len(lines) == 9 and lines[-1] == "2 more  20.0 %"
    assert panel_model.simplex_text(12) == "#12"
    assert panel_model.simplex_text([12], 3) == "#12 (3 vertices)"
    assert panel_model.simplex_text([], 2) == "- (2 vertices)"  # a mix at t = 0 / 1
    assert panel_model.simplex_text(None, 1) == "- (1 vertex)"
    assert panel_model.fit_error_text(0.012345) == "0.01235"
    assert "42%" in panel_model.progress_text(0.42, "clustering", 3.2) and "Esc" in panel_model.progress_text(0, "", 0)


def test_fresnel_line_says_what_the_check_chose():
    assert panel_model.fresnel_text({"fresnel_ior": 0.0}) == "Fresnel terms: off"
    assert panel_model.fresnel_text({}) == "Fresnel terms: off"  # a record from before the option
    assert panel_model.fresnel_text({"fresnel_ior": 1.5}) == "Fresnel terms: IOR 1.50"
    kept = {"fresnel_ior": 1.5, "fresnel_choice": {"ggx": 0.812, "fresnel": 0.704, "picked": "fresnel"}}
    assert panel_model.fresnel_text(kept) == "Fresnel terms: IOR 1.50 (kept by the check: dE 0.70 with, 0.81 without)"
    dropped = {"fresnel_ior": 0.0, "fresnel_choice": {"ggx": 1.03, "fresnel": 1.31, "picked": "ggx"}}
    assert panel_model.fresnel_text(dropped) == "Fresnel terms: off (dropped by the check: dE 1.31 with, 1.03 without)"


def test_atlas_summary_and_labels(builtin):
    atlas = brdfmix.Atlas(method="isomap", auto=False, n_components=4, n_neighbors=8, n_clusters=9).fit(builtin)
    assert panel_model.atlas_summary(atlas) == "78 materials, 9 clusters, ISOMAP 4-D, 8 neighbours"
    assert panel_model.atlas_lines(atlas) == ["78 materials, 9 clusters", "ISOMAP 4-D, 8 neighbours"]
    labels = panel_model.cluster_labels(atlas)
    assert set(labels) == set(builtin.names) and len(set(labels.values())) == 9
    assert panel_model.cluster_labels(None) == {}
