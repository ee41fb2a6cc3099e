#pragma once
// Centred Gram matrix and pairwise Euclidean distances of a data set with few points and many
// features (N = 100 materials, D up to 786,432 slice values). Every reduction method needs only
// these N x N matrices, so the D-sized data is read once.
#include <Eigen/Dense>

namespace brdfmix {

/// Row-major dense matrix: one data point per row, as numpy passes it without a copy.
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Throws InvalidArgument unless X has at least `min_points` rows, at least one column and only
/// finite values. `what` names the argument in the message.
/// @param[in] X  #N by #D data, one point per row
void check_data(const Eigen::Ref<const RowMatrixXd>& X, int min_points = 3, const char* what = "X");

/// Column means of X.
/// @param[in] X  #N by #D data
/// @return #D column means
Eigen::VectorXd column_means(const Eigen::Ref<const RowMatrixXd>& X);

/// Gram matrix of the column-centred data, Kc = (X - mean)(X - mean)^T. Accumulated over fixed
/// column blocks in parallel and summed in block order, so the result does not depend on the
/// number of threads.
/// @param[in] X  #N by #D data
/// @return #N by #N symmetric positive semi-definite matrix
Eigen::MatrixXd centered_gram(const Eigen::Ref<const RowMatrixXd>& X);

/// Squared Euclidean distances from a Gram matrix: D2(i,j) = K(i,i) + K(j,j) - 2 K(i,j), clamped
/// at 0 (rounding), exact zeros on the diagonal, symmetric.
/// @param[in] K  #N by #N Gram matrix (centred or not; distances do not depend on it)
/// @return #N by #N squared distances
Eigen::MatrixXd squared_distances_from_gram(const Eigen::MatrixXd& K);

/// Throws InvalidArgument naming the first non-finite entry (row = material, column = feature).
/// @param[in] X     #N by #D features
/// @param[in] what  name of the matrix used in the message (e.g. "features")
void check_finite_features(const Eigen::Ref<const RowMatrixXd>& X, const char* what = "features");

/// Squared Euclidean distances between rows (via the centred Gram matrix; parallel, deterministic);
/// diagonal exactly 0. Non-finite input => InvalidArgument from check_finite_features.
/// @param[in] X  #N by #D features
/// @return #N by #N symmetric matrix of ||x_i - x_j||^2
Eigen::MatrixXd pairwise_squared_distances(const Eigen::Ref<const RowMatrixXd>& X);

/// Checks a caller-supplied distance matrix: square, finite, non-negative, zero diagonal,
/// symmetric (to 1e-9 of its largest entry). Throws InvalidArgument naming the offending entry.
/// @param[in] D     #N by #N distances
/// @param[in] what  name used in the message
void check_distance_matrix(const Eigen::Ref<const Eigen::MatrixXd>& D, const char* what = "distance matrix");

/// Pairwise Euclidean distances of the rows of X (via the centred Gram matrix).
/// @param[in] X  #N by #D data
/// @return #N by #N distances
Eigen::MatrixXd pairwise_distances(const Eigen::Ref<const RowMatrixXd>& X);

}  // namespace brdfmix
