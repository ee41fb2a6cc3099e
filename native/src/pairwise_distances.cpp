#include "brdfmix/pairwise_distances.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brdfmix/error.h"
#include "brdfmix/parallel.h"

namespace brdfmix {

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
  const Eigen::Index n = X.rows(), d = X.cols();
  // Fixed decomposition: columns in blocks of kBlock, blocks grouped into at most kGroups partial
  // Gram matrices summed in group order, so the bits do not depend on the thread count.
  constexpr Eigen::Index kBlock = 4096;
  constexpr Eigen::Index kGroups = 16;
  const Eigen::Index blocks = std::max<Eigen::Index>(1, (d + kBlock - 1) / kBlock);
  const Eigen::Index groups = std::min(kGroups, blocks);
  std::vector<Eigen::MatrixXd> partial(static_cast<std::size_t>(groups));
  parallel_for(
      static_cast<std::size_t>(groups),
      [&](std::size_t g0, std::size_t g1) {
        Eigen::MatrixXd centred;
        for (std::size_t g = g0; g < g1; ++g) {
          Eigen::MatrixXd& G = partial[g];
          G = Eigen::MatrixXd::Zero(n, n);
          const Eigen::Index b0 = blocks * static_cast<Eigen::Index>(g) / groups;
          const Eigen::Index b1 = blocks * static_cast<Eigen::Index>(g + 1) / groups;
          for (Eigen::Index b = b0; b < b1; ++b) {
            const Eigen::Index c0 = b * kBlock, c = std::min(kBlock, d - c0);
            if (c <= 0) continue;
            // Centring per column: distances are translation invariant, and subtracting the mean
            // keeps ||x||^2 small relative to the distances (less cancellation in the Gram trick).
            centred = X.block(0, c0, n, c);
            centred.rowwise() -= centred.colwise().mean();
            G.selfadjointView<Eigen::Lower>().rankUpdate(centred);
          }
        }
      },
      1);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
  for (const auto& P : partial) G += P;
  Eigen::MatrixXd D2(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    D2(j, j) = 0.0;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double v = std::max(0.0, G(i, i) + G(j, j) - 2.0 * G(i, j));  // lower triangle is filled
      D2(i, j) = v;
      D2(j, i) = v;
    }
  }
  return D2;
}

Eigen::MatrixXd pairwise_distances(const Eigen::Ref<const RowMatrixXd>& X) {
  return pairwise_squared_distances(X).array().sqrt().matrix();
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
        throw InvalidArgument(name + " entry (" + std::to_string(i) + ", " + std::to_string(j) + ") = " +
                              std::to_string(v) + "; distances must be finite and non-negative");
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

}  // namespace brdfmix
