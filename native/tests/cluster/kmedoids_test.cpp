#include "brdfmix/cluster/kmedoids.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/slices/pairwise_distances.h"
#include "clustering_test_util.h"

using namespace brdfmix;

namespace {
double cost_of(const Eigen::MatrixXd& D, const std::vector<int>& medoids) {
  double c = 0;
  for (Eigen::Index o = 0; o < D.rows(); ++o) {
    double b = std::numeric_limits<double>::infinity();
    for (int m : medoids) b = std::min(b, D(o, m));
    c += b;
  }
  return c;
}

// Global optimum over all k-subsets (brute force).
double brute_force_cost(const Eigen::MatrixXd& D, int k) {
  const int n = static_cast<int>(D.rows());
  std::vector<int> idx(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) idx[static_cast<std::size_t>(i)] = i;
  double best = std::numeric_limits<double>::infinity();
  while (true) {
    best = std::min(best, cost_of(D, idx));
    int i = k - 1;
    while (i >= 0 && idx[static_cast<std::size_t>(i)] == n - k + i) --i;
    if (i < 0) break;
    ++idx[static_cast<std::size_t>(i)];
    for (int j = i + 1; j < k; ++j) idx[static_cast<std::size_t>(j)] = idx[static_cast<std::size_t>(j - 1)] + 1;
  }
  return best;
}
}  // namespace

TEST(KMedoids, MatchesBruteForceOnSmallClusteredProblems) {
  // PAM is a local search; with k equal to the number of clusters in the data (and for k = 1,
  // where BUILD alone is optimal) it reaches the global optimum over all k-subsets.
  RowMatrixXd C(4, 3);
  C << 0, 0, 0, 3, 0, 0, 0, 3, 0, 0, 0, 3;
  for (unsigned seed = 0; seed < 6; ++seed) {
    const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::blobs(C, 3, 0.8, seed));
    for (int k : {1, 4}) {
      const KMedoidsResult r = kmedoids(D, k);
      EXPECT_NEAR(r.total_cost, brute_force_cost(D, k), 1e-12) << "seed " << seed << " k " << k;
    }
  }
}

TEST(KMedoids, NeverBelowBruteForceAndSwapOptimalOnUnstructuredData) {
  // Uniform noise: PAM may stop in a local optimum above the global one, never below it, and no
  // single (medoid, non-medoid) exchange may lower its cost.
  for (unsigned seed = 0; seed < 6; ++seed) {
    const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(11, 3, 0, 1, seed));
    for (int k = 1; k <= 4; ++k) {
      const KMedoidsResult r = kmedoids(D, k);
      EXPECT_GE(r.total_cost, brute_force_cost(D, k) - 1e-12);
      std::vector<int> med(r.medoid_indices.data(), r.medoid_indices.data() + k);
      for (int s = 0; s < k; ++s)
        for (int h = 0; h < 11; ++h) {
          if (std::find(med.begin(), med.end(), h) != med.end()) continue;
          std::vector<int> alt = med;
          alt[static_cast<std::size_t>(s)] = h;
          EXPECT_GE(cost_of(D, alt), r.total_cost - 1e-12) << "seed " << seed << " k " << k;
        }
    }
  }
}

TEST(KMedoids, NoSingleSwapImprovesTheResult) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(30, 5, 0, 1, 77));
  for (int k : {2, 5, 9}) {
    const KMedoidsResult r = kmedoids(D, k);
    std::vector<int> med(r.medoid_indices.data(), r.medoid_indices.data() + k);
    EXPECT_NEAR(cost_of(D, med), r.total_cost, 1e-12);
    for (int s = 0; s < k; ++s)
      for (int h = 0; h < 30; ++h) {
        if (std::find(med.begin(), med.end(), h) != med.end()) continue;
        std::vector<int> alt = med;
        alt[static_cast<std::size_t>(s)] = h;
        EXPECT_GE(cost_of(D, alt), r.total_cost - 1e-12) << "swap " << med[static_cast<std::size_t>(s)] << "->" << h;
      }
  }
}

TEST(KMedoids, LabelsPointToTheNearestMedoidAndMedoidsAreSorted) {
  Eigen::VectorXi truth;
  RowMatrixXd C(3, 2);
  C << 0, 0, 20, 0, 0, 20;
  const RowMatrixXd X = brdfmix_test::blobs(C, 7, 0.4, 3, &truth);
  const Eigen::MatrixXd D = pairwise_distances(X);
  const KMedoidsResult r = kmedoids(D, 3);
  EXPECT_TRUE(brdfmix_test::same_partition(r.labels, truth));
  for (int s = 1; s < 3; ++s) EXPECT_LT(r.medoid_indices(s - 1), r.medoid_indices(s));
  for (Eigen::Index o = 0; o < D.rows(); ++o) {
    EXPECT_EQ(r.labels(r.medoid_indices(r.labels(o))), r.labels(o));
    for (int s = 0; s < 3; ++s) EXPECT_LE(D(o, r.medoid_indices(r.labels(o))), D(o, r.medoid_indices(s)));
  }
  EXPECT_EQ(kmedoids(D, 3).labels, r.labels);  // deterministic
}

TEST(KMedoids, BuildOrderIsGreedyAndItsPrefixesGiveEveryK) {
  // BUILD against a brute-force greedy (each step: the material whose addition gives the lowest
  // cost, recomputed from scratch), and PAM from a prefix of the largest k's BUILD equal to PAM for
  // that k bit for bit (what the cluster sweep relies on).
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(40, 3, 0, 1, 8));
  const std::vector<Eigen::Index> build = kmedoids_build(D, 12);
  ASSERT_EQ(build.size(), 12u);
  std::vector<int> greedy;
  for (int step = 0; step < 12; ++step) {
    int pick = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int h = 0; h < 40; ++h) {
      if (std::find(greedy.begin(), greedy.end(), h) != greedy.end()) continue;
      std::vector<int> trial = greedy;
      trial.push_back(h);
      const double c = cost_of(D, trial);
      if (c < best) {
        best = c;
        pick = h;
      }
    }
    greedy.push_back(pick);
    EXPECT_EQ(build[static_cast<std::size_t>(step)], pick) << "step " << step;
  }
  for (int k = 1; k <= 12; ++k) {
    const KMedoidsResult a = kmedoids(D, k), b = kmedoids_from_build(D, build, k);
    EXPECT_EQ(a.medoid_indices, b.medoid_indices) << "k " << k;
    EXPECT_EQ(a.labels, b.labels) << "k " << k;
    EXPECT_EQ(a.total_cost, b.total_cost) << "k " << k;
    EXPECT_EQ(a.n_iter, b.n_iter) << "k " << k;
  }
  EXPECT_THROW(kmedoids_from_build(D, build, 13), InvalidArgument);  // the order is too short
  std::vector<Eigen::Index> twice = build;
  twice[1] = twice[0];
  EXPECT_THROW(kmedoids_from_build(D, twice, 3), InvalidArgument);
  EXPECT_THROW(kmedoids_build(D, 41), InvalidArgument);
}

TEST(KMedoids, BadInputThrowsInvalidArgument) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(6, 2, 0, 1, 1));
  EXPECT_THROW(kmedoids(D, 0), InvalidArgument);
  EXPECT_THROW(kmedoids(D, 7), InvalidArgument);
  EXPECT_THROW(kmedoids(Eigen::MatrixXd::Ones(3, 2), 2), InvalidArgument);
  Eigen::MatrixXd bad = D;
  bad(0, 3) = bad(3, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(kmedoids(bad, 2), InvalidArgument);
  EXPECT_THROW(kmedoids(D, 2, -1), InvalidArgument);
}
