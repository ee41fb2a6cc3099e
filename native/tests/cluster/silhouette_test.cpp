#include "brdfmix/cluster/silhouette.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "brdfmix/base/error.h"
#include "brdfmix/slices/pairwise_distances.h"
#include "clustering_test_util.h"

using namespace brdfmix;

namespace {
// Naive Rousseeuw silhouette written from the definition (scikit-learn conventions).
Eigen::VectorXd naive_silhouette(const Eigen::MatrixXd& D, const Eigen::VectorXi& labels) {
  const Eigen::Index n = D.rows();
  Eigen::VectorXd s(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double a = 0;
    int own = 0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i && labels(j) == labels(i)) {
        a += D(i, j);
        ++own;
      }
    if (own == 0) {
      s(i) = 0;
      continue;
    }
    a /= own;
    double b = std::numeric_limits<double>::infinity();
    for (Eigen::Index c = 0; c < n; ++c) {  // each other label, via its first member
      if (labels(c) == labels(i)) continue;
      bool first = true;
      for (Eigen::Index q = 0; q < c; ++q)
        if (labels(q) == labels(c)) first = false;
      if (!first) continue;
      double sum = 0;
      int cnt = 0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (labels(j) == labels(c)) {
          sum += D(i, j);
          ++cnt;
        }
      b = std::min(b, sum / cnt);
    }
    s(i) = (b - a) / std::max(a, b);
  }
  return s;
}
}  // namespace

TEST(Silhouette, MatchesNaiveDefinition) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(37, 6, 0, 1, 12));
  std::mt19937 rng(4);
  for (int k : {2, 3, 7, 20, 36}) {
    Eigen::VectorXi labels(37);
    for (Eigen::Index i = 0; i < 37; ++i) labels(i) = static_cast<int>(i % k);  // every cluster non-empty
    std::shuffle(labels.data(), labels.data() + 37, rng);
    const Eigen::VectorXd s = silhouette_samples(D, labels), r = naive_silhouette(D, labels);
    EXPECT_LT((s - r).cwiseAbs().maxCoeff(), 1e-14) << "k " << k;
    EXPECT_NEAR(silhouette_score(D, labels), r.mean(), 1e-14);
  }
}

TEST(Silhouette, SingletonClusterScoresZeroAndLabelValuesDoNotMatter) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(10, 3, 0, 1, 2));
  Eigen::VectorXi labels(10), renamed(10);
  labels << 0, 0, 0, 1, 1, 1, 1, 2, 2, 3;  // material 9 alone
  const Eigen::VectorXd s = silhouette_samples(D, labels);
  EXPECT_EQ(s(9), 0.0);
  for (Eigen::Index i = 0; i < 10; ++i) renamed(i) = labels(i) * -7 + 100;
  EXPECT_EQ(silhouette_samples(D, renamed), s);
  EXPECT_LT((s - naive_silhouette(D, labels)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Silhouette, WellSeparatedClustersScoreNearOne) {
  RowMatrixXd C(2, 2);
  C << 0, 0, 1000, 0;
  Eigen::VectorXi truth;
  const RowMatrixXd X = brdfmix_test::blobs(C, 5, 1.0, 7, &truth);
  const Eigen::VectorXd s = silhouette_samples(pairwise_distances(X), truth);
  EXPECT_GT(s.minCoeff(), 0.98);
  EXPECT_LE(s.maxCoeff(), 1.0);
}

TEST(Silhouette, DefinedOnlyFor2ToNMinus1Clusters) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(5, 2, 0, 1, 3));
  Eigen::VectorXi one = Eigen::VectorXi::Zero(5), all(5), wrong(4);
  all << 0, 1, 2, 3, 4;
  wrong << 0, 1, 0, 1;
  try {
    silhouette_score(D, one);
    FAIL() << "k = 1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("got 1 clusters"), std::string::npos) << e.what();
  }
  EXPECT_THROW(silhouette_score(D, all), InvalidArgument);
  EXPECT_THROW(silhouette_samples(D, wrong), InvalidArgument);
}

TEST(Silhouette, ScoreOfRowsIsTheNaiveMeanOverThoseRows) {
  const Eigen::MatrixXd D = pairwise_distances(brdfmix_test::uniform(41, 5, 0, 1, 21));
  Eigen::VectorXi labels(41);
  for (Eigen::Index i = 0; i < 41; ++i) labels(i) = static_cast<int>((i * 7) % 6);
  const Eigen::VectorXd r = naive_silhouette(D, labels);
  const std::vector<Eigen::Index> rows{0, 3, 4, 17, 29, 40};
  double want = 0;
  for (Eigen::Index i : rows) want += r(i);
  EXPECT_NEAR(silhouette_score_of_rows(D, labels, rows), want / double(rows.size()), 1e-14);
  std::vector<Eigen::Index> all(41);
  for (Eigen::Index i = 0; i < 41; ++i) all[std::size_t(i)] = i;
  EXPECT_NEAR(silhouette_score_of_rows(D, labels, all), silhouette_score(D, labels), 1e-15);
  EXPECT_THROW(silhouette_score_of_rows(D, labels, {}), InvalidArgument);
  EXPECT_THROW(silhouette_score_of_rows(D, labels, {41}), InvalidArgument);
}
