#include "brdfmix/reduce/pca.h"

#include "brdfmix/reduce/classical_mds.h"

namespace brdfmix {

Eigen::MatrixXd pca(const Eigen::Ref<const RowMatrixXd>& X, int n_components, Eigen::VectorXd* explained_variance) {
  check_data(X);
  check_components(static_cast<int>(X.rows()), n_components);
  // Xc = U S V^T  =>  Xc Xc^T = U S^2 U^T and the scores Xc V = U S.
  const SymmetricEigen eig = symmetric_eigen_descending(centered_gram(X));
  if (explained_variance)
    *explained_variance = eig.values.head(n_components).cwiseMax(0.0) / static_cast<double>(X.rows() - 1);
  return embedding_from_eigen(eig, n_components);
}

}  // namespace brdfmix
