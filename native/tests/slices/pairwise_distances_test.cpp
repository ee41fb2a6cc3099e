#include "brdfmix/slices/pairwise_distances.h"

#include <gtest/gtest.h>

#include <limits>

#include "brdfmix/base/error.h"
#include "clustering_test_util.h"

using namespace brdfmix;

TEST(PairwiseDistances, MatchesDirectSumEvenFarFromTheOrigin) {
  // Offset 1e4 with unit spread: without centring the Gram trick would lose ~8 digits here.
  RowMatrixXd X = brdfmix_test::uniform(23, 9000, 0.0, 1.0, 4);
  X.array() += 1e4;
  const Eigen::MatrixXd D = pairwise_distances(X);
  const Eigen::MatrixXd R = brdfmix_test::direct_distances(X);
  EXPECT_LT((D - R).cwiseAbs().maxCoeff(), 1e-10 * R.maxCoeff());
  for (Eigen::Index i = 0; i < 23; ++i) EXPECT_EQ(D(i, i), 0.0);
  EXPECT_EQ(D, D.transpose());
}

TEST(PairwiseDistances, SquaredIsSquareOfDistances) {
  const RowMatrixXd X = brdfmix_test::uniform(8, 5000, -2.0, 3.0, 5);
  const Eigen::MatrixXd D2 = pairwise_squared_distances(X);
  const Eigen::MatrixXd R = brdfmix_test::direct_distances(X);
  EXPECT_LT((D2 - R.array().square().matrix()).cwiseAbs().maxCoeff(), 1e-10 * D2.maxCoeff());
  EXPECT_EQ(pairwise_distances(X), pairwise_distances(X));  // deterministic bits
}

TEST(PairwiseDistances, NonFiniteFeaturesAreRejectedWithTheirIndex) {
  RowMatrixXd X = brdfmix_test::uniform(4, 6, 0, 1, 1);
  X(2, 5) = -std::numeric_limits<double>::infinity();
  try {
    pairwise_squared_distances(X);  // the clustering entry point names material and feature
    FAIL() << "inf accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("material 2, feature 5"), std::string::npos) << e.what();
  }
}

TEST(PairwiseDistances, DistanceMatrixChecks) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(5, 3, 0, 1, 2));
  EXPECT_NO_THROW(check_distance_matrix(D));
  EXPECT_THROW(check_distance_matrix(Eigen::MatrixXd::Zero(3, 4)), InvalidArgument);
  Eigen::MatrixXd bad = D;
  bad(1, 3) = -1;
  EXPECT_THROW(check_distance_matrix(bad), InvalidArgument);
  bad = D;
  bad(1, 3) += 0.5;
  EXPECT_THROW(check_distance_matrix(bad), InvalidArgument);  // not symmetric
  bad = D;
  bad(2, 2) = 0.3;
  EXPECT_THROW(check_distance_matrix(bad), InvalidArgument);  // non-zero diagonal
  bad = D;
  bad(0, 1) = bad(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(check_distance_matrix(bad), InvalidArgument);
}
