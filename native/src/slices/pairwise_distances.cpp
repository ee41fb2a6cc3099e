#include "brdfmix/slices/pairwise_distances.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {

void check_data(const Eigen::Ref<const RowMatrixXd>& X, int min_points, const char* what) {
  if (X.rows() < min_points)
    throw InvalidArgument(std::string(what) + " has " + std::to_string(X.rows()) + " points (rows); at least " +
                          std::to_string(min_points) + " are needed");
  if (X.cols() < 1) throw InvalidArgument(std::string(what) + " has no features (0 columns)");
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index j = 0; j < X.cols(); ++j)
      if (!std::isfinite(X(i, j)))
        throw InvalidArgument(std::string(what) + " has a non-finite value (NaN or inf) at row " + std::to_string(i) +
                              ", column " + std::to_string(j) + "; clean or drop that point first");
}

namespace {
// Column block width for the Gram accumulation: fixed (not derived from the thread count) so
// that the summation order, and thus the result, is the same on every machine.
constexpr Eigen::Index kBlock = 2048;
}  // namespace

Eigen::VectorXd column_means(const Eigen::Ref<const RowMatrixXd>& X) { return X.colwise().mean().transpose(); }

Eigen::MatrixXd centered_gram(const Eigen::Ref<const RowMatrixXd>& X) {
  const Eigen::Index n = X.rows(), d = X.cols();
  const Eigen::Index blocks = (d + kBlock - 1) / kBlock;
  std::vector<Eigen::MatrixXd> partial(static_cast<std::size_t>(blocks));
  parallel_for(
      static_cast<std::size_t>(blocks),
      [&](std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
          const Eigen::Index c0 = static_cast<Eigen::Index>(b) * kBlock, w = std::min(kBlock, d - c0);
          RowMatrixXd Xc = X.middleCols(c0, w);
          Xc.rowwise() -= Xc.colwise().mean();
          Eigen::MatrixXd Kb = Eigen::MatrixXd::Zero(n, n);
          Kb.selfadjointView<Eigen::Lower>().rankUpdate(Xc);
          partial[b] = Kb;
        }
      },
      1);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  for (const auto& Kb : partial) K += Kb;
  K = K.selfadjointView<Eigen::Lower>();
  return K;
}

Eigen::MatrixXd squared_distances_from_gram(const Eigen::MatrixXd& K) {
  const Eigen::Index n = K.rows();
  Eigen::MatrixXd D2(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    D2(j, j) = 0.0;
    for (Eigen::Index i = j + 1; i < n; ++i) D2(i, j) = D2(j, i) = std::max(0.0, K(i, i) + K(j, j) - 2.0 * K(i, j));
  }
  return D2;
}

void check_finite_features(const Eigen::Ref<const RowMatrixXd>& X, const char* what) {
  if (X.allFinite()) return;
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index f = 0; f < X.cols(); ++f)
      if (!std::isfinite(X(i, f)))
        throw InvalidArgument(std::string(what) + " contain a non-finite value (" + std::to_string(X(i, f)) +
                              ") at material " + std::to_string(i) + ", feature " + std::to_string(f) +
                              "; remove NaN/inf values (e.g. invalid pixels) before clustering");
}

Eigen::MatrixXd pairwise_squared_distances(const Eigen::Ref<const RowMatrixXd>& X) {
  check_finite_features(X);
  return squared_distances_from_gram(centered_gram(X));
}

void check_distance_matrix(const Eigen::Ref<const Eigen::MatrixXd>& D, const char* what) {
  const std::string name(what);
  if (D.rows() != D.cols())
    throw InvalidArgument(name + " must be square (N by N), got " + std::to_string(D.rows()) + " by " +
                          std::to_string(D.cols()));
  const Eigen::Index n = D.rows();
  double largest = 0;
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i) {
      const double v = D(i, j);
      if (!std::isfinite(v) || v < 0)
        throw InvalidArgument(name + " entry (" + std::to_string(i) + ", " + std::to_string(j) +
                              ") = " + std::to_string(v) + "; distances must be finite and non-negative");
      largest = std::max(largest, v);
    }
  const double tol = 1e-9 * largest;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (D(j, j) > tol)
      throw InvalidArgument(name + " diagonal entry " + std::to_string(j) + " = " + std::to_string(D(j, j)) +
                            "; the distance of a material to itself must be 0");
    for (Eigen::Index i = j + 1; i < n; ++i)
      if (std::abs(D(i, j) - D(j, i)) > tol)
        throw InvalidArgument(name + " is not symmetric: entry (" + std::to_string(i) + ", " + std::to_string(j) +
                              ") = " + std::to_string(D(i, j)) + " but (" + std::to_string(j) + ", " +
                              std::to_string(i) + ") = " + std::to_string(D(j, i)));
  }
}

Eigen::MatrixXd pairwise_distances(const Eigen::Ref<const RowMatrixXd>& X) {
  check_data(X, 1);
  return squared_distances_from_gram(centered_gram(X)).cwiseSqrt();
}

}  // namespace brdfmix
