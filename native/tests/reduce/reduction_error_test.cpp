#include "brdfmix/reduce/reduction_error.h"

#include <gtest/gtest.h>

#include <random>

#include "brdfmix/base/error.h"

using namespace brdfmix;

namespace {
RowMatrixXd random_points(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  RowMatrixXd X(n, d);
  for (int i = 0; i < n * d; ++i) X(i) = g(rng);
  return X;
}
}  // namespace

TEST(ReductionError, ZeroWhenNothingIsLost) {
  const RowMatrixXd X = random_points(30, 6, 1);
  for (int k : {3, 10, 29}) EXPECT_EQ(reduction_error(X, X, k), 0.0);
  // A rigid motion loses nothing either.
  Eigen::MatrixXd R = Eigen::HouseholderQR<Eigen::MatrixXd>(random_points(6, 6, 2)).householderQ();
  const RowMatrixXd Y = ((X * R).rowwise() + Eigen::RowVectorXd::Constant(6, 3.0)).eval();
  EXPECT_LT(reduction_error(X, Y, 5), 1e-12);
}

TEST(ReductionError, UniformScalingGivesItsFactor) {
  // Scaling by s keeps the kNN graph and scales every geodesic by s: error = |1 - s|.
  const RowMatrixXd X = random_points(25, 4, 3);
  for (double s : {0.5, 2.0}) EXPECT_NEAR(reduction_error(X, s * X, 6), std::abs(1 - s), 1e-12);
}

TEST(ReductionError, InfinityNormIsMaxAbsoluteRowSum) {
  Eigen::MatrixXd G(2, 2), Gt(2, 2);
  G << 0, 4, 4, 0;
  Gt << 0, 1, 6, 0;
  // rows of |G - Gt|: 3 and 2 -> 3; ||G||_inf = 4.
  EXPECT_DOUBLE_EQ(relative_inf_norm_error(G, Gt), 0.75);
}

TEST(ReductionError, DisconnectedGraphsAreReported) {
  RowMatrixXd X(6, 2);
  X << 0, 0, 1, 0, 0, 1, 100, 100, 101, 100, 100, 101;
  try {
    reduction_error(X, X, 2);
    FAIL();
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("original space"), std::string::npos) << e.what();
  }
  // Connected original (k = 3 bridges the clusters) but a reduced space that splits them.
  RowMatrixXd Y(6, 1);
  Y << 0, 0.1, 0.2, 100, 100.1, 100.2;
  RowMatrixXd X2(6, 1);
  X2 << 0, 1, 2, 3, 4, 5;
  try {
    reduction_error(X2, Y, 2);
    FAIL();
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("reduced space"), std::string::npos) << e.what();
  }
  EXPECT_THROW(reduction_error(X, X.topRows(5), 2), InvalidArgument);
}
