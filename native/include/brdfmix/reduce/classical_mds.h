#pragma once
// Classical (Torgerson) multidimensional scaling: double-centre -D^2/2 and take the top
// eigenvectors scaled by sqrt(eigenvalue). Also the shared eigen-embedding helpers used by PCA and
// Isomap, and the sign convention of every brdfmix embedding.
#include <Eigen/Dense>

namespace brdfmix {

/// Eigen-decomposition of a symmetric matrix with eigenvalues in descending order.
struct SymmetricEigen {
  Eigen::VectorXd values;   ///< #N eigenvalues, largest first
  Eigen::MatrixXd vectors;  ///< #N by #N unit eigenvectors, column i for values(i)
};

/// Symmetric eigen-decomposition, eigenvalues descending.
/// @param[in] B  #N by #N symmetric matrix
SymmetricEigen symmetric_eigen_descending(const Eigen::MatrixXd& B);

/// The sign convention: flips each column so that its largest-magnitude entry (the first one on
/// exact ties) is positive. Makes embeddings deterministic across eigensolvers.
/// @param[in,out] Y  #N by #h embedding
void orient_columns(Eigen::MatrixXd* Y);

/// Embedding from the top eigenpairs of a centred kernel: column i = vectors(:, i) * sqrt(values(i)),
/// with negative eigenvalues (non-Euclidean input) clamped to 0, then oriented.
/// @param[in] eig  decomposition (symmetric_eigen_descending) of an #N by #N kernel
/// @param[in] n_components  h, 1 <= h <= N
/// @return #N by #h
Eigen::MatrixXd embedding_from_eigen(const SymmetricEigen& eig, int n_components);

/// Double centring: B = -J D2 J / 2 with J = I - 11^T / N.
/// @param[in] D2  #N by #N squared distances
Eigen::MatrixXd double_center(const Eigen::MatrixXd& D2);

/// Classical MDS of precomputed distances.
/// @param[in] D  #N by #N symmetric non-negative distances with zero diagonal (N >= 3)
/// @param[in] n_components  h, 1 <= h < N
/// @return #N by #h configuration (for Euclidean distances: the PCA scores, up to sign)
Eigen::MatrixXd classical_mds(const Eigen::MatrixXd& D, int n_components);

/// Throws InvalidArgument unless 1 <= n_components < n_points.
void check_components(int n_points, int n_components);

}  // namespace brdfmix
