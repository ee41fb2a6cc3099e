#pragma once
// Principal component analysis scores. The data has few points and many features (100 x 786,432
// is typical), so the decomposition is of the N x N Gram matrix of the centred data, never of the
// D x D covariance: scores = U S from the SVD Xc = U S V^T.
#include <Eigen/Dense>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

/// PCA scores: the centred data projected on its top principal directions, oriented by the
/// brdfmix sign convention (orient_columns).
/// @param[in] X  #N by #D data (N >= 3, finite)
/// @param[in] n_components  h, 1 <= h < N
/// @param[out] explained_variance  #h variances of the scores (eigenvalue / (N - 1)), as
///   sklearn's explained_variance_ (may be null)
/// @return #N by #h scores
Eigen::MatrixXd pca(const Eigen::Ref<const RowMatrixXd>& X, int n_components,
                    Eigen::VectorXd* explained_variance = nullptr);

}  // namespace brdfmix
