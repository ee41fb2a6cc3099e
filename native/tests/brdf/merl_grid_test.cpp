#include "brdfmix/brdf/merl_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace brdfmix;

TEST(MerlGrid, HalfDiffRoundTripsThroughDirections) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 1000; ++n) {
    const double th = u(rng) * merl::kPi / 2, ph = (u(rng) * 2 - 1) * merl::kPi;
    const double td = u(rng) * merl::kPi / 2, pd = (u(rng) * 2 - 1) * merl::kPi;
    double wi[3], wo[3];
    merl::directions_from_half_diff(th, ph, td, pd, wi, wo);
    const auto r = merl::half_diff_from_directions(wi, wo);
    EXPECT_NEAR(r.theta_h, th, 1e-7);
    EXPECT_NEAR(r.theta_d, td, 1e-7);
    if (th > 1e-3) {
      EXPECT_NEAR(std::remainder(r.phi_h - ph, 2 * merl::kPi), 0.0, 1e-6);
    }
    if (td > 1e-3) {
      EXPECT_NEAR(std::remainder(r.phi_d - pd, 2 * merl::kPi), 0.0, 1e-6);
    }
  }
}

TEST(MerlGrid, SpecularConfigurationHasZeroHalfAngle) {
  const double wi[3] = {std::sin(0.4), 0, std::cos(0.4)};
  const double wo[3] = {-std::sin(0.4), 0, std::cos(0.4)};
  const auto r = merl::half_diff_from_directions(wi, wo);
  EXPECT_NEAR(r.theta_h, 0.0, 1e-12);
  EXPECT_NEAR(r.theta_d, 0.4, 1e-12);
}

TEST(MerlGrid, BinCoordinatesInvertBinAngles) {
  for (int i = 0; i < merl::kThetaH; ++i) EXPECT_NEAR(merl::theta_h_coord(merl::theta_h_of_bin(i)), i, 1e-9);
  for (int j = 0; j < merl::kThetaD; ++j) EXPECT_NEAR(merl::theta_d_coord(merl::theta_d_of_bin(j)), j, 1e-9);
  for (int k = 0; k < merl::kPhiD; ++k) EXPECT_NEAR(merl::phi_d_coord(merl::phi_d_of_bin(k)), k, 1e-9);
  EXPECT_NEAR(merl::phi_d_coord(-0.5 * merl::kPi), 90.0, 1e-9);  // reciprocity fold
}
