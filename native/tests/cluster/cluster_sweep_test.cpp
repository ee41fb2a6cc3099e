#include "brdfmix/cluster/cluster_sweep.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/cluster/silhouette.h"
#include "clustering_test_util.h"

using namespace brdfmix;

namespace {
RowMatrixXd eight_blobs(Eigen::VectorXi* truth) {
  RowMatrixXd C = RowMatrixXd::Zero(8, 8);
  for (Eigen::Index j = 0; j < 8; ++j) C(j, j) = 30.0;
  return brdfmix_test::blobs(C, 5, 0.5, 19, truth);
}
}  // namespace

TEST(ClusterSweep, FindsTheEightBlobs) {
  Eigen::VectorXi truth;
  const RowMatrixXd X = eight_blobs(&truth);
  const ClusterSweepResult r = cluster_sweep(X);
  ASSERT_EQ(r.k_values.size(), 38);
  EXPECT_EQ(r.k_values(0), 2);
  EXPECT_EQ(r.k_values(37), 39);
  EXPECT_EQ(r.n_clusters, 8);
  EXPECT_EQ(r.kmeans_best_k, 8);
  EXPECT_EQ(r.kmedoids_best_k, 8);
  EXPECT_TRUE(r.k_min_applied);
  EXPECT_TRUE(brdfmix_test::same_partition(r.labels, truth));
  // Same partition from both algorithms and the same score: the tie goes to k-means.
  EXPECT_EQ(r.algorithm, ClusterAlgorithm::kKMeans);
}

TEST(ClusterSweep, CurvesAreTheSilhouettesOfTheReportedPartitions) {
  const RowMatrixXd X = brdfmix_test::uniform(20, 15, 0, 1, 33);
  ClusterSweepOptions o;
  o.random_state = 5;
  const ClusterSweepResult r = cluster_sweep(X, o);
  const Eigen::MatrixXd D = pairwise_distances(X);
  KMeansOptions km;
  km.random_state = 5;
  for (Eigen::Index t = 0; t < r.k_values.size(); ++t) {
    const int k = r.k_values(t);
    const Eigen::VectorXi a = r.kmeans_labels.row(t).transpose(), b = r.kmedoids_labels.row(t).transpose();
    EXPECT_NEAR(r.kmeans_silhouette(t), silhouette_score(D, a), 1e-14);
    EXPECT_NEAR(r.kmedoids_silhouette(t), silhouette_score(D, b), 1e-14);
    EXPECT_EQ(kmeans(X, k, km).labels, a) << "k " << k;  // the sweep's k-means is kmeans(X, k)
    EXPECT_EQ(kmedoids(D, k).labels, b) << "k " << k;
  }
  // The choice is the best score among k >= 7, and no k >= 7 beats it in either curve.
  for (Eigen::Index t = 0; t < r.k_values.size(); ++t)
    if (r.k_values(t) >= 7) {
      EXPECT_LE(r.kmeans_silhouette(t), r.silhouette);
      EXPECT_LE(r.kmedoids_silhouette(t), r.silhouette);
    }
  EXPECT_GE(r.n_clusters, 7);
}

TEST(ClusterSweep, FewMaterialsUseTheWholeRangeAndSaySo) {
  const RowMatrixXd X = brdfmix_test::uniform(6, 4, 0, 1, 8);  // N - 1 = 5 < k_min = 7
  const ClusterSweepResult r = cluster_sweep(X);
  EXPECT_FALSE(r.k_min_applied);
  ASSERT_EQ(r.k_values.size(), 4);
  const double best = std::max(r.kmeans_silhouette.maxCoeff(), r.kmedoids_silhouette.maxCoeff());
  EXPECT_EQ(r.silhouette, best);
}

TEST(ClusterSweep, ReportsProgressAndCancels) {
  const RowMatrixXd X = brdfmix_test::uniform(30, 5, 0, 1, 8);
  std::vector<double> seen;
  cluster_sweep(X, {}, [&](double f, const std::string&) {
    seen.push_back(f);
    return true;
  });
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GT(seen[i], seen[i - 1]);
  int calls = 0;
  EXPECT_THROW(cluster_sweep(X, {}, [&](double, const std::string&) { return ++calls < 2; }), Cancelled);
  EXPECT_EQ(calls, 2);
}

TEST(ClusterSweep, BadInputThrowsInvalidArgument) {
  try {
    cluster_sweep(brdfmix_test::uniform(2, 4, 0, 1, 8));
    FAIL() << "2 materials accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 materials"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 2"), std::string::npos) << e.what();
  }
  const RowMatrixXd X = brdfmix_test::uniform(10, 4, 0, 1, 8);
  ClusterSweepOptions o;
  o.n_init = 0;
  EXPECT_THROW(cluster_sweep(X, o), InvalidArgument);
  o = ClusterSweepOptions{};
  o.k_min = 1;
  EXPECT_THROW(cluster_sweep(X, o), InvalidArgument);
  RowMatrixXd bad = X;
  bad(7, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cluster_sweep(bad), InvalidArgument);
}

TEST(ClusterSweep, BoundedRangeForLargeNAndSampledSilhouettesBeyondAThousand) {
  EXPECT_EQ(cluster_sweep_k_max(40), 39);
  EXPECT_EQ(cluster_sweep_k_max(100), 99);
  EXPECT_EQ(cluster_sweep_k_max(1000), 100);
  EXPECT_EQ(cluster_sweep_k_max(40000), 400);
  // 1050 materials in 3 blobs, k = 2..4 only: every silhouette is the mean over 1000 sampled rows,
  // close to the exact one, and the same in every run.
  const RowMatrixXd X = brdfmix_test::uniform(1050, 3, 0, 1, 5);
  RowMatrixXd Y = X;
  for (Eigen::Index i = 0; i < Y.rows(); ++i) Y(i, 0) += 5.0 * double(i % 3);
  ClusterSweepOptions o;
  o.k_max = 4;
  o.k_min = 2;
  o.n_init = 2;
  const ClusterSweepResult a = cluster_sweep(Y, o), b = cluster_sweep(Y, o);
  ASSERT_EQ(a.k_values.size(), 3);
  EXPECT_EQ(a.silhouette_sample_size, kExactSilhouetteMax);
  EXPECT_EQ(a.kmeans_silhouette, b.kmeans_silhouette);
  const Eigen::MatrixXd D = pairwise_distances(Y);
  for (Eigen::Index t = 0; t < 3; ++t) {
    const double exact = silhouette_score(D, a.kmeans_labels.row(t).transpose());
    EXPECT_NEAR(a.kmeans_silhouette(t), exact, 0.02) << "k " << a.k_values(t);
  }
  EXPECT_EQ(a.n_clusters, 3);
  o.k_max = 1;
  EXPECT_THROW(cluster_sweep(Y, o), InvalidArgument);
}
