#pragma once
// k-means (Lloyd) with greedy k-means++ seeding and restarts, as scikit-learn's KMeans, plus an
// optional Hartigan-Wong refinement of each restart (KMeansOptions::refine).
//
// Every centre Lloyd's algorithm visits is the mean of a subset of the N materials, so all the
// distances it needs follow from the N x N matrix of squared pairwise distances d2:
//   ||x_i - mean(S)||^2 = (1/|S|) sum_{l in S} d2(i,l) - (1/(2|S|^2)) sum_{l,m in S} d2(l,m).
// With N = 100 materials and D up to 786,432 features (512 x 512 x 3 slices) this makes one Lloyd
// iteration O(N^2) instead of O(N k D): the D-dimensional work is the one Gram product behind d2.
#include <Eigen/Core>
#include <cstdint>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

struct KMeansOptions {
  int n_init = 10;                 ///< restarts (>= 1); the run with the lowest inertia is kept
  int max_iter = 300;              ///< Lloyd iterations per restart (>= 1)
  double tol = 1e-6;               ///< stop when the summed squared centre shift <= tol * mean feature variance
  std::uint64_t random_state = 0;  ///< seed: the same seed gives the same result
  /// After Lloyd converges, apply Hartigan-Wong single-material moves until none lowers the
  /// inertia. The result is still a Lloyd fixed point, never worse, and usually better.
  bool refine = true;
};

/// Labels and inertia of a k-means run, without the D-dimensional centres.
struct KMeansPartition {
  Eigen::VectorXi labels;  ///< #N cluster of each material, in [0, k)
  double inertia = 0;      ///< sum of squared distances of the materials to their cluster mean
  int n_iter = 0;          ///< Lloyd iterations of the kept restart (refinement passes not counted)
};

struct KMeansResult {
  Eigen::VectorXi labels;       ///< #N cluster of each material, in [0, k)
  RowMatrixXd cluster_centers;  ///< #k by #D cluster means
  double inertia = 0;           ///< sum over materials of ||x_i - c_label(i)||^2 (computed in feature space)
  int n_iter = 0;               ///< Lloyd iterations of the kept restart
};

/// k-means on the features.
/// @param[in] X           #N by #D features (finite), N >= 3 materials
/// @param[in] n_clusters  k, 1 <= k <= N
/// @param[in] options     restarts, iterations, tolerance, seed
KMeansResult kmeans(const Eigen::Ref<const RowMatrixXd>& X, int n_clusters, const KMeansOptions& options = {});

/// k-means given only the squared pairwise distances (see the file comment); kmeans() calls this.
/// Restart r is seeded with a generator derived from (random_state, r), so restarts are
/// independent and the result does not depend on how they are scheduled.
/// @param[in] D2          #N by #N squared Euclidean distances between the materials
/// @param[in] n_features  D, the feature dimension (scales tol into a mean feature variance)
/// @param[in] n_clusters  k, 1 <= k <= N
/// @param[in] options     restarts, iterations, tolerance, seed
/// @param[in] parallel    run restarts on several threads (false when the caller parallelises)
KMeansPartition kmeans_from_squared_distances(const Eigen::MatrixXd& D2, Eigen::Index n_features, int n_clusters,
                                              const KMeansOptions& options = {}, bool parallel = true);

}  // namespace brdfmix
