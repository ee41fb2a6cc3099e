"""The add-on's background jobs as seen from the UI thread: a WorkerTask is a core BackgroundJob that
a modal operator polls on a window-manager timer, with its status text in the area header and the
status bar, registered in props.runtime.<slot> while it runs.

AtlasBuildTask runs Atlas.fit in a worker thread; Esc cancels (the progress callback then returns
False and Atlas.fit raises Cancelled), and a cancelled or failed build publishes nothing: the
previous atlas and the list's cluster tags stay as they were. CreationSpaceTask prepares a creation
space that is not cached yet (its Delaunay triangulation can take a minute on a large database).
Tests drive both through tick()."""

import traceback

import bpy

from ..core import panel_model
from ..core.jobs import CANCELLED, FAILED, FINISHED, RUNNING, BackgroundJob
from . import previews, props


def _api():
    from . import api

    return api


def describe(exc):
    """A user-facing message for an exception: brdfmix's own errors already say what to do (a parameter
    they name is worded as the panel's field); anything else is unexpected (its traceback goes to the console)."""
    from ..core.errors import BrdfmixError, worded

    if isinstance(exc, (BrdfmixError, panel_model.InterestError)):
        return worded(exc, props.field_words(props.BRDFMIX_PG_scene))
    traceback.print_exception(type(exc), exc, exc.__traceback__)
    return f"unexpected {type(exc).__name__}: {exc} (details in the system console; please report it)"


class WorkerTask:
    """A BackgroundJob watched from the UI thread by a modal operator: registered in
    props.runtime.<slot> while it runs, with its status text in the area header and status bar."""

    runtime_slot = ""

    def __init__(self, job):
        self.job = job
        self.area = None

    def start(self, context):
        setattr(props.runtime, self.runtime_slot, self)
        self.area = getattr(context, "area", None)
        self.job.start()
        return self

    def cancel(self):
        self.job.cancel()

    def _status(self, context, text):
        if self.area is not None:
            try:
                self.area.header_text_set(text)
            except (ReferenceError, AttributeError):
                self.area = None
        workspace = getattr(context, "workspace", None)
        if workspace is not None:
            workspace.status_text_set(text)

    def _end(self, context):
        """Clears the status text and the runtime slot once the job is done."""
        self._status(context, None)
        if getattr(props.runtime, self.runtime_slot) is self:
            setattr(props.runtime, self.runtime_slot, None)
        previews.redraw()


PREPARE_SHARE = 0.7  # share of the progress bar for the atlas build; the rest is the preparation


class AtlasBuildTask(WorkerTask):
    """One atlas build in a worker thread. The worker opens its own Database object (no object is
    shared between threads); the result is published on the main thread by tick() only when the
    build finished: runtime.atlases[source] and the cluster tags of the scene's list."""

    runtime_slot = "build"

    def __init__(self, source, params, cache_dir, scene_name):
        from ..core.errors import Cancelled

        self.source, self.params, self.cache_dir, self.scene_name = source, dict(params), cache_dir, scene_name
        super().__init__(BackgroundJob(self._work, cancelled_types=(Cancelled,), name="brdfmix atlas build"))
        self.ticks = 0

    def _work(self, progress):
        api = _api()
        database = api.open_database(self.source, cache_dir=self.cache_dir or None)
        # The build, then the preparation of the live fit (every material sampled once, stored on
        # disk), so that the first drag of t meets no unsampled material.
        atlas = api.build_atlas(database, progress=lambda f, s: progress(PREPARE_SHARE * f, s), **self.params)
        api.prepare_atlas(atlas, progress=lambda f, s: progress(PREPARE_SHARE + (1 - PREPARE_SHARE) * f, s))
        return atlas

    def start(self, context):
        context.window_manager.progress_begin(0, 100)
        return super().start(context)

    def tick(self, context, report):
        """One poll from the UI thread (a few microseconds while the worker runs). -> the modal
        operator's return set."""
        self.ticks += 1
        snap = self.job.poll()
        wm = context.window_manager
        if not snap.done:
            wm.progress_update(int(round(100 * snap.fraction)))
            self._status(context, panel_model.progress_text(snap.fraction, snap.status, snap.elapsed))
            previews.redraw()
            return {"RUNNING_MODAL"}
        wm.progress_end()
        self._end(context)
        if snap.state == FINISHED:
            publish_atlas(self.source, snap.result, self.scene_name, self.cache_dir)
            report(
                {"INFO"},
                f"atlas of '{props.source_label(self.source)}' built in {snap.elapsed:.1f} s: "
                f"{panel_model.atlas_summary(snap.result)}",
            )
            return {"FINISHED"}
        if snap.state == CANCELLED:
            report({"WARNING"}, "atlas build cancelled; nothing changed (the previous atlas, if any, is kept)")
            return {"CANCELLED"}
        assert snap.state == FAILED
        report({"ERROR"}, f"atlas build failed: {describe(snap.error)}")
        return {"CANCELLED"}


def publish_atlas(source, atlas, scene_name, cache_dir):
    props.runtime.atlases[source] = atlas
    scene = bpy.data.scenes.get(scene_name) if scene_name else None
    s = getattr(scene, "brdfmix", None)
    if s is None:
        return
    if s.listed_source == source:
        props.set_cluster_tags(s, source)
    elif props.current_source(s) == source:
        props.fill_material_list(s, source, cache_dir)


class CreationSpaceTask(WorkerTask):
    """Prepares the creation space of interest points (a, b) in a worker thread: on a large database
    its Delaunay triangulation in the reduced space takes seconds to minutes (MERL-100 in 10-D:
    17-81 s), which the UI must not wait for. Once the space is cached the operator creates its
    materials on the UI thread, which is then fast. Esc stops waiting and creates nothing; CGAL cannot
    be interrupted, so the worker still finishes and caches the space (invisible, and it makes the
    next Create instant)."""

    runtime_slot = "space_task"

    def __init__(self, atlas, *points):
        self.atlas, self.points = atlas, list(points)
        super().__init__(BackgroundJob(self._work, name="brdfmix creation space"))

    def _work(self, progress):
        progress(0.0, "triangulating the creation space")
        return self.atlas.points_space(self.points)

    def _which(self):
        return "A and B" if len(self.points) == 2 else "A, B and C"

    def tick(self, context, report):
        """One poll from the UI thread -> RUNNING, FINISHED (the space is cached), CANCELLED or FAILED."""
        snap = self.job.poll()
        if not snap.done:
            h = self.atlas.n_components_
            self._status(
                context,
                f"brdfmix: triangulating the creation space of {self._which()} ({h}-D), {snap.elapsed:.0f} s; Esc cancels",
            )
            previews.redraw()  # the panel's waiting line
            return RUNNING
        self._end(context)
        if snap.state == CANCELLED:
            report({"WARNING"}, "cancelled while preparing the creation space; no material was created")
        elif snap.state == FAILED:
            report({"ERROR"}, f"could not prepare the creation space of {self._which()}: {describe(snap.error)}")
        return snap.state
