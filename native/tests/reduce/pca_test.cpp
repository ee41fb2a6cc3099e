#include "brdfmix/reduce/pca.h"

#include <gtest/gtest.h>

#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/reduce/classical_mds.h"

using namespace brdfmix;

namespace {

RowMatrixXd correlated_data(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd Z(n, 6), A(6, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 6; ++j) Z(i, j) = g(rng) * (6 - j);  // distinct variances -> separated components
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < d; ++j) A(i, j) = g(rng);
  RowMatrixXd X = Z * A;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) X(i, j) += 0.01 * g(rng) + 3.0;  // offset: centring matters
  return X;
}

}  // namespace

TEST(Pca, ScoresMatchSvdOfCentredDataUpToSign) {
  for (int d : {4, 50, 2000}) {  // D < N and D >> N
    const RowMatrixXd X = correlated_data(30, d, d);
    Eigen::VectorXd var;
    const Eigen::MatrixXd Y = pca(X, 3, &var);
    // Oracle: SVD of the explicitly centred data, scores = U S.
    const Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
    Eigen::BDCSVD<Eigen::MatrixXd> svd(Xc, Eigen::ComputeThinU);
    for (int c = 0; c < 3; ++c) {
      const Eigen::VectorXd ref = svd.matrixU().col(c) * svd.singularValues()(c);
      const double sign = ref.dot(Y.col(c)) >= 0 ? 1.0 : -1.0;
      EXPECT_LT((Y.col(c) - sign * ref).cwiseAbs().maxCoeff(), 1e-8 * ref.cwiseAbs().maxCoeff()) << "d=" << d;
      EXPECT_NEAR(var(c), svd.singularValues()(c) * svd.singularValues()(c) / 29.0, 1e-9 * var(0));
    }
  }
}

TEST(Pca, SignConventionMakesLargestEntryPositive) {
  const RowMatrixXd X = correlated_data(20, 10, 3);
  const Eigen::MatrixXd Y = pca(X, 4);
  for (int c = 0; c < 4; ++c) {
    Eigen::Index i;
    Y.col(c).cwiseAbs().maxCoeff(&i);
    EXPECT_GT(Y(i, c), 0.0);
  }
  // Negating the data negates the scores before orientation; the convention undoes it.
  const RowMatrixXd Xneg = -X;
  EXPECT_LT((pca(Xneg, 4) - Y).cwiseAbs().maxCoeff(), 1e-9 * Y.cwiseAbs().maxCoeff());
}

TEST(Pca, ScoresAreTheClassicalMdsConfiguration) {
  const RowMatrixXd X = correlated_data(25, 40, 9);
  EXPECT_LT((pca(X, 5) - classical_mds(pairwise_distances(X), 5)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Pca, BadInputIsRejected) {
  const RowMatrixXd X = correlated_data(10, 5, 1);
  EXPECT_THROW(pca(X, 10), InvalidArgument);
  EXPECT_THROW(pca(X, 0), InvalidArgument);
  EXPECT_THROW(pca(X.topRows(2), 1), InvalidArgument);
  RowMatrixXd Xn = X;
  Xn(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(pca(Xn, 2), InvalidArgument);
}
