"""brdfmix's headless Blender API: new materials from a database of measured BRDFs, in scripts run
with `blender --background --python SCRIPT` (no UI, no operators; the add-on's panel calls these).

    from brdfmix.blender import api
    db = api.open_database("builtin")                       # or a MERL / NBRDF folder
    atlas = api.build_atlas(db, method="mds", auto=True)    # clusters + reduced space (seconds)
    mat = api.create_material(atlas, "gold-polished", "red-fabric-velvet", t=0.3)
    api.set_material_t(mat, 0.6)                            # live: LUT pixels rewritten in place
    api.set_material_fresnel(mat, 1.5)                      # renderable Fresnel terms (0 = off), kept by t
    api.set_material_fresnel(mat, 1.5, check=True)          # ... only where a quick render check keeps them
    tri = api.create_material(atlas, points=["gold-polished", "red-fabric-velvet", "blue-plastic-glossy"],
                              weights=[0.5, 0.3, 0.2])      # among three (or more) interest points
    api.set_material_weights(tri, [0.2, 0.3, 0.5])          # live, like set_material_t
    mats = api.create_sequence(atlas, "gold-polished", "red-fabric-velvet", steps=7, spheres=True)
    api.render_strip(mats, "/tmp/strip.png")
    api.export_binary(mat, "/tmp/mat.binary")               # MERL .binary of the full table
    api.export_materialx(mat, "/tmp/mat.mtlx", usd_path="/tmp/mat.usda")   # MaterialX 1.39 (+ USD)

A brdfmix material is an ordinary node material: a node group "brdfmix NAME" (Diffuse + K Glossy GGX
closures whose colours come from a packed float LUT image, one colour per cos(theta_o) node; see
node_group.py) plus custom properties that remember how it was made:

    material["brdfmix_recipe"]  JSON of Atlas.recipe(...) (database identity, atlas parameters,
                                interest points, t); absent for a model applied without its database
    material["brdfmix_model"]   JSON {"alphas", "roughness", "n_bins", "smith_g", "distribution",
                                "fit_error", "fresnel_ior", "weights", "simplex"} (the colours are the
                                LUT's pixels; fresnel_ior 0 or absent: no Fresnel terms), with
                                "fresnel_choice" {"ggx", "fresnel", "picked"} after a Fresnel check
    material["brdfmix_lut"]     name of the LUT image (packed: a saved .blend renders on its own)

Read them with material_info(); never edit them by hand. Every function raises brdfmix's errors
(brdfmix.InvalidArgument, BrdfmixIOError, Cancelled, ...) with a message that says what to do, and
leaves nothing half-created (no orphan image, node group or material) when it fails.

Fitting uses the Smith masking of the running Blender's Cycles (separable up to 3.5, height-correlated
from 3.6; core/bridge.py smith_for_blender). The logic without bpy is core/live.py. Over 600 lines
because the headless API is one module, as scripts import it: each public function carries the
checks and the clean-up that keep a failed call from leaving half-made data behind."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Iterable, Mapping, Sequence

import bpy
import numpy as np

from ..core import atomic, bridge, limits, live, panel_model
from ..core.atlas import Atlas, _check_t, interest_label, is_points_recipe
from ..core.database import open_database as _open_database
from ..core.database import Database
from ..core.errors import BrdfmixError, Cancelled, InvalidArgument
from ..core.hints import Interest, Json, PathLike, Progress
from . import compat, node_group, render_scene

RECIPE_KEY = "brdfmix_recipe"
MODEL_KEY = "brdfmix_model"
LUT_KEY = "brdfmix_lut"
N_BINS = live.N_BINS
N_LOBES = live.N_LOBES

# One process-wide cache of fit samples (per database material) and of fitted atlases (per database
# identity and parameters), shared by every material: a t change samples nothing it has seen before.
_samples = live.SampleCache()
_atlases = live.AtlasRegistry()


# --------------------------------------------------------------------------------------------------
# Databases and atlases
# --------------------------------------------------------------------------------------------------
def open_database(source: PathLike = "builtin", cache_dir: PathLike | None = None) -> Database:
    """Opens a database of measured materials: 'builtin' (78 materials shipped with brdfmix), a folder
    of MERL .binary files, a folder of NBRDF networks (.h5 + .json), or one file.
    cache_dir: where image slices are cached (default: the user cache). -> brdfmix Database."""
    return _open_database(source, cache_dir=cache_dir)


def build_atlas(
    database: Database, method: str = "mds", auto: bool = True, progress: Progress | None = None, **atlas_params: Any
) -> Atlas:
    """Clusters the database and builds its reduced space (docs/PIPELINE.md §2-§3) -> fitted brdfmix Atlas.

    method: 'mds' | 'isomap' | 'lle' | 'pca'; auto: choose n_components / n_neighbors by the error
    sweep. atlas_params: the other Atlas parameters (n_components, n_neighbors, n_clusters, k_min,
    resolution, normalization, random_state, reduction_input, max_cached_tables).
    progress(fraction, status) -> bool is called along the way; returning False cancels with
    brdfmix.Cancelled. The atlas is remembered, so materials made from it update without passing it."""
    known = set(Atlas().get_params()) | {"max_cached_tables"}
    unknown = sorted(set(atlas_params) - known)
    if unknown:
        raise InvalidArgument(
            f"build_atlas: unknown parameter(s) {', '.join(unknown)}; "
            f"the atlas takes {', '.join(sorted(known - {'method', 'auto'}))}"
        )
    atlas = Atlas(method=method, auto=auto, **atlas_params).fit(database, progress=progress)
    return _atlases.register(atlas)


def prepare_atlas(atlas: Atlas, progress: Progress | None = None, workers: int | None = None) -> int:
    """Samples every database material of the atlas for the live fit, in parallel, and stores the
    samples on disk (the user cache, BRDFMIX_CACHE_DIR): after this no drag of t meets an unsampled
    material, in this session or a later one. progress(fraction, status) -> False cancels (raises
    brdfmix.Cancelled; what was sampled stays stored). -> number of materials sampled now."""
    _check_atlas(atlas)
    stop = []

    def cancelled():
        return bool(stop)

    def report(fraction, status):
        if progress is not None and progress(fraction, status) is False:
            stop.append(True)

    done = _samples.precompute(atlas, workers=workers, progress=report, cancelled=cancelled)
    if stop:
        raise Cancelled("preparation cancelled")
    report(1.0, "live fit ready")  # also when every material was stored already (no step reported)
    return done


def clear_caches() -> None:
    """Forgets the fit samples and atlases held in memory (the next update reads the samples from
    the disk cache, or samples again, and re-derives atlases)."""
    _samples.clear()
    _atlases.clear()


def cache_stats() -> Json:
    """{'samples': cached materials, 'atlases': cached atlases, 'first_use_seconds': time spent
    sampling database materials so far}."""
    return {"samples": len(_samples), "atlases": len(_atlases), "first_use_seconds": _samples.first_use_seconds}


# --------------------------------------------------------------------------------------------------
# Materials
# --------------------------------------------------------------------------------------------------
def create_material(
    atlas: Atlas,
    a: Interest | None = None,
    b: Interest | None = None,
    t: float | None = None,
    name: str | None = None,
    n_lobes: int = N_LOBES,
    extrapolate: bool = False,
    route: str = "segment",
    points: Sequence[Interest] | None = None,
    weights: Mapping[str, float] | Sequence[float] | None = None,
    fresnel_ior: float = 0.0,
    fresnel_check: bool = False,
) -> bpy.types.Material:
    """The new material at s(t) = (1 - t) a + t b of `atlas` as a Blender material (route="path": at t
    along the kNN shortest path through the intermediate materials, Atlas.sequence; the recipe keeps it).

    a, b: a database material name, or a {name: weight} mix (weights >= 0 summing to 1);
    t: in [0, 1] (beyond with extrapolate=True); name: the material's name (default "A to B t=..");
    n_lobes: GGX lobes of the closure model (0..4). The model is fitted once with a full roughness
    search (~1 s); set_material_t later keeps these roughnesses. The material has a fake user, so a
    saved .blend keeps it even before an object uses it.
    Instead of a, b and t: points=[A, B, C, ...] and weights=[u, v, w, ...] (one per point, >= 0,
    normalised to sum to 1) make the material at sum_i w_i p_i (Atlas.create_among); its weights
    change live with set_material_weights.
    fresnel_ior: 0 (default) = none; 1.01 .. 10 = each lobe gets a Fresnel-weighted colour of this IOR
    that Blender renders exactly (bridge.fit_material's renderable Fresnel terms; docs/FIDELITY.md),
    kept by every live update; set_material_fresnel changes it later. fresnel_check=True (with an IOR):
    fitted without and with the terms, and the one a quick render check (24 px, 3 suns + sky, against
    the blend's measured renders; docs/FIDELITY.md) finds closer is kept, ~1 s more; the material
    keeps that choice through t. -> bpy.types.Material"""
    _check_atlas(atlas)
    n_lobes = _check_lobes(n_lobes)
    fresnel_ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    if points is not None or weights is not None:
        if a is not None or b is not None or t is not None:
            raise InvalidArgument("create_material: give either a, b and t, or points and weights, not both")
        if points is None or weights is None:
            raise InvalidArgument("create_material: points and weights go together (one weight per point)")
        if extrapolate or route != "segment":
            raise InvalidArgument("create_material: extrapolate and route apply to a, b and t, not to points")
        pts, w = atlas.interest_points(points, weights)
        state = live.create_points_state(
            atlas,
            pts,
            w,
            n_lobes=n_lobes,
            n_bins=N_BINS,
            smith_g=_smith(),
            cache=_samples,
            fresnel_ior=fresnel_ior,
            fresnel_check=bool(fresnel_check),
        )
        _atlases.register(atlas)
        if name is None:
            name = panel_model.points_name(pts, w)
        return _build_material(_check_name(name), state.model, state.record, state.recipe)
    if a is None or b is None or t is None:
        raise InvalidArgument("create_material: give interest points a and b and t (or points and weights)")
    state = live.create_state(
        atlas,
        a,
        b,
        t,
        n_lobes=n_lobes,
        n_bins=N_BINS,
        smith_g=_smith(),
        extrapolate=extrapolate,
        cache=_samples,
        route=route,
        fresnel_ior=fresnel_ior,
        fresnel_check=bool(fresnel_check),
    )
    _atlases.register(atlas)
    if name is None:
        ia, ib = atlas.interest(a), atlas.interest(b)
        name = f"{interest_label(ia)} to {interest_label(ib)} t={float(t):.3f}"
    return _build_material(_check_name(name), state.model, state.record, state.recipe)


def material_from_model(model: Json, name: str, recipe: Json | str | None = None) -> bpy.types.Material:
    """A brdfmix material from a fitted model dict, as core/bridge.py fit_material / read_baked return
    it (alphas (K,), diffuse (W, 3), lobes (K, W, 3), smith_g, optionally error, weights, simplex, and
    Fresnel terms: fresnel_ior with fresnel (K, W, 3), Blender-renderable).
    recipe: the Atlas.recipe dict (or its JSON) that made the model, so set_material_t works when its
    database is available; None for a preset applied without a database. -> bpy.types.Material"""
    name = _check_name(name)
    if not isinstance(model, dict):
        raise InvalidArgument(
            f"material_from_model: model must be a dict (alphas, diffuse, lobes, smith_g), got {type(model).__name__}"
        )
    for key in ("alphas", "diffuse", "lobes"):
        if key not in model:
            raise InvalidArgument(
                f"material_from_model: the model has no '{key}'; pass a dict from "
                f"bridge.fit_material or bridge.read_baked"
            )
    alphas = np.asarray(model["alphas"], dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(alphas)) or np.any(alphas <= 0) or np.any(alphas > 1):
        raise InvalidArgument(f"material_from_model: GGX alphas must be in (0, 1], got {alphas.tolist()}")
    smith = str(model.get("smith_g", "height_correlated"))
    if smith not in ("height_correlated", "separable"):
        raise InvalidArgument(f"material_from_model: smith_g must be 'height_correlated' or 'separable', got '{smith}'")
    full = {
        "alphas": alphas,
        "diffuse": np.asarray(model["diffuse"], dtype=np.float64),
        "lobes": np.asarray(model["lobes"], dtype=np.float64),
        "smith_g": smith,
    }
    if "error" in model or "fit_error" in model:
        full["error"] = model.get("error", model.get("fit_error"))
    ior = limits.fresnel_ior("material_from_model: fresnel_ior", model.get("fresnel_ior") or 0.0)
    if ior > 0:
        full["fresnel_ior"] = ior
        full["fresnel"] = np.asarray(model.get("fresnel"), dtype=np.float64)
    pixels = live.lut_pixels(full)  # checks the shapes before anything is created
    if ior > 0:
        try:  # the LUT decoder refuses Fresnel terms the node group would not render exactly
            live.model_from_lut_pixels(pixels, alphas, smith, fresnel_ior=ior)
        except BrdfmixError as exc:
            raise InvalidArgument(
                f"material_from_model: {exc}; fit the model with fresnel_renderable=True (bridge.fit_material's default)"
            ) from None
    if isinstance(recipe, str):
        try:
            recipe = json.loads(recipe)
        except ValueError:
            raise InvalidArgument("material_from_model: recipe is not valid JSON") from None
    if recipe is not None:
        live.check_recipe(recipe)
    record = live.model_record(
        full, model.get("weights"), model.get("simplex"), model.get("distribution", live.DISTRIBUTION)
    )
    return _build_material(name, full, record, recipe)


def set_material_t(
    material: bpy.types.Material,
    t: float,
    atlas: Atlas | None = None,
    refit_alphas: bool = False,
    route: str | None = None,
) -> Json:
    """Moves a brdfmix material to t along its recipe's segment, live: the blend's colours are refitted
    at the material's roughnesses (~10 ms; the fit samples of each database material are cached), the
    LUT pixels are rewritten in place (image.pixels.foreach_set) and re-packed, the recipe updated.

    atlas: the atlas to use (its database must be the recipe's); None = the atlas the recipe names,
    from this session's cache, or re-derived once from its database (a reopened .blend; that takes as
    long as build_atlas). refit_alphas=True also searches the roughnesses again (~0.5 s) and updates
    the node group's Glossy roughness. route: 'segment' | 'path' to move on (None: the material's
    own, from its recipe). -> {t, weights, simplex, fit_error}"""
    recipe, record = _read_refittable(material, "t cannot change")
    if is_points_recipe(recipe):
        raise InvalidArgument(
            f"material '{material.name}' is made of weighted interest points, not t between two: "
            f"change its weights with api.set_material_weights"
        )
    _check_t(t, bool(recipe.get("extrapolate", False)))
    atlas = _atlas_of(material, recipe, atlas)
    state = live.update_state(recipe, record, t, atlas, cache=_samples, refit_alphas=bool(refit_alphas), route=route)
    _apply_state(material, state, record, refit_alphas)
    return state.info()


def set_material_fresnel(
    material: bpy.types.Material,
    fresnel_ior: float,
    atlas: Atlas | None = None,
    refit_alphas: bool = False,
    check: bool = False,
) -> Json:
    """Gives a brdfmix material Fresnel terms of this IOR (1.01 .. 10; 0 removes them): its blend is
    refitted at its roughnesses (colours only, unless refit_alphas), the LUT image resized to the new
    layout and the node group rebuilt in place (same datablock) when the terms appear, go or change
    IOR; the recipe and model properties record it, so later t updates and re-derivations keep it.
    check=True: the terms only if the render check keeps them at the material's blend (as
    create_material's fresnel_check). atlas: as set_material_t. -> {t, weights, simplex, fit_error}
    (with "fresnel_choice" when checked)"""
    ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    recipe, record = _read_refittable(material, "it cannot be refitted with other terms")
    atlas = _atlas_of(material, recipe, atlas)
    state = live.refresnel_state(
        recipe, record, ior, atlas, cache=_samples, refit_alphas=bool(refit_alphas), fresnel_check=bool(check)
    )
    _apply_state(material, state, record, refit_alphas)
    info = state.info()
    if "fresnel_choice" in state.record:
        info["fresnel_choice"] = dict(state.record["fresnel_choice"])
    return info


def _atlas_of(material, recipe, atlas):
    """The atlas to move `material` with: `atlas` (checked against the recipe's database) or the one
    the recipe names (registered, or re-derived)."""
    if atlas is None:
        return _atlases.for_recipe(recipe)
    _check_atlas(atlas)
    have, want = atlas.database_identity_["content_hash"], recipe["database"]["content_hash"]
    if have != want:
        raise InvalidArgument(
            f"material '{material.name}' was made from database '{recipe['database'].get('path')}' "
            f"(hash {want}); this atlas is of '{atlas.database_identity_.get('path')}' (hash {have}); "
            f"pass an atlas built from the material's database"
        )
    return _atlases.register(atlas)


def _apply_state(material, state, old_record, refit_alphas):
    """Writes a refitted state into the material: LUT pixels in place, roughness, properties. When
    the model's terms differ from old_record's (Fresnel on / off or another IOR) the image is resized
    and the node group rebuilt in place; a t step that keeps them only writes pixels."""
    image = _lut_image(material)
    pixels = live.lut_pixels(state.model)
    size = (pixels.shape[1], pixels.shape[0])
    old_ior, new_ior = live.record_fresnel_ior(old_record), live.record_fresnel_ior(state.record)
    relayout = old_ior != new_ior
    if tuple(image.size) != size:
        if not relayout:
            raise InvalidArgument(
                f"LUT image '{image.name}' of material '{material.name}' is {tuple(image.size)} pixels, "
                f"the model needs {size}; recreate the material"
            )
        image.scale(*size)
    group = _node_group(material) if relayout or (refit_alphas and new_ior > 0) else None
    if (relayout or (refit_alphas and new_ior > 0)) and group is None:
        raise InvalidArgument(f"material '{material.name}' has no brdfmix node group; recreate the material")
    _write_pixels(image, pixels)
    if group is not None:  # the Principled closures of the Fresnel terms carry IOR and roughness too
        node_group.rebuild_node_group(
            group,
            image,
            [float(x) for x in state.record["alphas"]],
            distribution=state.record.get("distribution", live.DISTRIBUTION),
            fresnel_ior=new_ior,
        )
    elif refit_alphas:
        _set_roughness(material, state.record["alphas"])
    _write_properties(material, state.record, state.recipe, image, state.model)


def _node_group(material):
    """The brdfmix node group the material's surface uses, or None."""
    if material.node_tree is None:
        return None
    for node in material.node_tree.nodes:
        tree = getattr(node, "node_tree", None)
        if tree is not None and tree.name.startswith(node_group.GROUP_PREFIX):
            return tree
    return None


def set_material_weights(
    material: bpy.types.Material, weights: Sequence[float], atlas: Atlas | None = None, refit_alphas: bool = False
) -> Json:
    """Moves a material made from weighted interest points (create_material(points=..., weights=...))
    to new weights of the same points (one per point, in the recipe's order; >= 0, normalised), live
    as set_material_t moves a material along t. atlas, refit_alphas: as set_material_t.
    -> {point_weights, weights, simplex, fit_error}"""
    recipe, record = _read_refittable(material, "its weights cannot change")
    atlas = _atlas_of(material, recipe, atlas)
    state = live.update_points_state(recipe, record, weights, atlas, cache=_samples, refit_alphas=bool(refit_alphas))
    _apply_state(material, state, record, refit_alphas)
    return state.info()


def is_brdfmix_material(material: object) -> bool:
    """True for a material made by this API (it carries brdfmix's model property)."""
    if not isinstance(material, bpy.types.Material):
        return False
    try:
        return _record(material) is not None
    except InvalidArgument:
        return False


def material_info(material: bpy.types.Material | None) -> Json | None:
    """What a brdfmix material is made of, or None if it is not one:
    {name, t (None without recipe or for weighted points), points and point_weights (a material of
    weighted interest points: its points and their weights, else None), recipe (dict or None), model
    (the model property), weights {database material: weight}, simplex, fit_error, lut (image name)}."""
    if not is_brdfmix_material(material):
        return None
    recipe, record = _read(material)
    points = recipe is not None and is_points_recipe(recipe)
    return {
        "name": material.name,
        "t": None if recipe is None or points else float(recipe["t"]),
        "points": recipe["interest_points"]["points"] if points else None,
        "point_weights": recipe["interest_points"]["weights"] if points else None,
        "recipe": recipe,
        "model": record,
        "weights": dict(record["weights"]),
        "simplex": list(record["simplex"]),
        "fit_error": record["fit_error"],
        "lut": material.get(LUT_KEY),
    }


def material_model(material: bpy.types.Material) -> Json:
    """The full model dict the material's node group evaluates (alphas, roughness, diffuse (W, 3),
    lobes (K, W, 3), smith_g, and fresnel_ior, fresnel (K, W, 3) with Fresnel terms), read from its
    LUT image: bridge.render_model renders it."""
    _, record = _read(material)
    image = _lut_image(material)
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    model = live.model_from_lut_pixels(
        px.reshape(h, w, 4), record["alphas"], record["smith_g"], fresnel_ior=live.record_fresnel_ior(record)
    )
    model["error"] = record["fit_error"]
    return model


def create_sequence(
    atlas: Atlas,
    a: Interest,
    b: Interest,
    steps: int = 7,
    name: str = "transition",
    spheres: bool = False,
    collection: bpy.types.Collection | None = None,
    route: str = "segment",
    fresnel_ior: float = 0.0,
    fresnel_check: bool = False,
    progress: Progress | None = None,
) -> list[bpy.types.Material]:
    """`steps` materials at evenly spaced t from a (t = 0) to b (t = 1), named "NAME 00", "NAME 01", ...
    on `route` ('segment', or 'path': the kNN shortest path through the intermediate materials).
    Each is fitted with its own roughness search. spheres=True also adds a row of UV spheres (one per
    step, 2.5 units apart along x) with those materials, in `collection` (default: a new collection
    NAME in the active scene). fresnel_ior, fresnel_check: as create_material's (checked per step).
    progress(fraction, status) -> False cancels (brdfmix.Cancelled) after each step's fit, before
    anything is created. -> [bpy.types.Material]"""
    _check_atlas(atlas)
    name = _check_name(name)
    steps = limits.integer("steps", steps, *limits.STEPS)
    if collection is not None and not isinstance(collection, bpy.types.Collection):
        raise InvalidArgument(f"collection must be a bpy.types.Collection or None, got {type(collection).__name__}")
    fresnel_ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    smith = _smith()
    states = []
    sequence = atlas.sequence(a, b, steps=steps, route=route)
    for step in sequence:  # every fit before anything is created
        model = live.fit_blend(
            atlas,
            step["weights"],
            n_lobes=N_LOBES,
            n_bins=N_BINS,
            smith_g=smith,
            cache=_samples,
            fresnel_ior=fresnel_ior,
            fresnel_check=bool(fresnel_check),
        )
        states.append(
            live.LiveState(
                live.with_fresnel(atlas.recipe(a, b, step["t"], route=route), live.model_fresnel_ior(model)),
                live.model_record(model, step["weights"], step["simplex"]),
                model,
            )
        )
        if (
            progress is not None
            and progress(len(states) / len(sequence), f"fitted {len(states)} of {len(sequence)}") is False
        ):
            raise Cancelled("sequence cancelled: nothing was created")
    _atlases.register(atlas)
    created, objects = [], []
    made_collection = None
    try:
        for k, state in enumerate(states):
            created.append(_build_material(f"{name} {k:02d}", state.model, state.record, state.recipe))
        if spheres:
            if collection is None:
                made_collection = collection = bpy.data.collections.new(name)
                bpy.context.scene.collection.children.link(collection)
            for k, material in enumerate(created):
                objects.append(
                    render_scene.add_sphere(
                        f"{name} sphere {k:02d}", material, collection, (2.5 * (k - (len(created) - 1) / 2), 0, 0)
                    )
                )
    except BaseException:
        for obj in objects:
            mesh = obj.data
            bpy.data.objects.remove(obj)
            bpy.data.meshes.remove(mesh)
        for material in created:
            _remove_material(material)
        if made_collection is not None:
            bpy.data.collections.remove(made_collection)
        raise
    return created


def export_binary(material: bpy.types.Material, path: PathLike, overwrite: bool = False) -> str:
    """Writes the full measured table of a brdfmix material (the blend of database tables its recipe
    names, not the fitted model) as a MERL .binary, atomically. Needs the recipe's database (see
    set_material_t for how the atlas is found). Refuses to replace a file unless overwrite. -> path"""
    recipe, _ = _read(material)
    if recipe is None:
        raise InvalidArgument(
            f"material '{material.name}' has no brdfmix recipe (applied without its database); "
            f"only materials made with api.create_material can be exported as .binary"
        )
    path = os.fspath(path)
    if os.path.exists(path) and not overwrite:
        raise InvalidArgument(f"'{path}' exists; choose another name or pass overwrite=True")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidArgument(f"export_binary: folder '{folder}' does not exist; create it first")
    live.write_binary(_atlases.for_recipe(recipe), recipe, path)
    return path


def export_materialx(
    material: bpy.types.Material, path: PathLike, usd_path: PathLike | None = None, overwrite: bool = False
) -> Json:
    """Writes the model the material's node group evaluates as a MaterialX 1.39 document `path` (.mtlx),
    its LUT beside it (STEM.exr + STEM.json) and, with usd_path, a USD stage binding it to a sphere
    (core/mtlx.py; needs the Python packages 'materialx' and, for USD, 'usd-core' in Blender's Python).
    Refuses to replace files unless overwrite. -> {mtlx, lut, sidecar, usd, material}"""
    from ..core import mtlx

    recipe, _ = _read(material)
    return mtlx.export(
        material_model(material), path, name=material.name, usd_path=usd_path, recipe=recipe, overwrite=overwrite
    )


# --------------------------------------------------------------------------------------------------
# A picture of materials
# --------------------------------------------------------------------------------------------------
def render_strip(
    materials: Iterable[bpy.types.Material], path: PathLike, engine: str = "CYCLES", size: int = 128, samples: int = 16
) -> str:
    """Renders one sphere per material, side by side (size x size pixels each), under a sun and a grey
    sky, to the PNG `path` (written atomically), in a temporary scene that is removed afterwards.
    engine: 'CYCLES' or 'EEVEE'. -> path"""
    materials = list(materials)
    if not materials or not all(isinstance(m, bpy.types.Material) for m in materials):
        raise InvalidArgument("render_strip needs a non-empty list of bpy.types.Material")
    if engine not in ("CYCLES", "EEVEE"):
        raise InvalidArgument(f"engine must be 'CYCLES' or 'EEVEE', got {engine!r}")
    size = limits.integer("size", size, *limits.RENDER_SIZE)
    samples = limits.integer("samples", samples, *limits.RENDER_SAMPLES)
    limits.check_memory(f"a strip of {len(materials)} spheres of {size} px", len(materials) * size * size * 4 * 4 * 3)
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidArgument(f"render_strip: folder '{folder}' does not exist; create it first")
    made = {"objects": [], "meshes": [], "cameras": [], "lights": [], "worlds": []}
    results_before = {im.name for im in bpy.data.images if im.type == "RENDER_RESULT"}
    scene = bpy.data.scenes.new("brdfmix strip")
    try:
        n = len(materials)
        for k, material in enumerate(materials):
            obj = render_scene.add_sphere(
                f"brdfmix strip {k:02d}", material, scene.collection, (2.2 * (k - (n - 1) / 2), 0, 0)
            )
            made["objects"].append(obj)
            made["meshes"].append(obj.data)
        # the camera looks along +y with z up, the sun shines from the upper left front
        cam = render_scene.add_camera(
            scene, "brdfmix strip camera", 2.2 * n, (0.0, -10.0, 0.0), (math.pi / 2, 0.0, 0.0)
        )
        made["objects"].append(cam)
        made["cameras"].append(cam.data)
        sun = render_scene.add_sun(
            scene,
            "brdfmix strip sun",
            3.0,
            angle=math.radians(2.0),
            rotation_euler=(math.radians(60), 0.0, math.radians(-35)),
        )
        made["objects"].append(sun)
        made["lights"].append(sun.data)
        world = bpy.data.worlds.new("brdfmix strip world")
        made["worlds"].append(world)
        _gradient_sky(world)
        scene.world = world
        render = render_scene.set_render(
            scene, engine, size * n, size, samples, file_format="PNG", color_mode="RGB", transparent=False
        )
        render.use_file_extension = False
        with atomic.atomic_path(path) as tmp:
            render.filepath = tmp
            bpy.ops.render.render(write_still=True, scene=scene.name)
            if not os.path.getsize(tmp):
                raise BrdfmixError(f"render_strip: Blender wrote no image to '{tmp}'")
    finally:
        bpy.data.scenes.remove(scene)
        for obj in made["objects"]:
            bpy.data.objects.remove(obj)
        for kind in ("meshes", "cameras", "lights", "worlds"):
            for block in made[kind]:
                getattr(bpy.data, kind).remove(block)
        for im in [im for im in bpy.data.images if im.type == "RENDER_RESULT" and im.name not in results_before]:
            bpy.data.images.remove(im)  # the "Render Result" our render created
    return path


# --------------------------------------------------------------------------------------------------
# Internals
# --------------------------------------------------------------------------------------------------
def _smith():
    return bridge.smith_for_blender(compat.blender_version())


def _check_atlas(atlas):
    if not isinstance(atlas, Atlas):
        raise InvalidArgument(f"expected a brdfmix Atlas (api.build_atlas), got {type(atlas).__name__}")
    atlas._check_fitted()


def _check_lobes(n_lobes):
    try:
        k = int(n_lobes)
    except (TypeError, ValueError):
        raise InvalidArgument(f"n_lobes must be an integer in 0..4, got {n_lobes!r}") from None
    if not 0 <= k <= 4:
        raise InvalidArgument(f"n_lobes must be in 0..4, got {k}")
    return k


def _check_name(name):
    if not isinstance(name, str) or not name.strip():
        raise InvalidArgument(f"a material name must be a non-empty string, got {name!r}")
    return name.strip()


def _record(material):
    """The parsed model property, None when absent; InvalidArgument when present but unreadable."""
    record = _json_property(material, MODEL_KEY, "brdfmix JSON")
    if record is None:
        return None
    if not isinstance(record, dict) or record.get("format") != live.MODEL_FORMAT or "alphas" not in record:
        raise InvalidArgument(
            f"material '{material.name}': its '{MODEL_KEY}' property is not a brdfmix model; recreate the material"
        )
    live.record_fresnel_ior(record)
    return record


def _read(material):
    """(recipe dict or None, model record) of a brdfmix material; InvalidArgument otherwise."""
    if not isinstance(material, bpy.types.Material):
        raise InvalidArgument(f"expected a bpy.types.Material, got {type(material).__name__}")
    record = _record(material)
    if record is None:
        raise InvalidArgument(
            f"material '{material.name}' is not a brdfmix material; make one with "
            f"api.create_material or api.material_from_model"
        )
    recipe = _json_property(material, RECIPE_KEY, "JSON")
    return (None if recipe is None else live.check_recipe(recipe)), record


def _read_refittable(material, so_what):
    """(recipe, record) of a material live updates can refit; refuses one without a recipe (applied
    from a bare model), saying `so_what` cannot happen."""
    recipe, record = _read(material)
    if recipe is None:
        raise InvalidArgument(
            f"material '{material.name}' has no brdfmix recipe (it was applied from a model without its "
            f"database), so {so_what}; create it with api.create_material"
        )
    return recipe, record


def _json_property(material, key, what):
    """The JSON custom property `key` of a material parsed, None when absent; InvalidArgument (saying
    it is not `what`) when it does not parse."""
    raw = material.get(key)
    if raw is None:
        return None
    try:
        return json.loads(raw)
    except (TypeError, ValueError):
        raise InvalidArgument(
            f"material '{material.name}': its '{key}' property is not {what}; recreate the material"
        ) from None


def _lut_image(material):
    """The material's LUT image: by the name it records, else the image its node group samples."""
    image = bpy.data.images.get(material.get(LUT_KEY) or "")
    if image is None and material.node_tree is not None:
        for node in material.node_tree.nodes:
            tree = getattr(node, "node_tree", None)
            if tree is not None and tree.name.startswith(node_group.GROUP_PREFIX):
                for inner in tree.nodes:
                    if inner.bl_idname == "ShaderNodeTexImage" and inner.image is not None:
                        image = inner.image
                        break
    if image is None:
        raise InvalidArgument(
            f"material '{material.name}': its LUT image '{material.get(LUT_KEY)}' is gone; recreate the material"
        )
    return image


def _write_pixels(image, pixels):
    image.pixels.foreach_set(np.ascontiguousarray(pixels, dtype=np.float32).reshape(-1))
    image.update()
    image.pack()  # the packed copy is what a saved .blend keeps (float images pack as EXR)


def _write_properties(material, record, recipe, image, model):
    material[MODEL_KEY] = json.dumps(record)
    if recipe is not None:
        material[RECIPE_KEY] = json.dumps(recipe)
    elif RECIPE_KEY in material:
        del material[RECIPE_KEY]
    material[LUT_KEY] = image.name
    # The solid viewport shows diffuse_color: the model's colour seen head-on (last node), clipped.
    diffuse = np.asarray(model["diffuse"], dtype=float)[-1]
    lobes = np.asarray(model["lobes"], dtype=float)
    rgb = diffuse + (lobes[:, -1].sum(axis=0) if lobes.size else 0.0)
    material.diffuse_color = (*np.clip(rgb, 0.0, 1.0).tolist(), 1.0)


def _set_roughness(material, alphas):
    for node in material.node_tree.nodes:
        tree = getattr(node, "node_tree", None)
        if tree is None or not tree.name.startswith(node_group.GROUP_PREFIX):
            continue
        glossy = [n for n in tree.nodes if n.type == "BSDF_GLOSSY"]  # bl_idname differs in 4.0+
        glossy.sort(key=lambda n: -n.location.y)  # lobe k sits at y = -220 (k + 1)
        for n, alpha in zip(glossy, alphas):
            n.inputs["Roughness"].default_value = math.sqrt(float(alpha))


def _build_material(name, model, record, recipe):
    """Image + node group + material, or nothing if any step fails."""
    pixels = live.lut_pixels(model)
    h, w = pixels.shape[:2]
    image = group = material = None
    try:
        image = bpy.data.images.new(f"{name} lut", w, h, alpha=True, float_buffer=True)
        image.colorspace_settings.name = compat.non_color_space()
        _write_pixels(image, pixels)
        group = node_group.build_node_group(
            name,
            image,
            [float(x) for x in record["alphas"]],
            distribution=record.get("distribution", live.DISTRIBUTION),
            fresnel_ior=live.record_fresnel_ior(record),
        )
        material = node_group.new_material(name, group)
        material.use_fake_user = True  # kept in a saved .blend even before an object uses it
        _write_properties(material, record, recipe, image, model)
    except BaseException:
        if material is not None:
            bpy.data.materials.remove(material)
        if group is not None:
            bpy.data.node_groups.remove(group)
        if image is not None:
            bpy.data.images.remove(image)
        raise
    return material


def _remove_material(material):
    """Removes a brdfmix material with its node group and LUT image."""
    image = bpy.data.images.get(material.get(LUT_KEY) or "")
    groups = [n.node_tree for n in material.node_tree.nodes if getattr(n, "node_tree", None) is not None]
    bpy.data.materials.remove(material)
    for group in groups:
        if group.name.startswith(node_group.GROUP_PREFIX) and group.users == 0:
            bpy.data.node_groups.remove(group)
    if image is not None and image.users == 0:
        bpy.data.images.remove(image)


def _gradient_sky(world):
    """A world that is dark below the horizon and a bright bluish grey above: reflections on metals
    then show a horizon instead of a uniform grey."""
    compat.enable_nodes(world)
    nodes, links = world.node_tree.nodes, world.node_tree.links
    background = nodes["Background"]
    coords = nodes.new("ShaderNodeTexCoord")
    split = nodes.new("ShaderNodeSeparateXYZ")
    to_unit = nodes.new("ShaderNodeMapRange")  # z in [-1, 1] -> [0, 1]
    to_unit.inputs["From Min"].default_value = -1.0
    ramp = nodes.new("ShaderNodeValToRGB")
    elements = ramp.color_ramp.elements
    elements[0].position, elements[0].color = 0.45, (0.03, 0.03, 0.03, 1.0)
    elements[1].position, elements[1].color = 0.8, (0.75, 0.82, 0.9, 1.0)
    middle = elements.new(0.52)
    middle.color = (0.45, 0.45, 0.45, 1.0)
    links.new(coords.outputs["Generated"], split.inputs["Vector"])
    links.new(split.outputs["Z"], to_unit.inputs["Value"])
    links.new(to_unit.outputs["Result"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], background.inputs["Color"])
    background.inputs["Strength"].default_value = 1.0
