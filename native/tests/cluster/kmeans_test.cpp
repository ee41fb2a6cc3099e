#include "brdfmix/cluster/kmeans.h"

#include <gtest/gtest.h>

#include <limits>

#include "brdfmix/base/error.h"
#include "clustering_test_util.h"

using namespace brdfmix;

namespace {
RowMatrixXd five_centres(Eigen::Index d) {
  RowMatrixXd C = RowMatrixXd::Zero(5, d);
  for (Eigen::Index j = 0; j < 5; ++j) C(j, j % d) = 10.0 * static_cast<double>(j + 1);
  return C;
}
}  // namespace

TEST(KMeans, RecoversSeparatedBlobs) {
  Eigen::VectorXi truth;
  const RowMatrixXd X = brdfmix_test::blobs(five_centres(6), 12, 0.5, 11, &truth);
  const KMeansResult r = kmeans(X, 5);
  EXPECT_TRUE(brdfmix_test::same_partition(r.labels, truth));
  EXPECT_EQ(r.cluster_centers.rows(), 5);
  EXPECT_EQ(r.cluster_centers.cols(), 6);
}

TEST(KMeans, CentresAreMeansAndInertiaIsTheDirectSum) {
  const RowMatrixXd X = brdfmix_test::uniform(40, 30, -1, 1, 2);
  const KMeansResult r = kmeans(X, 4);
  double inertia = 0;
  for (int j = 0; j < 4; ++j) {
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(30);
    int count = 0;
    for (Eigen::Index i = 0; i < 40; ++i)
      if (r.labels(i) == j) {
        mean += X.row(i);
        ++count;
      }
    ASSERT_GT(count, 0) << "empty cluster " << j;
    mean /= count;
    EXPECT_LT((mean - r.cluster_centers.row(j)).cwiseAbs().maxCoeff(), 1e-12);
  }
  for (Eigen::Index i = 0; i < 40; ++i) inertia += (X.row(i) - r.cluster_centers.row(r.labels(i))).squaredNorm();
  EXPECT_NEAR(r.inertia, inertia, 1e-10 * inertia);
  // The Gram-space inertia agrees with the feature-space one.
  const KMeansPartition p = kmeans_from_squared_distances(pairwise_squared_distances(X), 30, 4);
  EXPECT_TRUE(brdfmix_test::same_partition(p.labels, r.labels));
  EXPECT_NEAR(p.inertia, r.inertia, 1e-10 * inertia);
}

TEST(KMeans, ResultIsALloydFixedPoint) {
  // Every material is at least as close to its own centre as to any other (no Lloyd move left).
  const RowMatrixXd X = brdfmix_test::uniform(60, 12, 0, 1, 8);
  for (bool refine : {false, true}) {
    KMeansOptions o;
    o.refine = refine;
    o.tol = 0;
    const KMeansResult r = kmeans(X, 6, o);
    for (Eigen::Index i = 0; i < 60; ++i) {
      const double own = (X.row(i) - r.cluster_centers.row(r.labels(i))).squaredNorm();
      for (int j = 0; j < 6; ++j)
        EXPECT_LE(own, (X.row(i) - r.cluster_centers.row(j)).squaredNorm() + 1e-12) << "material " << i;
    }
  }
}

TEST(KMeans, RefinementNeverIncreasesInertia) {
  const RowMatrixXd X = brdfmix_test::uniform(50, 8, 0, 1, 21);
  for (int k = 2; k <= 10; ++k)
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      KMeansOptions o;
      o.n_init = 1;
      o.random_state = seed;
      o.refine = false;
      const double plain = kmeans(X, k, o).inertia;
      o.refine = true;
      EXPECT_LE(kmeans(X, k, o).inertia, plain * (1 + 1e-12)) << "k " << k << " seed " << seed;
    }
}

TEST(KMeans, SameSeedSameResultAndMoreRestartsNeverWorse) {
  const RowMatrixXd X = brdfmix_test::uniform(45, 20, 0, 1, 5);
  KMeansOptions o;
  o.random_state = 42;
  const KMeansResult a = kmeans(X, 7, o), b = kmeans(X, 7, o);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.inertia, b.inertia);
  EXPECT_EQ(a.cluster_centers, b.cluster_centers);
  // Restart r does not depend on n_init, so 20 restarts contain the first 10.
  KMeansOptions more = o;
  more.n_init = 20;
  EXPECT_LE(kmeans(X, 7, more).inertia, a.inertia);
  // Parallel and serial restarts give the same bits.
  const Eigen::MatrixXd D2 = pairwise_squared_distances(X);
  const KMeansPartition par = kmeans_from_squared_distances(D2, 20, 7, o, true);
  const KMeansPartition ser = kmeans_from_squared_distances(D2, 20, 7, o, false);
  EXPECT_EQ(par.labels, ser.labels);
  EXPECT_EQ(par.inertia, ser.inertia);
}

TEST(KMeans, KEqualsNGivesZeroInertiaAndKOneTheTotalScatter) {
  const RowMatrixXd X = brdfmix_test::uniform(9, 4, 0, 1, 6);
  EXPECT_NEAR(kmeans(X, 9).inertia, 0.0, 1e-12);
  const double scatter = (X.rowwise() - X.colwise().mean()).squaredNorm();
  EXPECT_NEAR(kmeans(X, 1).inertia, scatter, 1e-12 * scatter);
}

TEST(KMeans, BadInputThrowsInvalidArgument) {
  RowMatrixXd X = brdfmix_test::uniform(10, 3, 0, 1, 6);
  EXPECT_THROW(kmeans(X, 0), InvalidArgument);
  try {
    kmeans(X, 11);
    FAIL() << "k > N accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 10]"), std::string::npos) << e.what();
  }
  KMeansOptions o;
  o.n_init = 0;
  try {
    kmeans(X, 3, o);
    FAIL() << "n_init = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("n_init"), std::string::npos) << e.what();
  }
  o = KMeansOptions{};
  o.max_iter = 0;
  EXPECT_THROW(kmeans(X, 3, o), InvalidArgument);
  o = KMeansOptions{};
  o.tol = -1;
  EXPECT_THROW(kmeans(X, 3, o), InvalidArgument);
  X(4, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(kmeans(X, 3), InvalidArgument);
}
