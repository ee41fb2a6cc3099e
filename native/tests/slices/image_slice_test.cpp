#include "brdfmix/slices/image_slice.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"

using namespace brdfmix;

namespace {
SlicePlane plane_from(float (*f)(int td, int th, int c)) {
  SlicePlane p;
  for (int td = 0; td < 90; ++td)
    for (int th = 0; th < 90; ++th)
      for (int c = 0; c < 3; ++c) p.rgb[(std::size_t(td) * 90 + th) * 3 + c] = f(td, th, c);
  return p;
}
}  // namespace

TEST(ImageSlice, NativeIsThePlaneUnchanged) {
  const SlicePlane p = plane_from([](int td, int th, int c) { return float(td * 1000 + th * 10 + c); });
  const ImageSlice s = make_image_slice(p, SliceSpec{0});
  EXPECT_EQ(s.rows, 90);
  EXPECT_EQ(s.cols, 90);
  EXPECT_EQ(s.rgb, p.rgb);
}

TEST(ImageSlice, UniformReproducesAFunctionLinearInBinCoordinates) {
  // Bilinear interpolation is exact for data linear in (theta_d bin, theta_h bin).
  const SlicePlane p = plane_from([](int td, int th, int c) { return float(2 * td + 3 * th + c); });
  const int n = 64;
  const ImageSlice s = make_image_slice(p, SliceSpec{n});
  for (int r = 0; r < n; ++r)
    for (int col = 0; col < n; ++col) {
      const double angle_d = double(r) / (n - 1) * merl::kPi / 2, angle_h = double(col) / (n - 1) * merl::kPi / 2;
      const double y = std::min(89.0, merl::theta_d_coord(angle_d)), x = std::min(89.0, merl::theta_h_coord(angle_h));
      EXPECT_NEAR(s.rgb[(std::size_t(r) * n + col) * 3 + 1], 2 * y + 3 * x + 1, 1e-3);
    }
}

TEST(ImageSlice, UniformSkipsInvalidCornersAndMarksEmptyPixels) {
  SlicePlane p = plane_from([](int, int, int) { return 2.0f; });
  for (int td = 0; td < 90; ++td) {
    p.valid[std::size_t(td) * 90 + 0] = 0;  // theta_h = 0 column invalid
    for (int c = 0; c < 3; ++c) p.rgb[(std::size_t(td) * 90) * 3 + c] = 1e9f;
  }
  const ImageSlice s = make_image_slice(p, SliceSpec{16});
  EXPECT_FALSE(s.valid[0]);  // theta_h = 0 exactly: only the invalid column contributes
  for (std::size_t i = 0; i < s.valid.size(); ++i)
    if (s.valid[i]) {
      EXPECT_FLOAT_EQ(s.rgb[i * 3], 2.0f);
    }
}

TEST(ImageSlice, ResolutionOutOfRangeIsRefused) {
  SlicePlane p;
  EXPECT_THROW(make_image_slice(p, SliceSpec{1}), InvalidArgument);
  EXPECT_THROW(make_image_slice(p, SliceSpec{5000}), InvalidArgument);
}
