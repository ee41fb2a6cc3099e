"""The add-on's panel, properties and operators inside Blender (headless): registration leaves
nothing behind, the operators work on the built-in database and report what to do when they
cannot, the Build Atlas modal path (driven tick by tick) publishes only finished atlases, the t
slider rewrites the active material's LUT pixels (coalesced), thumbnails reach the previews, and
the draw code only calls UILayout functions, parameters, properties, operators and icons that exist
in this Blender (checked against its RNA, since panels do not draw in background mode). One file
over 600 lines because it tests one thing, the panel as a user meets it, and its tests share the
helpers that drive it (Reports, settings, mesh_object, the registered fixture)."""

import struct
import threading
import time

import bpy
import bpy.utils.previews
import numpy as np
import pytest

import brdfmix
from brdfmix.blender import addon, api, operators, panel, previews, props
from brdfmix.core import panel_model, thumbnails

BUILTIN_NAMES = None


def handler_counts():
    return {
        name: len(getattr(bpy.app.handlers, name))
        for name in dir(bpy.app.handlers)
        if isinstance(getattr(bpy.app.handlers, name), list)
    }


def our_timers():
    return [fn for fn in (props.live_tick, props._autoload, previews._tick) if bpy.app.timers.is_registered(fn)]


class Reports(list):
    def __call__(self, kind, message):
        self.append((next(iter(kind)), message))


@pytest.fixture
def registered():
    brdfmix.register()
    yield
    brdfmix.unregister()


@pytest.fixture(scope="module")
def builtin_names():
    return list(brdfmix.open_database("builtin").names)


def settings():
    return bpy.context.scene.brdfmix


def mesh_object(name="probe"):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def lut_pixels(material):
    image = bpy.data.images[material["brdfmix_lut"]]
    px = np.empty(len(image.pixels), np.float32)
    image.pixels.foreach_get(px)
    return px


def build_sync(**params):
    s = settings()
    for key, value in params.items():
        setattr(s, key, value)
    assert bpy.ops.brdfmix.build_atlas() == {"FINISHED"}
    return props.runtime.atlas("builtin")


def drive(task, timeout=300.0, running=lambda result: "RUNNING_MODAL" in result):
    """Runs a worker task's tick (the modal operator's step) until its job ends -> (last tick's result,
    reports)."""
    reports = Reports()
    deadline = time.monotonic() + timeout
    while True:
        result = task.tick(bpy.context, reports)
        if not running(result):
            return result, reports
        assert time.monotonic() < deadline, "the task did not end"
        time.sleep(0.02)


# --------------------------------------------------------------------------------------------------
# Registration
# --------------------------------------------------------------------------------------------------
def test_register_unregister_twenty_times_leaves_no_handlers_timers_or_previews():
    brdfmix.unregister()
    handlers, open_previews = handler_counts(), len(bpy.utils.previews._uuid_open)
    for _ in range(20):
        brdfmix.register()
        assert isinstance(bpy.context.scene.brdfmix, props.BRDFMIX_PG_scene)
        for name in ("BRDFMIX_PT_main", "BRDFMIX_PT_material", "BRDFMIX_PT_main_advanced", "BRDFMIX_UL_materials"):
            assert getattr(bpy.types, name).is_registered
        assert bpy.ops.brdfmix.build_atlas.idname() == "BRDFMIX_OT_build_atlas"
        assert previews.collection() is not None
        assert len(bpy.utils.previews._uuid_open) == open_previews + 1
        assert props._on_load_post in bpy.app.handlers.load_post
        settings().t = 0.25  # no brdfmix material is active: nothing to update, no timer
        brdfmix.unregister()
        assert not hasattr(bpy.types.Scene, "brdfmix")
        assert not hasattr(bpy.types, "BRDFMIX_PT_main") or not bpy.types.BRDFMIX_PT_main.is_registered
        assert previews.collection() is None
        assert our_timers() == []
    assert handler_counts() == handlers
    assert len(bpy.utils.previews._uuid_open) == open_previews


def _held_at(task, status):
    """Holds the task's worker at its first progress report with `status` ("" = the first report of
    all) until released: -> (reached, release)."""
    reached, release = threading.Event(), threading.Event()
    inner = task.job._work

    def held(progress):
        def watched(fraction, text=""):
            if not status or text == status:
                reached.set()
                release.wait(60)
            return progress(fraction, text)

        return inner(watched)

    task.job._work = held
    return reached, release


def test_unregister_during_a_build_and_thumbnails_stops_their_threads(registered, tmp_path):
    """Disabling the add-on asks the threads to stop and never waits for them: unregister() returns
    while the build worker is still held inside its work."""
    task = operators.AtlasBuildTask("builtin", props.atlas_params(settings()), None, bpy.context.scene.name)
    reached, release = _held_at(task, "")
    task.start(bpy.context)
    previews.request("builtin", str(tmp_path))  # an empty cache: 78 renders, far from done at once
    thumbs = previews.job("builtin")
    assert reached.wait(60)
    brdfmix.unregister()
    worker_still_held = task.job._thread.is_alive()  # it waits up to 60 s: alive unless unregister joined it
    release.set()
    assert worker_still_held, "unregister() waited for the build worker"
    assert task.job.cancel_requested and thumbs.cancel_requested
    assert task.job.join(300) and thumbs.join(300)  # the threads end (at their next progress call)
    assert task.job.poll().state == "cancelled" and thumbs.poll().state == "cancelled"
    assert props.runtime.build is None and props.runtime.atlases == {}


def test_a_feature_list_without_the_scene_group_registers_without_the_pointer(monkeypatch):
    """The hook adds Scene.brdfmix only when its property group is registered (test doubles of
    feature_classes, degraded mode)."""
    monkeypatch.setattr(addon, "feature_classes", ())
    brdfmix.register()
    try:
        assert not hasattr(bpy.types.Scene, "brdfmix")
    finally:
        brdfmix.unregister()


# --------------------------------------------------------------------------------------------------
# Database list, atlas
# --------------------------------------------------------------------------------------------------
def test_open_database_lists_every_material_and_search_filters(registered, builtin_names):
    assert bpy.ops.brdfmix.open_database() == {"FINISHED"}
    s = settings()
    assert [m.name for m in s.materials] == builtin_names
    assert s.listed_source == "builtin" and all(m.cluster == -1 for m in s.materials)
    s.search = "gold rough"
    flags, order = panel.BRDFMIX_UL_materials.filter_items(
        type("UL", (), {"bitflag_filter_item": 1 << 30})(), bpy.context, s, "materials"
    )
    shown = [m.name for m, f in zip(s.materials, flags) if f]
    assert shown == [n for n in builtin_names if "gold" in n and "rough" in n] and order == []


def test_build_atlas_sync_tags_each_listed_material_with_its_cluster(registered, builtin_names):
    bpy.ops.brdfmix.open_database()
    atlas = build_sync(method="isomap", auto=False, n_components=5, n_neighbors=9, n_clusters=8)
    assert atlas.get_params()["method"] == "isomap" and atlas.n_components_ == 5 and atlas.n_neighbors_ == 9
    tags = {m.name: m.cluster for m in settings().materials}
    assert tags == {n: int(k) for n, k in zip(atlas.names_, atlas.labels_)}
    assert len(set(tags.values())) == 8


def test_modal_build_progresses_never_blocks_and_publishes(registered):
    """The modal ticks never wait for the worker: while it is held mid-build (clustering) three ticks
    return RUNNING_MODAL; then the build finishes and the tick publishes it."""
    bpy.ops.brdfmix.open_database()
    task = operators.AtlasBuildTask("builtin", props.atlas_params(settings()), None, bpy.context.scene.name)
    reached, release = _held_at(task, "clustering")
    task.start(bpy.context)
    assert props.runtime.build is task
    fractions, held_ticks = [], []
    reports = Reports()
    while True:
        result = task.tick(bpy.context, reports)
        fractions.append(task.job.poll().fraction)
        if reached.is_set() and not release.is_set():
            held_ticks.append(result)
            if len(held_ticks) == 3:
                release.set()
        if "RUNNING_MODAL" not in result:
            break
        time.sleep(0.02)
    release.set()
    assert held_ticks == [{"RUNNING_MODAL"}] * 3
    assert result == {"FINISHED"}
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(fractions) > 3
    kind, message = reports[-1]
    assert kind == "INFO" and "atlas of 'Built-in' built in" in message and "78 materials" in message
    atlas = props.runtime.atlas("builtin")
    assert atlas is task.job.poll().result and props.runtime.build is None
    assert {m.cluster for m in settings().materials} == set(range(atlas.n_clusters_))


def test_cancelled_build_reports_and_keeps_the_previous_atlas(registered):
    bpy.ops.brdfmix.open_database()
    previous = build_sync(method="mds", auto=False, n_components=4, n_clusters=7)
    tags_before = [m.cluster for m in settings().materials]
    reached, release = threading.Event(), threading.Event()
    task = operators.AtlasBuildTask("builtin", {"method": "pca", "auto": True}, None, bpy.context.scene.name)
    inner = task.job._work

    def gated(progress):  # holds the worker at the clustering step until the user has pressed Esc
        def watched(fraction, status=""):
            if status == "clustering":
                reached.set()
                release.wait(30)
            return progress(fraction, status)

        return inner(watched)

    task.job._work = gated
    task.start(bpy.context)
    assert reached.wait(60)
    task.cancel()  # what Esc and the Cancel button do
    release.set()
    result, reports = drive(task)
    assert result == {"CANCELLED"}
    assert reports == [("WARNING", "atlas build cancelled; nothing changed (the previous atlas, if any, is kept)")]
    assert props.runtime.atlas("builtin") is previous and props.runtime.build is None
    assert [m.cluster for m in settings().materials] == tags_before


def test_build_cancelled_before_any_work_leaves_no_atlas(registered):
    task = operators.AtlasBuildTask("builtin", {"method": "mds", "auto": True}, None, bpy.context.scene.name)
    task.job.cancel()
    task.start(bpy.context)
    result, reports = drive(task)
    assert result == {"CANCELLED"} and reports[0][0] == "WARNING"
    assert props.runtime.atlas("builtin") is None


def test_failed_build_reports_what_to_do(registered):
    s = settings()
    s.n_clusters = 500
    task = operators.AtlasBuildTask("builtin", props.atlas_params(s), None, bpy.context.scene.name).start(bpy.context)
    result, reports = drive(task)
    assert result == {"CANCELLED"}
    ((kind, message),) = reports
    # The message names the panel's field, not the API's argument (n_clusters=) or the CLI's flag.
    assert kind == "ERROR" and message.startswith("atlas build failed: the Clusters field must be between 2 and 77")
    assert props.runtime.atlas("builtin") is None
    with pytest.raises(RuntimeError, match="the Clusters field must be between 2 and 77"):
        bpy.ops.brdfmix.build_atlas()


@pytest.mark.parametrize("kind", ["missing folder", "empty folder", "unreadable file"])
def test_bad_database_reports_clearly_and_builds_nothing(registered, tmp_path, kind):
    if kind == "missing folder":
        source, expected = str(tmp_path / "nowhere"), "no such database"
    elif kind == "empty folder":
        source, expected = str(tmp_path), "has no materials"
    else:
        (tmp_path / "broken.binary").write_bytes(b"\x01\x02\x03 not a MERL file")
        source, expected = str(tmp_path / "broken.binary"), "broken.binary"
    with pytest.raises(RuntimeError) as err:
        bpy.ops.brdfmix.build_atlas(source=source)
    message = str(err.value)
    assert f"cannot open database '{source}'" in message and expected in message, message
    assert "Preferences > Add-ons > brdfmix" in message
    assert props.runtime.atlases == {} and props.runtime.build is None
    with pytest.raises(RuntimeError, match=f"cannot open database '{source}'"):
        bpy.ops.brdfmix.open_database(source=source)


def test_second_build_while_one_runs_is_refused(registered):
    task = operators.AtlasBuildTask("builtin", {"method": "mds", "auto": True}, None, bpy.context.scene.name)
    task.start(bpy.context)
    try:
        assert bpy.ops.brdfmix.build_atlas() == {"CANCELLED"}  # a warning, not an error
    finally:
        task.cancel()
        drive(task)


def test_cancel_button_stops_a_running_build(registered):
    assert bpy.ops.brdfmix.cancel_build() == {"CANCELLED"}  # nothing runs: a warning, no error
    task = operators.AtlasBuildTask("builtin", {"method": "mds", "auto": True}, None, bpy.context.scene.name)
    task.start(bpy.context)
    assert bpy.ops.brdfmix.cancel_build() == {"FINISHED"}
    result, reports = drive(task)
    assert result == {"CANCELLED"} and reports[0][0] == "WARNING" and props.runtime.atlas("builtin") is None


# --------------------------------------------------------------------------------------------------
# Interest points, materials, live t
# --------------------------------------------------------------------------------------------------
def set_interest_points():
    assert bpy.ops.brdfmix.interest_add(which="A", material="gold-polished") == {"FINISHED"}
    assert bpy.ops.brdfmix.interest_add(which="B", material="red-plastic-glossy") == {"FINISHED"}
    assert bpy.ops.brdfmix.interest_add(which="B", material="blue-plastic-glossy") == {"FINISHED"}
    s = settings()
    s.interest_b[0].weight = 3.0


def test_interest_point_operators(registered):
    bpy.ops.brdfmix.open_database()
    s = settings()
    s.material_index = 2
    assert bpy.ops.brdfmix.interest_add(which="A") == {"FINISHED"}  # the list's selection
    assert [(e.material, e.weight) for e in s.interest_a] == [(s.materials[2].name, 1.0)]
    assert bpy.ops.brdfmix.interest_add(which="A") == {"CANCELLED"}  # already there: a warning
    assert bpy.ops.brdfmix.interest_add(which="B", material="nylon-x") == {"FINISHED"}
    with pytest.raises(RuntimeError, match="interest point B has no entry 3 \\(it has 1\\)"):
        bpy.ops.brdfmix.interest_remove(which="B", index=2)
    assert bpy.ops.brdfmix.interest_remove(which="B", index=0) == {"FINISHED"}
    assert len(s.interest_b) == 0
    for op in (
        operators.BRDFMIX_OT_interest_add,
        operators.BRDFMIX_OT_interest_remove,
        operators.BRDFMIX_OT_create_material,
        operators.BRDFMIX_OT_create_sequence,
    ):
        assert "UNDO" in op.bl_options


def test_create_material_needs_an_atlas_and_finished_interest_points(registered):
    with pytest.raises(RuntimeError, match="no atlas of 'Built-in' yet: press Build Atlas first"):
        bpy.ops.brdfmix.create_material()
    build_sync(method="mds", auto=False, n_components=5)
    with pytest.raises(RuntimeError, match="interest point A is empty: select a material in the list"):
        bpy.ops.brdfmix.create_material()
    bpy.ops.brdfmix.interest_add(which="A", material="gold-polishd")
    bpy.ops.brdfmix.interest_add(which="B", material="red-rubber")
    with pytest.raises(
        RuntimeError, match="unknown material 'gold-polishd' in interest point; did you mean 'gold-polished'"
    ):
        bpy.ops.brdfmix.create_material()
    assert not any(api.is_brdfmix_material(m) for m in bpy.data.materials)  # nothing half-made


def _held_creation_spaces(monkeypatch):
    """Records every creation space built (CreationSpace.__init__: the Delaunay triangulation) with the
    thread that built it, and holds each build until released: -> (builder thread idents, reached,
    release). The test's stand-in for a slow triangulation, and its witness of where it ran."""
    from brdfmix.core.atlas import CreationSpace

    builders, reached, release = [], threading.Event(), threading.Event()
    inner = CreationSpace.__init__

    def held(self, *args):
        builders.append(threading.get_ident())
        reached.set()
        assert release.wait(60)
        inner(self, *args)

    monkeypatch.setattr(CreationSpace, "__init__", held)
    return builders, reached, release


def drive_space_task(task):
    return drive(task, timeout=120.0, running=lambda state: state == "running")


def test_creation_space_is_prepared_in_a_worker_then_create_is_immediate(registered, monkeypatch):
    """The behaviour, not a wall time: the triangulation runs once, in the task's worker thread; while
    the worker is held inside it the UI thread's ticks return (they never wait for the worker), and
    Create then uses the cached space (no triangulation on the UI thread)."""
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    a, b = props.interest(settings(), "A"), props.interest(settings(), "B")
    assert not atlas.has_creation_space(a, b)
    builders, reached, release = _held_creation_spaces(monkeypatch)
    task = operators.CreationSpaceTask(atlas, a, b).start(bpy.context)
    assert props.runtime.space_task is task
    assert reached.wait(30)
    for _ in range(3):  # the worker is inside the triangulation; the UI thread is not held by it
        assert task.tick(bpy.context, Reports()) == "running"
    assert not task.job.poll().done
    release.set()
    state, reports = drive_space_task(task)
    assert state == "finished" and not reports and props.runtime.space_task is None
    assert builders == [task.job._thread.ident] and builders[0] != threading.main_thread().ident
    assert atlas.has_creation_space(a, b)
    made = sum(api.is_brdfmix_material(m) for m in bpy.data.materials)
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    assert sum(api.is_brdfmix_material(m) for m in bpy.data.materials) == made + 1
    assert len(builders) == 1  # no triangulation left to do: Create used the worker's space


def test_cancelled_creation_space_creates_no_material(registered, monkeypatch):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    a, b = props.interest(settings(), "A"), props.interest(settings(), "B")
    _, reached, release = _held_creation_spaces(monkeypatch)
    task = operators.CreationSpaceTask(atlas, a, b).start(bpy.context)
    assert reached.wait(30)
    task.cancel()  # what Esc does
    release.set()
    state, reports = drive_space_task(task)
    assert state == "cancelled"
    assert reports[-1] == ("WARNING", "cancelled while preparing the creation space; no material was created")
    assert not any(api.is_brdfmix_material(m) for m in bpy.data.materials)
    assert props.runtime.space_task is None


def test_creation_space_failure_is_reported(registered):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    a, b = props.interest(settings(), "A"), props.interest(settings(), "B")

    def broken(a, b):
        raise brdfmix.GeometryError("the creation space's points are degenerate")

    atlas.creation_space = broken
    state, reports = drive_space_task(operators.CreationSpaceTask(atlas, a, b).start(bpy.context))
    del atlas.creation_space
    assert state == "failed"
    kind, message = reports[-1]
    assert kind == "ERROR" and message.startswith("could not prepare the creation space of A and B:")
    assert "degenerate" in message


def test_create_material_assigns_it_and_its_recipe_is_the_panel_state(registered):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    settings().t = 0.3
    obj = mesh_object()
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    material = obj.active_material
    info = api.material_info(material)
    assert info["recipe"]["interest_points"] == {
        "a": {"gold-polished": 1.0},
        "b": {"red-plastic-glossy": 0.75, "blue-plastic-glossy": 0.25},
    }
    assert info["t"] == pytest.approx(0.3)
    _, _, core = atlas.create({"gold-polished": 1.0}, {"red-plastic-glossy": 0.75, "blue-plastic-glossy": 0.25}, 0.3)
    assert info["weights"] == pytest.approx(core["weights"])  # the read-outs are the core's blend


def test_fresnel_toggle_creates_with_it_and_refits_the_active_material(registered):
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    s.t, s.fresnel_ior, s.fresnel_check, s.fresnel = 0.3, 1.6, False, True
    obj = mesh_object()
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    material = obj.active_material
    info = api.material_info(material)
    assert info["model"]["fresnel_ior"] == pytest.approx(1.6) and info["recipe"]["fresnel_ior"] == pytest.approx(1.6)
    assert "fresnel_choice" not in info["model"]  # Check off: the terms, unchecked
    h_on = bpy.data.images[info["lut"]].size[1]
    s.fresnel = False  # the toggle refits the active material without the terms, at once
    info = api.material_info(material)
    assert info["model"]["fresnel_ior"] == 0.0 and "fresnel_ior" not in info["recipe"]
    assert bpy.data.images[info["lut"]].size[1] < h_on
    assert props.runtime.live_error == "" and props.runtime.live_status.startswith("Fresnel off applied")


def test_fresnel_check_creates_what_the_check_picks_and_its_toggle_refits(registered):
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    s.t, s.fresnel_ior, s.fresnel = 0.3, 1.6, True
    assert s.fresnel_check  # on by default
    obj = mesh_object()
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    material = obj.active_material
    info = api.material_info(material)
    choice = info["model"]["fresnel_choice"]
    kept = choice["picked"] == "fresnel"
    assert kept == (choice["fresnel"] < choice["ggx"])
    assert info["model"]["fresnel_ior"] == (pytest.approx(1.6) if kept else 0.0)
    assert ("fresnel_ior" in info["recipe"]) == kept
    assert panel_model.fresnel_text(info["model"]).startswith(
        "Fresnel terms: IOR 1.60 (kept" if kept else "Fresnel terms: off (dropped"
    )
    s.fresnel_check = False  # the toggle refits the active material with the terms, unchecked
    info = api.material_info(material)
    assert info["model"]["fresnel_ior"] == pytest.approx(1.6) and "fresnel_choice" not in info["model"]
    s.fresnel_check = True  # and on again: checked at the material's blend
    assert "fresnel_choice" in api.material_info(material)["model"]
    assert props.runtime.live_error == "" and props.runtime.live_status.startswith("Fresnel check (")
    s.fresnel = False  # Check Fresnel Here decides again at the material's blend, whatever the toggle
    api.set_material_t(material, 0.8)  # a t step keeps the terms as they are and drops the old scores
    assert "fresnel_choice" not in api.material_info(material)["model"]
    assert bpy.ops.brdfmix.check_fresnel() == {"FINISHED"}
    choice = api.material_info(material)["model"]["fresnel_choice"]  # at the material's roughnesses now
    kept = choice["picked"] == "fresnel"
    assert kept == (choice["fresnel"] < choice["ggx"])
    assert api.material_info(material)["model"]["fresnel_ior"] == (pytest.approx(1.6) if kept else 0.0)


def test_dragging_t_coalesces_and_rewrites_the_lut_pixels(registered):
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    s.t = 0.1
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    material = obj.active_material
    before = lut_pixels(material)
    applied = props.runtime.live.applied
    for t in (0.2, 0.35, 0.5, 0.65, 0.8):  # a drag: five updates before the timer runs
        s.t = t
    assert bpy.app.timers.is_registered(props.live_tick)
    assert props.runtime.live.pending == {material.name: pytest.approx(0.8)}
    np.testing.assert_array_equal(lut_pixels(material), before)  # nothing refitted inside the callback
    props.flush_live()
    assert props.runtime.live.applied == applied + 1  # one refit for the whole drag
    after = lut_pixels(material)
    assert np.abs(after - before).max() > 1e-3
    info = api.material_info(material)
    assert info["t"] == pytest.approx(0.8)
    _, _, core = atlas.create({"gold-polished": 1.0}, {"red-plastic-glossy": 0.75, "blue-plastic-glossy": 0.25}, 0.8)
    assert info["weights"] == pytest.approx(core["weights"])
    assert props.runtime.live_status.startswith("t = 0.800 applied in") and props.runtime.live_error == ""
    assert not bpy.app.timers.is_registered(props.live_tick)


TRIANGLE = [
    {"gold-polished": 1.0},
    {"red-plastic-glossy": 0.75, "blue-plastic-glossy": 0.25},
    {"white-fabric-felt": 1.0},
]


def test_triangle_picker_creates_moves_live_and_renders(registered, tmp_path):
    """Three points in the panel: C added from the list, the two weight sliders set, Create Material
    makes the material of the triangle; dragging the sliders is coalesced like t (one refit for the
    drag, LUT pixels rewritten in place); the result renders unlike the material at A."""
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    assert bpy.ops.brdfmix.interest_add(which="C", material="white-fabric-felt") == {"FINISHED"}
    s = settings()
    s.weight_a, s.weight_b = 0.5, 0.3
    obj = mesh_object()
    assert bpy.ops.brdfmix.create_material() == {"FINISHED"}
    material = obj.active_material
    info = api.material_info(material)
    assert info["recipe"]["interest_points"]["points"] == TRIANGLE
    assert info["point_weights"] == pytest.approx([0.5, 0.3, 0.2]) and info["t"] is None
    _, _, core = atlas.create_among(TRIANGLE, [0.5, 0.3, 0.2])
    assert info["weights"] == pytest.approx(core["weights"])
    text = labels(draw_everything())
    assert "C = 1 - A - B = 0.200" in text and "weights 0.500 / 0.300 / 0.200" in text
    before, applied = lut_pixels(material), props.runtime.live.applied
    for u, v in ((0.4, 0.3), (0.3, 0.3), (0.2, 0.2), (0.1, 0.2)):  # a drag: eight updates
        s.weight_a, s.weight_b = u, v
    assert bpy.app.timers.is_registered(props.live_tick)
    kind, weights = props.runtime.live.pending[material.name]
    assert kind == "weights" and weights == pytest.approx((0.1, 0.2, 0.7))
    np.testing.assert_array_equal(lut_pixels(material), before)  # nothing refitted inside the callback
    props.flush_live()
    assert props.runtime.live.applied == applied + 1
    assert np.abs(lut_pixels(material) - before).max() > 1e-3
    info = api.material_info(material)
    assert info["point_weights"] == pytest.approx([0.1, 0.2, 0.7])
    _, _, core = atlas.create_among(TRIANGLE, [0.1, 0.2, 0.7])
    assert info["weights"] == pytest.approx(core["weights"])
    assert props.runtime.live_status.startswith("weights 0.10/0.20/0.70 applied in") and not props.runtime.live_error
    # A + B above 1: said in the panel, nothing submitted, and Create Material refuses.
    s.weight_a = 0.9
    assert "more than 1" in props.runtime.live_error and props.runtime.live.pending == {}
    assert "more than 1" in " ".join(labels(draw_everything()))  # wrapped over lines
    with pytest.raises(RuntimeError, match="more than 1"):
        bpy.ops.brdfmix.create_material()
    s.weight_a = 0.1
    props.flush_live()
    # Take from material restores the sliders from the material's weights.
    props.runtime.quiet_t = True
    s.weight_a, s.weight_b = 0.6, 0.1
    props.runtime.quiet_t = False
    assert bpy.ops.brdfmix.take_t() == {"FINISHED"}
    assert (s.weight_a, s.weight_b) == pytest.approx((0.1, 0.2))
    # Renders: the triangle's material (mostly white felt) is unlike the one at A (gold).
    gold = api.create_material(atlas, points=TRIANGLE, weights=[1.0, 0.0, 0.0], name="at A")
    path = api.render_strip([material, gold], str(tmp_path / "triangle.png"), size=24, samples=2)
    image = bpy.data.images.load(path)
    px = np.empty(48 * 24 * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(24, 48, 4)[..., :3]
    assert np.abs(px[:, :24].mean((0, 1)) - px[:, 24:].mean((0, 1))).max() > 0.02


def test_live_t_updates_rewrite_the_lut_in_place_per_step(registered, monkeypatch):
    """One drag step = property update + the timer's refit: every step applies its t to the active
    material, rewrites the pixels of the same LUT image (no new image, no new material) and builds
    no creation space (the cached one is used). The time per step is printed, not asserted (the
    issue's budget, a median of 50 ms, is a benchmark on a quiet machine)."""
    from brdfmix.core.atlas import CreationSpace

    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    material = obj.active_material
    image, n_images, n_materials = (
        bpy.data.images[material["brdfmix_lut"]],
        len(bpy.data.images),
        len(bpy.data.materials),
    )
    builds = []
    inner = CreationSpace.__init__
    monkeypatch.setattr(CreationSpace, "__init__", lambda self, *args: (builds.append(1), inner(self, *args))[1])
    s = settings()
    times, previous = [], lut_pixels(material)
    for k in range(20):
        start = time.perf_counter()
        s.t = 0.05 + 0.045 * k
        props.flush_live()
        times.append(time.perf_counter() - start)
        assert api.material_info(obj.active_material)["t"] == pytest.approx(s.t)
        pixels = lut_pixels(material)
        assert not np.array_equal(pixels, previous), k
        previous = pixels
    assert obj.active_material == material and bpy.data.images[material["brdfmix_lut"]] == image
    assert (len(bpy.data.images), len(bpy.data.materials)) == (n_images, n_materials)
    assert builds == []
    median = sorted(times)[len(times) // 2]
    print(f"t update -> LUT pixels: median {1000 * median:.1f} ms, max {1000 * max(times):.1f} ms")


def test_autoload_keeps_a_saved_list_and_drops_tags_of_atlases_not_in_this_session(registered):
    bpy.ops.brdfmix.open_database()
    build_sync(method="mds", auto=False, n_components=4, n_clusters=7)
    assert {m.cluster for m in settings().materials} == set(range(7))
    props.runtime.atlases.clear()  # a new session opening the saved .blend
    props._autoload()
    assert all(m.cluster == -1 for m in settings().materials) and len(settings().materials) == 78
    assert previews.job("builtin") is not None


def test_live_t_after_the_session_forgot_the_atlas_rederives_it_in_a_worker(registered):
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    settings().t = 0.2
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    material = obj.active_material
    before = lut_pixels(material)
    props.runtime.atlases.clear()  # as after reopening the .blend in a new session
    settings().t = 0.9
    props.live_tick()  # the timer's first run starts the re-derivation and returns at once
    assert props.runtime.rederive_job is not None
    props.flush_live()
    assert api.material_info(material)["t"] == pytest.approx(0.9)
    assert np.abs(lut_pixels(material) - before).max() > 1e-3


def test_take_t_sets_the_slider_without_a_refit(registered):
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    s.t = 0.3
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    props.flush_live()
    s.t = 0.9
    props.runtime.live.discard()  # the user picked another material meanwhile: nothing applied
    applied = props.runtime.live.applied
    assert bpy.ops.brdfmix.take_t() == {"FINISHED"}
    assert s.t == pytest.approx(0.3) and props.runtime.live.pending == {}
    props.flush_live()
    assert props.runtime.live.applied == applied
    obj.active_material = bpy.data.materials.new("plain")
    with pytest.raises(RuntimeError, match="not a brdfmix material with a recipe"):
        bpy.ops.brdfmix.take_t()


def test_t_on_a_material_without_recipe_says_why(registered):
    values, valid = brdfmix.open_database("builtin").table("gold-satin")
    from brdfmix.core import bridge

    model = bridge.fit_material(values, valid, n_lobes=1, n_bins=32)
    material = api.material_from_model(model, "preset gold")
    mesh_object().data.materials.append(material)
    settings().t = 0.7
    props.flush_live()
    assert "has no recipe" in props.runtime.live_error


def test_create_sequence_with_spheres(registered):
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    s.steps, s.spheres, s.sequence_name = 4, True, "walk"
    assert bpy.ops.brdfmix.create_sequence() == {"FINISHED"}
    names = [f"walk {k:02d}" for k in range(4)]
    assert all(api.is_brdfmix_material(bpy.data.materials[n]) for n in names)
    spheres = [o for o in bpy.data.objects if o.name.startswith("walk sphere")]
    assert sorted(o.active_material.name for o in spheres) == names
    ts = [api.material_info(bpy.data.materials[n])["t"] for n in names]
    assert ts == pytest.approx([0, 1 / 3, 2 / 3, 1])


def test_route_toggle_drives_create_sequence_and_live_t(registered):
    """Graph path in the panel: Create Sequence makes the path route's steps (recipes say so), and
    the live t moves the active material along the route the toggle shows."""
    atlas = build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    s = settings()
    a = {"gold-polished": 1.0}
    b = {"red-plastic-glossy": 0.75, "blue-plastic-glossy": 0.25}
    s.route, s.steps, s.spheres, s.sequence_name = "path", 5, False, "route"
    assert bpy.ops.brdfmix.create_sequence() == {"FINISHED"}
    want = atlas.sequence(a, b, steps=5, route="path")
    for k, step in enumerate(want):
        info = api.material_info(bpy.data.materials[f"route {k:02d}"])
        assert info["recipe"]["route"] == "path" and info["t"] == pytest.approx(step["t"])
        assert info["weights"] == pytest.approx(step["weights"])
    obj = mesh_object()
    s.route = "segment"
    bpy.ops.brdfmix.create_material()
    material = obj.active_material
    assert "route" not in api.material_info(material)["recipe"]
    s.route = "path"
    s.t = 0.3
    props.flush_live()
    info = api.material_info(obj.active_material)
    assert info["recipe"]["route"] == "path"
    assert info["weights"] == pytest.approx(atlas.create(a, b, 0.3, route="path")[2]["weights"])


def brdfmix_material_on_object():
    """An object whose active material Create Material made (atlas built, A and B set)."""
    build_sync(method="mds", auto=False, n_components=5)
    set_interest_points()
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    return obj


def test_export_binary_writes_merl_and_never_overwrites_without_confirmation(registered, tmp_path):
    obj = brdfmix_material_on_object()
    path = tmp_path / "mix.binary"
    assert bpy.ops.brdfmix.export_binary(filepath=str(path)) == {"FINISHED"}
    data = path.read_bytes()
    assert struct.unpack("<3i", data[:12]) == (90, 90, 180)
    assert len(data) == 12 + 8 * 3 * 90 * 90 * 180
    stamp = path.stat().st_mtime_ns
    with pytest.raises(RuntimeError, match="exists: tick Overwrite in the file browser's options"):
        bpy.ops.brdfmix.export_binary(filepath=str(path))
    assert path.stat().st_mtime_ns == stamp
    assert bpy.ops.brdfmix.export_binary(filepath=str(path), overwrite=True) == {"FINISHED"}
    assert bpy.ops.brdfmix.export_binary(filepath=str(tmp_path / "noext")) == {"FINISHED"}
    assert (tmp_path / "noext.binary").is_file()
    obj.active_material = bpy.data.materials.new("plain")
    assert not bpy.ops.brdfmix.export_binary.poll()  # only a brdfmix material can be exported


def test_export_materialx_writes_the_document_or_names_the_missing_package(registered, tmp_path):
    from brdfmix.core import bridge

    obj = brdfmix_material_on_object()
    path = tmp_path / "mix.mtlx"
    try:
        import MaterialX as mx
        from pxr import Usd, UsdShade
    except ImportError:  # Debian's Blender 3.4: its Python has neither; the panel says what to install
        with pytest.raises(RuntimeError, match="needs the Python package '(materialx|usd-core)'"):
            bpy.ops.brdfmix.export_mtlx(filepath=str(path))
        assert not path.exists() and not (tmp_path / "mix.exr").exists()
        return
    assert bpy.ops.brdfmix.export_mtlx(filepath=str(path)) == {"FINISHED"}
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, str(path))
    name = doc.getMaterialNodes()[0].getName()
    library = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), library)
    doc.setDataLibrary(library)
    assert doc.validate()[0]
    baked = bridge.read_baked(tmp_path / "mix.exr", tmp_path / "mix.json")
    shown = api.material_model(obj.active_material)  # what the node group evaluates
    np.testing.assert_allclose(baked["lobes"], shown["lobes"], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(baked["alphas"], shown["alphas"], rtol=1e-12)
    stage = Usd.Stage.Open(str(tmp_path / "mix.usda"))
    bound, _ = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath("/World/sphere")).ComputeBoundMaterial()
    assert bound and bound.GetPath().name == name
    stamp = path.stat().st_mtime_ns
    with pytest.raises(RuntimeError, match="exists: tick Overwrite in the file browser's options"):
        bpy.ops.brdfmix.export_mtlx(filepath=str(path))
    assert path.stat().st_mtime_ns == stamp
    assert bpy.ops.brdfmix.export_mtlx(filepath=str(path), overwrite=True) == {"FINISHED"}


# --------------------------------------------------------------------------------------------------
# Thumbnails
# --------------------------------------------------------------------------------------------------
def test_thumbnails_reach_the_previews_as_our_renderer_draws_them(registered, builtin_names):
    bpy.ops.brdfmix.open_database()
    job = previews.job("builtin")
    assert job is not None and bpy.app.timers.is_registered(previews._tick)
    deadline = time.monotonic() + 300
    ready = []
    while len(ready) < 3:
        assert time.monotonic() < deadline
        time.sleep(0.05)
        previews.pump()
        ready = [n for n in builtin_names if previews.preview("builtin", n) is not None]
    assert ready == builtin_names[: len(ready)]  # in database order
    name = ready[0]
    item = previews.preview("builtin", name)
    size = previews.THUMBNAIL_SIZE
    assert tuple(item.image_size) == (size, size)
    got = np.empty(size * size * 4, np.float32)
    item.image_pixels_float.foreach_get(got)
    values, valid = brdfmix.open_database("builtin").table(name)
    rendered = thumbnails.render_thumbnail(values, valid, size)
    np.testing.assert_allclose(got, thumbnails.preview_pixels(rendered), atol=1.5 / 255)
    assert tuple(item.icon_size) == (thumbnails.ICON_SIZE,) * 2  # list rows draw the small icon
    small = np.empty(thumbnails.ICON_SIZE**2 * 4, np.float32)
    item.icon_pixels_float.foreach_get(small)
    np.testing.assert_allclose(small, thumbnails.preview_pixels(thumbnails.icon(rendered)), atol=1.5 / 255)


# --------------------------------------------------------------------------------------------------
# Draw code against this Blender's RNA
# --------------------------------------------------------------------------------------------------
ICONS = set(bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys())


class CheckedOperatorProps:
    def __init__(self, idname):
        module, name = idname.split(".")
        self._rna = getattr(getattr(bpy.ops, module), name).get_rna_type()

    def __setattr__(self, key, value):
        if key != "_rna":
            assert key in self._rna.properties, f"operator has no property '{key}'"
        object.__setattr__(self, key, value)


class CheckedLayout:
    """Records a draw; fails on any UILayout function, parameter, property, operator or icon this
    Blender does not have."""

    FUNCTIONS = {f.identifier: [p.identifier for p in f.parameters] for f in bpy.types.UILayout.bl_rna.functions}

    def __init__(self, calls):
        object.__setattr__(self, "calls", calls)

    def __setattr__(self, key, value):
        assert key in bpy.types.UILayout.bl_rna.properties, f"UILayout has no attribute '{key}'"

    def __getattr__(self, name):
        assert name in self.FUNCTIONS, f"UILayout.{name} does not exist in Blender {bpy.app.version_string}"
        params = self.FUNCTIONS[name]

        def call(*args, **kwargs):
            bound = dict(zip(params, args))
            for key in kwargs:
                assert key in params, f"UILayout.{name} has no parameter '{key}' in {bpy.app.version_string}"
            bound.update(kwargs)
            if "icon" in bound:
                assert bound["icon"] in ICONS, f"no icon '{bound['icon']}'"
            if name.startswith("prop"):
                data, prop = bound["data"], bound["property"]
                assert prop in data.bl_rna.properties, f"{data} has no property '{prop}'"
            if name == "template_list":
                assert getattr(bpy.types, bound["listtype_name"]).is_registered
                assert bound["propname"] in bound["dataptr"].bl_rna.properties
                assert bound["active_propname"] in bound["active_dataptr"].bl_rna.properties
            self.calls.append((name, bound))
            if name == "operator":
                return CheckedOperatorProps(bound["operator"])
            if name in ("row", "column", "box", "split", "column_flow", "grid_flow"):
                return CheckedLayout(self.calls)
            return None

        return call


def draw_everything():
    calls = []
    panel.draw(CheckedLayout(calls), bpy.context)
    panel.draw_advanced(CheckedLayout(calls), bpy.context)
    s = settings()
    for layout_type in ("DEFAULT", "GRID"):
        for index, item in enumerate(list(s.materials)[:3]):
            fake = type("UL", (), {"layout_type": layout_type})()
            panel.BRDFMIX_UL_materials.draw_item(
                fake, bpy.context, CheckedLayout(calls), s, item, 0, s, "material_index", index
            )
    return calls


def labels(calls):
    return [b.get("text", "") for name, b in calls if name == "label"]


def test_draw_code_uses_only_what_this_blender_has_in_every_state(registered, builtin_names):
    calls = draw_everything()  # nothing listed yet
    assert any(b.get("text") == "List Materials" for n, b in calls if n == "operator")
    bpy.ops.brdfmix.open_database()
    task = operators.AtlasBuildTask("builtin", {"method": "mds", "auto": True}, None, bpy.context.scene.name)
    task.start(bpy.context)
    calls = draw_everything()  # while building: progress + cancel
    assert any(b.get("operator") == "brdfmix.cancel_build" for n, b in calls if n == "operator")
    drive(task)
    set_interest_points()
    obj = mesh_object()
    bpy.ops.brdfmix.create_material()
    calls = draw_everything()  # atlas, interest mixes, active brdfmix material read-outs
    text = labels(calls)
    info = api.material_info(obj.active_material)
    assert all(line in text for line in panel_model.atlas_lines(props.runtime.atlas("builtin")))
    assert f"Fit error: {panel_model.fit_error_text(info['fit_error'])}" in text
    assert f"Simplex {panel_model.simplex_text(info['simplex'], len(info['weights']))}" in text
    assert any(t.strip() in panel_model.weight_lines(info["weights"]) for t in text)
    assert "75%" in text and "25%" in text  # B's weights 3 : 1, shown normalised
    assert any(n == "template_list" for n, _ in calls)
    obj.active_material = bpy.data.materials.new("plain")
    assert "'plain' is not a brdfmix material" in labels(draw_everything())
    props.runtime.errors["builtin"] = "simulated: the folder vanished"
    assert "Cannot open this database:" in labels(draw_everything())
