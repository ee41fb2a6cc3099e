"""The panel's settings (bpy.types.Scene.brdfmix -> BRDFMIX_PG_scene) and the session state that
cannot live in a .blend: opened databases, fitted atlases, the build in progress and the live t.

The t slider (and the triangle's two weight sliders, for a material of three points) updates the
active brdfmix material live: its update callback only records the value
(core/coalesce.py); a timer applies the latest one with api.set_material_t, at most one refit at a
time and paced by the refit's own duration, so dragging stays smooth. A reopened .blend whose atlas
is not in this session yet re-derives it from the recipe in a worker thread first (seconds), then
applies the t the user asked for last.

api.py and the core are imported on first use, so the add-on's module imports without the native
module (enabling then shows the reason in the preferences instead of failing)."""

import json
import time

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..core import panel_model
from ..core.coalesce import Coalescer
from ..core.jobs import BackgroundJob
from . import lifecycle, preferences, previews

METHOD_ITEMS = [
    ("mds", "MDS", "Classical multidimensional scaling (linear, fast)"),
    ("isomap", "Isomap", "Geodesic distances on the k-nearest-neighbour graph"),
    ("lle", "LLE", "Locally linear embedding"),
    ("pca", "PCA", "Principal component analysis"),
]
LIVE_MIN_INTERVAL = 0.03  # s between two live refits at least (more when a refit takes longer)


def _api():
    from . import api

    return api


# --------------------------------------------------------------------------------------------------
# Session state
# --------------------------------------------------------------------------------------------------
class Runtime:
    """What the add-on knows in this Blender session (never saved): per database source, the opened
    Database (used on the main thread only) and the last atlas built from it."""

    def __init__(self):
        self.databases = {}
        self.atlases = {}
        self.rederived = {}  # atlas_key -> atlas re-derived from a recipe (reopened .blend)
        self.errors = {}  # source -> why it could not be opened
        self.build = None  # operators.AtlasBuildTask while one runs
        self.space_task = None  # operators.CreationSpaceTask while one runs
        self.live = Coalescer(lambda name, t: _apply_t(name, t), min_interval=LIVE_MIN_INTERVAL)
        self.live_status = ""  # last live update: "t = 0.40 in 12 ms" or the error
        self.live_error = ""
        self.rederive_job = None
        self.rederive_pending = None  # (material name, t) to apply once the atlas is re-derived
        self.quiet_t = False  # True while the slider is set from a material (no refit)

    def database(self, source, cache_dir=None):
        """The Database of `source` (opened once); raises brdfmix errors that say what to do."""
        db = self.databases.get(source)
        if db is None:
            try:
                db = _api().open_database(source, cache_dir=cache_dir or None)
            except Exception as exc:
                self.errors[source] = str(exc)
                raise
            self.errors.pop(source, None)
            self.databases[source] = db
        return db

    def atlas(self, source):
        return self.atlases.get(source)

    def matching_atlas(self, recipe):
        """An atlas of this session that a material's recipe names (same database and parameters)."""
        from ..core.live import atlas_key

        want = atlas_key(recipe["database"], recipe["atlas"])
        for atlas in list(self.atlases.values()) + list(self.rederived.values()):
            if atlas_key(atlas.database_identity_, _jsonable(atlas.chosen_params_())) == want:
                return atlas
        return None

    def shutdown(self):
        """Cancels the work in flight and forgets everything (add-on unregistered)."""
        if self.build is not None:
            try:
                bpy.context.window_manager.progress_end()
            except (AttributeError, RuntimeError):
                pass
        # Cancelled work stops at its next progress call; a step without one (a database's first
        # slices) may take seconds, so the wait is short and the daemon thread ends on its own
        # later, publishing nothing (its result is only taken by a runtime that no longer exists).
        for job in (self.build.job if self.build is not None else None, self.rederive_job):
            if job is not None:
                job.cancel()
                job.join(1.0)
        self.__init__()


def _jsonable(params):
    return json.loads(json.dumps(params, default=lambda v: v.item() if hasattr(v, "item") else str(v)))


runtime = Runtime()


# --------------------------------------------------------------------------------------------------
# Helpers for the panel and the operators
# --------------------------------------------------------------------------------------------------
def settings(context=None):
    scene = (context or bpy.context).scene
    return getattr(scene, "brdfmix", None)


def cache_dir(context=None):
    prefs = preferences.get_preferences(context)
    return prefs.cache_dir if prefs is not None else None


def sources(context=None):
    prefs = preferences.get_preferences(context)
    return preferences.database_sources(prefs) if prefs is not None else ["builtin"]


def source_label(source):
    if source == "builtin":
        return "Built-in"
    import os

    return os.path.basename(source.rstrip("/\\")) or source


def current_source(s):
    return s.database or "builtin"


def active_material(context=None):
    """The active object's active material, or None."""
    context = context or bpy.context
    obj = getattr(context, "object", None) or getattr(context, "active_object", None)
    return obj.active_material if obj is not None else None


def active_brdfmix_material(context=None):
    material = active_material(context)
    if material is not None and _api().is_brdfmix_material(material):
        return material
    return None


def atlas_params(s):
    """The scene's atlas settings as api.build_atlas keyword arguments."""
    params = {
        "method": s.method,
        "auto": bool(s.auto),
        "n_clusters": int(s.n_clusters) or None,
        "resolution": "native" if s.resolution_mode == "NATIVE" else f"uniform {int(s.resolution)}",
    }
    if not s.auto:
        params.update(n_components=int(s.n_components), n_neighbors=int(s.n_neighbors))
    return params


def field_words(*owners):
    """words(name, value) for core.errors.worded: an API parameter named in an error as the UI field that
    sets it, a property of one of `owners` (property groups or operators): 'the Components field' for
    n_components; None when no field sets it."""

    def words(name, value):
        for owner in owners:
            prop = owner.bl_rna.properties.get(name)
            if prop is not None:
                return f"the {prop.name} field"
        return None

    return words


def interest_collection(s, which):
    """The scene's entries of interest point A, B or C."""
    return {"A": s.interest_a, "B": s.interest_b, "C": s.interest_c}[which]


def interest_entries(s, which):
    return [(e.material, e.weight) for e in interest_collection(s, which)]


def interest(s, which):
    """An interest point as the api takes it ({name: weight} summing to 1); InterestError when the
    user has not finished it."""
    return panel_model.interest_spec(interest_entries(s, which), which)


def fill_material_list(s, source, cache_dir_=None):
    """The list shows `source`'s materials with their cluster tags; starts its thumbnails."""
    db = runtime.database(source, cache_dir_)
    labels = panel_model.cluster_labels(runtime.atlas(source))
    s.materials.clear()
    for name in db.names:
        item = s.materials.add()
        item.name = name
        item.cluster = labels.get(name, -1)
    s.listed_source = source
    s.material_index = min(max(s.material_index, 0), max(len(db.names) - 1, 0))
    previews.request(source, cache_dir_)


def set_cluster_tags(s, source):
    labels = panel_model.cluster_labels(runtime.atlas(source))
    if s.listed_source == source:
        for item in s.materials:
            item.cluster = labels.get(item.name, -1)


# --------------------------------------------------------------------------------------------------
# Live t
# --------------------------------------------------------------------------------------------------
def _apply_t(name, t):
    """Coalescer callback (main thread): moves material `name` to t, or to the triangle's weights when
    t is ("weights", (u, v, w)) (submitted by the triangle's sliders)."""
    api = _api()
    material = bpy.data.materials.get(name)
    if material is None:
        return
    info = api.material_info(material)
    recipe = info["recipe"] if info else None
    if recipe is None:
        runtime.live_error = (
            f"'{name}' has no recipe (applied without its database): t cannot change it; "
            f"create the material with Create Material"
        )
        return
    atlas = runtime.matching_atlas(recipe)
    if atlas is None:
        _start_rederive(recipe, name, t)
        return
    start = time.perf_counter()
    weights = t[1] if isinstance(t, tuple) else None
    try:
        if weights is not None:
            api.set_material_weights(material, list(weights), atlas=atlas)
        else:
            api.set_material_t(material, t, atlas=atlas, route=settings().route)
    except Exception as exc:
        runtime.live_error = f"{'weights' if weights is not None else 't'} of '{name}': {exc}"
        raise
    runtime.live_error = ""
    what = "weights " + "/".join(f"{w:.2f}" for w in weights) if weights is not None else f"t = {t:.3f}"
    runtime.live_status = f"{what} applied in {1000 * (time.perf_counter() - start):.0f} ms"


def _start_rederive(recipe, name, t):
    runtime.rederive_pending = (name, t)
    if runtime.rederive_job is not None and not runtime.rederive_job.poll().done:
        return
    path = recipe["database"].get("path", "builtin")
    cache = cache_dir()

    def work(progress):
        from ..core.atlas import Atlas
        from ..core.database import open_database

        return Atlas.from_recipe(recipe, open_database(path, cache_dir=cache or None), progress=progress)

    from ..core.errors import Cancelled

    runtime.live_status = f"re-deriving the atlas of '{name}' from database '{path}' ..."
    runtime.rederive_job = BackgroundJob(work, cancelled_types=(Cancelled,), name="brdfmix re-derive").start()


def _poll_rederive():
    """-> True while a re-derivation runs. On success the pending t is submitted again."""
    job = runtime.rederive_job
    if job is None:
        return False
    snap = job.poll()
    if not snap.done:
        runtime.live_status = f"re-deriving the material's atlas {100 * snap.fraction:.0f}% ({snap.status})"
        return True
    runtime.rederive_job = None
    pending, runtime.rederive_pending = runtime.rederive_pending, None
    if snap.state == "finished":
        from ..core.live import atlas_key

        atlas = snap.result
        runtime.rederived[atlas_key(atlas.database_identity_, _jsonable(atlas.chosen_params_()))] = atlas
        if pending is not None:
            runtime.live.submit(*pending)
    else:
        runtime.live_error = (
            f"could not re-derive the material's atlas: {snap.error}; open its database in "
            f"Preferences > Add-ons > brdfmix and press Build Atlas"
        )
    return False


def live_tick():
    """The live-t timer: applies the latest pending t (if due) and keeps going while needed."""
    rederiving = _poll_rederive()
    delay = runtime.live.pump()
    if runtime.live.last_error is not None:
        key, value, exc = runtime.live.last_error
        runtime.live_error = runtime.live_error or f"t of '{key}': {exc}"
        runtime.live.last_error = None
    previews.redraw()
    if rederiving or runtime.rederive_job is not None:
        return 0.1 if delay is None else min(delay, 0.1)
    return delay


def flush_live(timeout=600.0):
    """Applies every pending t now, waiting for a re-derivation in flight (scripts and tests; the
    UI uses the timer)."""
    deadline = time.monotonic() + timeout
    while True:
        runtime.live.flush()
        if runtime.rederive_job is None:
            break
        if time.monotonic() > deadline:
            raise TimeoutError("re-deriving the material's atlas took too long")
        runtime.rederive_job.join(0.05)
        _poll_rederive()
    if bpy.app.timers.is_registered(live_tick):
        bpy.app.timers.unregister(live_tick)


def _on_t(self, context):
    if runtime.quiet_t:
        return
    material = active_brdfmix_material(context)
    if material is None:
        return
    runtime.live.submit(material.name, float(self.t))
    lifecycle.add_timer(live_tick, first_interval=0.0)


def fresnel_options(s):
    """The panel's Fresnel settings as the API's {fresnel_ior (0 = off), fresnel_check}."""
    return {
        "fresnel_ior": float(s.fresnel_ior) if s.fresnel else 0.0,
        "fresnel_check": bool(s.fresnel and s.fresnel_check),
    }


def _on_fresnel(self, context):
    """The Fresnel toggle / IOR: refits the active brdfmix material with (or without) the terms now
    (one refit, the node group rebuilt for the new layout); new materials take it at creation."""
    if runtime.quiet_t:
        return
    material = active_brdfmix_material(context)
    if material is None:
        return
    api = _api()
    info = api.material_info(material)
    recipe = info["recipe"] if info else None
    ior, check = fresnel_options(self).values()
    if recipe is None or (not check and float(recipe.get("fresnel_ior", 0.0)) == ior):
        return  # a material without recipe keeps its model; nothing to change otherwise (a check reruns)
    atlas = runtime.matching_atlas(recipe)
    if atlas is None:
        runtime.live_error = (
            f"the atlas of '{material.name}' is not in this session yet: move t once (that re-derives it), "
            f"then set Fresnel again"
        )
        return
    start = time.perf_counter()
    try:
        info = api.set_material_fresnel(material, ior, atlas=atlas, check=check)
    except Exception as exc:  # noqa: BLE001 (an update callback cannot report: the panel shows it)
        runtime.live_error = f"Fresnel of '{material.name}': {exc}"
        return
    runtime.live_error = ""
    what = f"Fresnel IOR {ior:.2f}" if ior > 0 else "Fresnel off"
    if "fresnel_choice" in info:
        what = f"Fresnel check ({'kept' if info['fresnel_choice']['picked'] == 'fresnel' else 'dropped'})"
    runtime.live_status = f"{what} applied in {1000 * (time.perf_counter() - start):.0f} ms"


def _on_triangle(self, context):
    """The triangle's sliders: the same coalesced path as t, for a material of three weighted points."""
    if runtime.quiet_t:
        return
    material = active_brdfmix_material(context)
    if material is None:
        return
    try:
        weights = panel_model.triangle_weights(self.weight_a, self.weight_b)
    except panel_model.InterestError as exc:
        runtime.live.discard(material.name)
        runtime.live_error = str(exc)
        return
    runtime.live_error = ""
    runtime.live.submit(material.name, ("weights", weights))
    lifecycle.add_timer(live_tick, first_interval=0.0)


# --------------------------------------------------------------------------------------------------
# Database selector
# --------------------------------------------------------------------------------------------------
_source_items = []  # Blender needs the enum strings kept alive by Python


def _database_items(self, context):
    items = [
        (src, source_label(src), "The built-in database" if src == "builtin" else src, i)
        for i, src in enumerate(sources(context))
    ]
    _source_items[:] = items
    return _source_items


def _on_database(self, context):
    try:
        fill_material_list(self, current_source(self), cache_dir(context))
    except Exception:  # noqa: BLE001 (shown in the panel: runtime.errors; an update callback cannot report)
        self.materials.clear()
        self.listed_source = ""


# --------------------------------------------------------------------------------------------------
# Property groups
# --------------------------------------------------------------------------------------------------
class BRDFMIX_PG_listed(bpy.types.PropertyGroup):
    """One database material in the panel's list (name = the material's name)."""

    cluster: IntProperty(default=-1, description="Cluster of the last atlas (-1: no atlas yet)")


class BRDFMIX_PG_interest(bpy.types.PropertyGroup):
    """One material of an interest point and its weight (weights are normalised to sum to 1)."""

    material: StringProperty(name="Material", description="A material of the database")
    weight: FloatProperty(
        name="Weight",
        default=1.0,
        min=0.0,
        soft_max=10.0,
        description="Relative weight in the mix (normalised to sum to 1)",
    )


def _triangle_weight(point):
    """The weight of interest point `point` (A or B), one of the triangle's two free weights."""
    return FloatProperty(
        name=point,
        default=1.0 / 3.0,
        min=0.0,
        max=1.0,
        precision=3,
        update=_on_triangle,
        description=f"Weight of interest point {point} in the triangle A, B, C (C gets 1 - A - B); dragging "
        "updates the active brdfmix material of three points live",
    )


class BRDFMIX_PG_scene(bpy.types.PropertyGroup):
    database: EnumProperty(
        name="Database",
        items=_database_items,
        update=_on_database,
        description="Where the materials come from (add folders in Preferences > Add-ons > brdfmix)",
    )
    listed_source: StringProperty(options={"HIDDEN"})
    materials: CollectionProperty(type=BRDFMIX_PG_listed)
    material_index: IntProperty(name="Material", default=0, min=0)
    search: StringProperty(
        name="Search", options={"TEXTEDIT_UPDATE"}, description="Show only materials whose name contains every word"
    )
    interest_a: CollectionProperty(type=BRDFMIX_PG_interest)
    interest_b: CollectionProperty(type=BRDFMIX_PG_interest)
    interest_c: CollectionProperty(type=BRDFMIX_PG_interest)
    weight_a: _triangle_weight("A")
    weight_b: _triangle_weight("B")
    method: EnumProperty(
        name="Method", items=METHOD_ITEMS, default="mds", description="Dimensionality reduction of the atlas"
    )
    auto: BoolProperty(
        name="Auto", default=True, description="Choose the number of components and neighbours by the error sweep"
    )
    n_components: IntProperty(
        name="Components", default=7, min=1, soft_max=30, description="Dimensions of the reduced space (Auto off)"
    )
    n_neighbors: IntProperty(
        name="Neighbours", default=10, min=1, soft_max=50, description="k of the nearest-neighbour graphs (Auto off)"
    )
    n_clusters: IntProperty(
        name="Clusters", default=0, min=0, soft_max=50, description="Number of clusters; 0 = chosen by the silhouette"
    )
    resolution_mode: EnumProperty(
        name="Slices",
        items=[
            ("NATIVE", "Native", "The MERL grid's own 90 x 90 slice"),
            ("UNIFORM", "Uniform", "A uniform N x N slice (the thesis used 512)"),
        ],
        default="NATIVE",
    )
    resolution: IntProperty(
        name="Resolution", default=128, min=2, max=4096, soft_max=512, description="N of the uniform N x N slices"
    )
    t: FloatProperty(
        name="t",
        default=0.5,
        min=0.0,
        max=1.0,
        precision=3,
        update=_on_t,
        description="Position between interest point A (0) and B (1); dragging updates the "
        "active brdfmix material live",
    )
    fresnel: BoolProperty(
        name="Fresnel",
        default=False,
        update=_on_fresnel,
        description="Fit each GGX lobe a second, Fresnel-weighted colour (IOR beside) that Blender renders "
        "exactly: brighter grazing reflections, closer to the measurement on most materials (docs/FIDELITY.md). "
        "New materials get it; toggling refits the active brdfmix material",
    )
    fresnel_ior: FloatProperty(
        name="IOR",
        default=1.5,
        min=1.01,
        max=10.0,
        soft_max=3.0,
        precision=2,
        update=_on_fresnel,
        description="Index of refraction of the Fresnel terms (with Fresnel on)",
    )
    fresnel_check: BoolProperty(
        name="Check",
        default=True,
        update=_on_fresnel,
        description="Keep the Fresnel terms only where a quick render check (24 px, 3 suns and a sky, against "
        "the measured blend) finds them closer: ~1 s more per new material, chosen once and kept as t moves",
    )
    material_name: StringProperty(name="Name", description="Name of the new material (empty: from A, B and t)")
    route: EnumProperty(
        name="Route",
        items=[
            ("segment", "Segment", "The straight segment from A to B in the reduced space"),
            (
                "path",
                "Graph path",
                "The shortest path of the nearest-neighbour graph through the database materials "
                "between A and B (t by length along it)",
            ),
        ],
        default="segment",
        description="The route t follows from A to B (Create Material, Create Sequence and the live t)",
    )
    steps: IntProperty(name="Steps", default=7, min=2, max=1001, soft_max=51, description="Materials in the sequence")
    spheres: BoolProperty(name="Spheres", default=False, description="Also add a row of spheres with the materials")
    sequence_name: StringProperty(name="Sequence", default="transition", description="Name of the sequence")


classes = (BRDFMIX_PG_listed, BRDFMIX_PG_interest, BRDFMIX_PG_scene)


# --------------------------------------------------------------------------------------------------
# Registration hook (Scene pointer, previews, autoload of the list)
# --------------------------------------------------------------------------------------------------
@bpy.app.handlers.persistent
def _on_load_post(*_args):
    lifecycle.add_timer(_autoload, first_interval=0.2)


def _autoload():
    """Fills the material list of scenes that show none yet (UI sessions: timers do not run in -b)."""
    for scene in bpy.data.scenes:
        s = getattr(scene, "brdfmix", None)
        if s is None:
            continue
        if s.listed_source != current_source(s):
            try:
                fill_material_list(s, current_source(s), cache_dir())
            except Exception:  # noqa: BLE001 (runtime.errors has it; the panel shows it)
                pass
        else:  # a list saved in the .blend: its thumbnails, and tags only of an atlas of this session
            set_cluster_tags(s, s.listed_source)
            previews.request(s.listed_source, cache_dir())
    previews.redraw()
    return None


def register():
    previews.register()
    if BRDFMIX_PG_scene.is_registered:
        bpy.types.Scene.brdfmix = bpy.props.PointerProperty(type=BRDFMIX_PG_scene)
        lifecycle.add_handler("load_post", _on_load_post)
        lifecycle.add_timer(_autoload, first_interval=0.2)


def unregister():
    runtime.shutdown()
    previews.unregister()
    if hasattr(bpy.types.Scene, "brdfmix"):
        del bpy.types.Scene.brdfmix
