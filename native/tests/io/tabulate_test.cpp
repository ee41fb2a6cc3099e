#include "brdfmix/io/tabulate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "brdfmix/brdf/diffuse.h"
#include "brdfmix/brdf/microfacet.h"
#include "brdfmix/io/material.h"

using namespace brdfmix;

TEST(Tabulate, LambertTableIsConstantAndHorizonSamplesAreInvalid) {
  const LambertBrdf lambert({0.25, 0.5, 0.75});
  const TabularBrdf t = tabulate(lambert);
  std::size_t invalid = 0;
  for (int th = 0; th < merl::kThetaH; ++th)
    for (int td = 0; td < merl::kThetaD; ++td)
      for (int pd = 0; pd < merl::kPhiD; ++pd) {
        const std::size_t s = merl::sample_index(th, td, pd);
        double wi[3], wo[3];
        merl::directions_from_half_diff(merl::theta_h_of_bin(th), 0, merl::theta_d_of_bin(td), merl::phi_d_of_bin(pd),
                                        wi, wo);
        const bool physical = wi[2] > 0 && wo[2] > 0;
        ASSERT_EQ(bool(t.valid[s]), physical) << th << " " << td << " " << pd;
        if (!physical) {
          ++invalid;
          for (int c = 0; c < 3; ++c) ASSERT_EQ(t.at(c, s), 0.0f);
          continue;
        }
        ASSERT_EQ(t.at(0, s), float(0.25 / merl::kPi));
        ASSERT_EQ(t.at(2, s), float(0.75 / merl::kPi));
      }
  // The grid covers theta_h + theta_d > 90 deg configurations; a good share is below the horizon.
  EXPECT_GT(invalid, merl::kSamples / 10);
  EXPECT_EQ(t.valid_count() + invalid, merl::kSamples);
  // Normal incidence (theta_h = theta_d = 0) is always valid.
  EXPECT_TRUE(t.valid[merl::sample_index(0, 0, 0)]);
}

TEST(Tabulate, PlaneEqualsThePhiD90PlaneOfTheFullTable) {
  const GgxConductorBrdf copper(0.09, {0.27105, 0.67693, 1.3164}, {3.6092, 2.6248, 2.2921});
  const TabularBrdf t = tabulate(copper);
  const SlicePlane from_table = slice_plane_of(t);
  const SlicePlane plane = tabulate_plane(copper);
  ASSERT_EQ(plane.rgb.size(), from_table.rgb.size());
  EXPECT_EQ(0, std::memcmp(plane.rgb.data(), from_table.rgb.data(), plane.rgb.size() * sizeof(float)));
  EXPECT_EQ(plane.valid, from_table.valid);
}

TEST(Tabulate, ValuesAreTheModelAtBinStarts) {
  const GgxDielectricBrdf coat(0.04, 1.5);
  const TabularBrdf t = tabulate(coat);
  for (int th : {0, 1, 10, 45, 80})
    for (int td : {0, 5, 30, 60})
      for (int pd : {0, 33, 90, 179}) {
        double wi[3], wo[3], rgb[3];
        merl::directions_from_half_diff(merl::theta_h_of_bin(th), 0, merl::theta_d_of_bin(td), merl::phi_d_of_bin(pd),
                                        wi, wo);
        const std::size_t s = merl::sample_index(th, td, pd);
        if (wi[2] <= 0 || wo[2] <= 0) {
          EXPECT_FALSE(t.valid[s]);
          continue;
        }
        ASSERT_TRUE(coat.eval(wi, wo, rgb));
        EXPECT_EQ(t.at(1, s), float(rgb[1]));
      }
}

TEST(Tabulate, IsDeterministic) {
  const OrenNayarBrdf on({0.6, 0.4, 0.2}, 0.5);
  const TabularBrdf a = tabulate(on), b = tabulate(on);
  EXPECT_EQ(0, std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)));
  EXPECT_EQ(a.valid, b.valid);
}

namespace {
// A model that declines some configurations and returns NaN in others.
struct Partial : BrdfEvaluator {
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    (void)wo;
    if (wi[0] > 0.5) return false;
    rgb[0] = rgb[1] = rgb[2] = wi[1] > 0.5 ? std::nan("") : 1.0;
    return true;
  }
};
}  // namespace

TEST(Tabulate, DeclinedAndNonFiniteSamplesAreInvalid) {
  const SlicePlane p = tabulate_plane(Partial());
  std::size_t declined = 0;
  for (int td = 0; td < merl::kThetaD; ++td)
    for (int th = 0; th < merl::kThetaH; ++th) {
      double wi[3], wo[3];
      merl::directions_from_half_diff(merl::theta_h_of_bin(th), 0, merl::theta_d_of_bin(td), merl::kPi / 2, wi, wo);
      const bool ok = wi[2] > 0 && wo[2] > 0 && wi[0] <= 0.5 && wi[1] <= 0.5;
      const std::size_t px = std::size_t(td) * merl::kThetaH + th;
      EXPECT_EQ(bool(p.valid[px]), ok) << th << " " << td;
      if (!ok) {
        ++declined;
        EXPECT_EQ(p.rgb[px * 3], 0.0f);
      }
    }
  EXPECT_GT(declined, 100u);
}
