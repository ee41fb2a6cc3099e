#include "brdfmix/render/tone_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

TEST(ToneMap, EndpointsAndClamp) {
  const float in[6] = {
      0.0f, 1.0f, -0.5f, 7.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()};
  const auto out = brdfmix::tone_map_srgb(in, 6, 0.0f);
  ASSERT_EQ(out.size(), 6u);
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_FLOAT_EQ(out[1], 1.0f);
  EXPECT_EQ(out[2], 0.0f);
  EXPECT_EQ(out[3], 1.0f);
  EXPECT_EQ(out[4], 0.0f);
  EXPECT_EQ(out[5], 1.0f);
}

TEST(ToneMap, SrgbCurveValues) {
  // IEC 61966-2-1: 12.92 x below 0.0031308, 1.055 x^(1/2.4) - 0.055 above; continuous at the knee.
  EXPECT_NEAR(brdfmix::srgb_oetf(0.5), 1.055 * std::pow(0.5, 1 / 2.4) - 0.055, 1e-12);
  EXPECT_NEAR(brdfmix::srgb_oetf(0.5), 0.735357, 1e-6);
  EXPECT_NEAR(brdfmix::srgb_oetf(0.18), 0.461356, 1e-6);
  EXPECT_NEAR(brdfmix::srgb_oetf(0.001), 0.01292, 1e-12);
  EXPECT_NEAR(brdfmix::srgb_oetf(0.0031308), 0.0404500, 1e-6);
  EXPECT_NEAR(brdfmix::srgb_oetf(0.0031308 + 1e-9), brdfmix::srgb_oetf(0.0031308 - 1e-9), 1e-6);
  // Monotone.
  double prev = -1;
  for (int i = 0; i <= 1000; ++i) {
    const double v = brdfmix::srgb_oetf(i / 1000.0);
    EXPECT_GT(v, prev);
    prev = v;
  }
}

TEST(ToneMap, ExposureIsInStops) {
  const float a[1] = {0.25f}, b[1] = {0.5f};
  EXPECT_FLOAT_EQ(brdfmix::tone_map_srgb(a, 1, 1.0f)[0], brdfmix::tone_map_srgb(b, 1, 0.0f)[0]);
  EXPECT_FLOAT_EQ(brdfmix::tone_map_srgb(b, 1, -1.0f)[0], brdfmix::tone_map_srgb(a, 1, 0.0f)[0]);
}

TEST(ToneMap, ImageKeepsAlpha) {
  brdfmix::Image img;
  img.width = 2;
  img.height = 1;
  img.channels = 4;
  img.pixels = {0.5f, 0.25f, 2.0f, 0.3f, 0.0f, 1.0f, 0.1f, 1.0f};
  const brdfmix::Image out = brdfmix::tone_map_srgb(img, 1.0f);
  EXPECT_EQ(out.width, 2);
  EXPECT_EQ(out.channels, 4);
  EXPECT_FLOAT_EQ(out.pixels[3], 0.3f);
  EXPECT_FLOAT_EQ(out.pixels[7], 1.0f);
  EXPECT_FLOAT_EQ(out.pixels[0], 1.0f);  // 0.5 * 2 = 1
  EXPECT_NEAR(out.pixels[1], brdfmix::srgb_oetf(0.5), 1e-6);
  EXPECT_NEAR(out.pixels[6], brdfmix::srgb_oetf(0.2), 1e-6);
}

}  // namespace
