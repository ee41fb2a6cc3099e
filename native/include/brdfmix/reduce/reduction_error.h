#pragma once
// The distance-preservation error of a reduction (docs/PIPELINE.md §3):
// error = ||G - G~||_inf / ||G||_inf (max absolute row sum), G and G~ the all-pairs shortest-path
// distances of the symmetric kNN graph (k neighbours, Euclidean edges) in the original and the
// reduced space.
#include <Eigen/Dense>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

/// ||G - Gt||_inf / ||G||_inf with ||A||_inf the maximum absolute row sum.
/// @param[in] G  #N by #N reference distances (not all zero)
/// @param[in] Gt  #N by #N approximation
double relative_inf_norm_error(const Eigen::MatrixXd& G, const Eigen::MatrixXd& Gt);

/// The reduction error of embedding Y of data X. Throws GeometryError (naming the space, k and
/// the number of components) when either kNN graph is disconnected.
/// @param[in] X  #N by #D original data (N >= 3, finite)
/// @param[in] Y  #N by #h reduced coordinates
/// @param[in] n_neighbors  k, 1 <= k < N
double reduction_error(const Eigen::Ref<const RowMatrixXd>& X, const Eigen::Ref<const RowMatrixXd>& Y, int n_neighbors);

}  // namespace brdfmix
