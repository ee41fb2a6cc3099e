#include "brdfmix/cluster/silhouette.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

namespace {
// Silhouette of the given rows (all rows when `rows` is null).
Eigen::VectorXd silhouette_rows(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels,
                                const std::vector<Eigen::Index>* rows) {
  check_distance_matrix(D, "silhouette distance matrix");
  const Eigen::Index n = D.rows();
  if (labels.size() != n)
    throw InvalidArgument("silhouette needs one label per material: " + std::to_string(labels.size()) + " labels for " +
                          std::to_string(n) + " materials");
  // Labels may be any integers: map them to 0..k-1 in sorted order.
  std::vector<int> uniq(labels.data(), labels.data() + n);
  std::sort(uniq.begin(), uniq.end());
  uniq.erase(std::unique(uniq.begin(), uniq.end()), uniq.end());
  const Eigen::Index k = static_cast<Eigen::Index>(uniq.size());
  if (k < 2 || k > n - 1)
    throw InvalidArgument("silhouette is defined for 2 <= number of clusters <= N - 1 = " + std::to_string(n - 1) +
                          " (N = " + std::to_string(n) + " materials), got " + std::to_string(k) + " clusters");
  std::vector<Eigen::Index> c(static_cast<std::size_t>(n));
  std::vector<double> size(static_cast<std::size_t>(k), 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    c[static_cast<std::size_t>(i)] = std::lower_bound(uniq.begin(), uniq.end(), labels(i)) - uniq.begin();
    size[static_cast<std::size_t>(c[static_cast<std::size_t>(i)])] += 1;
  }
  const Eigen::Index m_rows = rows ? static_cast<Eigen::Index>(rows->size()) : n;
  Eigen::VectorXd s(m_rows);
  std::vector<double> sum(static_cast<std::size_t>(k));
  for (Eigen::Index r = 0; r < m_rows; ++r) {
    const Eigen::Index i = rows ? (*rows)[static_cast<std::size_t>(r)] : r;
    if (i < 0 || i >= n) throw InvalidArgument("silhouette row " + std::to_string(i) + " is out of range");
    std::fill(sum.begin(), sum.end(), 0.0);
    for (Eigen::Index j = 0; j < n; ++j) sum[static_cast<std::size_t>(c[static_cast<std::size_t>(j)])] += D(j, i);
    const std::size_t own = static_cast<std::size_t>(c[static_cast<std::size_t>(i)]);
    if (size[own] < 2) {  // singleton cluster: s = 0 by definition
      s(r) = 0;
      continue;
    }
    const double a = sum[own] / (size[own] - 1);
    double b = std::numeric_limits<double>::infinity();
    for (std::size_t q = 0; q < sum.size(); ++q)
      if (q != own) b = std::min(b, sum[q] / size[q]);
    const double m = std::max(a, b);
    s(r) = m > 0 ? (b - a) / m : 0.0;
  }
  return s;
}
}  // namespace

Eigen::VectorXd silhouette_samples(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels) {
  return silhouette_rows(D, labels, nullptr);
}

double silhouette_score(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels) {
  return silhouette_samples(D, labels).mean();
}

double silhouette_score_of_rows(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels,
                                const std::vector<Eigen::Index>& rows) {
  if (rows.empty()) throw InvalidArgument("silhouette: no rows to score");
  return silhouette_rows(D, labels, &rows).mean();
}

}  // namespace brdfmix
