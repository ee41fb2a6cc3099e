#pragma once
// k-medoids by PAM (Kaufman and Rousseeuw 1990): greedy BUILD, then SWAP - repeatedly apply the
// single (medoid, non-medoid) exchange that lowers the total distance most, until none does.
// The cost of all k exchanges for one candidate is evaluated in O(N) from each point's nearest
// and second-nearest medoid (Schubert and Rousseeuw 2019, FastPAM1); the swap chosen is exactly
// the one classic PAM chooses. Deterministic: ties go to the lowest index.
#include <Eigen/Core>
#include <vector>

namespace brdfmix {

struct KMedoidsResult {
  Eigen::VectorXi medoid_indices;  ///< #k material indices of the medoids, ascending
  Eigen::VectorXi labels;          ///< #N index into medoid_indices of each material's nearest medoid
  double total_cost = 0;           ///< sum over materials of the distance to their medoid
  int n_iter = 0;                  ///< SWAP steps applied
};

/// PAM on a precomputed distance matrix (Euclidean distances in the pipeline).
/// @param[in] D           #N by #N distances (square, finite, non-negative, symmetric, zero diagonal)
/// @param[in] n_clusters  k, 1 <= k <= N
/// @param[in] max_iter    limit on SWAP steps (>= 0); PAM normally stops well before
KMedoidsResult kmedoids(const Eigen::MatrixXd& D, int n_clusters, int max_iter = 10000);

/// The greedy BUILD medoids in the order they are picked. BUILD for k is the first k of BUILD for
/// any larger k, so a sweep over k builds once (for its largest k) and starts each PAM from a prefix.
/// @return #n_clusters material indices
std::vector<Eigen::Index> kmedoids_build(const Eigen::MatrixXd& D, int n_clusters);

/// PAM's SWAP from the first n_clusters medoids of a BUILD order (kmedoids_build of the same D, for
/// at least n_clusters): the same result as kmedoids(D, n_clusters, max_iter), bit for bit. D is not
/// re-validated (kmedoids_build did).
KMedoidsResult kmedoids_from_build(const Eigen::MatrixXd& D, const std::vector<Eigen::Index>& build, int n_clusters,
                                   int max_iter = 10000);

}  // namespace brdfmix
