#pragma once
// Pairwise Euclidean distances between the rows of a feature matrix (materials x features), computed
// once per clustering run and shared by k-means, k-medoids and the silhouette. Uses the Gram trick
// ||xi||^2 - 2 xi.xj + ||xj||^2 on column-centred data (distances are translation invariant, and
// centring keeps the cancellation in the trick small), in fixed column blocks summed in a fixed
// order so the result does not depend on the thread count.
#include <Eigen/Core>

namespace brdfmix {

/// Row-major dense matrix: the layout of a C-contiguous numpy array (one material per row).
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Throws InvalidArgument naming the first non-finite entry (row = material, column = feature).
/// @param[in] X     #N by #D features
/// @param[in] what  name of the matrix used in the message (e.g. "features")
void check_finite_features(const Eigen::Ref<const RowMatrixXd>& X, const char* what = "features");

/// Squared Euclidean distances between rows (parallel, deterministic); diagonal exactly 0,
/// negatives from rounding clamped to 0.
/// @param[in] X  #N by #D features (finite; InvalidArgument otherwise)
/// @return #N by #N symmetric matrix of ||x_i - x_j||^2
Eigen::MatrixXd pairwise_squared_distances(const Eigen::Ref<const RowMatrixXd>& X);

/// Euclidean distances between rows: the element-wise square root of pairwise_squared_distances.
/// @param[in] X  #N by #D features
/// @return #N by #N symmetric matrix of ||x_i - x_j||
Eigen::MatrixXd pairwise_distances(const Eigen::Ref<const RowMatrixXd>& X);

/// Checks a caller-supplied distance matrix: square, finite, non-negative, zero diagonal,
/// symmetric (to 1e-9 of its largest entry). Throws InvalidArgument naming the offending entry.
/// @param[in] D     #N by #N distances
/// @param[in] what  name used in the message
void check_distance_matrix(const Eigen::Ref<const Eigen::MatrixXd>& D, const char* what = "distance matrix");

}  // namespace brdfmix
