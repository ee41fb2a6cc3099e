#pragma once
// Non-negative least squares, Lawson & Hanson (1974) active-set method, for the small problems of
// the lobe fit (a handful of unknowns, many rows): it works on the normal equations so the caller
// can accumulate A^T W A and A^T W b in one pass over the samples.
#include <Eigen/Core>

namespace brdfmix {

/// argmin_x ||A x - b||^2 subject to x >= 0, given the Gram matrix G = A^T A and r = A^T b.
/// @param[in] G  #n by #n symmetric positive semi-definite
/// @param[in] r  #n
/// @return  #n non-negative solution (x_j = 0 for columns that never help)
/// Throws InvalidArgument if the sizes disagree or a value is not finite.
Eigen::VectorXd nnls_normal(const Eigen::MatrixXd& G, const Eigen::VectorXd& r);

/// The same from the design matrix.
/// @param[in] A  #m by #n
/// @param[in] b  #m
Eigen::VectorXd nnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

}  // namespace brdfmix
