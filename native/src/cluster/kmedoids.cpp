#include "brdfmix/cluster/kmedoids.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

namespace {

using Eigen::Index;

// Nearest medoid slot, its distance and the distance to the second-nearest medoid, per material.
struct Assignment {
  std::vector<Index> near;
  Eigen::VectorXd d_near, d_second;
};

void assign(const Eigen::MatrixXd& D, const std::vector<Index>& medoids, Assignment& a) {
  const Index n = D.rows();
  a.near.assign(static_cast<std::size_t>(n), 0);
  a.d_near.resize(n);
  a.d_second.resize(n);
  const double inf = std::numeric_limits<double>::infinity();
  for (Index o = 0; o < n; ++o) {
    double b1 = inf, b2 = inf;
    Index s1 = 0;
    for (std::size_t s = 0; s < medoids.size(); ++s) {
      const double v = D(o, medoids[s]);
      if (v < b1) {
        b2 = b1;
        b1 = v;
        s1 = static_cast<Index>(s);
      } else if (v < b2) {
        b2 = v;
      }
    }
    a.near[static_cast<std::size_t>(o)] = s1;
    a.d_near(o) = b1;
    a.d_second(o) = b2;  // inf when k = 1: removing the only medoid is never chosen (see below)
  }
}

}  // namespace

namespace {

void check_k(Index n, int n_clusters) {
  if (n < 1) throw InvalidArgument("k-medoids needs at least 1 material, got 0");
  if (n_clusters < 1 || n_clusters > n)
    throw InvalidArgument("k-medoids n_clusters must be in [1, " + std::to_string(n) + "] for " + std::to_string(n) +
                          " materials, got " + std::to_string(n_clusters));
}

std::vector<Index> build_order(const Eigen::MatrixXd& D, Index k) {
  const Index n = D.rows();
  // BUILD: the most central material, then greedily the material that lowers the cost most.
  std::vector<Index> medoids;
  std::vector<char> is_medoid(static_cast<std::size_t>(n), 0);
  {
    Index first = 0;
    double best = std::numeric_limits<double>::infinity();
    for (Index i = 0; i < n; ++i) {
      const double s = D.col(i).sum();
      if (s < best) {
        best = s;
        first = i;
      }
    }
    medoids.push_back(first);
    is_medoid[static_cast<std::size_t>(first)] = 1;
  }
  Eigen::VectorXd d_near = D.col(medoids[0]);
  while (static_cast<Index>(medoids.size()) < k) {
    Index pick = -1;
    double best_gain = -1;
    for (Index h = 0; h < n; ++h) {
      if (is_medoid[static_cast<std::size_t>(h)]) continue;
      const double gain = (d_near - D.col(h)).cwiseMax(0.0).sum();
      if (gain > best_gain) {
        best_gain = gain;
        pick = h;
      }
    }
    medoids.push_back(pick);
    is_medoid[static_cast<std::size_t>(pick)] = 1;
    d_near = d_near.cwiseMin(D.col(pick));
  }
  return medoids;
}

}  // namespace

std::vector<Eigen::Index> kmedoids_build(const Eigen::MatrixXd& D, int n_clusters) {
  check_distance_matrix(D, "k-medoids distance matrix");
  check_k(D.rows(), n_clusters);
  return build_order(D, n_clusters);
}

KMedoidsResult kmedoids(const Eigen::MatrixXd& D, int n_clusters, int max_iter) {
  check_distance_matrix(D, "k-medoids distance matrix");
  check_k(D.rows(), n_clusters);
  if (max_iter < 0) throw InvalidArgument("k-medoids max_iter must be >= 0, got " + std::to_string(max_iter));
  return kmedoids_from_build(D, build_order(D, n_clusters), n_clusters, max_iter);
}

KMedoidsResult kmedoids_from_build(const Eigen::MatrixXd& D, const std::vector<Eigen::Index>& build, int n_clusters,
                                   int max_iter) {
  const Index n = D.rows();
  check_k(n, n_clusters);
  if (max_iter < 0) throw InvalidArgument("k-medoids max_iter must be >= 0, got " + std::to_string(max_iter));
  if (static_cast<Index>(build.size()) < n_clusters)
    throw InvalidArgument("the BUILD order holds " + std::to_string(build.size()) +
                          " medoids, fewer than n_clusters = " + std::to_string(n_clusters));
  const Index k = n_clusters;
  std::vector<Index> medoids(build.begin(), build.begin() + k);
  std::vector<char> is_medoid(static_cast<std::size_t>(n), 0);
  for (Index m : medoids) {
    if (m < 0 || m >= n || is_medoid[static_cast<std::size_t>(m)])
      throw InvalidArgument("the BUILD order is not a list of distinct materials");
    is_medoid[static_cast<std::size_t>(m)] = 1;
  }

  // SWAP. For candidate h and each material o (nearest medoid distance n_o, second s_o), the cost
  // change of exchanging medoid m for h is
  //   min(d(o,h), s_o) - n_o   if m is o's nearest medoid,   min(d(o,h) - n_o, 0)   otherwise,
  // so the changes for all k medoids follow from one pass over o.
  Assignment a;
  assign(D, medoids, a);
  double cost = a.d_near.sum();
  int iter = 0;
  std::vector<double> per_slot(static_cast<std::size_t>(k));
  while (iter < max_iter && k < n) {
    double best_delta = 0;
    Index best_slot = -1, best_h = -1;
    for (Index h = 0; h < n; ++h) {
      if (is_medoid[static_cast<std::size_t>(h)]) continue;
      std::fill(per_slot.begin(), per_slot.end(), 0.0);
      double common = 0;
      for (Index o = 0; o < n; ++o) {
        const double dh = D(o, h), no = a.d_near(o);
        const double other = std::min(dh - no, 0.0);
        const double own = std::min(dh, a.d_second(o)) - no;
        common += other;
        per_slot[static_cast<std::size_t>(a.near[static_cast<std::size_t>(o)])] += own - other;
      }
      for (Index s = 0; s < k; ++s) {
        const double delta = common + per_slot[static_cast<std::size_t>(s)];
        if (delta < best_delta) {
          best_delta = delta;
          best_slot = s;
          best_h = h;
        }
      }
    }
    // Stop unless the cost drops by more than rounding: guarantees termination.
    if (best_slot < 0 || !(best_delta < -1e-12 * cost)) break;
    is_medoid[static_cast<std::size_t>(medoids[static_cast<std::size_t>(best_slot)])] = 0;
    is_medoid[static_cast<std::size_t>(best_h)] = 1;
    medoids[static_cast<std::size_t>(best_slot)] = best_h;
    assign(D, medoids, a);
    cost = a.d_near.sum();
    ++iter;
  }

  // Canonical output: medoids ascending; each material labelled by its nearest medoid (ties ->
  // lowest medoid index), a medoid always by itself.
  std::sort(medoids.begin(), medoids.end());
  KMedoidsResult out;
  out.medoid_indices.resize(k);
  for (Index s = 0; s < k; ++s) out.medoid_indices(s) = static_cast<int>(medoids[static_cast<std::size_t>(s)]);
  out.labels.resize(n);
  out.total_cost = 0;
  for (Index o = 0; o < n; ++o) {
    Index best = 0;
    for (Index s = 1; s < k; ++s)
      if (D(o, medoids[static_cast<std::size_t>(s)]) < D(o, medoids[static_cast<std::size_t>(best)])) best = s;
    for (Index s = 0; s < k; ++s)
      if (medoids[static_cast<std::size_t>(s)] == o) best = s;
    out.labels(o) = static_cast<int>(best);
    out.total_cost += D(o, medoids[static_cast<std::size_t>(best)]);
  }
  out.n_iter = iter;
  return out;
}

}  // namespace brdfmix
