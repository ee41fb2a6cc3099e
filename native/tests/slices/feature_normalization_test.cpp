#include "brdfmix/slices/feature_normalization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "brdfmix/base/error.h"
#include "clustering_test_util.h"

using namespace brdfmix;

TEST(FeatureNormalization, ZScoreMatchesClosedFormPopulationStd) {
  RowMatrixXd X(3, 2);
  X << 1, 10, 2, 20, 3, 60;
  const RowMatrixXd Z = zscore_features(X);
  const double s0 = std::sqrt(2.0 / 3.0);  // population std of {1, 2, 3}
  EXPECT_NEAR(Z(0, 0), -1 / s0, 1e-15);
  EXPECT_NEAR(Z(1, 0), 0.0, 1e-15);
  EXPECT_NEAR(Z(2, 0), 1 / s0, 1e-15);
  const double m1 = 30, s1 = std::sqrt((400.0 + 100.0 + 900.0) / 3.0);
  EXPECT_NEAR(Z(0, 1), (10 - m1) / s1, 1e-15);
  EXPECT_NEAR(Z(2, 1), (60 - m1) / s1, 1e-15);
}

TEST(FeatureNormalization, ZScoreColumnsHaveZeroMeanUnitPopulationVariance) {
  const RowMatrixXd X = brdfmix_test::uniform(17, 50, -3.0, 40.0, 3);
  const RowMatrixXd Z = zscore_features(X);
  for (Eigen::Index f = 0; f < Z.cols(); ++f) {
    EXPECT_NEAR(Z.col(f).mean(), 0.0, 1e-13);
    EXPECT_NEAR(Z.col(f).squaredNorm() / 17.0, 1.0, 1e-12);
  }
}

TEST(FeatureNormalization, ZeroSpreadFeaturesBecomeExactlyZero) {
  RowMatrixXd X(4, 3);
  X << 0.1, 5, 1, 0.1, 5, 2, 0.1, 5, 3, 0.1, 5, 4;
  // Spread at the rounding level of the mean also counts as zero spread.
  X(2, 1) = std::nextafter(5.0, 10.0);
  const RowMatrixXd Z = zscore_features(X);
  for (Eigen::Index i = 0; i < 4; ++i) {
    EXPECT_EQ(Z(i, 0), 0.0);
    EXPECT_EQ(Z(i, 1), 0.0);
  }
  EXPECT_GT(Z(3, 2), 1.0);
}

TEST(FeatureNormalization, LogRelativeUsesPerFeatureMedian) {
  RowMatrixXd X(4, 2);  // even N: median = mean of the two middle values
  X << 1, 0, 9, 0, 3, 2, 5, 7;
  const double eps = 1e-3;
  const RowMatrixXd Y = log_relative_features(X, eps);
  const double med0 = (3.0 + 5.0) / 2, med1 = (0.0 + 2.0) / 2;
  for (Eigen::Index i = 0; i < 4; ++i) {
    EXPECT_NEAR(Y(i, 0), std::log((X(i, 0) + eps) / (med0 + eps)), 1e-14);
    EXPECT_NEAR(Y(i, 1), std::log((X(i, 1) + eps) / (med1 + eps)), 1e-14);
  }
  RowMatrixXd odd(3, 1);
  odd << 4, 1, 2;
  const RowMatrixXd Yo = log_relative_features(odd, 0.5);
  EXPECT_NEAR(Yo(2, 0), 0.0, 1e-15);  // the median material maps to 0
  EXPECT_NEAR(Yo(0, 0), std::log(4.5 / 2.5), 1e-15);
}

TEST(FeatureNormalization, NoneCopiesAndNamesParse) {
  const RowMatrixXd X = brdfmix_test::uniform(5, 4, 0, 1, 9);
  EXPECT_EQ(normalize_features(X, FeatureNormalization::kNone), X);
  EXPECT_EQ(feature_normalization_from_string("zscore"), FeatureNormalization::kZScore);
  EXPECT_EQ(feature_normalization_from_string("log_relative"), FeatureNormalization::kLogRelative);
  EXPECT_EQ(feature_normalization_from_string("none"), FeatureNormalization::kNone);
  EXPECT_EQ(normalize_features(X, FeatureNormalization::kZScore), zscore_features(X));
}

TEST(FeatureNormalization, BadInputThrowsInvalidArgument) {
  RowMatrixXd X = brdfmix_test::uniform(5, 4, 0, 1, 9);
  X(3, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    zscore_features(X);
    FAIL() << "NaN accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("material 3, feature 2"), std::string::npos) << e.what();
  }
  X(3, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(log_relative_features(X), InvalidArgument);
  RowMatrixXd neg = brdfmix_test::uniform(5, 4, 0, 1, 9);
  neg(1, 1) = -0.5;
  try {
    log_relative_features(neg, 1e-3);
    FAIL() << "value below -eps accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("material 1, feature 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(log_relative_features(brdfmix_test::uniform(5, 4, 0, 1, 9), 0.0), InvalidArgument);
  EXPECT_THROW(feature_normalization_from_string("minmax"), InvalidArgument);
  EXPECT_THROW(zscore_features(RowMatrixXd(0, 3)), InvalidArgument);
}

TEST(FeatureNormalization, ZScoreInPlaceEqualsTheCopyingVersionAcrossColumnBlocks) {
  // 9000 columns: several of parallel_for's 4096-column blocks, plus a constant column.
  RowMatrixXd X = brdfmix_test::uniform(7, 9000, -3, 5, 11);
  X.col(4100).setConstant(2.5);
  const RowMatrixXd expected = zscore_features(X);
  zscore_features_in_place(X);
  EXPECT_EQ(X, expected);
  EXPECT_EQ(X.col(4100).cwiseAbs().maxCoeff(), 0.0);
  RowMatrixXd bad = brdfmix_test::uniform(3, 4, 0, 1, 1);
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(zscore_features_in_place(bad), InvalidArgument);
}
