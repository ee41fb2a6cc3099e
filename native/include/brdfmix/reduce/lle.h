#pragma once
// Standard locally linear embedding (Roweis & Saul 2000), as scikit-learn's
// LocallyLinearEmbedding(method='standard', eigen_solver='dense'): barycentric weights from the
// regularised local Gram matrix (reg * trace), M = (I - W)^T (I - W), bottom eigenvectors of M
// skipping the constant one.
#include <Eigen/Dense>
#include <vector>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

struct LleResult {
  Eigen::MatrixXd embedding;          ///< #N by #h unit-norm eigenvectors of M, oriented
  double reconstruction_error = 0.0;  ///< sum of the h eigenvalues used (sklearn's reconstruction_error_)
};

/// Local Gram matrices C_i = Z_i Z_i^T, Z_i = rows X[order(i, 0..k-1)] - X[i], from the Gram
/// matrix K of X: C_i(a, b) = K(a,b) - K(a,i) - K(i,b) + K(i,i), so the D-sized data is not read
/// again. The matrix for any k' <= k is the leading k' x k' block (neighbours are nearest first).
/// @param[in] K  #N by #N Gram matrix of the data (centred_gram; centring does not change C_i)
/// @param[in] order  #N by #m neighbour order (neighbor_order), m >= k
/// @param[in] n_neighbors  k
/// @return N matrices of k by k
std::vector<Eigen::MatrixXd> local_grams(const Eigen::MatrixXd& K, const Eigen::MatrixXi& order, int n_neighbors);

/// The LLE matrix M = (I - W)^T (I - W) from local Gram matrices (leading k by k blocks used).
/// @param[in] grams  N local Gram matrices of at least k by k
/// @param[in] order  #N by #m neighbour order, m >= k
/// @param[in] n_neighbors  k
/// @param[in] reg  regularisation: reg * trace(C_i) is added to the diagonal (reg if the trace is 0)
/// @return #N by #N symmetric positive semi-definite
Eigen::MatrixXd lle_matrix(const std::vector<Eigen::MatrixXd>& grams, const Eigen::MatrixXi& order, int n_neighbors,
                           double reg);

/// Locally linear embedding.
/// @param[in] X  #N by #D data (N >= 3, finite)
/// @param[in] n_components  h, 1 <= h < N
/// @param[in] n_neighbors  k, 1 <= k < N
/// @param[in] reg  > 0, scikit-learn's default 1e-3
LleResult lle(const Eigen::Ref<const RowMatrixXd>& X, int n_components, int n_neighbors, double reg = 1e-3);

}  // namespace brdfmix
