#include "brdfmix/reduce/isomap.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"

using namespace brdfmix;

TEST(Isomap, UnrollsACurveToItsArcLength) {
  // Unevenly spaced points on a helix. The spacing grows along the curve, so each point's nearest
  // neighbour is its predecessor and with k = 1 the symmetric graph is the chain of consecutive
  // points (k = 2 would add the chord 0-2 at the end); the geodesic between i and j is the sum of chord lengths between
  // them, a 1-D metric, so 1-D Isomap reproduces cumulative chord length (centred) exactly.
  const int n = 30;
  RowMatrixXd X(n, 3);
  Eigen::VectorXd s(n);
  double acc = 0;
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i + 0.002 * i * i;
    X.row(i) << std::cos(t), std::sin(t), 0.5 * t;
    if (i > 0) acc += (X.row(i) - X.row(i - 1)).norm();
    s(i) = acc;
  }
  s.array() -= s.mean();
  const Eigen::MatrixXd Y = isomap(X, 1, 1);
  const double sign = Y.col(0).dot(s) >= 0 ? 1.0 : -1.0;
  EXPECT_LT((Y.col(0) - sign * s).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Isomap, WithAllNeighboursIsClassicalMdsOfEuclideanDistances) {
  // k = N - 1: every pair is an edge and by the triangle inequality the geodesic is the straight
  // distance, so Isomap preserves Euclidean distances as MDS does ("Isomap should preserve
  // distances when all neighbours are used", scikit-learn's test).
  RowMatrixXd X(8, 2);
  X << 0, 0, 1, 0, 0, 1, 1, 1, 2, 0.5, -1, 0.3, 0.4, 2, 1.5, -1;
  const Eigen::MatrixXd Y = isomap(X, 2, 7);
  EXPECT_LT((pairwise_distances(Y) - pairwise_distances(X)).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Isomap, DisconnectedGraphIsAnError) {
  RowMatrixXd X(6, 2);
  X << 0, 0, 1, 0, 0, 1, 100, 100, 101, 100, 100, 101;
  try {
    isomap(X, 1, 2);
    FAIL() << "expected GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("k=2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(isomap(X, 6, 2), InvalidArgument);
  EXPECT_THROW(isomap(X, 1, 6), InvalidArgument);
}
