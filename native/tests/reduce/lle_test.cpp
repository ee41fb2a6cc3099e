#include "brdfmix/reduce/lle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "brdfmix/base/error.h"

using namespace brdfmix;

namespace {

RowMatrixXd swiss_roll(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RowMatrixXd X(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = 1.5 * 3.14159 * (1 + 2 * u(rng)), h = 10 * u(rng);
    X.row(i) << t * std::cos(t), h, t * std::sin(t);
  }
  return X;
}

// The oracle: LLE written out from its definition, straight on the data (local differences
// Z = X[nbrs] - x_i, no Gram-matrix shortcut), with a full sort for the neighbours.
Eigen::MatrixXd reference_M(const RowMatrixXd& X, int k, double reg) {
  const int n = static_cast<int>(X.rows());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> c;
    for (int j = 0; j < n; ++j)
      if (j != i) c.emplace_back((X.row(j) - X.row(i)).squaredNorm(), j);
    std::sort(c.begin(), c.end());
    Eigen::MatrixXd Z(k, X.cols());
    for (int r = 0; r < k; ++r) Z.row(r) = X.row(c[r].second) - X.row(i);
    Eigen::MatrixXd C = Z * Z.transpose();
    C.diagonal().array() += reg * C.trace();
    Eigen::VectorXd w = C.fullPivLu().solve(Eigen::VectorXd::Ones(k));
    w /= w.sum();
    for (int r = 0; r < k; ++r) W(i, c[r].second) = w(r);
  }
  const Eigen::MatrixXd IW = Eigen::MatrixXd::Identity(n, n) - W;
  return IW.transpose() * IW;
}

}  // namespace

TEST(Lle, MatchesTheDefinitionWrittenOut) {
  const RowMatrixXd X = swiss_roll(80, 2);
  for (int k : {5, 10}) {
    const LleResult r = lle(X, 2, k, 1e-3);
    const Eigen::MatrixXd M = reference_M(X, k, 1e-3);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
    // Bottom eigenvectors skipping the constant one; compare up to sign.
    for (int c = 0; c < 2; ++c) {
      const Eigen::VectorXd ref = es.eigenvectors().col(c + 1);
      const double s = ref.dot(r.embedding.col(c)) >= 0 ? 1.0 : -1.0;
      EXPECT_LT((r.embedding.col(c) - s * ref).cwiseAbs().maxCoeff(), 1e-7) << "k=" << k << " c=" << c;
    }
    EXPECT_NEAR(r.reconstruction_error, es.eigenvalues()(1) + es.eigenvalues()(2), 1e-10);
    // The error is what the embedding costs: trace(Y^T M Y).
    EXPECT_NEAR(r.reconstruction_error, (r.embedding.transpose() * M * r.embedding).trace(), 1e-10);
  }
}

TEST(Lle, EmbeddingIsOrthonormalAndCentred) {
  const LleResult r = lle(swiss_roll(60, 5), 3, 8);
  EXPECT_LT((r.embedding.transpose() * r.embedding - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT(r.embedding.colwise().sum().cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Lle, InvariantToRotationTranslationAndScale) {
  // Barycentric weights are invariant to similarity transforms (reg scales with the trace).
  const RowMatrixXd X = swiss_roll(50, 9);
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const RowMatrixXd X2 = ((3.5 * X * R.transpose()).rowwise() + Eigen::RowVector3d(10, -4, 2)).eval();
  const LleResult a = lle(X, 2, 7), b = lle(X2, 2, 7);
  EXPECT_LT((a.embedding - b.embedding).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_NEAR(a.reconstruction_error, b.reconstruction_error, 1e-10);
}

TEST(Lle, BadInputIsRejected) {
  const RowMatrixXd X = swiss_roll(10, 1);
  EXPECT_THROW(lle(X, 10, 4), InvalidArgument);
  EXPECT_THROW(lle(X, 2, 10), InvalidArgument);
  EXPECT_THROW(lle(X, 2, 0), InvalidArgument);
  EXPECT_THROW(lle(X, 2, 4, 0.0), InvalidArgument);
  EXPECT_THROW(lle(X.topRows(2), 1, 1), InvalidArgument);
}
