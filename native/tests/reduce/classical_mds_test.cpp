#include "brdfmix/reduce/classical_mds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/slices/pairwise_distances.h"

using namespace brdfmix;

TEST(ClassicalMds, RecoversAKnownPlanarConfiguration) {
  // A 3 x 4 rectangle's corners plus its centre, rotated into 6-D and translated: MDS in 2-D must
  // reproduce every distance exactly, and the configuration is centred with principal axes along
  // the rectangle's sides (variances 4^2 and 3^2 per corner, so the first axis is the long side).
  Eigen::MatrixXd P(5, 2);
  P << -2, -1.5, 2, -1.5, 2, 1.5, -2, 1.5, 0, 0;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g;
  Eigen::MatrixXd R(6, 6);
  for (int i = 0; i < 36; ++i) R(i) = g(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(R).householderQ();
  RowMatrixXd X = (P * Q.topRows(2)).rowwise() + Eigen::RowVectorXd::Constant(6, 7.0);
  const Eigen::MatrixXd D = pairwise_distances(X);
  const Eigen::MatrixXd Y = classical_mds(D, 2);
  EXPECT_LT((pairwise_distances(Y) - D).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT(Y.colwise().sum().cwiseAbs().maxCoeff(), 1e-10);
  // Up to the sign convention, Y equals the rectangle in its own axes.
  for (int c = 0; c < 2; ++c) {
    const double s = Y.col(c).dot(P.col(c)) >= 0 ? 1.0 : -1.0;
    EXPECT_LT((Y.col(c) - s * P.col(c)).cwiseAbs().maxCoeff(), 1e-10) << "axis " << c;
  }
  // A third component of planar points is zero.
  EXPECT_LT(classical_mds(D, 3).col(2).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ClassicalMds, DoubleCentringGivesTheCentredGram) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g;
  RowMatrixXd X(12, 4);
  for (int i = 0; i < 48; ++i) X(i) = g(rng);
  const Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
  const Eigen::MatrixXd B = double_center(pairwise_distances(X).cwiseAbs2());
  EXPECT_LT((B - Xc * Xc.transpose()).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(ClassicalMds, BadInputIsRejected) {
  Eigen::MatrixXd D(3, 3);
  D << 0, 1, 2, 1, 0, 1, 2, 1, 0;
  EXPECT_NO_THROW(classical_mds(D, 2));
  EXPECT_THROW(classical_mds(D, 3), InvalidArgument);
  Eigen::MatrixXd A = D;
  A(0, 1) = 5;
  EXPECT_THROW(classical_mds(A, 1), InvalidArgument);  // not symmetric
  A = D;
  A(1, 1) = 1;
  EXPECT_THROW(classical_mds(A, 1), InvalidArgument);  // non-zero diagonal
  A = D;
  A(0, 2) = A(2, 0) = -1;
  EXPECT_THROW(classical_mds(A, 1), InvalidArgument);  // negative
  A = D;
  A(0, 2) = A(2, 0) = std::nan("");
  EXPECT_THROW(classical_mds(A, 1), InvalidArgument);
  EXPECT_THROW(classical_mds(Eigen::MatrixXd::Zero(3, 2), 1), InvalidArgument);
  EXPECT_THROW(classical_mds(Eigen::MatrixXd::Zero(2, 2), 1), InvalidArgument);
}
