#include "brdfmix/reduce/lle.h"

#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/reduce/classical_mds.h"
#include "brdfmix/reduce/knn_graph.h"

namespace brdfmix {

std::vector<Eigen::MatrixXd> local_grams(const Eigen::MatrixXd& K, const Eigen::MatrixXi& order, int n_neighbors) {
  const Eigen::Index n = K.rows();
  std::vector<Eigen::MatrixXd> grams(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::MatrixXd& C = grams[static_cast<std::size_t>(i)];
    C.resize(n_neighbors, n_neighbors);
    for (int a = 0; a < n_neighbors; ++a)
      for (int b = 0; b <= a; ++b) {
        const int p = order(i, a), q = order(i, b);
        C(a, b) = C(b, a) = K(p, q) - K(p, i) - K(i, q) + K(i, i);
      }
  }
  return grams;
}

Eigen::MatrixXd lle_matrix(const std::vector<Eigen::MatrixXd>& grams, const Eigen::MatrixXi& order, int n_neighbors,
                           double reg) {
  const int n = static_cast<int>(order.rows());
  // I - W, row i: 1 at i, -w_ij at its neighbours.
  Eigen::MatrixXd IW = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(n_neighbors);
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd C = grams[static_cast<std::size_t>(i)].topLeftCorner(n_neighbors, n_neighbors);
    const double trace = C.trace();
    C.diagonal().array() += trace > 0 ? reg * trace : reg;
    Eigen::VectorXd w = C.ldlt().solve(ones);
    w /= w.sum();
    if (!w.allFinite())
      throw GeometryError("LLE weights of point " + std::to_string(i) +
                          " are not finite (singular local Gram matrix); "
                          "increase reg");
    for (int r = 0; r < n_neighbors; ++r) IW(i, order(i, r)) -= w(r);
  }
  Eigen::MatrixXd M = IW.transpose() * IW;
  return 0.5 * (M + M.transpose());
}

LleResult lle(const Eigen::Ref<const RowMatrixXd>& X, int n_components, int n_neighbors, double reg) {
  check_data(X);
  const int n = static_cast<int>(X.rows());
  check_components(n, n_components);
  if (n_neighbors < 1 || n_neighbors >= n)
    throw InvalidArgument("n_neighbors = " + std::to_string(n_neighbors) + " is out of range: with " +
                          std::to_string(n) + " points it must be in [1, " + std::to_string(n - 1) + "]");
  if (!(reg > 0) || !std::isfinite(reg))
    throw InvalidArgument("reg = " + std::to_string(reg) + " must be a positive number");
  const Eigen::MatrixXd K = centered_gram(X);
  const Eigen::MatrixXi order = neighbor_order(squared_distances_from_gram(K), n_neighbors);
  const Eigen::MatrixXd M = lle_matrix(local_grams(K, order, n_neighbors), order, n_neighbors, reg);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
  if (es.info() != Eigen::Success) throw GeometryError("the LLE eigen-decomposition did not converge");
  LleResult r;
  // Eigenvalues ascending; index 0 is the constant vector (eigenvalue 0), skipped.
  r.embedding = es.eigenvectors().middleCols(1, n_components);
  r.reconstruction_error = es.eigenvalues().segment(1, n_components).sum();
  orient_columns(&r.embedding);
  return r;
}

}  // namespace brdfmix
