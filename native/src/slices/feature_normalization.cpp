#include "brdfmix/slices/feature_normalization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {

FeatureNormalization feature_normalization_from_string(const std::string& name) {
  if (name == "zscore") return FeatureNormalization::kZScore;
  if (name == "log_relative") return FeatureNormalization::kLogRelative;
  if (name == "none") return FeatureNormalization::kNone;
  throw InvalidArgument("unknown feature normalization '" + name + "'; use 'zscore', 'log_relative' or 'none'");
}

namespace {
void check_nonempty(const Eigen::Ref<const RowMatrixXd>& X) {
  if (X.rows() < 1 || X.cols() < 1)
    throw InvalidArgument("features must be a non-empty #materials by #features matrix, got " +
                          std::to_string(X.rows()) + " by " + std::to_string(X.cols()));
}
}  // namespace

RowMatrixXd zscore_features(const Eigen::Ref<const RowMatrixXd>& X) {
  RowMatrixXd Y = X;
  zscore_features_in_place(Y);
  return Y;
}

void zscore_features_in_place(Eigen::Ref<RowMatrixXd> X) {
  check_nonempty(X);
  check_finite_features(X);
  const Eigen::Index n = X.rows(), d = X.cols();
  auto& Y = X;  // each column block is read completely (mean, variance) before it is overwritten
  const double eps = std::numeric_limits<double>::epsilon();
  // Column blocks, rows streamed inside a block: contiguous access on row-major data.
  parallel_for(
      static_cast<std::size_t>(d),
      [&](std::size_t f0, std::size_t f1) {
        const Eigen::Index c0 = static_cast<Eigen::Index>(f0), c = static_cast<Eigen::Index>(f1 - f0);
        Eigen::ArrayXd mean = Eigen::ArrayXd::Zero(c), var = Eigen::ArrayXd::Zero(c);
        for (Eigen::Index i = 0; i < n; ++i) mean += X.row(i).segment(c0, c).transpose().array();
        mean /= static_cast<double>(n);
        // Two passes (mean, then squared deviations) for accuracy; population variance (ddof = 0).
        for (Eigen::Index i = 0; i < n; ++i) var += (X.row(i).segment(c0, c).transpose().array() - mean).square();
        var /= static_cast<double>(n);
        Eigen::ArrayXd scale(c);
        for (Eigen::Index f = 0; f < c; ++f) {
          const double sd = std::sqrt(var(f));
          // zero spread: no information, and dividing would amplify rounding noise -> output 0
          scale(f) = (sd == 0.0 || sd <= static_cast<double>(n) * eps * std::abs(mean(f))) ? 0.0 : 1.0 / sd;
        }
        for (Eigen::Index i = 0; i < n; ++i)
          Y.row(i).segment(c0, c) = ((X.row(i).segment(c0, c).transpose().array() - mean) * scale).transpose();
      },
      4096);
}

RowMatrixXd log_relative_features(const Eigen::Ref<const RowMatrixXd>& X, double eps) {
  check_nonempty(X);
  check_finite_features(X);
  if (!(eps > 0) || !std::isfinite(eps))
    throw InvalidArgument("log_relative eps must be finite and > 0, got " + std::to_string(eps));
  const Eigen::Index n = X.rows(), d = X.cols();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index f = 0; f < d; ++f)
      if (!(X(i, f) + eps > 0))
        throw InvalidArgument("log_relative needs every feature > -eps = " + std::to_string(-eps) + "; material " +
                              std::to_string(i) + ", feature " + std::to_string(f) + " is " + std::to_string(X(i, f)));
  RowMatrixXd Y(n, d);
  parallel_for(
      static_cast<std::size_t>(d),
      [&](std::size_t f0, std::size_t f1) {
        std::vector<double> v(static_cast<std::size_t>(n));
        for (std::size_t f = f0; f < f1; ++f) {
          const auto col = X.col(static_cast<Eigen::Index>(f));
          for (Eigen::Index i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = col(i);
          const std::size_t mid = static_cast<std::size_t>(n) / 2;
          std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
          double median = v[mid];
          if (n % 2 == 0)
            median = 0.5 * (median + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
          const double ref = std::log(median + eps);
          auto out = Y.col(static_cast<Eigen::Index>(f));
          for (Eigen::Index i = 0; i < n; ++i) out(i) = std::log(col(i) + eps) - ref;
        }
      },
      256);
  return Y;
}

RowMatrixXd normalize_features(const Eigen::Ref<const RowMatrixXd>& X, FeatureNormalization method, double eps) {
  switch (method) {
    case FeatureNormalization::kZScore:
      return zscore_features(X);
    case FeatureNormalization::kLogRelative:
      return log_relative_features(X, eps);
    case FeatureNormalization::kNone:
      break;
  }
  check_nonempty(X);
  check_finite_features(X);
  return RowMatrixXd(X);
}

}  // namespace brdfmix
