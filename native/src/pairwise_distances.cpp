#include "brdfmix/pairwise_distances.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brdfmix/error.h"
#include "brdfmix/parallel.h"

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

Eigen::MatrixXd pairwise_distances(const Eigen::Ref<const RowMatrixXd>& X) {
  check_data(X, 1);
  return squared_distances_from_gram(centered_gram(X)).cwiseSqrt();
}

}  // namespace brdfmix
