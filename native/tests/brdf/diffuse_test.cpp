#include "brdfmix/brdf/diffuse.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/albedo.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(OrenNayar, ZeroSigmaIsLambert) {
  const OrenNayarBrdf on({0.3, 0.6, 0.9}, 0.0);
  const double wi[3] = {0.6, 0.0, 0.8}, wo[3] = {-0.28, 0.0, 0.96};
  double rgb[3];
  ASSERT_TRUE(on.eval(wi, wo, rgb));
  EXPECT_NEAR(rgb[1], 0.6 / kPi, 1e-15);
  EXPECT_DOUBLE_EQ(on.normalisation(), 1.0);
}

TEST(OrenNayar, MatchesTheTrigonometricFormula) {
  const double sigma = 0.5, s2 = sigma * sigma;
  const double a = 1 - 0.5 * s2 / (s2 + 0.33), b = 0.45 * s2 / (s2 + 0.09);
  const OrenNayarBrdf on({1, 1, 1}, sigma);
  for (double ti : {0.2, 0.9, 1.3})
    for (double to : {0.1, 0.7, 1.4})
      for (double dphi : {0.0, 0.8, 2.0}) {
        const double wi[3] = {std::sin(ti) * std::cos(dphi), std::sin(ti) * std::sin(dphi), std::cos(ti)};
        const double wo[3] = {std::sin(to), 0, std::cos(to)};
        const double al = std::max(ti, to), be = std::min(ti, to);
        const double expected =
            on.normalisation() / kPi * (a + b * std::max(0.0, std::cos(dphi)) * std::sin(al) * std::tan(be));
        double rgb[3];
        ASSERT_TRUE(on.eval(wi, wo, rgb));
        EXPECT_NEAR(rgb[0], expected, 1e-13);
      }
}

TEST(OrenNayar, NormalisedAlbedoNeverExceedsOne) {
  for (double sigma : {0.3, 0.6, 1.0, 1.5}) {
    const OrenNayarBrdf on({1, 1, 1}, sigma);
    EXPECT_GT(on.normalisation(), 0.5);
    EXPECT_LE(on.normalisation(), 1.0);
    for (double deg = 0; deg < 90; deg += 1.0)
      EXPECT_LE(directional_albedo(on, deg * kPi / 180, 48)[0], 1.0) << sigma << " " << deg;
  }
}

TEST(Diffuse, RejectsOutOfRangeAlbedo) {
  EXPECT_THROW(LambertBrdf({0.5, 1.2, 0.5}), InvalidArgument);
  EXPECT_THROW(OrenNayarBrdf({0.5, 0.5, -0.1}, 0.3), InvalidArgument);
  EXPECT_THROW(OrenNayarBrdf({0.5, 0.5, 0.5}, -1), InvalidArgument);
  try {
    LambertBrdf({0.5, 0.5, 2.0});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("channel 2"), std::string::npos);
  }
}
