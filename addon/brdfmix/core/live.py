"""Live materials without Blender: the logic behind blender/api.py's create_material / set_material_t.

A brdfmix material at s(t) is the barycentric combination (weights w_i) of a few database materials.
Its Blender model (Lambert + K GGX lobes, colours per cos(theta_o) node; core/bridge.py) is fitted on
the fixed sample set of lobe_fit.h. The BRDF is linear in the table, so the samples of the blend are
the same combination of the members' samples: each database material is sampled ONCE
(SampleCache), and a change of t costs a Delaunay locate, a weighted sum of a few 11k x 3 arrays and a
colours-only refit at the material's alphas (no full table is touched).

    cache, atlases = SampleCache(), AtlasRegistry()
    state = create_state(atlas, "gold-polished", "red-fabric-velvet", 0.3, smith_g="separable", cache=cache)
    state = update_state(state.recipe, state.record, 0.6, atlas, cache=cache)   # colours-only refit
    pixels = lut_pixels(state.model)                               # (H, W, 4), Blender's row order

The LUT layout is lut.h's: width W (node b at u = (b + 0.5) / W), height T * P with term t
(0 = diffuse, k + 1 = lobe k, then the sheen lobe and the K Fresnel terms when the model has them;
T = n_terms) in Blender rows [t P, (t + 1) P) counted from the BOTTOM (Blender's image.pixels
order), i.e. file rows [(T - 1 - t) P, (T - t) P) from the top.

Fresnel terms (fresnel_ior > 0, 0 = off): the option of the fit (bridge.fit_material's, renderable)
that the recipe ("fresnel_ior", absent = off, so older recipes read as off) and the record carry, so
a refit at a new t, a re-derivation from the recipe and a preset give the same kind of model; the
LUT then has K more terms and the node group another structure (blender/node_group.py).
bpy-free: numpy and the native core only. Over 600 lines because the live material is one concept:
its samples, LUT pixels, recipe and record checks and the create / move / refit steps share these
helpers, and splitting them would scatter the state a material carries."""

import functools
import json
import os
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from .atlas import RECIPE_FORMAT, RECIPE_VERSION, Atlas, check_database, check_route, is_points_recipe
from . import fresnel_choice, limits
from .bridge import N_BINS, N_LOBES, fresnel_options
from .cache import CACHE_FORMAT, MaterialCache, content_key
from .errors import BrdfmixError, BrdfmixIOError, FormatError, InvalidArgument
from .native import native

ROWS_PER_TERM = 4  # lut.h kLutRowsPerTerm
DISTRIBUTION = "GGX"
MODEL_FORMAT = "brdfmix-model"
SAMPLES_FORMAT = 1  # on-disk FitSamples (SampleCache): bump when the sample set or sampling changes


# --------------------------------------------------------------------------------------------------
# The lookup texture as a pixel array
# --------------------------------------------------------------------------------------------------
def n_terms(n_lobes, sheen=False, fresnel=False):
    """The LUT's terms (lut.h): diffuse, K lobes, the sheen lobe and K Fresnel terms when present."""
    k = int(n_lobes)
    return k + 1 + (1 if sheen else 0) + (k if fresnel else 0)


def lut_size(n_lobes, n_bins, rows_per_term=ROWS_PER_TERM, sheen=False, fresnel=False):
    """(width, height) of the LUT of a model with n_lobes lobes and n_bins colour nodes."""
    return int(n_bins), n_terms(n_lobes, sheen, fresnel) * int(rows_per_term)


def model_has_sheen(model):
    return float(model.get("sheen_sigma") or 0.0) > 0


def model_fresnel_ior(model):
    """The model's Fresnel IOR, 0.0 without Fresnel terms."""
    return float(model.get("fresnel_ior") or 0.0)


def lut_pixels(model, rows_per_term=ROWS_PER_TERM):
    """The LUT of a model dict (diffuse (W, 3), lobes (K, W, 3), optionally sheen (W, 3) with
    sheen_sigma and fresnel (K, W, 3) with fresnel_ior) as float32 RGBA pixels (H, W, 4) in Blender's
    order (row 0 = bottom), alpha 1: what image.pixels.foreach_set takes (flattened)."""
    diffuse = np.asarray(model["diffuse"], dtype=np.float64)
    lobes = np.asarray(model["lobes"], dtype=np.float64)
    if diffuse.ndim != 2 or diffuse.shape[1] != 3:
        raise InvalidArgument(f"model: diffuse must be (W, 3), got shape {diffuse.shape}")
    if lobes.ndim != 3 or lobes.shape[1:] != diffuse.shape:
        raise InvalidArgument(f"model: lobes must be (K, {diffuse.shape[0]}, 3), got shape {lobes.shape}")
    terms = [diffuse[None], lobes]  # lut.h's order, term 0 = diffuse
    if model_has_sheen(model):
        sheen = np.asarray(model["sheen"], dtype=np.float64)
        if sheen.shape != diffuse.shape:
            raise InvalidArgument(f"model: sheen must be {diffuse.shape}, got shape {sheen.shape}")
        terms.append(sheen[None])
    if model_fresnel_ior(model) > 0:
        fresnel = np.asarray(model["fresnel"], dtype=np.float64)
        if fresnel.shape != lobes.shape:
            raise InvalidArgument(f"model: fresnel must be {lobes.shape}, got shape {fresnel.shape}")
        terms.append(fresnel)
    p = int(rows_per_term)
    stacked = np.concatenate(terms, axis=0)  # (T, W, 3)
    out = np.ones((stacked.shape[0] * p, stacked.shape[1], 4), dtype=np.float32)
    out[..., :3] = np.repeat(stacked, p, axis=0)  # bottom-up: term t in rows [t P, (t + 1) P)
    return out


def model_from_lut_pixels(pixels, alphas, smith_g, rows_per_term=ROWS_PER_TERM, sheen_sigma=0.0, fresnel_ior=0.0):
    """The model dict a LUT pixel array (H, W, 3 or 4), Blender's row order, encodes with these alphas
    (and sheen sigma / Fresnel IOR, 0 = none): decoded by the native LUT reader (lut.h), so
    FormatError unless the size fits them and every term's rows agree."""
    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim != 3:
        raise FormatError(f"LUT image: pixels have shape {px.shape}; expected (height, width, 3 or 4)")
    alphas = np.asarray(alphas, dtype=np.float64).reshape(-1)
    return native.lut_model_from_pixels(
        px[::-1], alphas.tolist(), str(smith_g), int(rows_per_term), float(sheen_sigma), float(fresnel_ior)
    )


# --------------------------------------------------------------------------------------------------
# Fit samples per database material
# --------------------------------------------------------------------------------------------------
class SampleCache(MaterialCache):
    """FitSamples of database materials, keyed by (database content hash, material name, n_bins); LRU
    bounded by max_items (one entry is ~130 KB for 32 nodes), backed by a folder on disk
    (`disk`: a folder, True = the default cache folder of core/cache.py (BRDFMIX_CACHE_DIR), False =
    memory only) so a material is sampled once per machine, not once per process: a reopened .blend
    or a second CLI call loads ~130 KB instead of tabulating and sampling the full table.
    first_use_seconds: time spent loading tables and sampling them or reading them from disk (the
    one-off cost of a material), reported separately from the refits. Thread-safe (precompute fills it
    from worker threads while the UI reads it)."""

    folder = "fit_samples"

    def __init__(self, max_items=512, disk=True):
        super().__init__(max_items, disk)
        # the Fresnel check's renders per material: made on a check's first use of a material (a table
        # load and ~0.03 s of rendering), not by precompute, which would take twice as long with them
        self.references = fresnel_choice.ReferenceCache(disk=disk)
        self.first_use_seconds = 0.0
        self.misses = 0
        self.hits = 0
        self.disk_hits = 0

    @staticmethod
    def _key(atlas, name, n_bins):
        return (atlas.database_identity_["content_hash"], str(name), int(n_bins))

    @staticmethod
    def _disk_key(key):
        return content_key(CACHE_FORMAT, "fit-samples", SAMPLES_FORMAT, *key)

    def _load(self, key):
        pair = self._stored_pair(key)
        if pair is None:
            return None
        try:
            return native.fit_samples_from_arrays(pair[0], pair[1], n_bins=key[2])
        except InvalidArgument:
            return None  # damaged: recomputed and rewritten

    def is_stored(self, atlas, name, n_bins=N_BINS):
        """True when the material's samples are in memory or on disk (get() costs no sampling)."""
        return self._is_stored(self._key(atlas, name, n_bins))

    def get(self, atlas, name, n_bins=N_BINS):
        key = self._key(atlas, name, n_bins)
        hit = self._memory(key)
        if hit is not None:
            with self._lock:
                self.hits += 1
            return hit
        start = time.perf_counter()
        samples = self._load(key)
        if samples is None:
            values, valid = table_of(atlas, name)
            samples = native.make_fit_samples(values, valid, n_bins=int(n_bins))
            del values, valid
            if self.disk is not None:
                self.disk.store(self._disk_key(key), samples.values, samples.valid)
        else:
            self.disk_hits += 1
        with self._lock:
            self.first_use_seconds += time.perf_counter() - start
            self.misses += 1
        return self._remember(key, samples)

    def precompute(self, atlas, names=None, n_bins=N_BINS, workers=None, progress=None, cancelled=None):
        """Samples every material of `names` (default: the atlas' database) that is not stored yet, in
        parallel (worker threads; the native table and sampling code release the GIL), and stores
        them on disk: the background preparation after an atlas build, so the first drag of t meets
        no unsampled material. progress(fraction, status) after each material; cancelled() -> True
        stops early. -> number of materials sampled."""
        from concurrent.futures import ThreadPoolExecutor

        names = list(atlas.names_ if names is None else names)
        todo = [n for n in names if not self.is_stored(atlas, n, n_bins)]
        workers = max(1, int(workers or min(4, os.cpu_count() or 1)))
        done = 0

        def one(name):
            if cancelled is not None and cancelled():
                return False
            self.get(atlas, name, n_bins)  # stored on disk; memory keeps what fits the LRU
            return True

        with ThreadPoolExecutor(max_workers=workers) as pool:
            for ok in pool.map(one, todo):
                done += bool(ok)
                if progress is not None:
                    progress(done / max(1, len(todo)), f"sampled {done} of {len(todo)} materials for the live fit")
        return done

    def combined(self, atlas, weights, n_bins=N_BINS):
        """FitSamples of sum_i w_i * material_i for weights {name: w} (names of the atlas' database)."""
        names = list(weights)
        if not names:
            raise InvalidArgument("a blend needs at least one material")
        members = [self.get(atlas, n, n_bins) for n in names]
        w = [float(weights[n]) for n in names]
        if len(members) == 1 and w[0] == 1.0:
            return members[0]
        return native.combine_fit_samples(members, w)


def table_of(atlas, name):
    """The full table (values, valid) of database material `name`, not cached on disk (a pass over
    the database would otherwise store 19 MB per material)."""
    return database_of(atlas).table(name, cache=False)


def database_of(atlas):
    """The atlas' database, or InvalidArgument saying how to attach one."""
    database = getattr(atlas, "_database", None)
    if database is None:
        ident = atlas.database_identity_
        raise InvalidArgument(
            f"this atlas has no database for full tables; open '{ident.get('path')}' and attach it "
            f"(atlas.attach(brdfmix.open_database(...)))"
        )
    return database


# --------------------------------------------------------------------------------------------------
# Atlases by recipe
# --------------------------------------------------------------------------------------------------
def atlas_key(identity, chosen_params):
    """Cache key of an atlas: its database's content hash and its chosen parameters."""
    return (str(identity["content_hash"]), json.dumps(chosen_params, sort_keys=True, default=str))


def check_recipe(recipe):
    if not isinstance(recipe, dict) or recipe.get("format") != RECIPE_FORMAT or recipe.get("version") != RECIPE_VERSION:
        raise InvalidArgument(
            f"not a brdfmix recipe (format '{RECIPE_FORMAT}' version {RECIPE_VERSION}); "
            f"recreate the material with api.create_material"
        )
    points = is_points_recipe(recipe)
    for key in ("database", "atlas", "interest_points") + (() if points else ("t",)):
        if key not in recipe:
            raise InvalidArgument(
                f"brdfmix recipe has no '{key}' entry; recreate the material with api.create_material"
            )
    if points:
        ip = recipe["interest_points"]
        if not isinstance(ip.get("points"), list) or not isinstance(ip.get("weights"), list):
            raise InvalidArgument(
                "brdfmix recipe: interest_points needs lists 'points' and 'weights'; recreate the material"
            )
    if "route" in recipe:
        check_route(recipe["route"])
    if "fresnel_ior" in recipe:
        recipe_fresnel_ior(recipe)
    return recipe


def recipe_fresnel_ior(recipe):
    """The Fresnel IOR a recipe's material is fitted with: 0.0 when it has none (every recipe written
    before the option existed); InvalidArgument for a bad value."""
    value = recipe.get("fresnel_ior", 0.0)
    try:
        return limits.fresnel_ior("fresnel_ior", value)
    except InvalidArgument as exc:
        raise InvalidArgument(
            f"brdfmix recipe: {exc}; fix the recipe's 'fresnel_ior' or recreate the material"
        ) from None


def with_fresnel(recipe, fresnel_ior):
    """The recipe with this Fresnel option ('fresnel_ior' present only when on, so a recipe without
    Fresnel terms is the same bytes as before the option existed)."""
    out = dict(recipe)
    ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    if ior > 0:
        out["fresnel_ior"] = ior
    else:
        out.pop("fresnel_ior", None)
    return out


def record_fresnel_ior(record):
    """The Fresnel IOR of the model a record describes (0.0: none; a record from before the option)."""
    try:
        return limits.fresnel_ior("fresnel_ior", record.get("fresnel_ior", 0.0))
    except InvalidArgument as exc:
        raise InvalidArgument(f"brdfmix model record: {exc}; recreate the material") from None


class AtlasRegistry:
    """Fitted atlases by (database identity, chosen parameters): the atlas a material's recipe names is
    found here, or re-derived once from its database (a reopened .blend) and kept. Databases opened
    for re-derivation are kept by path too."""

    def __init__(self, max_items=8):
        self.max_items = int(max_items)
        self._atlases = OrderedDict()
        self._databases = {}

    def __len__(self):
        return len(self._atlases)

    def clear(self):
        self._atlases.clear()
        self._databases.clear()

    def register(self, atlas, recipe=None):
        """Keeps `atlas` under its own key (and under `recipe`'s, when it was re-derived from one)."""
        atlas._check_fitted()
        keys = [atlas_key(atlas.database_identity_, atlas.chosen_params_())]
        if recipe is not None:
            keys.append(atlas_key(recipe["database"], recipe["atlas"]))
        for key in keys:
            self._atlases[key] = atlas
            self._atlases.move_to_end(key)
        while len(self._atlases) > max(1, self.max_items):
            self._atlases.popitem(last=False)
        return atlas

    def lookup(self, recipe):
        """The registered atlas of a recipe, or None."""
        check_recipe(recipe)
        key = atlas_key(recipe["database"], recipe["atlas"])
        atlas = self._atlases.get(key)
        if atlas is not None:
            self._atlases.move_to_end(key)
        return atlas

    def for_recipe(self, recipe, database=None, progress=None, cache_dir=None):
        """The atlas of a recipe: registered, or re-derived from `database` (default: the database the
        recipe names, opened from its recorded path). Raises BrdfmixIOError when that database cannot
        be opened and InvalidArgument when its content differs, each saying what to do."""
        atlas = self.lookup(recipe)
        if atlas is not None:
            return atlas
        ident = recipe["database"]
        if database is None:
            database = self._open(ident, cache_dir)
        check_database(ident, database)
        atlas = Atlas.from_recipe(recipe, database, progress=progress)
        return self.register(atlas, recipe)

    def _open(self, ident, cache_dir):
        from .database import open_database

        path = ident.get("path")
        if path in self._databases:
            return self._databases[path]
        try:
            database = open_database(path, cache_dir=cache_dir)
        except BrdfmixError as exc:
            raise BrdfmixIOError(
                f"the database this material was made from ({ident.get('kind')} '{path}', {ident.get('materials')} "
                f"materials) cannot be opened ({exc}); put it back at that path, or open it where it is now "
                f"(api.open_database(PATH)), build its atlas (api.build_atlas) and pass atlas= to set_material_t"
            ) from None
        self._databases[path] = database
        return database


# --------------------------------------------------------------------------------------------------
# Fitting a blend
# --------------------------------------------------------------------------------------------------
def weights_at(atlas, a, b, t, extrapolate=False, project_outside=False, route="segment"):
    """(simplex, OrderedDict name -> weight) of the material at s(t) between interest points a and b
    on `route` ('segment' | 'path', Atlas.sequence)."""
    space = atlas.creation_space(a, b)
    simplex, idx, w, _ = atlas._weights_at(space, t, extrapolate, project_outside, check_route(route))
    return int(simplex), OrderedDict((atlas.names_[int(i)], float(x)) for i, x in zip(idx, w))


def fit_blend(
    atlas,
    weights,
    n_lobes=N_LOBES,
    n_bins=N_BINS,
    smith_g="height_correlated",
    alphas=None,
    cache=None,
    fresnel_ior=0.0,
    fresnel_check=False,
    warm_alphas=None,
):
    """The closure model of the blend {name: w}. alphas None: full fit (alpha search, ~0.7 s; warm
    started at warm_alphas when given); alphas given: colours only at those alphas (~10 ms).
    fresnel_ior > 0 (1.01 .. 10): with Fresnel terms that Blender renders and MaterialX exports exactly
    (bridge.fit_material's with fresnel_exportable=True, so the panel's Export MaterialX takes what the
    panel shows). fresnel_check: fitted without and with them, and the one the render check keeps
    (check_blend_fresnel; ~0.1 s beside the second fit). -> the fit dict of fit_lobes_from_samples
    (with "fresnel_choice" when checked)."""
    cache = cache if cache is not None else SampleCache()
    ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    if fresnel_check:
        fresnel_choice.check_ior(ior, "the Fresnel check")
        ggx, fresnel = (
            fit_blend(atlas, weights, n_lobes, n_bins, smith_g, alphas, cache, fresnel_ior=x, warm_alphas=warm_alphas)
            for x in (0.0, ior)
        )
        return check_blend_fresnel(atlas, weights, ggx, fresnel, cache)
    terms = fresnel_options(ior, fresnel_exportable=True)
    samples = cache.combined(atlas, weights, n_bins)
    if alphas is None:
        warm = {} if warm_alphas is None else {"initial_alphas": [float(x) for x in warm_alphas]}
        k = len(warm_alphas) if warm_alphas is not None else int(n_lobes)
        return native.fit_lobes_from_samples(samples, n_lobes=k, smith_g=smith_g, **warm, **terms)
    alphas = [float(x) for x in np.asarray(alphas, dtype=np.float64).reshape(-1)]
    return native.fit_lobes_from_samples(
        samples, n_lobes=len(alphas), smith_g=smith_g, initial_alphas=alphas, max_evaluations=0, **terms
    )


def check_blend_fresnel(atlas, weights, ggx_model, fresnel_model, cache):
    """fresnel_choice.pick between two fits of the blend {name: w} by the render check, against the
    blend of its members' cached references (cache.references), or a render of the blended table
    when those do not blend exactly (members' masks differ, extrapolation)."""
    table = functools.partial(table_of, atlas)
    references = cache.references.blend(atlas, weights, table)
    if references is None:
        tables = [table(n) for n in weights]
        values, valid = native.blend_tables(
            [v for v, _ in tables], [m for _, m in tables], [float(weights[n]) for n in weights]
        )
        references = fresnel_choice.reference_renders(values, valid)
    scores = fresnel_choice.scores_against(references, [ggx_model, fresnel_model])
    return fresnel_choice.pick(scores, ggx_model, fresnel_model)


def model_record(model, weights=None, simplex=None, distribution=DISTRIBUTION):
    """The JSON-ready summary stored with a material (no colours: those are the LUT's pixels)."""
    alphas = [float(x) for x in np.asarray(model["alphas"]).reshape(-1)]
    n_bins = int(np.asarray(model["diffuse"]).shape[0])
    err = model.get("error", model.get("fit_error"))
    out = {
        "format": MODEL_FORMAT,
        "alphas": alphas,
        "roughness": [float(np.sqrt(x)) for x in alphas],
        "n_bins": n_bins,
        "smith_g": str(model.get("smith_g", "height_correlated")),
        "distribution": str(distribution),
        "fit_error": None if err is None else float(err),
        "fresnel_ior": model_fresnel_ior(model),
        "weights": {} if weights is None else {str(n): float(w) for n, w in weights.items()},
        "simplex": [] if simplex is None else ([int(simplex)] if np.isscalar(simplex) else [int(s) for s in simplex]),
    }
    if "fresnel_choice" in model:  # the check's scores, at the blend they were measured on
        out["fresnel_choice"] = dict(model["fresnel_choice"])
    return out


@dataclass
class LiveState:
    """What a brdfmix material carries: its recipe (None for a preset without database), the record
    (model_record) and the full model dict (colours included) it was last fitted to."""

    recipe: dict
    record: dict
    model: dict = field(repr=False)

    def info(self):
        """{t, weights, simplex, fit_error}; a material of weighted points has t None and its
        point_weights too."""
        points = self.recipe is not None and is_points_recipe(self.recipe)
        out = {
            "t": None if self.recipe is None or points else float(self.recipe["t"]),
            "weights": dict(self.record["weights"]),
            "simplex": list(self.record["simplex"]),
            "fit_error": self.record["fit_error"],
        }
        if points:
            out["point_weights"] = list(self.recipe["interest_points"]["weights"])
        return out


def create_state(
    atlas,
    a,
    b,
    t,
    n_lobes=N_LOBES,
    n_bins=N_BINS,
    smith_g="height_correlated",
    extrapolate=False,
    cache=None,
    route="segment",
    fresnel_ior=0.0,
    fresnel_check=False,
):
    """The material at s(t) on `route`: weights, full fit (with Fresnel terms of this IOR when > 0; with
    fresnel_check, only when the render check keeps them) and recipe (its fresnel_ior: the model's)."""
    simplex, weights = weights_at(atlas, a, b, t, extrapolate, route=route)
    model = fit_blend(
        atlas,
        weights,
        n_lobes=n_lobes,
        n_bins=n_bins,
        smith_g=smith_g,
        cache=cache,
        fresnel_ior=fresnel_ior,
        fresnel_check=fresnel_check,
    )
    recipe = with_fresnel(atlas.recipe(a, b, t, extrapolate=extrapolate, route=route), model_fresnel_ior(model))
    return LiveState(recipe, model_record(model, weights, simplex), model)


def update_state(recipe, record, t, atlas, cache=None, refit_alphas=False, route=None):
    """The material of `recipe` moved to t, fitted at the record's alphas (colours only) unless
    refit_alphas (then the alphas are searched again, warm-started at the current ones). route: the
    route to move on ('segment' | 'path'; None: the recipe's own); the new recipe records it."""
    check_recipe(recipe)
    if is_points_recipe(recipe):
        raise InvalidArgument(
            "this material is made of weighted interest points, not t between two: change its weights "
            "(api.set_material_weights)"
        )
    a, b = recipe["interest_points"]["a"], recipe["interest_points"]["b"]
    extrapolate = bool(recipe.get("extrapolate", False))
    route = check_route(recipe.get("route", "segment") if route is None else route)
    simplex, weights = weights_at(atlas, a, b, t, extrapolate, bool(recipe.get("project_outside", False)), route)
    model = _refit(atlas, weights, record, cache, refit_alphas)
    new_recipe = atlas.recipe(
        a, b, t, extrapolate=extrapolate, project_outside=bool(recipe.get("project_outside", False)), route=route
    )
    new_recipe = with_fresnel(new_recipe, record_fresnel_ior(record))
    return LiveState(new_recipe, model_record(model, weights, simplex, record.get("distribution", DISTRIBUTION)), model)


def _refit(atlas, weights, record, cache, refit_alphas, fresnel_ior=None, fresnel_check=False):
    """The model of the blend {name: w} at the record's alphas (colours only), or with the alphas
    searched again (warm-started at them) when refit_alphas; with the record's Fresnel terms unless
    fresnel_ior says otherwise (fresnel_check: as fit_blend's)."""
    alphas = [float(x) for x in record["alphas"]]
    ior = record_fresnel_ior(record) if fresnel_ior is None else limits.fresnel_ior("fresnel_ior", fresnel_ior)
    return fit_blend(
        atlas,
        weights,
        n_bins=int(record["n_bins"]),
        smith_g=record["smith_g"],
        alphas=None if refit_alphas else alphas,
        warm_alphas=alphas if refit_alphas else None,
        cache=cache,
        fresnel_ior=ior,
        fresnel_check=fresnel_check,
    )


def refresnel_state(recipe, record, fresnel_ior, atlas, cache=None, refit_alphas=False, fresnel_check=False):
    """The material of `recipe` (at its t or point weights: the record's blend) with Fresnel terms of
    this IOR (0: without; fresnel_check: only if the render check keeps them), fitted at the record's
    alphas (colours only) unless refit_alphas. The new recipe and record carry the option; the LUT's
    layout changes when it turns on or off."""
    check_recipe(recipe)
    ior = limits.fresnel_ior("fresnel_ior", fresnel_ior)
    weights = OrderedDict((str(n), float(w)) for n, w in record["weights"].items())
    model = _refit(atlas, weights, record, cache, refit_alphas, fresnel_ior=ior, fresnel_check=fresnel_check)
    new_record = model_record(model, weights, record.get("simplex"), record.get("distribution", DISTRIBUTION))
    return LiveState(with_fresnel(recipe, model_fresnel_ior(model)), new_record, model)


# --------------------------------------------------------------------------------------------------
# Two or more weighted interest points (Atlas.create_among)
# --------------------------------------------------------------------------------------------------
def weights_among(atlas, points, weights, project_outside=False):
    """(simplex, OrderedDict name -> weight) of the material at sum_i w_i p_i of interest points
    `points` with `weights` (Atlas.interest_points checks them)."""
    pts, w = atlas.interest_points(points, weights)
    _, simplex, idx, bw, _ = atlas._weights_among(pts, w, project_outside)
    return int(simplex), OrderedDict((atlas.names_[int(i)], float(x)) for i, x in zip(idx, bw))


def create_points_state(
    atlas,
    points,
    weights,
    n_lobes=N_LOBES,
    n_bins=N_BINS,
    smith_g="height_correlated",
    cache=None,
    project_outside=False,
    fresnel_ior=0.0,
    fresnel_check=False,
):
    """The material at sum_i w_i p_i: weights, full fit (Fresnel as create_state's) and recipe
    (Atlas.points_recipe)."""
    simplex, blend = weights_among(atlas, points, weights, project_outside)
    model = fit_blend(
        atlas,
        blend,
        n_lobes=n_lobes,
        n_bins=n_bins,
        smith_g=smith_g,
        cache=cache,
        fresnel_ior=fresnel_ior,
        fresnel_check=fresnel_check,
    )
    recipe = with_fresnel(
        atlas.points_recipe(points, weights, project_outside=project_outside), model_fresnel_ior(model)
    )
    return LiveState(recipe, model_record(model, blend, simplex), model)


def update_points_state(recipe, record, weights, atlas, cache=None, refit_alphas=False):
    """The material of a points recipe moved to new weights of the same interest points (one per
    point, in the recipe's order), fitted as update_state fits."""
    check_recipe(recipe)
    if not is_points_recipe(recipe):
        raise InvalidArgument(
            "this material lies at t between two interest points, it has no point weights: change its t "
            "(api.set_material_t)"
        )
    points = recipe["interest_points"]["points"]
    project_outside = bool(recipe.get("project_outside", False))
    simplex, blend = weights_among(atlas, points, weights, project_outside)
    model = _refit(atlas, blend, record, cache, refit_alphas)
    new_recipe = with_fresnel(
        atlas.points_recipe(points, weights, project_outside=project_outside), record_fresnel_ior(record)
    )
    return LiveState(new_recipe, model_record(model, blend, simplex, record.get("distribution", DISTRIBUTION)), model)


def state_from_recipe(
    atlas, recipe, n_lobes=N_LOBES, n_bins=N_BINS, smith_g="height_correlated", cache=None, fresnel_check=False
):
    """The material a recipe names, fitted afresh (create_state or create_points_state), with the
    Fresnel terms the recipe asks for (fresnel_check: only if the render check keeps them)."""
    check_recipe(recipe)
    ip = recipe["interest_points"]
    fresnel_ior = recipe_fresnel_ior(recipe)
    if is_points_recipe(recipe):
        return create_points_state(
            atlas,
            ip["points"],
            ip["weights"],
            n_lobes=n_lobes,
            n_bins=n_bins,
            smith_g=smith_g,
            cache=cache,
            project_outside=bool(recipe.get("project_outside", False)),
            fresnel_ior=fresnel_ior,
            fresnel_check=fresnel_check,
        )
    return create_state(
        atlas,
        ip["a"],
        ip["b"],
        recipe["t"],
        n_lobes=n_lobes,
        n_bins=n_bins,
        smith_g=smith_g,
        extrapolate=bool(recipe.get("extrapolate", False)),
        cache=cache,
        route=recipe.get("route", "segment"),
        fresnel_ior=fresnel_ior,
        fresnel_check=fresnel_check,
    )


def write_binary(atlas, recipe, path):
    """Writes the full measured table a recipe names (the blend of its database tables, not the fitted
    model) as a MERL .binary at `path` (atomically, as native write_merl does). -> path"""
    values, valid, _ = atlas.recreate(recipe)
    native.write_merl(str(path), values, valid)
    return path
