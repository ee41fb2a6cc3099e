#include "brdfmix/reduce/isomap.h"

#include "brdfmix/reduce/classical_mds.h"
#include "brdfmix/reduce/knn_graph.h"

namespace brdfmix {

Eigen::MatrixXd isomap(const Eigen::Ref<const RowMatrixXd>& X, int n_components, int n_neighbors) {
  check_data(X);
  check_components(static_cast<int>(X.rows()), n_components);
  const Eigen::MatrixXd G = all_pairs_shortest_paths(knn_graph(X, n_neighbors));
  return embedding_from_eigen(symmetric_eigen_descending(double_center(G.cwiseAbs2())), n_components);
}

}  // namespace brdfmix
