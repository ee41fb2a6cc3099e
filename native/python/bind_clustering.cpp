// Clustering (docs/PIPELINE.md section 2): feature normalisation, k-means, k-medoids, silhouette,
// pairwise distances and the k sweep. Thin: numpy <-> Eigen, GIL released on the numerics.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <string>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/cluster/cluster_sweep.h"
#include "brdfmix/cluster/kmeans.h"
#include "brdfmix/cluster/kmedoids.h"
#include "brdfmix/cluster/silhouette.h"
#include "brdfmix/slices/feature_normalization.h"
#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {
namespace python {

namespace {

using RowMatrixXi = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// Features arrive as C-contiguous float64 (converted by pybind11 if needed); Ref avoids a copy.
using FeaturesIn = Eigen::Ref<const RowMatrixXd>;

// Distances for metric="euclidean" (computed from features) or metric="precomputed" (X is D).
Eigen::MatrixXd distances_for(const FeaturesIn& X, const std::string& metric) {
  if (metric == "euclidean") return pairwise_distances(X);
  if (metric == "precomputed") {
    Eigen::MatrixXd D = X;
    check_distance_matrix(D);
    return D;
  }
  throw InvalidArgument("unknown metric '" + metric + "'; use 'euclidean' or 'precomputed'");
}

Eigen::VectorXi labels_in(const py::array_t<long long, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 1)
    throw InvalidArgument("labels must be a 1-d array, got " + std::to_string(a.ndim()) + " dimensions");
  Eigen::VectorXi v(a.shape(0));
  auto r = a.unchecked<1>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v(i) = static_cast<int>(r(i));
  return v;
}

// Options (KMeansOptions or ClusterSweepOptions, which share these fields) with the k-means knobs set.
template <typename Options>
Options with_kmeans_knobs(int n_init, int max_iter, double tol, std::uint64_t random_state, bool refine) {
  Options o;
  o.n_init = n_init;
  o.max_iter = max_iter;
  o.tol = tol;
  o.random_state = random_state;
  o.refine = refine;
  return o;
}

// A silhouette of (distances, labels) as a binding of (features or distances, labels, metric); the GIL
// released for the distances and the silhouette.
template <typename Result>
auto of_labelled_features(Result (*silhouette)(const Eigen::MatrixXd&, const Eigen::VectorXi&)) {
  return
      [silhouette](const FeaturesIn& X, const py::array_t<long long, py::array::c_style | py::array::forcecast>& labels,
                   const std::string& metric) {
        const Eigen::VectorXi l = labels_in(labels);
        py::gil_scoped_release release;
        return silhouette(distances_for(X, metric), l);
      };
}

}  // namespace

void bind_clustering(py::module_& m) {
  m.def(
      "normalize_features",
      [](const FeaturesIn& X, const std::string& method, double eps) {
        const FeatureNormalization f = feature_normalization_from_string(method);
        py::gil_scoped_release release;
        return normalize_features(X, f, eps);
      },
      py::arg("X"), py::arg("method") = "zscore", py::arg("eps") = 1e-3,
      "Per-feature normalisation of #materials by #features X: 'zscore' ((x - mean) / std, population std "
      "ddof=0, zero-spread features -> 0), 'log_relative' (log((x + eps) / (median + eps)), Nielsen 2015) or "
      "'none'.");
  m.def(
      "zscore_features_in_place",
      [](Eigen::Ref<RowMatrixXd> X) {
        py::gil_scoped_release release;
        zscore_features_in_place(X);
      },
      py::arg("X").noconvert(),
      "normalize_features(X, 'zscore') written into X itself (a writable C-contiguous float64 array): no second "
      "copy of large slice bases.");

  m.def(
      "pairwise_distances",
      [](const FeaturesIn& X) {
        py::gil_scoped_release release;
        return pairwise_squared_distances(X).cwiseSqrt().eval();
      },
      py::arg("X"), "Euclidean distances between the rows of X (N by N).");

  m.def(
      "kmeans",
      [](const FeaturesIn& X, int n_clusters, int n_init, int max_iter, double tol, std::uint64_t random_state,
         bool refine) {
        const KMeansOptions o = with_kmeans_knobs<KMeansOptions>(n_init, max_iter, tol, random_state, refine);
        KMeansResult r;
        {
          py::gil_scoped_release release;
          r = kmeans(X, n_clusters, o);
        }
        py::dict d;
        d["labels"] = py::array(py::cast(r.labels));
        d["cluster_centers"] = py::cast(std::move(r.cluster_centers));
        d["inertia"] = r.inertia;
        d["n_iter"] = r.n_iter;
        return d;
      },
      py::arg("X"), py::arg("n_clusters"), py::arg("n_init") = 10, py::arg("max_iter") = 300, py::arg("tol") = 1e-6,
      py::arg("random_state") = 0, py::arg("refine") = true,
      "k-means (greedy k-means++, n_init restarts, Lloyd, then Hartigan-Wong moves if refine). Returns dict(labels, "
      "cluster_centers, inertia, n_iter).");

  m.def(
      "kmedoids",
      [](const FeaturesIn& X, int n_clusters, const std::string& metric, int max_iter) {
        KMedoidsResult r;
        {
          py::gil_scoped_release release;
          r = kmedoids(distances_for(X, metric), n_clusters, max_iter);
        }
        py::dict d;
        d["medoid_indices"] = py::cast(r.medoid_indices);
        d["labels"] = py::cast(r.labels);
        d["total_cost"] = r.total_cost;
        d["n_iter"] = r.n_iter;
        return d;
      },
      py::arg("X"), py::arg("n_clusters"), py::arg("metric") = "euclidean", py::arg("max_iter") = 10000,
      "k-medoids by PAM (BUILD + SWAP). X: features (metric='euclidean') or an N by N distance matrix "
      "(metric='precomputed'). Returns dict(medoid_indices, labels, total_cost, n_iter).");

  m.def("silhouette_samples", of_labelled_features(&silhouette_samples), py::arg("X"), py::arg("labels"),
        py::arg("metric") = "euclidean", "Per-sample silhouette (as sklearn.metrics.silhouette_samples).");

  m.def("silhouette_score", of_labelled_features(&silhouette_score), py::arg("X"), py::arg("labels"),
        py::arg("metric") = "euclidean", "Mean silhouette (as sklearn.metrics.silhouette_score).");

  m.def(
      "cluster_sweep_k_max", [](Eigen::Index n) { return cluster_sweep_k_max(n); }, py::arg("n"),
      "the largest k cluster_sweep sweeps by default for n materials: min(n - 1, max(100, floor(2 sqrt n)))");
  m.def(
      "cluster_sweep",
      [](const FeaturesIn& X, int k_min, int n_init, int max_iter, double tol, std::uint64_t random_state, bool refine,
         const py::object& progress, int k_max) {
        auto o = with_kmeans_knobs<ClusterSweepOptions>(n_init, max_iter, tol, random_state, refine);
        o.k_min = k_min;
        o.k_max = k_max;
        ProgressCallback cb;
        if (!progress.is_none()) {
          // Captures a borrowed handle (no refcounting without the GIL); `progress` outlives the call.
          py::handle fn = progress;
          cb = [fn](double fraction, const std::string& status) {
            py::gil_scoped_acquire gil;
            py::object ret = fn(fraction, status);
            return ret.is_none() || ret.cast<bool>();
          };
        }
        ClusterSweepResult r;
        {
          py::gil_scoped_release release;
          r = cluster_sweep(X, o, cb);
        }
        py::dict d;
        d["k"] = py::cast(r.k_values);
        d["kmeans_silhouette"] = py::cast(r.kmeans_silhouette);
        d["kmedoids_silhouette"] = py::cast(r.kmedoids_silhouette);
        d["kmeans_inertia"] = py::cast(r.kmeans_inertia);
        d["kmedoids_cost"] = py::cast(r.kmedoids_cost);
        d["kmeans_labels"] = py::cast(RowMatrixXi(r.kmeans_labels));
        d["kmedoids_labels"] = py::cast(RowMatrixXi(r.kmedoids_labels));
        d["kmeans_best_k"] = r.kmeans_best_k;
        d["kmedoids_best_k"] = r.kmedoids_best_k;
        d["algorithm"] = std::string(cluster_algorithm_name(r.algorithm));
        d["n_clusters"] = r.n_clusters;
        d["silhouette"] = r.silhouette;
        d["labels"] = py::cast(r.labels);
        d["k_min_applied"] = r.k_min_applied;
        d["silhouette_sample_size"] = r.silhouette_sample_size;
        return d;
      },
      py::arg("X"), py::arg("k_min") = 7, py::arg("n_init") = 10, py::arg("max_iter") = 300, py::arg("tol") = 1e-6,
      py::arg("random_state") = 0, py::arg("refine") = true, py::arg("progress") = py::none(), py::arg("k_max") = 0,
      "Sweep k = 2..k_max (0: min(N - 1, max(100, 2 sqrt N)); silhouettes sampled on 1000 materials when N > 1000, "
      "silhouette_sample_size says so) with k-means and k-medoids on X (#materials by #features, already normalised); "
      "choose the k >= k_min with the highest mean silhouette, the better algorithm (ties -> kmeans). "
      "progress(fraction, status) may return False to cancel (raises Cancelled). k_min_applied is False "
      "when k_max < k_min and the best k over the whole range was taken.");
}

}  // namespace python
}  // namespace brdfmix
