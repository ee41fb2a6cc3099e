#include "brdfmix/reduce/classical_mds.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"

namespace brdfmix {

void check_components(int n_points, int n_components) {
  if (n_components < 1 || n_components >= n_points)
    throw InvalidArgument("n_components = " + std::to_string(n_components) + " is out of range: with " +
                          std::to_string(n_points) + " points it must be in [1, " + std::to_string(n_points - 1) + "]");
}

SymmetricEigen symmetric_eigen_descending(const Eigen::MatrixXd& B) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(B);
  if (es.info() != Eigen::Success) throw GeometryError("the symmetric eigen-decomposition did not converge");
  SymmetricEigen e;
  e.values = es.eigenvalues().reverse();
  e.vectors = es.eigenvectors().rowwise().reverse();
  return e;
}

void orient_columns(Eigen::MatrixXd* Y) {
  for (Eigen::Index c = 0; c < Y->cols(); ++c) {
    Eigen::Index arg = 0;
    double best = -1.0;
    for (Eigen::Index r = 0; r < Y->rows(); ++r)
      if (std::abs((*Y)(r, c)) > best) {
        best = std::abs((*Y)(r, c));
        arg = r;
      }
    if ((*Y)(arg, c) < 0) Y->col(c) *= -1.0;
  }
}

Eigen::MatrixXd embedding_from_eigen(const SymmetricEigen& eig, int n_components) {
  Eigen::MatrixXd Y = eig.vectors.leftCols(n_components);
  for (int c = 0; c < n_components; ++c) Y.col(c) *= std::sqrt(std::max(0.0, eig.values(c)));
  orient_columns(&Y);
  return Y;
}

Eigen::MatrixXd double_center(const Eigen::MatrixXd& D2) {
  const Eigen::VectorXd row_mean = D2.rowwise().mean();
  const Eigen::RowVectorXd col_mean = D2.colwise().mean();
  const double mean = row_mean.mean();
  Eigen::MatrixXd B = D2;
  B.colwise() -= row_mean;
  B.rowwise() -= col_mean;
  B.array() += mean;
  B *= -0.5;
  return 0.5 * (B + B.transpose());  // exactly symmetric for the eigensolver
}

Eigen::MatrixXd classical_mds(const Eigen::MatrixXd& D, int n_components) {
  if (D.rows() != D.cols())
    throw InvalidArgument("classical_mds needs a square distance matrix, got " + std::to_string(D.rows()) + " x " +
                          std::to_string(D.cols()));
  const int n = static_cast<int>(D.rows());
  if (n < 3) throw InvalidArgument("classical_mds needs at least 3 points, got " + std::to_string(n));
  check_components(n, n_components);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double d = D(i, j);
      if (!std::isfinite(d) || d < 0)
        throw InvalidArgument("distance (" + std::to_string(i) + ", " + std::to_string(j) + ") = " + std::to_string(d) +
                              " is not a finite non-negative number");
      if (i == j && d != 0)
        throw InvalidArgument("distance (" + std::to_string(i) + ", " + std::to_string(i) + ") must be 0");
      if (std::abs(d - D(j, i)) > 1e-9 * std::max(1.0, std::abs(d)))
        throw InvalidArgument("the distance matrix is not symmetric at (" + std::to_string(i) + ", " +
                              std::to_string(j) + ")");
    }
  return embedding_from_eigen(symmetric_eigen_descending(double_center(D.cwiseAbs2())), n_components);
}

}  // namespace brdfmix
