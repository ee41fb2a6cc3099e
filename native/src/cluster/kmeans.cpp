#include "brdfmix/cluster/kmeans.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {

namespace {

using Eigen::Index;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from the top 53 bits: the same on every platform (unlike
// std::uniform_real_distribution, whose algorithm is implementation-defined).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Centres in "set form": centre j is the mean of a set S_j of materials, described by
//   P(i, j) = sum_{l in S_j} d2(i, l),  W(j) = sum_{l, m in S_j} d2(l, m),  count(j) = |S_j|,
// so that ||x_i - c_j||^2 = P(i, j) / |S_j| - W(j) / (2 |S_j|^2).
struct Centres {
  Eigen::MatrixXd P;
  Eigen::VectorXd W;
  Eigen::VectorXd count;
};

Centres centres_of_points(const Eigen::MatrixXd& D2, const std::vector<Index>& points) {
  const Index n = D2.rows(), k = static_cast<Index>(points.size());
  Centres c{Eigen::MatrixXd(n, k), Eigen::VectorXd::Zero(k), Eigen::VectorXd::Ones(k)};
  for (Index j = 0; j < k; ++j) c.P.col(j) = D2.col(points[static_cast<std::size_t>(j)]);
  return c;
}

Centres centres_of_labels(const Eigen::MatrixXd& D2, const Eigen::VectorXi& labels, Index k) {
  const Index n = D2.rows();
  Centres c{Eigen::MatrixXd::Zero(n, k), Eigen::VectorXd::Zero(k), Eigen::VectorXd::Zero(k)};
  for (Index l = 0; l < n; ++l) {
    c.P.col(labels(l)) += D2.col(l);
    c.count(labels(l)) += 1;
  }
  for (Index l = 0; l < n; ++l) c.W(labels(l)) += c.P(l, labels(l));
  return c;
}

// dist(i, j) = ||x_i - c_j||^2 (clamped at 0 against rounding).
void distances_to_centres(const Centres& c, Eigen::MatrixXd& dist) {
  const Eigen::ArrayXd inv = c.count.array().inverse();
  const Eigen::ArrayXd self = c.W.array() * inv.square() * 0.5;
  dist = ((c.P.array().rowwise() * inv.transpose()).rowwise() - self.transpose()).cwiseMax(0.0).matrix();
}

void nearest(const Eigen::MatrixXd& dist, Eigen::VectorXi& labels) {
  const Index n = dist.rows(), k = dist.cols();
  labels.resize(n);
  for (Index i = 0; i < n; ++i) {
    Index best = 0;
    double bd = dist(i, 0);
    for (Index j = 1; j < k; ++j)
      if (dist(i, j) < bd) {
        bd = dist(i, j);
        best = j;
      }
    labels(i) = static_cast<int>(best);
  }
}

// Empty clusters take the material farthest from its centre among clusters with >1 member
// (as scikit-learn relocates them); ties -> lowest index.
void fill_empty_clusters(const Eigen::MatrixXd& dist, Eigen::VectorXi& labels, Index k) {
  const Index n = labels.size();
  std::vector<Index> count(static_cast<std::size_t>(k), 0);
  for (Index i = 0; i < n; ++i) ++count[static_cast<std::size_t>(labels(i))];
  for (Index j = 0; j < k; ++j) {
    if (count[static_cast<std::size_t>(j)] > 0) continue;
    Index far = -1;
    double fd = -1;
    for (Index i = 0; i < n; ++i) {
      if (count[static_cast<std::size_t>(labels(i))] < 2) continue;
      const double v = dist(i, labels(i));
      if (v > fd) {
        fd = v;
        far = i;
      }
    }
    // far >= 0 always: k <= N, so while a cluster is empty another one has two members.
    --count[static_cast<std::size_t>(labels(far))];
    labels(far) = static_cast<int>(j);
    count[static_cast<std::size_t>(j)] = 1;
  }
}

// Greedy k-means++ (Arthur and Vassilvitskii 2007, with scikit-learn's 2 + floor(ln k) local
// trials per centre, keeping the trial that lowers the potential most).
std::vector<Index> kmeanspp_seeds(const Eigen::MatrixXd& D2, Index k, std::mt19937_64& rng) {
  const Index n = D2.rows();
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  std::vector<Index> seeds;
  seeds.reserve(static_cast<std::size_t>(k));
  seeds.push_back(std::min<Index>(n - 1, static_cast<Index>(uniform01(rng) * static_cast<double>(n))));
  Eigen::VectorXd closest = D2.col(seeds[0]);
  double potential = closest.sum();
  Eigen::VectorXd cumulative(n), candidate(n), best_closest(n);
  for (Index c = 1; c < k; ++c) {
    double acc = 0;
    Index last_positive = 0;
    for (Index i = 0; i < n; ++i) {
      acc += closest(i);
      cumulative(i) = acc;
      if (closest(i) > 0) last_positive = i;
    }
    double best_potential = std::numeric_limits<double>::infinity();
    Index best = -1;
    for (int t = 0; t < trials; ++t) {
      const double r = uniform01(rng) * potential;
      // first material whose cumulative weight exceeds r (so its own weight is > 0)
      Index id = static_cast<Index>(std::upper_bound(cumulative.data(), cumulative.data() + n, r) - cumulative.data());
      if (id >= n) id = last_positive;
      candidate = closest.cwiseMin(D2.col(id));
      const double pot = candidate.sum();
      if (pot < best_potential) {
        best_potential = pot;
        best = id;
        best_closest = candidate;
      }
    }
    seeds.push_back(best);
    closest = best_closest;
    potential = best_potential;
  }
  return seeds;
}

double inertia_of(const Centres& c) {
  double s = 0;
  for (Index j = 0; j < c.W.size(); ++j)
    if (c.count(j) > 0) s += c.W(j) / (2.0 * c.count(j));
  return s;
}

// Hartigan-Wong single-material moves (Hartigan and Wong 1979; Telgarsky and Vattani 2010):
// moving i from A to B changes the inertia by |B|/(|B|+1) ||x_i - c_B||^2 - |A|/(|A|-1) ||x_i - c_A||^2.
// Applies the best improving move per material until none is left. Every such fixed point is also a
// Lloyd fixed point, and the inertia only decreases, so this refines Lloyd's result.
void hartigan_refine(const Eigen::MatrixXd& D2, Eigen::VectorXi& labels, Index k) {
  Centres c = centres_of_labels(D2, labels, k);
  const Index n = labels.size();
  const int max_passes = 1000;
  for (int pass = 0; pass < max_passes; ++pass) {
    bool moved = false;
    for (Index i = 0; i < n; ++i) {
      const Index a = labels(i);
      if (c.count(a) < 2) continue;
      auto dist = [&](Index j) {
        return std::max(0.0, c.P(i, j) / c.count(j) - c.W(j) / (2 * c.count(j) * c.count(j)));
      };
      const double leave = c.count(a) / (c.count(a) - 1) * dist(a);
      double best = 0;
      Index to = -1;
      for (Index j = 0; j < k; ++j) {
        if (j == a) continue;
        const double delta = c.count(j) / (c.count(j) + 1) * dist(j) - leave;
        if (delta < best) {
          best = delta;
          to = j;
        }
      }
      // Only moves that beat rounding (relative to the material's own term), so this terminates.
      if (to < 0 || !(best < -1e-12 * leave)) continue;
      c.W(a) -= 2 * c.P(i, a);
      c.W(to) += 2 * c.P(i, to);
      c.P.col(a) -= D2.col(i);
      c.P.col(to) += D2.col(i);
      c.count(a) -= 1;
      c.count(to) += 1;
      labels(i) = static_cast<int>(to);
      moved = true;
    }
    if (!moved) break;
  }
}

KMeansPartition lloyd(const Eigen::MatrixXd& D2, Index k, int max_iter, double tol_abs, bool refine,
                      std::mt19937_64& rng) {
  Centres c = centres_of_points(D2, kmeanspp_seeds(D2, k, rng));
  Eigen::MatrixXd dist;
  Eigen::VectorXi labels, next;
  distances_to_centres(c, dist);
  nearest(dist, labels);
  KMeansPartition out;
  for (int it = 1; it <= max_iter; ++it) {
    fill_empty_clusters(dist, labels, k);
    Centres m = centres_of_labels(D2, labels, k);
    // Summed squared centre shift: ||mean(A) - mean(B)||^2 = S_AB/(|A||B|) - W_A/(2|A|^2) - W_B/(2|B|^2)
    // with S_AB = sum_{a in A} P_old(a, j).
    Eigen::VectorXd cross = Eigen::VectorXd::Zero(k);
    for (Index a = 0; a < labels.size(); ++a) cross(labels(a)) += c.P(a, labels(a));
    double shift = 0;
    for (Index j = 0; j < k; ++j)
      shift += std::max(0.0, cross(j) / (m.count(j) * c.count(j)) - m.W(j) / (2 * m.count(j) * m.count(j)) -
                                 c.W(j) / (2 * c.count(j) * c.count(j)));
    c = std::move(m);
    distances_to_centres(c, dist);
    nearest(dist, next);
    out.n_iter = it;
    if (next == labels) break;  // strict convergence: the centres no longer move
    labels = next;
    if (shift <= tol_abs) break;
  }
  // Labels and centres consistent: the reported centres are the means of the reported labels.
  fill_empty_clusters(dist, labels, k);
  if (refine) hartigan_refine(D2, labels, k);
  out.inertia = inertia_of(centres_of_labels(D2, labels, k));
  out.labels = labels;
  return out;
}

void check_options(const KMeansOptions& o) {
  if (o.n_init < 1)
    throw InvalidArgument("k-means n_init must be >= 1 (number of restarts), got " + std::to_string(o.n_init));
  if (o.max_iter < 1) throw InvalidArgument("k-means max_iter must be >= 1, got " + std::to_string(o.max_iter));
  if (!(o.tol >= 0) || !std::isfinite(o.tol))
    throw InvalidArgument("k-means tol must be finite and >= 0, got " + std::to_string(o.tol));
}

void check_k(Index n, int k) {
  if (n < 1) throw InvalidArgument("k-means needs at least 1 material, got 0");
  if (k < 1 || k > n)
    throw InvalidArgument("k-means n_clusters must be in [1, " + std::to_string(n) + "] for " + std::to_string(n) +
                          " materials, got " + std::to_string(k));
}

}  // namespace

KMeansPartition kmeans_from_squared_distances(const Eigen::MatrixXd& D2, Eigen::Index n_features, int n_clusters,
                                              const KMeansOptions& options, bool parallel) {
  check_options(options);
  if (D2.rows() != D2.cols())
    throw InvalidArgument("k-means squared distances must be N by N, got " + std::to_string(D2.rows()) + " by " +
                          std::to_string(D2.cols()));
  const Index n = D2.rows();
  check_k(n, n_clusters);
  if (n_features < 1) throw InvalidArgument("k-means n_features must be >= 1");
  // tol is relative to the mean feature variance, as in scikit-learn:
  // sum_f var_f = (1/N) sum_i ||x_i - mean||^2 = (1 / (2 N^2)) sum_{i,l} d2(i, l).
  const double mean_var =
      D2.sum() / (2.0 * static_cast<double>(n) * static_cast<double>(n)) / static_cast<double>(n_features);
  const double tol_abs = options.tol * mean_var;
  std::vector<KMeansPartition> runs(static_cast<std::size_t>(options.n_init));
  auto run = [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) {
      std::mt19937_64 rng(splitmix64(options.random_state ^ splitmix64(static_cast<std::uint64_t>(r))));
      runs[r] = lloyd(D2, n_clusters, options.max_iter, tol_abs, options.refine, rng);
    }
  };
  if (parallel)
    parallel_for(runs.size(), run, 1);
  else
    run(0, runs.size());
  std::size_t best = 0;
  for (std::size_t r = 1; r < runs.size(); ++r)
    if (runs[r].inertia < runs[best].inertia) best = r;
  return runs[best];
}

KMeansResult kmeans(const Eigen::Ref<const RowMatrixXd>& X, int n_clusters, const KMeansOptions& options) {
  check_options(options);
  check_k(X.rows(), n_clusters);
  if (X.cols() < 1) throw InvalidArgument("k-means features must have at least 1 column");
  const Eigen::MatrixXd D2 = pairwise_squared_distances(X);  // also rejects NaN / inf
  KMeansPartition p = kmeans_from_squared_distances(D2, X.cols(), n_clusters, options);
  const Index n = X.rows(), d = X.cols(), k = n_clusters;
  KMeansResult out;
  out.labels = p.labels;
  out.n_iter = p.n_iter;
  out.cluster_centers = RowMatrixXd::Zero(k, d);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
  for (Index i = 0; i < n; ++i) {
    out.cluster_centers.row(p.labels(i)) += X.row(i);
    count(p.labels(i)) += 1;
  }
  for (Index j = 0; j < k; ++j) out.cluster_centers.row(j) /= count(j);
  // Inertia in feature space (the definition), per material then summed in order.
  Eigen::VectorXd per(n);
  parallel_for(
      static_cast<std::size_t>(n),
      [&](std::size_t i0, std::size_t i1) {
        for (std::size_t i = i0; i < i1; ++i) {
          const Index ii = static_cast<Index>(i);
          per(ii) = (X.row(ii) - out.cluster_centers.row(p.labels(ii))).squaredNorm();
        }
      },
      8);
  out.inertia = per.sum();
  return out;
}

}  // namespace brdfmix
