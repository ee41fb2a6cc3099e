#include "brdfmix/brdf/sheen.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/albedo.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(CharlieSheen, DistributionProjectsToUnitArea) {
  for (double alpha : {0.1, 0.3, 0.7, 1.0}) {
    const int n = 200000;
    double s = 0;
    for (int i = 0; i < n; ++i) {  // midpoint in theta
      const double th = (i + 0.5) / n * (kPi / 2);
      s += charlie_d(alpha, std::cos(th)) * std::cos(th) * std::sin(th);
    }
    EXPECT_NEAR(2 * kPi * s * (kPi / 2) / n, 1.0, 1e-6) << alpha;
  }
}

TEST(CharlieSheen, PeaksAtGrazingHalfVectorsAndConservesEnergy) {
  const CharlieSheenBrdf sheen({0.9, 0.5, 0.2}, 0.3);
  EXPECT_GT(sheen.normalisation(), 0.0);
  EXPECT_LE(sheen.normalisation(), 1.0);
  double at_normal[3], at_grazing[3];
  const double n[3] = {0, 0, 1};
  // Two grazing directions 2.5 rad apart in azimuth: their half vector is far from the normal.
  const double gi[3] = {std::sin(1.4), 0, std::cos(1.4)};
  const double go[3] = {std::sin(1.4) * std::cos(2.5), std::sin(1.4) * std::sin(2.5), std::cos(1.4)};
  ASSERT_TRUE(sheen.eval(n, n, at_normal));
  ASSERT_TRUE(sheen.eval(gi, go, at_grazing));
  EXPECT_DOUBLE_EQ(at_normal[0], 0.0);  // h = n: sin(theta_h) = 0
  EXPECT_GT(at_grazing[0], 0.1);
  for (double deg = 0; deg < 90; deg += 2)
    for (double a : directional_albedo(sheen, deg * kPi / 180, 64)) EXPECT_LE(a, 0.9) << deg;
}

TEST(RetroReflection, PeaksAtWiEqualsWoAndIsBoundedByItsColour) {
  const RetroReflectionBrdf retro({0.5, 0.3, 1.0}, 10);
  const double w[3] = {std::sin(0.8), 0, std::cos(0.8)};
  double peak[3];
  ASSERT_TRUE(retro.eval(w, w, peak));
  EXPECT_NEAR(peak[0], 0.5 * 11 / (2 * kPi), 1e-14);
  // At normal view the whole lobe is above the horizon: albedo = c (m + 1) / (m + 2) exactly.
  const auto a0 = directional_albedo(retro, 0.0, 64);
  EXPECT_NEAR(a0[0], 0.5 * 11.0 / 12.0, 1e-6);
  EXPECT_NEAR(a0[2], 11.0 / 12.0, 1e-6);
  double previous = 2;
  for (double deg = 0; deg < 90; deg += 3) {
    const auto a = directional_albedo(retro, deg * kPi / 180, 64);
    EXPECT_LE(a[2], 1.0);
    EXPECT_LE(a[0], 0.5);
    EXPECT_LT(a[2], previous + 1e-9) << deg;  // more of the lobe falls below the horizon
    previous = a[2];
  }
  EXPECT_THROW(RetroReflectionBrdf({0.5, 0.5, 0.5}, 0.5), InvalidArgument);
  EXPECT_THROW(CharlieSheenBrdf({0.5, 0.5, 0.5}, 0.0), InvalidArgument);
}
