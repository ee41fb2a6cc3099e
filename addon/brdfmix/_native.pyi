# Generated from the built brdfmix._native by tools/native_stub.py (pybind11-stubgen); do not edit.
"""
brdfmix native core (C++17): databases, image slices, pipeline numerics
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['BrdfmixError', 'BrdfmixIOError', 'Cancelled', 'Database', 'Delaunay', 'DelaunayLP', 'FitSamples', 'FormatError', 'GeometryError', 'InvalidArgument', 'MERL_CHANNEL_SCALE', 'MaskedRmse', 'Material', 'PHI_D_BINS', 'THETA_D_BINS', 'THETA_H_BINS', 'all_pairs_shortest_paths', 'bake_lut', 'blend_tables', 'ciede2000', 'classical_mds', 'closest_name', 'cluster_sweep', 'cluster_sweep_k_max', 'combine_fit_samples', 'connected_components', 'dijkstra', 'directions_from_half_diff', 'draw_text', 'evaluate_lobes', 'export_merl', 'fit_lobes', 'fit_lobes_from_samples', 'fit_samples_from_arrays', 'graph_all_pairs_shortest_paths', 'half_diff_from_directions', 'isomap', 'kmeans', 'kmedoids', 'knn_graph', 'linear_srgb_to_lab', 'lle', 'lobe_objective', 'lookup_table', 'lut_from_sidecar', 'lut_model_from_pixels', 'make_fit_samples', 'merl_file_check', 'nbrdf_evaluate', 'nbrdf_kernel', 'nbrdf_table', 'nbrdf_weights', 'normalize_features', 'pairwise_distances', 'pca', 'read_image', 'read_lut', 'read_merl', 'reduction_error', 'reduction_sweep', 'render_lobe_sphere', 'render_sphere', 'shortest_path', 'silhouette_samples', 'silhouette_score', 'sky_dome', 'sky_dome_radiance', 'sky_lights', 'tone_map_srgb', 'write_image', 'write_merl', 'zscore_features_in_place']
class BrdfmixError(Exception):
    pass
class FormatError(BrdfmixError):
    pass
class BrdfmixIOError(BrdfmixError):
    pass
class InvalidArgument(BrdfmixError):
    pass
class GeometryError(BrdfmixError):
    pass
class Cancelled(BrdfmixError):
    pass
class Material:
    """
    One measured material (MERL file, NBRDF network or built-in model).
    """
    def slice(self, resolution: typing.SupportsInt | typing.SupportsIndex = 0) -> tuple[numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.uint8]]:
        """
        (rgb (rows, cols, 3) float32, valid (rows, cols) uint8): phi_d = 90 deg, rows theta_d, cols theta_h
        """
    def table(self) -> tuple:
        """
        (values (3, 90, 90, 180) float32 in 1/sr, valid (90, 90, 180) uint8) on the MERL grid
        """
    @property
    def category(self) -> str:
        ...
    @property
    def kind(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def source(self) -> str:
        ...
class Database:
    """
    A named, ordered set of materials from one source.
    """
    @staticmethod
    def open(path: typing.Any) -> Database:
        """
        Open 'builtin', a folder of MERL .binary files, a folder of NBRDF networks, or one file.
        """
    def __len__(self) -> int:
        ...
    def index_of(self, name: typing.Any) -> int:
        ...
    def material(self, name: typing.Any) -> Material:
        ...
    def material_at(self, index: typing.SupportsInt | typing.SupportsIndex) -> Material:
        ...
    def slice_base(self, resolution: typing.SupportsInt | typing.SupportsIndex = 0, progress: typing.Any = None) -> tuple[numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.uint8]]:
        """
        (X (N, rows*cols*3) float32, valid (N, rows*cols) uint8): one image slice per row, HWC
        """
    @property
    def kind(self) -> str:
        ...
    @property
    def names(self) -> list:
        ...
    @property
    def path(self) -> str:
        ...
    @property
    def stamps(self) -> list:
        ...
class MaskedRmse:
    """
    RMSE between tables over valid samples, skipping theta_i/theta_o > 80 deg, wi-wo angle < 3 deg
    (retro-reflection) and theta_d > 70 deg; per channel, averaged over RGB (docs/PIPELINE.md §6).
    """
    @staticmethod
    def consecutive_rmse(G: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], count: typing.SupportsInt | typing.SupportsIndex, weights: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        RMSE between consecutive blends (rows of weights (S, K), each summing to 1) from gram(): (S-1,)
        """
    def __init__(self, max_theta_io_deg: typing.SupportsFloat | typing.SupportsIndex = 80.0, retro_deg: typing.SupportsFloat | typing.SupportsIndex = 3.0, max_theta_d_deg: typing.SupportsFloat | typing.SupportsIndex = 70.0) -> None:
        ...
    def gram(self, values: collections.abc.Sequence, valid: collections.abc.Sequence) -> tuple:
        """
        (G (3, K, K), count): inner products of (T_k - T_0) per channel over the common mask of all K tables
        """
    def per_channel(self, a_values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], a_valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], b_values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], b_valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8]) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    def rmse(self, a_values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], a_valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], b_values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], b_valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8]) -> float:
        ...
    @property
    def count(self) -> int:
        ...
    @property
    def mask(self) -> numpy.typing.NDArray[numpy.uint8]:
        ...
class FitSamples:
    """
    One material's BRDF values on the fit's fixed sample set; combine linearly with combine_fit_samples and fit with fit_lobes_from_samples.
    """
    @property
    def n_bins(self) -> int:
        ...
    @property
    def n_phi_h(self) -> int:
        ...
    @property
    def n_samples(self) -> int:
        ...
    @property
    def n_theta_h(self) -> int:
        ...
    @property
    def valid(self) -> numpy.typing.NDArray[numpy.uint8]:
        ...
    @property
    def values(self) -> numpy.typing.NDArray[numpy.float32]:
        ...
    @property
    def weight(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def wi(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def wo(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class Delaunay:
    """
    Delaunay triangulation (CGAL, dD) of #N by #h points, in their affine hull when they span fewer than h dimensions.
    """
    def __init__(self, points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], rank_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10) -> None:
        ...
    def locate(self, q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], project_outside: bool = False) -> tuple[int, typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], float]:
        """
        (simplex_id, vertex_indices, barycentric, projection_distance) of the simplex containing q
        """
    def locate_many(self, Q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], project_outside: bool = False) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        locate() for each row of Q: (simplex_ids #M, vertices #M by d+1, barycentric #M by d+1, projection_distance #M)
        """
    @property
    def ambient_dimension(self) -> int:
        ...
    @property
    def dimension(self) -> int:
        """
        affine dimension d of the points
        """
    @property
    def duplicates(self) -> list[tuple[int, int]]:
        """
        list of (dropped index, kept index) for points that coincide with an earlier one
        """
    @property
    def n_points(self) -> int:
        ...
    @property
    def n_simplices(self) -> int:
        ...
    @property
    def neighbors(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, n]"]:
        """
        #S by d+1: simplex opposite vertex k, -1 on the hull
        """
    @property
    def simplices(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, n]"]:
        """
        #S by d+1 vertex indices into the original points (rows sorted)
        """
class DelaunayLP:
    """
    Delaunay point location without the triangulation (exact LP over the lifted points, CGAL's QP solver): the same simplices and weights as Delaunay.
    """
    def __init__(self, points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], rank_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10) -> None:
        ...
    def locate(self, q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], project_outside: bool = False, hint: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[m, 1]"] | None = None) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], float]:
        """
        (vertex_indices sorted, barycentric, projection_distance) of the Delaunay simplex containing q; hint: a previous result's vertex_indices (skips the LP when q is well inside that simplex)
        """
    def locate_many(self, Q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], project_outside: bool = False) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        locate() for each row of Q, each hinted by the previous row: (vertices #M by d+1, barycentric #M by d+1, projection_distance #M)
        """
    @property
    def ambient_dimension(self) -> int:
        ...
    @property
    def dimension(self) -> int:
        """
        affine dimension d of the points
        """
    @property
    def duplicates(self) -> list[tuple[int, int]]:
        """
        list of (dropped index, kept index) for points that coincide with an earlier one
        """
    @property
    def n_points(self) -> int:
        ...
def all_pairs_shortest_paths(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_neighbors: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    N x N geodesic distances on the symmetric kNN graph of X; GeometryError if disconnected.
    """
def bake_lut(model: dict, exr_path: str, json_path: str, recipe_json: str = '') -> None:
    """
    Write the lookup texture (float EXR, layout in lut.h) and its JSON sidecar, atomically.
    """
def blend_tables(values: collections.abc.Sequence, valid: collections.abc.Sequence, weights: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> tuple[numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.uint8]]:
    """
    Weighted sum of tables: values = list of (3, 90, 90, 180) float32, valid = list of (90, 90, 180) uint8,
    weights >= 0 summing to 1. Masks are intersected; invalid samples hold 0. -> (values, valid)
    """
def ciede2000(lab1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 3]"], lab2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 3]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    (n,) CIEDE2000 differences of two (n, 3) CIELAB arrays.
    """
def classical_mds(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_components: typing.SupportsInt | typing.SupportsIndex, dissimilarity: str = 'euclidean') -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Classical (Torgerson) MDS of data X (dissimilarity='euclidean') or of an N x N distance matrix (dissimilarity='precomputed').
    """
def closest_name(wanted: str, names: collections.abc.Sequence[str]) -> str:
    ...
def cluster_sweep(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], k_min: typing.SupportsInt | typing.SupportsIndex = 7, n_init: typing.SupportsInt | typing.SupportsIndex = 10, max_iter: typing.SupportsInt | typing.SupportsIndex = 300, tol: typing.SupportsFloat | typing.SupportsIndex = 1e-06, random_state: typing.SupportsInt | typing.SupportsIndex = 0, refine: bool = True, progress: typing.Any = None, k_max: typing.SupportsInt | typing.SupportsIndex = 0) -> dict:
    """
    Sweep k = 2..k_max (0: min(N - 1, max(100, 2 sqrt N)); silhouettes sampled on 1000 materials when N > 1000, silhouette_sample_size says so) with k-means and k-medoids on X (#materials by #features, already normalised); choose the k >= k_min with the highest mean silhouette, the better algorithm (ties -> kmeans). progress(fraction, status) may return False to cancel (raises Cancelled). k_min_applied is False when k_max < k_min and the best k over the whole range was taken.
    """
def cluster_sweep_k_max(n: typing.SupportsInt | typing.SupportsIndex) -> int:
    """
    the largest k cluster_sweep sweeps by default for n materials: min(n - 1, max(100, floor(2 sqrt n)))
    """
def combine_fit_samples(samples: collections.abc.Sequence[FitSamples], weights: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> FitSamples:
    """
    sum_i weights[i] * samples[i] (valid where all members are).
    """
def connected_components(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_neighbors: typing.SupportsInt | typing.SupportsIndex) -> tuple[int, numpy.typing.NDArray[numpy.int32]]:
    """
    (n_components, labels) of the symmetric kNN graph of X.
    """
def dijkstra(indptr: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], indices: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], weights: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], source: typing.SupportsInt | typing.SupportsIndex) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.int32]]:
    """
    Single-source Dijkstra on a CSR graph: (distances with inf if unreachable, predecessors with -1).
    """
def directions_from_half_diff(theta_h: typing.SupportsFloat | typing.SupportsIndex, phi_h: typing.SupportsFloat | typing.SupportsIndex, theta_d: typing.SupportsFloat | typing.SupportsIndex, phi_d: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[list[float], "FixedSize(3)"], typing.Annotated[list[float], "FixedSize(3)"]]:
    ...
def draw_text(pixels: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], x: typing.SupportsInt | typing.SupportsIndex, y: typing.SupportsInt | typing.SupportsIndex, text: str, size: typing.SupportsInt | typing.SupportsIndex = 14, rgb: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"] = [1.0, 1.0, 1.0], font: str = '') -> None:
    """
    Draw text into an (H, W, C) float32 array in place (baseline-left at x, y).
    """
def evaluate_lobes(model: dict, wi: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], wo: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    RGB BRDF (1/sr) of a model dict at unit local directions (n, 3).
    """
def export_merl(material: Material, path: typing.Any) -> None:
    """
    Write a material as a MERL .binary (MERL sources are copied bit-exactly).
    """
def fit_lobes(values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], n_lobes: typing.SupportsInt | typing.SupportsIndex = 3, n_bins: typing.SupportsInt | typing.SupportsIndex = 32, view_dependent: bool = True, smith_g: str = 'height_correlated', initial_alphas: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex] | None = None, alpha_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.0001, max_evaluations: typing.SupportsInt | typing.SupportsIndex = 400, objective_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, match_albedo: bool = True, mapping: str = 'cbrt', sheen: bool = False, sheen_sigma: typing.SupportsFloat | typing.SupportsIndex = 0.0, retro: bool = False, fresnel_ior: typing.SupportsFloat | typing.SupportsIndex = 0.0, fresnel_max: typing.SupportsFloat | typing.SupportsIndex = 0.0, fresnel_renderable: bool = False, fresnel_exportable: bool = False, theta_d_weight_power: typing.SupportsFloat | typing.SupportsIndex = 0.0, theta_d_weight_floor: typing.SupportsFloat | typing.SupportsIndex = 0.1) -> dict:
    """
    Fit the Blender closure model to a full table: values (3, 90, 90, 180) float32, valid (90, 90, 180) uint8. Returns a dict: alphas, roughness, diffuse (W, 3), lobes (K, W, 3), smith_g, error, objective, per_bin_error (W,), model_albedo, measured_albedo, albedo_factors (W, 3), evaluations, flags. match_albedo rescales each bin's colours so the model's directional albedo equals the measured one. mapping: the objective's compressive mapping, 'cbrt' (default), 'log' or 'linear' (error is always cube-root).
    """
def fit_lobes_from_samples(samples: FitSamples, n_lobes: typing.SupportsInt | typing.SupportsIndex = 3, view_dependent: bool = True, smith_g: str = 'height_correlated', initial_alphas: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex] | None = None, alpha_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.0001, max_evaluations: typing.SupportsInt | typing.SupportsIndex = 400, objective_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, match_albedo: bool = True, mapping: str = 'cbrt', sheen: bool = False, sheen_sigma: typing.SupportsFloat | typing.SupportsIndex = 0.0, retro: bool = False, fresnel_ior: typing.SupportsFloat | typing.SupportsIndex = 0.0, fresnel_max: typing.SupportsFloat | typing.SupportsIndex = 0.0, fresnel_renderable: bool = False, fresnel_exportable: bool = False, theta_d_weight_power: typing.SupportsFloat | typing.SupportsIndex = 0.0, theta_d_weight_floor: typing.SupportsFloat | typing.SupportsIndex = 0.1) -> dict:
    """
    Fit Lambert + n_lobes GGX lobes (colours per cos(theta_o) bin if view_dependent) to FitSamples. initial_alphas warm-starts the roughness search (e.g. the previous fit's alphas). sheen adds an Ashikhmin velvet lobe (its sigma searched, or sheen_sigma when > 0). retro adds an Oren-Nayar (roughness 1) term; fresnel_ior > 0 a Fresnel-weighted colour per lobe (measured options, off by default); fresnel_renderable keeps those within what one Principled closure per lobe renders; fresnel_exportable also within what MaterialX's generalized_schlick_bsdf + dielectric_bsdf split renders. theta_d_weight_power > 0 (in [0, 2]) multiplies the objective's solid-angle weights by clamp(sin(2 theta_d), theta_d_weight_floor, 1)^(-power) (a measured experiment, off by default).
    """
def fit_samples_from_arrays(values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], n_bins: typing.SupportsInt | typing.SupportsIndex = 32, n_theta_h: typing.SupportsInt | typing.SupportsIndex = 32, n_phi_h: typing.SupportsInt | typing.SupportsIndex = 16) -> FitSamples:
    """
    FitSamples from the arrays FitSamples.values / .valid return (on make_fit_sample_set(n_bins, ...)).
    """
def graph_all_pairs_shortest_paths(indptr: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], indices: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], weights: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    All-pairs shortest paths of a CSR graph.
    """
def half_diff_from_directions(wi: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], wo: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> tuple[float, float, float, float]:
    """
    Rusinkiewicz angles (theta_h, phi_h, theta_d, phi_d) of unit directions.
    """
def isomap(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_components: typing.SupportsInt | typing.SupportsIndex, n_neighbors: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Isomap embedding (symmetric kNN graph, Dijkstra geodesics, classical MDS); GeometryError if the graph is disconnected.
    """
def kmeans(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_clusters: typing.SupportsInt | typing.SupportsIndex, n_init: typing.SupportsInt | typing.SupportsIndex = 10, max_iter: typing.SupportsInt | typing.SupportsIndex = 300, tol: typing.SupportsFloat | typing.SupportsIndex = 1e-06, random_state: typing.SupportsInt | typing.SupportsIndex = 0, refine: bool = True) -> dict:
    """
    k-means (greedy k-means++, n_init restarts, Lloyd, then Hartigan-Wong moves if refine). Returns dict(labels, cluster_centers, inertia, n_iter).
    """
def kmedoids(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_clusters: typing.SupportsInt | typing.SupportsIndex, metric: str = 'euclidean', max_iter: typing.SupportsInt | typing.SupportsIndex = 10000) -> dict:
    """
    k-medoids by PAM (BUILD + SWAP). X: features (metric='euclidean') or an N by N distance matrix (metric='precomputed'). Returns dict(medoid_indices, labels, total_cost, n_iter).
    """
def knn_graph(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_neighbors: typing.SupportsInt | typing.SupportsIndex, dense: bool = False) -> typing.Any:
    """
    Symmetric kNN graph of the rows of X. dense=False: scipy CSR arrays (indptr, indices, weights), i.e. scipy.sparse.csr_matrix((weights, indices, indptr), shape=(N, N)); dense=True: N x N edge lengths, 0 = no edge.
    """
def linear_srgb_to_lab(rgb: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 3]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
    """
    (n, 3) linear sRGB -> (n, 3) CIELAB (D65).
    """
def lle(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_components: typing.SupportsInt | typing.SupportsIndex, n_neighbors: typing.SupportsInt | typing.SupportsIndex, reg: typing.SupportsFloat | typing.SupportsIndex = 0.001) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], float]:
    """
    Standard LLE: returns (embedding N x n_components, reconstruction_error).
    """
def lobe_objective(model: dict, samples: FitSamples) -> tuple[float, float, numpy.typing.NDArray[numpy.float64]]:
    """
    (objective, relative_error, per_bin_error) of a model on FitSamples.
    """
def lookup_table(values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], wi: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], wo: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], trilinear: bool = False) -> tuple[numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.uint8]]:
    """
    BRDF values of a table at direction pairs: MERL's own bin lookup, or trilinear. -> (rgb (n, 3), ok (n,))
    """
def lut_from_sidecar(sidecar_json: str, pixels: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], name: str = 'sidecar') -> dict:
    """
    read_lut on a sidecar's JSON text and the texture's pixels (height, width, 3 or 4) float32, top row first; `name` names the sidecar in errors.
    """
def lut_model_from_pixels(pixels: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], alphas: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], smith_g: str = 'height_correlated', rows_per_term: typing.SupportsInt | typing.SupportsIndex = 4, sheen_sigma: typing.SupportsFloat | typing.SupportsIndex = 0.0, fresnel_ior: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> dict:
    """
    The model dict of a LUT texture's pixels (height, width, 3 or 4) float32, top row first, with these alphas (and sheen sigma / Fresnel IOR, 0 = none: their terms follow the lobes'): one colour per column, FormatError unless every term's rows agree.
    """
def make_fit_samples(values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], n_bins: typing.SupportsInt | typing.SupportsIndex = 32, n_theta_h: typing.SupportsInt | typing.SupportsIndex = 32, n_phi_h: typing.SupportsInt | typing.SupportsIndex = 16) -> FitSamples:
    """
    FitSamples of a table: values (3, 90, 90, 180) float32 (1/sr), valid (90, 90, 180) uint8.
    """
def merl_file_check(path: typing.Any) -> None:
    """
    Raise FormatError/BrdfmixIOError unless path is a well-formed MERL .binary file.
    """
def nbrdf_evaluate(h5_path: str, theta_h: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], theta_d: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], phi_d: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float32]:
    """
    BRDF values (1/sr) of the network NAME.h5 (+ NAME.json) at angle arrays of one length (radians,
    flattened): (n, 3) float32, max(network output, 0); NaN rows where the output is not finite.
    """
def nbrdf_kernel() -> str:
    """
    The forward-pass kernel NBRDF tabulation uses now: 'avx2' (the CPU has AVX2 + FMA) or 'portable'
    (other CPUs, or the environment variable BRDFMIX_SIMD=off).
    """
def nbrdf_table(h5_path: str, return_clamped: bool = False) -> typing.Any:
    """
    The network tabulated on the MERL grid: (values (3, 90, 90, 180) float32 channel-major, clamped at 0,
    valid (90, 90, 180) uint8) [, number of samples clamped from < 0 when return_clamped].
    """
def nbrdf_weights(h5_path: str) -> list:
    """
    The weights of the network NAME.h5 (+ NAME.json) as brdfmix decodes them: [kernel 1, bias 1,
    kernel 2, bias 2, kernel 3, bias 3], float32, kernels input-major (6 x 21, 21 x 21, 21 x 3).
    """
def normalize_features(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], method: str = 'zscore', eps: typing.SupportsFloat | typing.SupportsIndex = 0.001) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Per-feature normalisation of #materials by #features X: 'zscore' ((x - mean) / std, population std ddof=0, zero-spread features -> 0), 'log_relative' (log((x + eps) / (median + eps)), Nielsen 2015) or 'none'.
    """
def pairwise_distances(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Euclidean distances between the rows of X (N by N).
    """
def pca(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_components: typing.SupportsInt | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
    """
    PCA scores of the rows of X (N x D): returns (scores N x n_components, explained_variance).
    """
def read_image(path: str) -> numpy.typing.NDArray[numpy.float32]:
    ...
def read_lut(exr_path: str, json_path: str) -> dict:
    """
    Read a LUT and sidecar written by bake_lut back into a model dict.
    """
def read_merl(path: typing.Any) -> tuple:
    """
    (values, valid) of a MERL .binary file.
    """
def reduction_error(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], Y: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_neighbors: typing.SupportsInt | typing.SupportsIndex) -> float:
    """
    ||G - G~||_inf / ||G||_inf of the kNN-graph geodesics of X and of its embedding Y.
    """
def reduction_sweep(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], methods: collections.abc.Sequence[str] = ['pca', 'mds', 'isomap', 'lle'], components: tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex] = (1, 10), neighbors: tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex] = (1, 30), lle_components: tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex] = (4, 10), lle_neighbors: tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex] = (4, 10), reg: typing.SupportsFloat | typing.SupportsIndex = 0.001, progress: typing.Any = None, apsp: str = 'auto') -> dict:
    """
    The `auto` selection of docs/PIPELINE.md §3. Ranges are inclusive (min, max); apsp: 'auto' (Floyd-Warshall up to 700 materials, Dijkstra beyond), 'dijkstra' or 'floyd_warshall' (exact both; last bits differ). Returns {method: {components, neighbors, error (grid, NaN where disconnected), best_components, best_neighbors, best_error, disconnected_neighbors, disconnected_cells, criterion}}. progress(fraction, status) is called with the GIL held; returning False raises Cancelled.
    """
def render_lobe_sphere(model: dict, width: typing.SupportsInt | typing.SupportsIndex = 256, height: typing.SupportsInt | typing.SupportsIndex = 256, lights: collections.abc.Sequence[tuple[typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]]] = [], environment: typing.Any = None, env_samples: typing.SupportsInt | typing.SupportsIndex = 1024, env_albedo_nodes: typing.SupportsInt | typing.SupportsIndex = 0, margin: typing.SupportsFloat | typing.SupportsIndex = 0.02, supersampling: typing.SupportsInt | typing.SupportsIndex = 1, return_info: bool = False) -> typing.Any:
    """
    render_sphere (same camera, lights, environment and arguments) shading with a lobe model dict
    instead of a table: what the Blender node group should show. Returns (height, width, 4) float32.
    """
def render_sphere(table_values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], width: typing.SupportsInt | typing.SupportsIndex = 256, height: typing.SupportsInt | typing.SupportsIndex = 256, lights: collections.abc.Sequence[tuple[typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]]] = [], environment: typing.Any = None, env_samples: typing.SupportsInt | typing.SupportsIndex = 1024, env_albedo_nodes: typing.SupportsInt | typing.SupportsIndex = 0, margin: typing.SupportsFloat | typing.SupportsIndex = 0.02, supersampling: typing.SupportsInt | typing.SupportsIndex = 1, return_info: bool = False) -> typing.Any:
    """
    Renders the unit sphere (orthographic camera along -z, world y up) with a tabular BRDF
    (trilinear lookup). lights: [(direction_to_light(3), irradiance_rgb(3)), ...];
    environment: None, a constant radiance (float or RGB) integrated with env_samples nodes,
    "sky" (the light set of sky_lights()) or "dome" (the smooth world sky_dome_radiance(),
    integrated with env_samples nodes at every point). env_albedo_nodes=K > 0 integrates the constant
    environment at K theta_o nodes and interpolates (valid for isotropic BRDFs; tables are). Returns (height, width, 4) float32 linear RGBA
    (alpha = coverage); with return_info=True also a dict (mask, invalid_evaluations,
    evaluations, pixel_size, env_samples_used).
    """
def shortest_path(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], n_neighbors: typing.SupportsInt | typing.SupportsIndex, source: typing.SupportsInt | typing.SupportsIndex, target: typing.SupportsInt | typing.SupportsIndex) -> tuple[list[int], float]:
    """
    Shortest path between rows source and target of X on the symmetric kNN graph: (node list, length).
    """
def silhouette_samples(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], labels: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], metric: str = 'euclidean') -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    Per-sample silhouette (as sklearn.metrics.silhouette_samples).
    """
def silhouette_score(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], labels: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], metric: str = 'euclidean') -> float:
    """
    Mean silhouette (as sklearn.metrics.silhouette_score).
    """
def sky_dome() -> dict:
    """
    The parameters of the smooth sky world (environment="dome"): horizon, zenith, ground_fade_rate,
    glow_direction, glow_radiance, glow_exponent; see sky_dome_radiance for the formula.
    """
def sky_dome_radiance(directions: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Radiance (n, 3) of the sky dome in world directions (n, 3) (x right, y up, z towards the camera):
    L = ((1 - y+) horizon + y+ zenith) * clamp(1 + ground_fade_rate * min(y, 0), 0, 1)
        + glow_radiance * max(d . glow_direction, 0) ** glow_exponent, d normalised, y+ = max(y, 0).
    """
def sky_lights() -> list[tuple[typing.Annotated[list[float], "FixedSize(3)"], typing.Annotated[list[float], "FixedSize(3)"]]]:
    """
    The procedural sky as directional lights [(direction_to_light, irradiance_rgb), ...] in the
    renderer's world frame (x right, y up, z towards the camera); the last one is the sun.
    """
def tone_map_srgb(img: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], exposure: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> numpy.typing.NDArray[numpy.float32]:
    """
    Display values: clamp(linear * 2^exposure, 0, 1) through the sRGB OETF. For an (H, W, 2) or
    (H, W, 4) array the last channel is alpha and is copied unchanged.
    """
def write_image(path: str, pixels: typing.Annotated[numpy.typing.ArrayLike, numpy.float32]) -> None:
    """
    Write (H, W[, C]) float pixels: .exr keeps floats, .png stores 8 bits of [0, 1] values. Atomic.
    """
def write_merl(path: typing.Any, values: typing.Annotated[numpy.typing.ArrayLike, numpy.float32], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8]) -> None:
    """
    Write a table as a MERL .binary (atomically).
    """
def zscore_features_in_place(X: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.writeable", "flags.c_contiguous"]) -> None:
    """
    normalize_features(X, 'zscore') written into X itself (a writable C-contiguous float64 array): no second copy of large slice bases.
    """
MERL_CHANNEL_SCALE: tuple = (0.0006666666666666666, 0.0007666666666666666, 0.0011066666666666666)
PHI_D_BINS: int = 180
THETA_D_BINS: int = 90
THETA_H_BINS: int = 90
__version__: str = '0.1.0'
