#pragma once
// Shared helpers of the clustering tests (not a test file itself: no _test suffix).
#include <Eigen/Core>
#include <random>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix_test {

/// n_per points around each of `centres` (#C by #D), Gaussian noise of the given sigma.
inline brdfmix::RowMatrixXd blobs(const brdfmix::RowMatrixXd& centres, int n_per, double sigma, unsigned seed,
                                  Eigen::VectorXi* truth = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  const Eigen::Index c = centres.rows(), d = centres.cols();
  brdfmix::RowMatrixXd X(c * n_per, d);
  if (truth) truth->resize(c * n_per);
  for (Eigen::Index j = 0; j < c; ++j)
    for (int p = 0; p < n_per; ++p) {
      const Eigen::Index i = j * n_per + p;
      for (Eigen::Index f = 0; f < d; ++f) X(i, f) = centres(j, f) + g(rng);
      if (truth) (*truth)(i) = static_cast<int>(j);
    }
  return X;
}

/// Uniform random matrix in [lo, hi).
inline brdfmix::RowMatrixXd uniform(Eigen::Index n, Eigen::Index d, double lo, double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  brdfmix::RowMatrixXd X(n, d);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index f = 0; f < d; ++f) X(i, f) = u(rng);
  return X;
}

/// Direct O(N^2 D) Euclidean distances (the oracle for the Gram trick).
inline Eigen::MatrixXd direct_distances(const brdfmix::RowMatrixXd& X) {
  Eigen::MatrixXd D(X.rows(), X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index j = 0; j < X.rows(); ++j) D(i, j) = (X.row(i) - X.row(j)).norm();
  return D;
}

/// True when labels a and b define the same partition (equal up to renaming the clusters).
inline bool same_partition(const Eigen::VectorXi& a, const Eigen::VectorXi& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    for (Eigen::Index j = 0; j < a.size(); ++j)
      if ((a(i) == a(j)) != (b(i) == b(j))) return false;
  return true;
}

}  // namespace brdfmix_test
