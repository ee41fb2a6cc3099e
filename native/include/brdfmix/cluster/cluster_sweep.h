#pragma once
// The choice of the number of clusters (docs/PIPELINE.md section 2): run k-means and k-medoids for
// every k in [2, k_max] (k_max = N-1 up to N = 100, the thesis' sweep; beyond, bounded by
// max(100, 2 sqrt N), see cluster_sweep_k_max), score each partition by its mean silhouette, and
// keep the k >= k_min with
// the highest score; between the two algorithms keep the higher score (ties -> k-means).
// The pairwise distance matrix is computed once and shared by both algorithms and the silhouette.
#include <Eigen/Core>
#include <string>

#include "brdfmix/base/progress.h"
#include "brdfmix/cluster/kmeans.h"
#include "brdfmix/cluster/kmedoids.h"
#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

enum class ClusterAlgorithm { kKMeans, kKMedoids };

/// "kmeans" | "kmedoids"
const char* cluster_algorithm_name(ClusterAlgorithm a);

struct ClusterSweepOptions {
  int k_min = 7;                   ///< smallest k the choice may take (7 = MERL's material categories)
  int n_init = 10;                 ///< k-means restarts per k
  int max_iter = 300;              ///< k-means Lloyd iterations per restart
  double tol = 1e-6;               ///< k-means tolerance (see KMeansOptions)
  std::uint64_t random_state = 0;  ///< k-means seed; the k-means run for k equals kmeans(X, k, ...)
  bool refine = true;              ///< k-means Hartigan refinement (see KMeansOptions)
  /// Largest k swept; 0 = cluster_sweep_k_max(N). Clamped to N - 1.
  int k_max = 0;
};

/// The default largest k: min(N - 1, max(100, floor(2 sqrt N))). Every k of the thesis' sizes
/// (N <= 101) is swept, so MERL-100 reproduces exactly; for large N the sweep is bounded
/// (N = 1,000: k <= 100; N = 10,000: k <= 200).
int cluster_sweep_k_max(Eigen::Index n);

/// Silhouettes are exact up to this many materials; beyond, each is the mean over a fixed sample
/// of this many materials (each sample's a and b still over all N), drawn once per sweep from
/// random_state.
constexpr int kExactSilhouetteMax = 1000;

struct ClusterSweepResult {
  Eigen::VectorXi k_values;             ///< #K the k swept: 2, 3, ..., k_max
  int silhouette_sample_size = 0;       ///< 0: exact silhouettes; else the sample size (N > 1000)
  Eigen::VectorXd kmeans_silhouette;    ///< #K mean silhouette of the k-means partition per k
  Eigen::VectorXd kmedoids_silhouette;  ///< #K mean silhouette of the k-medoids partition per k
  Eigen::VectorXd kmeans_inertia;       ///< #K k-means inertia (sum of squared distances to the means)
  Eigen::VectorXd kmedoids_cost;        ///< #K PAM total cost (sum of distances to the medoids)
  Eigen::MatrixXi kmeans_labels;        ///< #K by #N k-means labels per k
  Eigen::MatrixXi kmedoids_labels;      ///< #K by #N k-medoids labels per k
  int kmeans_best_k = 0;                ///< best k of k-means under the k_min rule
  int kmedoids_best_k = 0;              ///< best k of k-medoids under the k_min rule
  ClusterAlgorithm algorithm = ClusterAlgorithm::kKMeans;  ///< chosen algorithm
  int n_clusters = 0;                                      ///< chosen k
  double silhouette = 0;                                   ///< its mean silhouette
  Eigen::VectorXi labels;                                  ///< #N its labels
  /// true: the choice was restricted to k >= k_min. false: k_max < k_min, so the best k over the
  /// whole range [2, N-1] was taken instead.
  bool k_min_applied = true;
};

/// The full sweep. Parallel over k; progress is reported from the calling thread between batches
/// of k (fraction of k values done), and a false return from `progress` throws Cancelled.
/// @param[in] X         #N by #D (normalised) features, finite, N >= 3 materials
/// @param[in] options   k_min >= 2 and k-means settings
/// @param[in] progress  optional progress / cancellation callback
ClusterSweepResult cluster_sweep(const Eigen::Ref<const RowMatrixXd>& X, const ClusterSweepOptions& options = {},
                                 const ProgressCallback& progress = {});

}  // namespace brdfmix
