#include "brdfmix/cluster/cluster_sweep.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/cluster/silhouette.h"

namespace brdfmix {

const char* cluster_algorithm_name(ClusterAlgorithm a) {
  return a == ClusterAlgorithm::kKMeans ? "kmeans" : "kmedoids";
}

namespace {
// Index of the highest score among k >= k_lo (ties -> smallest k).
Eigen::Index best_index(const Eigen::VectorXd& score, const Eigen::VectorXi& ks, int k_lo) {
  Eigen::Index best = -1;
  for (Eigen::Index t = 0; t < score.size(); ++t)
    if (ks(t) >= k_lo && (best < 0 || score(t) > score(best))) best = t;
  return best;
}
}  // namespace

int cluster_sweep_k_max(Eigen::Index n) {
  const auto bound = std::max<Eigen::Index>(100, static_cast<Eigen::Index>(std::floor(2.0 * std::sqrt(double(n)))));
  return static_cast<int>(std::min<Eigen::Index>(n - 1, bound));
}

ClusterSweepResult cluster_sweep(const Eigen::Ref<const RowMatrixXd>& X, const ClusterSweepOptions& options,
                                 const ProgressCallback& progress) {
  const Eigen::Index n = X.rows();
  if (n < 3)
    throw InvalidArgument("clustering needs at least 3 materials (the silhouette needs 2 <= k <= N - 1), got " +
                          std::to_string(n));
  if (X.cols() < 1) throw InvalidArgument("clustering features must have at least 1 column");
  if (options.k_min < 2) throw InvalidArgument("k_min must be >= 2, got " + std::to_string(options.k_min));
  if (options.n_init < 1)
    throw InvalidArgument("k-means n_init must be >= 1 (number of restarts), got " + std::to_string(options.n_init));
  if (options.max_iter < 1)
    throw InvalidArgument("k-means max_iter must be >= 1, got " + std::to_string(options.max_iter));
  if (!(options.tol >= 0) || !std::isfinite(options.tol))
    throw InvalidArgument("k-means tol must be finite and >= 0, got " + std::to_string(options.tol));
  check_finite_features(X);

  report_progress(progress, 0.0, "pairwise distances");
  const Eigen::MatrixXd D2 = pairwise_squared_distances(X);
  const Eigen::MatrixXd D = D2.array().sqrt().matrix();

  if (options.k_max < 0 || options.k_max == 1)
    throw InvalidArgument("k_max must be 0 (automatic) or >= 2, got " + std::to_string(options.k_max));
  const int k_max =
      options.k_max == 0 ? cluster_sweep_k_max(n) : static_cast<int>(std::min<Eigen::Index>(n - 1, options.k_max));
  const Eigen::Index K = k_max - 1;
  ClusterSweepResult r;
  r.k_values = Eigen::VectorXi::LinSpaced(K, 2, k_max);
  // Large N: one deterministic sample of rows scores every partition (the same rows for every k).
  std::vector<Eigen::Index> rows;
  if (n > kExactSilhouetteMax) {
    std::vector<Eigen::Index> all(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
    std::mt19937_64 rng(options.random_state ^ 0x5157u);
    for (std::size_t i = 0; i < std::size_t(kExactSilhouetteMax); ++i) {
      std::uniform_int_distribution<std::size_t> pick(i, all.size() - 1);
      std::swap(all[i], all[pick(rng)]);
    }
    rows.assign(all.begin(), all.begin() + kExactSilhouetteMax);
    std::sort(rows.begin(), rows.end());
    r.silhouette_sample_size = kExactSilhouetteMax;
  }
  const auto score = [&](const Eigen::VectorXi& labels) {
    return rows.empty() ? silhouette_score(D, labels) : silhouette_score_of_rows(D, labels, rows);
  };
  r.kmeans_silhouette.resize(K);
  r.kmedoids_silhouette.resize(K);
  r.kmeans_inertia.resize(K);
  r.kmedoids_cost.resize(K);
  r.kmeans_labels.resize(K, n);
  r.kmedoids_labels.resize(K, n);
  KMeansOptions km;
  km.n_init = options.n_init;
  km.max_iter = options.max_iter;
  km.tol = options.tol;
  km.random_state = options.random_state;
  km.refine = options.refine;

  // PAM's BUILD for k is a prefix of BUILD for k_max: one greedy pass (k_max N^2) serves every k.
  const std::vector<Eigen::Index> build = kmedoids_build(D, k_max);
  // Parallel over k in batches; progress and cancellation are handled on this thread between
  // batches, so the callback is never called concurrently.
  const Eigen::Index batch = std::max<Eigen::Index>(1, 2 * static_cast<Eigen::Index>(worker_count()));
  for (Eigen::Index t0 = 0; t0 < K; t0 += batch) {
    const Eigen::Index t1 = std::min(K, t0 + batch);
    parallel_for(
        static_cast<std::size_t>(t1 - t0),
        [&](std::size_t a, std::size_t b) {
          for (std::size_t u = a; u < b; ++u) {
            const Eigen::Index t = t0 + static_cast<Eigen::Index>(u);
            const int k = r.k_values(t);
            const KMeansPartition p = kmeans_from_squared_distances(D2, X.cols(), k, km, false);
            r.kmeans_labels.row(t) = p.labels.transpose();
            r.kmeans_inertia(t) = p.inertia;
            r.kmeans_silhouette(t) = score(p.labels);
            const KMedoidsResult m = kmedoids_from_build(D, build, k);
            r.kmedoids_labels.row(t) = m.labels.transpose();
            r.kmedoids_cost(t) = m.total_cost;
            r.kmedoids_silhouette(t) = score(m.labels);
          }
        },
        1);
    report_progress(progress, static_cast<double>(t1) / static_cast<double>(K),
                    "clustering k = " + std::to_string(r.k_values(t1 - 1)) + " of " + std::to_string(k_max));
  }

  r.k_min_applied = options.k_min <= k_max;
  const int k_lo = r.k_min_applied ? options.k_min : 2;
  const Eigen::Index bm = best_index(r.kmeans_silhouette, r.k_values, k_lo);
  const Eigen::Index bd = best_index(r.kmedoids_silhouette, r.k_values, k_lo);
  r.kmeans_best_k = r.k_values(bm);
  r.kmedoids_best_k = r.k_values(bd);
  if (r.kmedoids_silhouette(bd) > r.kmeans_silhouette(bm)) {  // ties -> k-means
    r.algorithm = ClusterAlgorithm::kKMedoids;
    r.n_clusters = r.kmedoids_best_k;
    r.silhouette = r.kmedoids_silhouette(bd);
    r.labels = r.kmedoids_labels.row(bd).transpose();
  } else {
    r.algorithm = ClusterAlgorithm::kKMeans;
    r.n_clusters = r.kmeans_best_k;
    r.silhouette = r.kmeans_silhouette(bm);
    r.labels = r.kmeans_labels.row(bm).transpose();
  }
  return r;
}

}  // namespace brdfmix
