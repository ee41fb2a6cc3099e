"""The Atlas of a database: clusters, reduced space, creation spaces and new materials (docs/PIPELINE.md §2-§7).

    atlas = Atlas(method="mds", auto=True).fit(db)          # §2 clusters + §3 reduced space
    values, valid, info = atlas.create("gold-paint", "blue-acrylic", 0.3)    # §4-§5
    steps = atlas.sequence("gold-paint", {"nylon": 0.5, "teflon": 0.5}, steps=51)   # §6
    steps = atlas.sequence_among(["gold-paint", "nylon", "teflon"], [1, 0, 0], [0, 0.5, 0.5], steps=11)
    values, valid, info = atlas.create_among(["gold-paint", "nylon", "teflon"], [0.5, 0.3, 0.2])
    atlas.save("db.atlas"); Atlas.load("db.atlas", db)

Interest points are a material name or a {name: weight} combination (weights >= 0, normalised to 1).
bpy-free: numpy and the native core only. Over 600 lines because the Atlas is one object with one
lifetime: the fitted space, its creation spaces and their caches, its recipes and its file format all
share the fitted state, and splitting them would pass that state around instead.
"""

from __future__ import annotations

import difflib
import hashlib
import io
import json
import os
import threading
from collections import OrderedDict
from typing import TYPE_CHECKING, Iterable, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from . import atomic, limits
from .atlas_file import ATLAS_FORMAT, ATLAS_VERSION, PARAM_NAMES, read_atlas
from .errors import KNOB, GeometryError, InvalidArgument, argument_error
from .hints import Interest, Json, PathLike, Progress, Table
from .native import native
from .untrusted import read_json_file

if TYPE_CHECKING:  # for the hints only, not imported at run time
    from .database import Database

RECIPE_FORMAT = "brdfmix-recipe"
RECIPE_VERSION = 1
METHODS = ("mds", "isomap", "lle", "pca")
# The route s(t) follows from a to b (§6): the straight segment, or the kNN shortest path of §4
# through the intermediate database materials (piecewise linear, t by arc length).
ROUTES = ("segment", "path")
MAX_POINTS = 16  # interest points of create_among (the creation space joins every pair: 120 paths)
_SNAP = 1e-9  # barycentric weights this close to 0 / 1 are exactly 0 / 1 (vertices reproduce exactly)


# --------------------------------------------------------------------------------------------------
# Interest points
# --------------------------------------------------------------------------------------------------
def parse_interest(spec, names):
    """A name, 'NAME=w,NAME=w', a {name: weight} mapping or [(name, weight), ...] -> OrderedDict
    name -> weight (weights >= 0 summing to 1 within 1e-6, zero weights dropped). Unknown names,
    negative weights or weights that do not sum to 1 raise InvalidArgument (the message suggests the
    closest name / the normalised weights)."""
    if isinstance(spec, str):
        text = spec.strip()
        if "=" in text:
            items = []
            for part in text.split(","):
                if not part.strip():
                    continue
                name, _, w = part.rpartition("=")
                try:
                    items.append((name.strip(), float(w)))
                except ValueError:
                    raise InvalidArgument(
                        f"interest point {spec!r}: weight {w!r} of '{name.strip()}' is not a number"
                    ) from None
        else:
            items = [(text, 1.0)]
    elif isinstance(spec, dict):
        items = list(spec.items())
    else:
        try:
            items = [(str(n), float(w)) for n, w in spec]
        except (TypeError, ValueError):
            raise InvalidArgument(f"an interest point is a name or {{name: weight}}, got {spec!r}") from None
    if not items:
        raise InvalidArgument("an interest point needs at least one material")
    known = set(names)
    merged = OrderedDict()
    for name, w in items:
        name = str(name)
        if name not in known:
            close = difflib.get_close_matches(name, list(names), n=1, cutoff=0.0)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise InvalidArgument(f"unknown material '{name}' in interest point{hint}")
        w = float(w)
        if not np.isfinite(w) or w < 0:
            raise InvalidArgument(f"interest point weight of '{name}' is {w}; weights must be finite and >= 0")
        merged[name] = merged.get(name, 0.0) + w
    total = sum(merged.values())
    if total <= 0:
        raise InvalidArgument("interest point weights sum to 0; give at least one positive weight")
    if abs(total - 1.0) > 1e-6:
        hint = ",".join(f"{n}={w / total:.6g}" for n, w in merged.items() if w > 0)
        raise InvalidArgument(f"interest point weights sum to {total:.6g}, not 1; for example {hint}")
    return OrderedDict((n, w / total) for n, w in merged.items() if w > 0)


def interest_label(interest):
    if len(interest) == 1:
        return next(iter(interest))
    return ",".join(f"{n}={w:.4g}" for n, w in interest.items())


# --------------------------------------------------------------------------------------------------
# The native pipeline pieces (clustering, reduction, Delaunay) behind one small adapter each
# --------------------------------------------------------------------------------------------------
def _require(name):
    fn = getattr(native, name, None)
    if fn is None:
        raise InvalidArgument(
            f"this brdfmix build has no native '{name}' (clustering/reduction/Delaunay module missing); rebuild brdfmix"
        )
    return fn


def _cluster(Z, n_clusters, k_min, random_state, progress=None):
    """Z: normalised features -> labels (N,), chosen k, {algorithm: silhouette over k = 2..N-1}, algorithm."""
    # k is swept over 2..min(N - 1, max(100, 2 sqrt N)) (cluster_sweep.h); a fixed n_clusters beyond
    # that bound widens the sweep to reach it.
    k_max = 0 if n_clusters is None else max(int(n_clusters), _require("cluster_sweep_k_max")(len(Z)))
    sweep = _require("cluster_sweep")(Z, k_min=k_min, random_state=random_state, progress=progress, k_max=k_max)
    ks = [int(k) for k in sweep["k"]]
    curves = {alg: np.asarray(sweep[f"{alg}_silhouette"], dtype=np.float64) for alg in ("kmeans", "kmedoids")}
    if n_clusters is None:
        return np.asarray(sweep["labels"], dtype=np.int64), int(sweep["n_clusters"]), curves, str(sweep["algorithm"])
    k = int(n_clusters)
    row = ks.index(k)
    # As the sweep does for its own choice: the better algorithm at this k (ties -> k-means).
    alg = "kmeans" if curves["kmeans"][row] >= curves["kmedoids"][row] else "kmedoids"
    return np.asarray(sweep[f"{alg}_labels"][row], dtype=np.int64), k, curves, alg


# The thesis' sweep ranges (inclusive); a database of fewer materials sweeps what it allows (h, k <= N - 1).
SWEEP_RANGES = {"components": (1, 10), "neighbors": (1, 30), "lle_components": (4, 10), "lle_neighbors": (4, 10)}


def _sweep_ranges(n):
    out = {}
    for key, (lo, hi) in SWEEP_RANGES.items():
        hi = min(hi, n - 1)
        out[key] = (min(lo, hi), hi)
    return out


def _reduce(X, method, n_components, n_neighbors, auto, progress=None):
    """-> embedding (N, h), h, k, error grids {method: (components, neighbors) array} (empty unless auto)."""
    grids = {}
    if auto:
        sweep = _require("reduction_sweep")(X, methods=[method], progress=progress, **_sweep_ranges(len(X)))[method]
        grids[method] = np.asarray(sweep["error"], dtype=np.float64)
        n_components, n_neighbors = int(sweep["best_components"]), int(sweep["best_neighbors"])
    if method == "pca":
        Y = _require("pca")(X, n_components=n_components)[0]
    elif method == "mds":
        Y = _require("classical_mds")(X, n_components=n_components)
    elif method == "isomap":
        Y = _require("isomap")(X, n_components=n_components, n_neighbors=n_neighbors)
    else:
        Y = _require("lle")(X, n_components=n_components, n_neighbors=n_neighbors)[0]
    return np.asarray(Y, dtype=np.float64), n_components, n_neighbors, grids


# --------------------------------------------------------------------------------------------------
# Creation space (§4) and its triangulation (§5)
# --------------------------------------------------------------------------------------------------
class CreationSpace:
    """The materials of §4 between two interest points, and the Delaunay triangulation of their
    reduced coordinates. `indices` are database indices; `names` the matching names."""

    def __init__(self, atlas, a, b):
        self.a, self.b = a, b
        self.p, self.q = atlas._coords(a), atlas._coords(b)
        self.path, members, self.anchors = _pair_members(atlas, a, b)
        self._locate_members(atlas, members)

    def _locate_members(self, atlas, members):
        """Sets the members (sorted database indices and names) and the point locator over their
        reduced coordinates."""
        Y = atlas.embedding_
        self.indices = np.array(sorted(members), dtype=np.int64)
        self.names = [atlas.names_[i] for i in self.indices]
        self._embedding = Y
        # Fewer than h + 1 points (or points in a flat subspace) are located in their affine hull
        # (docs/PIPELINE.md §5); the native locators report a clear error when even that is impossible.
        points = np.ascontiguousarray(Y[self.indices])
        _set_locator(self, points)
        # Points on the hull boundary (e.g. the segment between two interest points that is a hull
        # edge) may land a rounding error outside; such a point is on the hull, not outside it.
        self.boundary_tolerance = 1e-9 * max(1.0, float(np.ptp(points, axis=0).max()))

    def waypoints(self, route):
        """The route's corners in reduced space (pieces + 1, h): a and b for 'segment'; for 'path' a, the
        intermediate materials of the §4 shortest path (its anchors excluded: the interest points
        replace them) and b. Every corner is a member, so each piece lies inside the creation space."""
        route = check_route(route)
        inner = self.path[1:-1] if route == "path" else []
        Y = self._embedding
        return np.vstack([self.p] + [Y[i] for i in inner] + [self.q])

    def breakpoints(self, route):
        """t of each corner (arc length along the route, normalised: 0 at a, 1 at b)."""
        W = self.waypoints(route)
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
        return cum / cum[-1] if cum[-1] > 0 else np.linspace(0.0, 1.0, len(W))

    def route_point(self, t, route="segment"):
        """-> (point s(t), index of the piece it is on). Beyond [0, 1] the first / last piece extends."""
        if check_route(route) == "segment":
            return (1.0 - t) * self.p + t * self.q, 0
        W, ts = self.waypoints(route), self.breakpoints(route)
        k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(W) - 2))
        # Corners are exact (a breakpoint gives exactly its material; t = 1 exactly b).
        if t == ts[k + 1]:
            return W[k + 1].copy(), k
        if t == ts[k] or ts[k + 1] == ts[k]:
            return W[k].copy(), k
        u = (t - ts[k]) / (ts[k + 1] - ts[k])
        return (1.0 - u) * W[k] + u * W[k + 1], k

    def locate(self, point, project_outside=False):
        """-> (simplex id, database indices of its vertices, barycentric weights, projection distance)."""
        point = np.asarray(point, dtype=np.float64)
        try:
            simplex, verts, bary, dist = self._locate(point, project_outside)
        except GeometryError:
            simplex, verts, bary, dist = self._locate(point, True)
            if dist > self.boundary_tolerance:
                raise
        verts = self.indices[np.asarray(verts, dtype=np.int64)]
        bary = np.asarray(bary, dtype=np.float64)
        return int(simplex), verts, bary, float(dist)

    def _locate(self, point, project_outside):
        if self.delaunay is not None:
            return self.delaunay.locate(point, project_outside)
        # The LP locator has no simplex ids: a simplex is numbered when this space first meets it
        # (ids colour a sequence's steps; they are labels, not rows of a triangulation). The
        # previous result hints the next (a sequence's steps mostly stay in one simplex).
        verts, bary, dist = self.locator.locate(point, project_outside, self._hint)
        key = tuple(int(v) for v in verts)
        with self._ids_lock:
            simplex = self._simplex_ids.setdefault(key, len(self._simplex_ids))
        self._hint = np.asarray(verts, dtype=np.int32)
        return simplex, verts, bary, dist


def _pair_members(atlas, a, b):
    """(shortest path, member set, anchors) of the §4 creation space of interest points a and b."""
    p, q = atlas._coords(a), atlas._coords(b)
    anchor_a, anchor_b = atlas._nearest(p), atlas._nearest(q)
    if anchor_a == anchor_b:
        path = [anchor_a]
    else:
        nodes, _ = _require("shortest_path")(
            atlas.embedding_, n_neighbors=atlas.n_neighbors_, source=anchor_a, target=anchor_b
        )
        path = [int(i) for i in nodes]
    members = set(path)
    for anchor in (anchor_a, anchor_b):
        members.update(np.flatnonzero(atlas.labels_ == atlas.labels_[anchor]).tolist())
    # Members of a combination enter too: its point is their convex combination, so it (and the
    # whole segment between the interest points) lies inside the hull.
    for interest in (a, b):
        members.update(atlas._index[n] for n in interest)
    return path, members, (anchor_a, anchor_b)


class PointsSpace(CreationSpace):
    """The creation space of three or more interest points: the union of the §4 creation spaces of
    every pair (the clusters and paths between all pairs), so each pair's segment, and by convexity
    the whole polytope of the interest points, lies inside its hull. `paths`: {(i, j): path}."""

    def __init__(self, atlas, points):
        self.points = list(points)
        self.a, self.b = self.points[0], self.points[1]
        self.coords = np.array([atlas._coords(pt) for pt in self.points])
        self.p, self.q = self.coords[0], self.coords[1]
        members, self.paths = set(), {}
        for i in range(len(self.points)):
            for j in range(i + 1, len(self.points)):
                path, pair, _ = _pair_members(atlas, self.points[i], self.points[j])
                self.paths[(i, j)] = path
                members |= pair
        self.path = self.paths[(0, 1)]
        self._locate_members(atlas, members)


# Full triangulation or LP (measured, docs/BENCHMARKS.md "Instant creation"): an exact LP locate
# costs 2-40 ms (h = 3..10, 10-40 members; a sequence reuses the previous simplex), the triangulation
# ~0.2-2 ms to build up to h + 7 members and in 3-D, but 0.1 s at 17 members in 10-D, 3 s at 28 and
# 11 s at 40 (108,293 simplices). A space is triangulated when that is cheap, else located by LP.
FULL_TRIANGULATION_EXTRA = 7


def _full_triangulation_pays(n_points, dim):
    return dim <= 3 or n_points <= dim + FULL_TRIANGULATION_EXTRA


def _set_locator(space, points, method=None):
    """Gives `space` its Delaunay locator: the full triangulation (space.delaunay) or the LP locator
    (space.locator, space.delaunay None). method: None (by size), 'triangulation' or 'lp'."""
    if method is None:
        method = "triangulation" if _full_triangulation_pays(*points.shape) else "lp"
    space.delaunay, space.locator = None, None
    if method == "triangulation":
        space.delaunay = native.Delaunay(points)
    else:
        space.locator = native.DelaunayLP(points)
        space._simplex_ids, space._ids_lock, space._hint = {}, threading.Lock(), None
    space.locate_method = method


def _snap_weights(indices, weights):
    """Drops weights ~0, snaps ~1 to exactly 1, renormalises: a vertex gives exactly its material."""
    weights = np.where(weights < _SNAP, 0.0, weights)
    if weights.max() > 1.0 - _SNAP:
        weights = (weights == weights.max()).astype(np.float64)
        weights /= weights.sum()
    keep = weights > 0
    idx, w = np.asarray(indices)[keep], weights[keep]
    return idx, w / w.sum()


# --------------------------------------------------------------------------------------------------
# The Atlas
# --------------------------------------------------------------------------------------------------
class Atlas:
    """Clusters and reduced space of one database, and new materials between interest points.

    Parameters (scikit-learn style; fitted state ends with an underscore):
      method         'mds' | 'isomap' | 'lle' | 'pca' (§3)
      auto           choose n_components / n_neighbors by the thesis' sweep (§3)
      n_components   h (used when auto=False; default 7)
      n_neighbors    k of the kNN graphs (used when auto=False; default 10)
      n_clusters     fixed k for clustering; None = best silhouette with k >= k_min (§2)
      k_min          smallest k the silhouette choice considers, >= 2 (default 7; a database of at most
                     k_min materials takes the best k of 2 .. N-1)
      resolution     slice resolution of the features ('native', 'uniform N', N)
      normalization  'zscore' | 'log_relative' | 'none' (clustering features, §2)
      reduction_input  'normalized' (default: the same normalised features as clustering) or 'raw'
                     slices (§3 "option: normalised"). Raw slices are dominated by the specular peaks
                     of a few polished metals; normalised ones give an evenly populated space and
                     reproduce the thesis' error minima (docs/REPRODUCTION.md).
      random_state   seed of the clustering (deterministic), 0 .. 2**32 - 1
      max_cached_tables  full tables kept in memory (LRU; one table is ~19 MB), 1 .. 1024
    n_clusters, n_components and n_neighbors are 1 .. N-1 (n_clusters 2 .. N-1) for N materials.
    """

    def __init__(
        self,
        method: str = "mds",
        auto: bool = True,
        n_components: int | None = None,
        n_neighbors: int | None = None,
        n_clusters: int | None = None,
        k_min: int = 7,
        resolution: int | str = "native",
        normalization: str = "zscore",
        random_state: int = 0,
        max_cached_tables: int = 16,
        reduction_input: str = "normalized",
    ) -> None:
        self.method = method
        self.auto = auto
        self.n_components = n_components
        self.n_neighbors = n_neighbors
        self.n_clusters = n_clusters
        self.k_min = k_min
        self.resolution = resolution
        self.normalization = normalization
        self.random_state = random_state
        self.reduction_input = reduction_input
        self.max_cached_tables = max_cached_tables
        self._database = None
        self._tables = OrderedDict()
        self._spaces = OrderedDict()
        # The add-on prepares a creation space in a worker thread while the UI thread may use
        # others: the cache is guarded; a space is built outside the lock (seconds to minutes in
        # high dimension), so the spaces already cached stay usable meanwhile.
        self._spaces_lock = threading.Lock()
        self._rmse = None

    def get_params(self) -> Json:
        return {k: getattr(self, k) for k in PARAM_NAMES}

    # --- fitting ----------------------------------------------------------------------------
    def _check_params(self, n):
        """The documented ranges (limits.py), checked before any work; InvalidArgument names the knob."""
        if str(self.normalization).replace("-", "_") not in ("zscore", "log_relative", "none"):
            raise InvalidArgument(
                f"normalization must be 'zscore', 'log_relative' or 'none', got {self.normalization!r}"
            )
        if self.reduction_input not in ("normalized", "raw"):
            raise argument_error(
                f"{KNOB} must be 'normalized' or 'raw', got {self.reduction_input!r}", "reduction_input"
            )
        if self.method not in METHODS:
            raise argument_error(f"{KNOB} must be one of {', '.join(METHODS)}, got {self.method!r}", "method")
        if not isinstance(self.auto, (bool, np.bool_)):
            raise argument_error(f"{KNOB} must be True or False, got {self.auto!r}", "auto")
        limits.integer("random_state", self.random_state, *limits.RANDOM_STATE)
        limits.integer("max_cached_tables", self.max_cached_tables, *limits.CACHED_TABLES)
        if n < 3:
            raise InvalidArgument(f"an atlas needs at least 3 materials, the database has {n}")
        if self.n_clusters is not None:
            limits.integer("n_clusters", self.n_clusters, 2, n - 1)
        else:
            limits.integer("k_min", self.k_min, 2, limits.NEIGHBORS_MAX)
        for name, value, default in (("n_components", self.n_components, 7), ("n_neighbors", self.n_neighbors, 10)):
            if value is not None:
                limits.integer(name, value, 1, n - 1)
            elif not self.auto and default > n - 1:
                raise argument_error(
                    f"{KNOB} defaults to {default}, more than the {n - 1} a database of {n} materials "
                    f"allows; give {KNOB} between 1 and {n - 1} (or use the auto sweep)",
                    name,
                )

    def fit(self, database: Database, progress: Progress | None = None) -> Atlas:
        """Clusters (§2) and reduces (§3) the database's slice base. progress(fraction, status) -> bool."""

        def report(f, status):
            if progress is not None and progress(f, status) is False:
                raise native.Cancelled()

        names = tuple(database.names)
        self._check_params(len(names))
        from .database import check_slices_memory, parse_resolution

        copies = 1 if self.normalization.replace("-", "_") == "zscore" and self.reduction_input == "normalized" else 2
        check_slices_memory(parse_resolution(self.resolution), len(names), 8, copies + 1)  # + the reduction's work
        report(0.0, "slices")
        base = database.slices(self.resolution, dtype=np.float64)
        keep = base.common_valid_features()
        # One float64 copy of the features (630 MB for 100 x 512 x 512 slices): no fancy-index
        # temporary when every feature is valid.
        X = base.X if keep.all() else np.ascontiguousarray(base.X[:, keep])
        del base, keep
        _check_distinct(X, names)
        report(0.3, "clustering")
        sub = None if progress is None else (lambda f, status="": progress(0.3 + 0.3 * float(f), status))
        # One normalised copy serves clustering and (by default) the reduction; the float64 raw copy
        # is dropped as soon as it is not needed (512 x 512 features are 630 MB per copy).
        method = self.normalization.replace("-", "_")
        if method == "zscore" and self.reduction_input == "normalized":
            _require("zscore_features_in_place")(X)  # the raw copy is not needed afterwards
            Z = X
        else:
            Z = np.ascontiguousarray(_require("normalize_features")(X, method=method))
        labels, k, curves, alg = _cluster(Z, self.n_clusters, int(self.k_min), int(self.random_state), sub)
        report(0.6, "dimensionality reduction")
        h = None if self.auto else (7 if self.n_components is None else int(self.n_components))
        kn = None if self.auto else (10 if self.n_neighbors is None else int(self.n_neighbors))
        sub = None if progress is None else (lambda f, status="": progress(0.6 + 0.35 * float(f), status))
        Y, h, kn, grids = _reduce(Z if self.reduction_input == "normalized" else X, self.method, h, kn, self.auto, sub)
        self._set_fitted(names, labels, k, alg, curves, Y, h, kn, grids, database.identity(), database)
        report(1.0, "done")
        return self

    def _set_fitted(self, names, labels, k, alg, curves, Y, h, kn, grids, identity, database):
        self.names_ = tuple(names)
        self._index = {n: i for i, n in enumerate(self.names_)}
        self.labels_ = np.asarray(labels, dtype=np.int64)
        self.n_clusters_ = int(k)
        self.cluster_algorithm_ = str(alg)
        self.silhouette_curves_ = {a: np.asarray(c, dtype=np.float64) for a, c in curves.items()}
        self.embedding_ = np.asarray(Y, dtype=np.float64)
        self.n_components_ = int(h)
        self.n_neighbors_ = int(kn)
        self.error_grids_ = {m: np.asarray(g, dtype=np.float64) for m, g in grids.items()}
        self.database_identity_ = dict(identity)
        self._database = database
        self._tables.clear()
        with self._spaces_lock:
            self._spaces.clear()

    def chosen_params_(self) -> Json:
        return {
            "method": self.method,
            "n_components": self.n_components_,
            "n_neighbors": self.n_neighbors_,
            "n_clusters": self.n_clusters_,
            "cluster_algorithm": self.cluster_algorithm_,
            "resolution": self.resolution,
            "normalization": self.normalization,
            "random_state": self.random_state,
            "reduction_input": self.reduction_input,
        }

    def _check_fitted(self):
        if not hasattr(self, "embedding_"):
            raise InvalidArgument("this Atlas is not fitted; call fit(database) or Atlas.load(path)")

    # --- persistence ------------------------------------------------------------------------
    def save(self, path: PathLike, overwrite: bool = True, inputs: Iterable[PathLike] = ()) -> str:
        """Writes a versioned .npz (arrays + JSON metadata) atomically (core/atomic.py); `inputs`:
        paths the output must not be (refused with InvalidArgument)."""
        self._check_fitted()
        path = os.fspath(path)
        meta = {
            "format": ATLAS_FORMAT,
            "version": ATLAS_VERSION,
            "params": _jsonable(self.get_params()),
            "names": list(self.names_),
            "n_clusters": self.n_clusters_,
            "cluster_algorithm": self.cluster_algorithm_,
            "n_components": self.n_components_,
            "n_neighbors": self.n_neighbors_,
            "database": self.database_identity_,
            "curves": sorted(self.silhouette_curves_),
            "grids": sorted(self.error_grids_),
        }
        arrays = {
            "meta": np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8),
            "labels": self.labels_,
            "embedding": self.embedding_,
        }
        arrays.update({f"curve_{a}": c for a, c in self.silhouette_curves_.items()})
        arrays.update({f"grid_{m}": g for m, g in self.error_grids_.items()})
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        return atomic.write_bytes(path, buf.getvalue(), overwrite=overwrite, inputs=inputs)

    @classmethod
    def load(cls, path: PathLike, database: Database | None = None) -> Atlas:
        """Reads an atlas written by save(), validated first (atlas_file.read_atlas: every field's type,
        range and size; FormatError naming the file and the field). The atlas names its database by
        content hash and never opens a path itself: pass `database` (checked against the hash), or
        attach() one later; without, the atlas locates points and create() asks for the database."""
        meta, arrays = read_atlas(path)
        atlas = cls(**meta["params"])
        identity = meta["database"]
        if database is not None:
            check_database(identity, database, names=meta["names"])
        atlas._set_fitted(
            meta["names"],
            arrays["labels"],
            meta["n_clusters"],
            meta["cluster_algorithm"],
            {a: arrays[f"curve_{a}"] for a in meta["curves"]},
            arrays["embedding"],
            meta["n_components"],
            meta["n_neighbors"],
            {m: arrays[f"grid_{m}"] for m in meta["grids"]},
            identity,
            database,
        )
        return atlas

    def attach(self, database: Database) -> Atlas:
        """Uses `database` for full tables after checking it is the atlas' own."""
        self._check_fitted()
        check_database(self.database_identity_, database, names=self.names_)
        self._database = database
        self._tables.clear()
        return self

    # --- geometry ---------------------------------------------------------------------------
    def _coords(self, interest):
        return sum(w * self.embedding_[self._index[n]] for n, w in interest.items())

    def _nearest(self, point):
        return int(np.argmin(((self.embedding_ - point) ** 2).sum(1)))

    def interest(self, spec: Interest) -> dict[str, float]:
        self._check_fitted()
        return parse_interest(spec, self.names_)

    def _space_key(self, a, b):
        a, b = self.interest(a), self.interest(b)
        return (tuple(a.items()), tuple(b.items())), a, b

    def has_creation_space(self, a: Interest, b: Interest) -> bool:
        """True when the creation space of (a, b) is cached (creation_space returns at once)."""
        self._check_fitted()
        key, _, _ = self._space_key(a, b)
        with self._spaces_lock:
            return key in self._spaces

    def creation_space(self, a: Interest, b: Interest) -> CreationSpace:
        """The §4 creation space between interest points a and b (cached, thread-safe)."""
        self._check_fitted()
        key, a, b = self._space_key(a, b)
        with self._spaces_lock:
            if key in self._spaces:
                self._spaces.move_to_end(key)
                return self._spaces[key]
        space = CreationSpace(self, a, b)
        return self._cache_space(key, space)

    def _cache_space(self, key, space):
        with self._spaces_lock:
            space = self._spaces.setdefault(key, space)  # a concurrent build of the same key: keep one
            self._spaces.move_to_end(key)
            while len(self._spaces) > 8:
                self._spaces.popitem(last=False)
            return space

    def point(
        self,
        a: Interest | None = None,
        b: Interest | None = None,
        t: float | None = None,
        extrapolate: bool = False,
        route: str = "segment",
        *,
        points: Sequence[Interest] | None = None,
        weights: Mapping[str, float] | Sequence[float] | None = None,
    ) -> np.ndarray:
        """s(t) in reduced space (§6): (1 - t) p + t q on the 'segment' route, the point at arc-length
        fraction t of the graph path on the 'path' route; t in [0, 1] unless extrapolate=True.
        With `weights` (no a, b, t): sum_i w_i p_i of two or more interest points, given as
        point(weights={A: u, B: v, C: w}) or point(points=[A, B, C], weights=[u, v, w])
        (weights >= 0, normalised; see create_among)."""
        self._check_fitted()
        if weights is not None or points is not None:
            if a is not None or b is not None or t is not None:
                raise InvalidArgument("point: give either a, b and t, or points and weights, not both")
            pts, w = self.interest_points(points, weights)
            if len(pts) == 2:  # exactly the segment's point at t = w_b (create_among reproduces create)
                return (1.0 - w[1]) * self._coords(pts[0]) + w[1] * self._coords(pts[1])
            return w @ np.array([self._coords(pt) for pt in pts])
        if a is None or b is None or t is None:
            raise InvalidArgument("point: give interest points a and b and t (or points and weights)")
        t = _check_t(t, extrapolate)
        if check_route(route) == "segment":
            p, q = self._coords(self.interest(a)), self._coords(self.interest(b))
            return (1.0 - t) * p + t * q
        return self.creation_space(a, b).route_point(t, route)[0]

    def route(self, a: Interest, b: Interest, route: str = "segment") -> Json:
        """The route's corners (pieces + 1, h), their t and database index (-1 for an interest point):
        {"points", "t", "materials"}."""
        space = self.creation_space(a, b)
        inner = list(space.path[1:-1]) if check_route(route) == "path" else []
        return {
            "points": space.waypoints(route),
            "t": space.breakpoints(route),
            "materials": [-1] + [int(i) for i in inner] + [-1],
        }

    def _weights_at(self, space, t, extrapolate=False, project_outside=False, route="segment"):
        """(simplex, database indices, weights, projection distance) of the material at t."""
        t = _check_t(t, extrapolate)
        # At the ends the material is the interest point itself (§4: a combination's BRDF is the same
        # combination of full tables), whichever simplex of the creation space contains its point.
        point, _ = space.route_point(t, route)
        simplex, verts, bary, dist = space.locate(point, project_outside)
        if t in (0.0, 1.0):
            interest = space.a if t == 0.0 else space.b
            idx = np.array([self._index[n] for n in interest], dtype=np.int64)
            return simplex, idx, np.array(list(interest.values()), dtype=np.float64), dist
        idx, w = _snap_weights(verts, bary)
        return simplex, idx, w, dist

    def locate(
        self,
        point: npt.ArrayLike,
        a: Interest | None = None,
        b: Interest | None = None,
        project_outside: bool = False,
    ) -> tuple[list[str], np.ndarray]:
        """Simplex vertex names and barycentric weights of a reduced-space point, in the creation space
        of (a, b) (default: all materials). Weights are >= 0, sum to 1 and reproduce the point."""
        self._check_fitted()
        if a is None or b is None:
            space = self._full_space()
        else:
            space = self.creation_space(a, b)
        point = np.asarray(point, dtype=np.float64).reshape(-1)
        if point.shape != (self.n_components_,):
            raise InvalidArgument(
                f"a point in the reduced space has {self.n_components_} coordinates, got {point.size}"
            )
        _, verts, bary, _ = space.locate(point, project_outside)
        idx, w = _snap_weights(verts, bary)
        return [self.names_[i] for i in idx], w

    def _full_space(self):
        key = ("*all*",)
        with self._spaces_lock:
            if key in self._spaces:
                self._spaces.move_to_end(key)
                return self._spaces[key]
        space = CreationSpace.__new__(CreationSpace)
        space.indices = np.arange(len(self.names_))
        space.names = list(self.names_)
        _set_locator(space, np.ascontiguousarray(self.embedding_))
        space.boundary_tolerance = 1e-9 * max(1.0, float(np.ptp(self.embedding_, axis=0).max()))
        return self._cache_space(key, space)

    # --- materials --------------------------------------------------------------------------
    def _table(self, index):
        """Full table of material `index` (LRU cache of at most max_cached_tables)."""
        if self._database is None:
            raise InvalidArgument(
                f"this atlas needs its database for full tables: {describe_identity(self.database_identity_)}; "
                f"give it (brdfmix: --db PATH; Python: Atlas.load(path, database) or atlas.attach(database))"
            )
        if index in self._tables:
            self._tables.move_to_end(index)
            return self._tables[index]
        values, valid = self._database.table(self.names_[index])
        self._tables[index] = (values, valid)
        while len(self._tables) > max(1, int(self.max_cached_tables)):
            self._tables.popitem(last=False)
        return values, valid

    def blend(self, indices: Sequence[int], weights: npt.ArrayLike) -> Table:
        """sum_i w_i * table(i), masks intersected -> (values, valid)."""
        tables = [self._table(int(i)) for i in indices]
        if len(tables) == 1 and float(weights[0]) == 1.0:
            values, valid = tables[0]
            return values.copy(), valid.copy()
        return native.blend_tables([t[0] for t in tables], [t[1] for t in tables], [float(w) for w in weights])

    def create(
        self,
        a: Interest,
        b: Interest,
        t: float,
        extrapolate: bool = False,
        project_outside: bool = False,
        route: str = "segment",
    ) -> tuple[np.ndarray, np.ndarray, Json]:
        """The new material at s(t) (§5) on `route` ('segment' | 'path'): -> (values (3, 90, 90, 180)
        float32, valid (90, 90, 180) uint8, info {simplex, vertices, weights by name, point, piece, recipe})."""
        check_route(route)
        space = self.creation_space(a, b)
        simplex, idx, w, dist = self._weights_at(space, t, extrapolate, project_outside, route)
        values, valid = self.blend(idx, w)
        point, piece = space.route_point(float(t), route)
        info = {
            "t": float(t),
            "simplex": simplex,
            "vertices": [self.names_[i] for i in idx],
            "weights": {self.names_[i]: float(x) for i, x in zip(idx, w)},
            "point": point.tolist(),
            "route": route,
            "piece": piece,
            "projection_distance": dist,
            "creation_space": list(space.names),
            "recipe": self.recipe(a, b, t, extrapolate=extrapolate, project_outside=project_outside, route=route),
        }
        return values, valid, info

    # --- two or more interest points with weights ----------------------------------------------
    def interest_points(
        self, points: Sequence[Interest] | Mapping[str, float], weights: Sequence[float] | None = None
    ) -> tuple[list[dict[str, float]], np.ndarray]:
        """Interest points and their weights, checked -> ([OrderedDict name -> weight], weights (n,)
        float64 summing to 1). points: [A, B, C, ...] (each an interest point, see parse_interest) with
        weights [u, v, w, ...]; or a {name: weight} mapping with weights None. Weights are finite,
        >= 0, with a positive sum, and normalised; a point given twice is merged (weights added);
        at least 2 and at most MAX_POINTS distinct points. Zero-weight points stay (they shape the
        creation space, so moving a weight to 0 and back keeps the same space)."""
        self._check_fitted()
        if weights is None and isinstance(points, dict):
            points, weights = list(points.keys()), list(points.values())
        elif points is None and isinstance(weights, dict):  # point(weights={A: u, B: v, C: w})
            points, weights = list(weights.keys()), list(weights.values())
        if points is None or weights is None:
            raise InvalidArgument("give the interest points and their weights: points=[A, B, C], weights=[u, v, w]")
        if isinstance(points, (str, dict)) or isinstance(weights, (str, dict)):
            raise InvalidArgument("points and weights are lists: points=[A, B, C], weights=[u, v, w]")
        try:
            points, weights = list(points), list(weights)
        except TypeError:
            raise InvalidArgument("points and weights are lists: points=[A, B, C], weights=[u, v, w]") from None
        if len(points) != len(weights):
            raise InvalidArgument(
                f"{len(points)} interest points but {len(weights)} weights; give one weight per point"
            )
        merged = OrderedDict()
        for k, (spec, w) in enumerate(zip(points, weights)):
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise InvalidArgument(f"weight {k + 1} ({w!r}) is not a number") from None
            if not np.isfinite(w) or w < 0:
                raise InvalidArgument(f"weight {k + 1} is {w}; weights must be finite and >= 0")
            interest = self.interest(spec)
            key = tuple(interest.items())
            merged[key] = (interest, merged[key][1] + w if key in merged else w)
        if len(merged) < 2:
            raise InvalidArgument(
                f"weights need at least 2 distinct interest points, got {len(merged)} "
                f"({', '.join(interest_label(i) for i, _ in merged.values())}); for one, use it directly"
            )
        if len(merged) > MAX_POINTS:
            raise InvalidArgument(f"at most {MAX_POINTS} interest points, got {len(merged)}")
        w = np.array([x for _, x in merged.values()], dtype=np.float64)
        if not w.sum() > 0:
            raise InvalidArgument("the weights sum to 0; give at least one positive weight")
        return [i for i, _ in merged.values()], w / w.sum()

    def has_points_space(self, points: Sequence[Interest]) -> bool:
        """True when the creation space of `points` is cached (points_space returns at once)."""
        self._check_fitted()
        points = [self.interest(p) for p in points]
        if len(points) == 2:
            return self.has_creation_space(*points)
        with self._spaces_lock:
            return _points_key(points) in self._spaces

    def points_space(self, points: Sequence[Interest]) -> CreationSpace | PointsSpace:
        """The creation space of interest points `points` (cached): for two, creation_space(a, b);
        for three or more the union of every pair's (PointsSpace)."""
        self._check_fitted()
        points = [self.interest(p) for p in points]
        if len(points) == 2:
            return self.creation_space(*points)
        key = _points_key(points)
        with self._spaces_lock:
            if key in self._spaces:
                self._spaces.move_to_end(key)
                return self._spaces[key]
        return self._cache_space(key, PointsSpace(self, points))

    def _weights_among(self, points, weights, project_outside=False):
        """(space, simplex, database indices, weights, projection distance) of the material at
        sum_i w_i p_i (points, weights as interest_points returns them)."""
        space = self.points_space(points)
        if len(points) == 2:  # the segment's own material at t = w_b
            return (space,) + self._weights_at(space, float(weights[1]), project_outside=project_outside)
        point = weights @ np.array([self._coords(p) for p in points])
        simplex, verts, bary, dist = space.locate(point, project_outside)
        if weights.max() == 1.0:  # one interest point: its own material, as at t = 0 / 1
            interest = points[int(np.argmax(weights))]
            idx = np.array([self._index[n] for n in interest], dtype=np.int64)
            return space, simplex, idx, np.array(list(interest.values()), dtype=np.float64), dist
        idx, w = _snap_weights(verts, bary)
        return space, simplex, idx, w, dist

    def create_among(
        self,
        points: Sequence[Interest] | Mapping[str, float],
        weights: Sequence[float] | None = None,
        project_outside: bool = False,
    ) -> tuple[np.ndarray, np.ndarray, Json]:
        """The new material at sum_i w_i p_i of two or more interest points (docs/PIPELINE.md §5):
        create_among([A, B, C], [u, v, w]) or create_among({A: u, B: v, C: w}). The point is located
        in the creation space of all the points (the union of every pair's creation space) and its
        simplex's tables blended by barycentric weights; project_outside as in create. Two points give
        exactly create(A, B, t = w_B). -> (values, valid, info) as create, info with 'points' and
        'point_weights' instead of t."""
        pts, w = self.interest_points(points, weights)
        space, simplex, idx, bw, dist = self._weights_among(pts, w, project_outside)
        values, valid = self.blend(idx, bw)
        info = {
            "points": [interest_label(p) for p in pts],
            "point_weights": w.tolist(),
            "simplex": simplex,
            "vertices": [self.names_[i] for i in idx],
            "weights": {self.names_[i]: float(x) for i, x in zip(idx, bw)},
            "point": self.point(points=pts, weights=w).tolist(),
            "projection_distance": dist,
            "creation_space": list(space.names),
            "recipe": self.points_recipe(pts, w, project_outside=project_outside),
        }
        return values, valid, info

    # --- navigation (§6) ----------------------------------------------------------------------
    def _rmse_measure(self):
        if self._rmse is None:
            self._rmse = native.MaskedRmse()
        return self._rmse

    def _pair_rmse(self, first, second):
        """Masked RMSE between two steps from the Gram form over the union of their vertex tables."""
        union = sorted(set(first[1].tolist()) | set(second[1].tolist()))
        pos = {v: k for k, v in enumerate(union)}
        W = np.zeros((2, len(union)))
        for row, (_, idx, w, _) in enumerate((first, second)):
            for i, x in zip(idx, w):
                W[row, pos[int(i)]] += x
        key = tuple(union)
        cache = self._gram_cache
        if key not in cache:
            tables = [self._table(i) for i in union]
            cache[key] = self._rmse_measure().gram([t[0] for t in tables], [t[1] for t in tables])
        G, count = cache[key]
        return float(native.MaskedRmse.consecutive_rmse(G, count, W)[0])

    def _sequence_rmse(self, ts, located):
        """Consecutive RMSEs of a whole sequence from ONE Gram matrix of the distinct tables it uses
        (when they fit in the table cache), else pair by pair."""
        union = sorted({int(i) for t in ts for i in located[t][1]})
        if len(union) > max(2, int(self.max_cached_tables)):
            return {t1: self._pair_rmse(located[t0], located[t1]) for t0, t1 in zip(ts[:-1], ts[1:])}
        pos = {v: k for k, v in enumerate(union)}
        W = np.zeros((len(ts), len(union)))
        for row, t in enumerate(ts):
            for i, x in zip(located[t][1], located[t][2]):
                W[row, pos[int(i)]] += x
        tables = [self._table(i) for i in union]
        G, count = self._rmse_measure().gram([tb[0] for tb in tables], [tb[1] for tb in tables])
        r = native.MaskedRmse.consecutive_rmse(G, count, W)
        return {t1: float(x) for t1, x in zip(ts[1:], r)}

    @staticmethod
    def _sequence_args(steps, adaptive, max_rmse, min_dt):
        """(steps, max_rmse, min_dt) checked (before any creation space is built)."""
        if adaptive:
            if max_rmse is None:
                raise argument_error(f"adaptive sequences need {KNOB} > 0 (the largest RMSE between steps)", "max_rmse")
            return (
                steps,
                limits.real("max_rmse", max_rmse, 0.0, open_lo=True),
                limits.real("min_dt", min_dt, *limits.STEP_MIN_DT),
            )
        return limits.integer("steps", steps, *limits.STEPS), max_rmse, min_dt

    def _steps_along(self, locate, corners, steps, adaptive, max_rmse, min_dt):
        """(ts, {t: located step}, {t: RMSE to the previous step}) of a sequence over t in [0, 1]:
        uniform `steps` values, or adaptive (from the `corners`, each interval bisected until its
        masked RMSE <= max_rmse or it is below min_dt). locate(t, corner) -> (simplex, idx, w, dist).
        Arguments as _sequence_args returns them."""
        self._gram_cache = {}
        try:
            if adaptive:
                located = {t: locate(t, corner=True) for t in corners}
                rmse = {}
                todo = list(zip(corners[:-1], corners[1:]))[::-1]
                while todo:
                    t0, t1 = todo.pop()
                    r = self._pair_rmse(located[t0], located[t1])
                    if r > float(max_rmse) and t1 - t0 > 2 * float(min_dt):
                        tm = 0.5 * (t0 + t1)
                        located[tm] = locate(tm)
                        todo += [(tm, t1), (t0, tm)]
                    else:
                        rmse[t1] = r
                ts = sorted(located)
            else:
                ts = np.linspace(0.0, 1.0, steps).tolist()
                located = {t: locate(t) for t in ts}
                rmse = self._sequence_rmse(ts, located)
        finally:
            self._gram_cache = {}
        return ts, located, rmse

    def sequence(
        self,
        a: Interest,
        b: Interest,
        steps: int = 51,
        adaptive: bool = False,
        max_rmse: float | None = None,
        min_dt: float = 1e-3,
        project_outside: bool = False,
        route: str = "segment",
    ) -> list[Json]:
        """Materials along s(t), t in [0, 1] (§6), on `route`: 'segment' (the straight segment a -> b) or
        'path' (the kNN shortest path through the intermediate materials, t by arc length). Uniform:
        `steps` values of t (2 .. 1001). Adaptive: bisects [0, 1] until every consecutive RMSE <=
        max_rmse (or the interval is below min_dt), so no two steps are closer than needed; on the path
        it starts from the route's corners, so the intermediate materials are steps. -> list of
        {t, simplex, vertices, weights, rmse, piece} (rmse to the previous step, None for the first;
        piece: index of the route's piece the step is on, 0 on the segment)."""
        check_route(route)
        steps, max_rmse, min_dt = self._sequence_args(steps, adaptive, max_rmse, min_dt)
        space = self.creation_space(a, b)

        def locate(t, corner=False):
            # A route's end is the interest point itself; project_outside applies between them.
            outside = project_outside and not (corner and t in (0.0, 1.0))
            return self._weights_at(space, t, project_outside=outside, route=route)

        corners = [float(t) for t in space.breakpoints(route)]
        ts, located, rmse = self._steps_along(locate, corners, steps, adaptive, max_rmse, min_dt)
        out = []
        for t in ts:
            simplex, idx, w, _ = located[t]
            out.append(
                {
                    "t": float(t),
                    "simplex": int(simplex),
                    "vertices": [self.names_[i] for i in idx],
                    "weights": {self.names_[i]: float(x) for i, x in zip(idx, w)},
                    "rmse": rmse.get(t) if t != ts[0] else None,
                    "piece": int(space.route_point(t, route)[1]),
                }
            )
        return out

    def sequence_material(self, step: Json) -> Table:
        """(values, valid) of one step returned by sequence()."""
        idx = [self._index[n] for n in step["weights"]]
        return self.blend(idx, np.array(list(step["weights"].values())))

    def sequence_among(
        self,
        points: Sequence[Interest],
        from_weights: Sequence[float],
        to_weights: Sequence[float],
        steps: int = 51,
        adaptive: bool = False,
        max_rmse: float | None = None,
        min_dt: float = 1e-3,
        project_outside: bool = False,
    ) -> list[Json]:
        """Materials among two or more interest points, from the weights `from_weights` (t = 0) to
        `to_weights` (t = 1) in a straight line: step t is create_among(points, (1 - t) f + t g) (f, g
        normalised), so in reduced space the steps lie on the segment between the two weighted points,
        inside the points' creation space. Uniform or adaptive spacing as sequence(). -> list of
        {t, point_weights, simplex, vertices, weights, rmse, piece (0)}."""
        try:
            ones = [1.0] * len(points)
        except TypeError:
            ones = None
        pts, _ = self.interest_points(points, ones)  # the points' own errors, before the weights'
        ends = []
        for name, given in (("from_weights", from_weights), ("to_weights", to_weights)):
            try:
                ends.append(self.interest_points(points, given)[1])
            except InvalidArgument as exc:
                raise argument_error(f"{KNOB}: {exc}", name) from None
        f, g = ends
        steps, max_rmse, min_dt = self._sequence_args(steps, adaptive, max_rmse, min_dt)
        self.points_space(pts)  # built (and cached) once, before the steps

        def weights_at(t):
            return f if t == 0.0 else g if t == 1.0 else (1.0 - t) * f + t * g

        def locate(t, corner=False):
            return self._weights_among(pts, weights_at(t), project_outside=project_outside)[1:]

        ts, located, rmse = self._steps_along(locate, [0.0, 1.0], steps, adaptive, max_rmse, min_dt)
        out = []
        for t in ts:
            simplex, idx, w, _ = located[t]
            out.append(
                {
                    "t": float(t),
                    "point_weights": [float(x) for x in weights_at(t)],
                    "simplex": int(simplex),
                    "vertices": [self.names_[i] for i in idx],
                    "weights": {self.names_[i]: float(x) for i, x in zip(idx, w)},
                    "rmse": rmse.get(t) if t != ts[0] else None,
                    "piece": 0,
                }
            )
        return out

    # --- recipes (§7) ---------------------------------------------------------------------------
    def recipe(
        self,
        a: Interest,
        b: Interest,
        t: float,
        extrapolate: bool = False,
        project_outside: bool = False,
        route: str = "segment",
    ) -> Json:
        """JSON-ready dict that recreates the material at t on `route` (see from_recipe; a recipe without
        'route' is on the segment)."""
        self._check_fitted()
        a, b = self.interest(a), self.interest(b)
        recipe = {
            "format": RECIPE_FORMAT,
            "version": RECIPE_VERSION,
            "database": dict(self.database_identity_),
            "atlas": _jsonable(self.chosen_params_()),
            "interest_points": {"a": dict(a), "b": dict(b)},
            "t": float(t),
            "extrapolate": bool(extrapolate),
            "project_outside": bool(project_outside),
        }
        if check_route(route) != "segment":  # a recipe without 'route' is on the segment (older recipes too)
            recipe["route"] = route
        return recipe

    def points_recipe(
        self,
        points: Sequence[Interest] | Mapping[str, float],
        weights: Sequence[float] | None = None,
        project_outside: bool = False,
    ) -> Json:
        """JSON-ready dict that recreates create_among(points, weights): interest_points holds
        {"points": [{name: weight}, ...], "weights": [normalised weights]} and there is no t."""
        pts, w = self.interest_points(points, weights)
        return {
            "format": RECIPE_FORMAT,
            "version": RECIPE_VERSION,
            "database": dict(self.database_identity_),
            "atlas": _jsonable(self.chosen_params_()),
            "interest_points": {"points": [dict(p) for p in pts], "weights": [float(x) for x in w]},
            "project_outside": bool(project_outside),
        }

    @classmethod
    def from_recipe(cls, recipe: Json | PathLike, database: Database, progress: Progress | None = None) -> Atlas:
        """The fitted Atlas a recipe names (same database, method and chosen parameters)."""
        if isinstance(recipe, (str, os.PathLike)):
            recipe = read_json_file(recipe, 1 << 20, "recipe")  # a regular file of at most 1 MiB
        if (
            not isinstance(recipe, dict)
            or recipe.get("format") != RECIPE_FORMAT
            or recipe.get("version") != RECIPE_VERSION
        ):
            raise InvalidArgument(f"not a brdfmix recipe of version {RECIPE_VERSION}")
        check_database(recipe["database"], database)
        p = recipe["atlas"]
        atlas = cls(
            method=p["method"],
            auto=False,
            n_components=p["n_components"],
            n_neighbors=p["n_neighbors"],
            n_clusters=p["n_clusters"],
            resolution=p["resolution"],
            normalization=p["normalization"],
            random_state=p["random_state"],
            reduction_input=p.get("reduction_input", "raw"),
        )
        return atlas.fit(database, progress=progress)

    def recreate(self, recipe: Json) -> tuple[np.ndarray, np.ndarray, Json]:
        """create() with a recipe's interest points and t (create_among for a recipe of points and
        weights) -> (values, valid, info)."""
        if is_points_recipe(recipe):
            ip = recipe["interest_points"]
            return self.create_among(ip["points"], ip["weights"], project_outside=recipe.get("project_outside", False))
        return self.create(
            recipe["interest_points"]["a"],
            recipe["interest_points"]["b"],
            recipe["t"],
            extrapolate=recipe.get("extrapolate", False),
            project_outside=recipe.get("project_outside", False),
            route=recipe.get("route", "segment"),
        )


def _points_key(points):
    """Cache key of the creation space of interest points (their order does not change the union)."""
    return ("points",) + tuple(sorted(tuple(p.items()) for p in points))


def is_points_recipe(recipe):
    """True for a recipe of two or more weighted interest points (points_recipe), False for one of a,
    b and t (recipe)."""
    ip = recipe.get("interest_points") if isinstance(recipe, dict) else None
    return isinstance(ip, dict) and "points" in ip


def describe_identity(identity):
    """'the mds database of 100 materials with content hash H (last seen at PATH)'."""
    seen = f" (last seen at '{identity['path']}')" if identity.get("path") else ""
    return (
        f"it was built from a {identity.get('kind')} database of {identity.get('materials')} materials with "
        f"content hash {identity.get('content_hash')}{seen}"
    )


def check_database(identity, database, names=None):
    """InvalidArgument unless `database` has the content hash recorded in `identity` (and, given
    `names`, exactly these material names in this order)."""
    mine = database.identity()
    if mine["content_hash"] != identity["content_hash"]:
        raise InvalidArgument(
            f"database '{mine['path']}' ({mine['materials']} materials, hash {mine['content_hash']}) "
            f"is not this atlas' database: {describe_identity(identity)}"
        )
    if names is not None and tuple(names) != tuple(database.names):
        raise InvalidArgument(
            f"database '{mine['path']}' has the atlas' content hash but other material names; "
            f"the atlas is damaged (rebuild it with 'brdfmix atlas')"
        )


def _check_distinct(X, names):
    digests = {}
    for i, row in enumerate(X):
        d = hashlib.sha1(np.ascontiguousarray(row).tobytes()).hexdigest()
        if d in digests:
            raise InvalidArgument(
                f"materials '{names[digests[d]]}' and '{names[i]}' have identical slices; "
                f"remove one (identical points have no Delaunay triangulation)"
            )
        digests[d] = i


def check_route(route):
    """`route` if it is one of ROUTES, else InvalidArgument naming the argument."""
    if not isinstance(route, str) or route not in ROUTES:
        raise argument_error(f"{KNOB} must be one of {', '.join(repr(r) for r in ROUTES)}, got {route!r}", "route")
    return route


def _check_t(t, extrapolate):
    try:
        t = float(t)
    except (TypeError, ValueError):
        raise InvalidArgument(f"t must be a number, got {t!r}") from None
    if not np.isfinite(t) or (not extrapolate and not 0.0 <= t <= 1.0):
        raise argument_error(
            f"t must be in [0, 1] (got {t}); pass {KNOB} to go beyond the interest points", "extrapolate", "True"
        )
    return t


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out
