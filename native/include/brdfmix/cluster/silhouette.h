#pragma once
// Silhouette (Rousseeuw 1987) exactly as scikit-learn's silhouette_samples / silhouette_score
// define it: for sample i in cluster C, a = mean distance to the other members of C, b = smallest
// mean distance to the members of another cluster, s = (b - a) / max(a, b); s = 0 when C has one
// member, and s = 0 when a = b = 0.
#include <Eigen/Core>
#include <vector>

namespace brdfmix {

/// Per-sample silhouette.
/// @param[in] D       #N by #N distances (square, finite, non-negative, symmetric)
/// @param[in] labels  #N cluster labels (any integers); the number k of distinct labels must
///                    satisfy 2 <= k <= N - 1 (InvalidArgument otherwise)
/// @return #N silhouette values in [-1, 1]
Eigen::VectorXd silhouette_samples(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels);

/// Mean of silhouette_samples.
double silhouette_score(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels);

/// The mean silhouette over the given rows only (each row's a and b still use every material):
/// the sampled score of large sweeps (cluster_sweep.h). Equals silhouette_score when rows = 0..N-1.
double silhouette_score_of_rows(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels,
                                const std::vector<Eigen::Index>& rows);

}  // namespace brdfmix
