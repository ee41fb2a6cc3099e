#pragma once
// Isomap (Tenenbaum et al. 2000): geodesic distances on the symmetric kNN graph (Dijkstra), then
// classical MDS. Matches scikit-learn's Isomap(path_method='D'), except that a disconnected graph
// is an error here instead of being silently completed.
#include <Eigen/Dense>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

/// Isomap embedding.
/// @param[in] X  #N by #D data (N >= 3, finite)
/// @param[in] n_components  h, 1 <= h < N
/// @param[in] n_neighbors  k, 1 <= k < N; the graph must be connected (else GeometryError)
/// @return #N by #h embedding
Eigen::MatrixXd isomap(const Eigen::Ref<const RowMatrixXd>& X, int n_components, int n_neighbors);

}  // namespace brdfmix
