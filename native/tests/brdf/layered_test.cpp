#include "brdfmix/brdf/layered.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/albedo.h"
#include "brdfmix/brdf/diffuse.h"
#include "brdfmix/brdf/microfacet.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(Layered, CoatOverLambertConservesEnergyExactly) {
  // Albedo = E_coat(theta_o) + (1 - E_coat(theta_o)) rho with the Lambertian coupling; E_coat is
  // measured here on the coat alone.
  auto coat = std::make_shared<GgxDielectricBrdf>(0.09, 1.5);
  const Rgb rho{0.9, 0.5, 0.1};
  auto layered = LayeredBrdf::over_lambert(coat, rho);
  for (double deg : {0.0, 20.0, 45.0, 70.0, 85.0}) {
    const double t = deg * kPi / 180;
    const double e = directional_albedo(*coat, t, 64)[0];
    const auto a = directional_albedo(*layered, t, 64);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], e + (1 - e) * rho[c], 2e-4) << deg << " " << c;
  }
}

TEST(Layered, WhiteFurnaceOverAWhiteBaseStaysBelowOne) {
  auto coat = std::make_shared<GgxDielectricBrdf>(0.01, 1.5);
  auto white = LayeredBrdf::over_lambert(coat, {1, 1, 1});
  auto metal = std::make_shared<GgxConductorBrdf>(0.2, Rgb{1.3456, 0.96521, 0.61722}, Rgb{7.4746, 6.3995, 5.3031});
  auto over_metal = LayeredBrdf::over(coat, metal);
  for (double deg = 0; deg < 90; deg += 2) {
    const double t = deg * kPi / 180;
    const auto a = directional_albedo(*white, t, 64);
    EXPECT_LE(a[0], 1.0 + 1e-4) << deg;  // interpolation of E between nodes (layered.h)
    EXPECT_GT(a[0], 0.995) << deg;       // white base + coat lose almost nothing
    for (double v : directional_albedo(*over_metal, t, 64)) EXPECT_LE(v, 1.0) << deg;
  }
}

TEST(Layered, CouplingIsReciprocal) {
  auto layered = LayeredBrdf::over(std::make_shared<GgxDielectricBrdf>(0.2, 1.6),
                                   std::make_shared<OrenNayarBrdf>(Rgb{0.5, 0.4, 0.3}, 0.4));
  const double wi[3] = {std::sin(1.2), 0, std::cos(1.2)};
  const double wo[3] = {std::sin(0.3) * std::cos(2.0), std::sin(0.3) * std::sin(2.0), std::cos(0.3)};
  double a[3], b[3];
  ASSERT_TRUE(layered->eval(wi, wo, a));
  ASSERT_TRUE(layered->eval(wo, wi, b));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-12 * a[c]);
  EXPECT_GT(layered->denominator()[0], 0.9);
  EXPECT_GT(layered->top_albedo(0, 0.0), layered->top_albedo(0, 1.0));  // Fresnel grows to grazing
}

TEST(SumBrdf, RejectsWeightsThatCreateEnergy) {
  auto l = std::make_shared<LambertBrdf>(Rgb{0.5, 0.5, 0.5});
  EXPECT_THROW(SumBrdf({}), InvalidArgument);
  EXPECT_THROW(SumBrdf({{{0.6, 0.6, 0.6}, l}, {{0.6, 0.1, 0.1}, l}}), InvalidArgument);
  EXPECT_THROW(SumBrdf({{{-0.1, 0.5, 0.5}, l}}), InvalidArgument);
  EXPECT_THROW(SumBrdf({{{0.5, 0.5, 0.5}, nullptr}}), InvalidArgument);
  EXPECT_NO_THROW(SumBrdf({{{0.5, 0.5, 0.5}, l}, {{0.5, 0.5, 0.5}, l}}));
  EXPECT_THROW(LayeredBrdf::over(nullptr, l), InvalidArgument);
}
