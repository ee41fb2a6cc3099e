#include "brdfmix/reduce/reduction_error.h"

#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/reduce/knn_graph.h"

namespace brdfmix {

double relative_inf_norm_error(const Eigen::MatrixXd& G, const Eigen::MatrixXd& Gt) {
  const double denom = G.cwiseAbs().rowwise().sum().maxCoeff();
  if (!(denom > 0))
    throw GeometryError("the reference distances are all zero (every point coincides); the error is undefined");
  return (G - Gt).cwiseAbs().rowwise().sum().maxCoeff() / denom;
}

double reduction_error(const Eigen::Ref<const RowMatrixXd>& X, const Eigen::Ref<const RowMatrixXd>& Y,
                       int n_neighbors) {
  check_data(X, 3, "X");
  check_data(Y, 3, "Y");
  if (X.rows() != Y.rows())
    throw InvalidArgument("X has " + std::to_string(X.rows()) + " points but Y has " + std::to_string(Y.rows()) +
                          "; they must be the same points");
  Eigen::MatrixXd G, Gt;
  const KnnGraph gx = knn_graph(X, n_neighbors), gy = knn_graph(Y, n_neighbors);
  if (!try_all_pairs_shortest_paths(gx, &G))
    throw GeometryError("original space: " + disconnected_message(gx, connected_components(gx)));
  if (!try_all_pairs_shortest_paths(gy, &Gt))
    throw GeometryError("reduced space: " + disconnected_message(gy, connected_components(gy)));
  return relative_inf_norm_error(G, Gt);
}

}  // namespace brdfmix
