#include "brdfmix/slices/image_slice.h"

#include <algorithm>
#include <cmath>

#include "brdfmix/base/error.h"

namespace brdfmix {
namespace {

// Bin coordinate of a uniform sample u in [0, 1] of [0, 90] deg, clamped to the last bin start
// (angles past the last bin start take its value, as MERL's reader does).
double clamp_coord(double coord, int bins) { return std::clamp(coord, 0.0, double(bins - 1)); }

}  // namespace

ImageSlice make_image_slice(const SlicePlane& plane, const SliceSpec& spec) {
  ImageSlice out;
  if (spec.is_native()) {
    out.rows = merl::kThetaD;
    out.cols = merl::kThetaH;
    out.rgb = plane.rgb;
    out.valid = plane.valid;
    return out;
  }
  const int n = spec.resolution;
  if (n < 2 || n > 4096)
    throw InvalidArgument("uniform slice resolution must be between 2 and 4096, got " + std::to_string(n));
  out.rows = out.cols = n;
  out.rgb.assign(std::size_t(n) * n * 3, 0.0f);
  out.valid.assign(std::size_t(n) * n, 0);
  // Column and row positions are separable: precompute them.
  std::vector<int> x0(n), y0(n);
  std::vector<double> fx(n), fy(n);
  for (int k = 0; k < n; ++k) {
    const double angle = double(k) / (n - 1) * (merl::kPi / 2);
    const double x = clamp_coord(merl::theta_h_coord(angle), merl::kThetaH);
    const double y = clamp_coord(merl::theta_d_coord(angle), merl::kThetaD);
    x0[k] = std::min(int(x), merl::kThetaH - 2);
    y0[k] = std::min(int(y), merl::kThetaD - 2);
    fx[k] = x - x0[k];
    fy[k] = y - y0[k];
  }
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      double acc[3] = {0, 0, 0}, wsum = 0;
      for (int b = 0; b < 2; ++b)
        for (int a = 0; a < 2; ++a) {
          const double w = (a ? fx[c] : 1 - fx[c]) * (b ? fy[r] : 1 - fy[r]);
          if (w <= 0) continue;
          const std::size_t px = std::size_t(y0[r] + b) * merl::kThetaH + (x0[c] + a);
          if (!plane.valid[px]) continue;
          wsum += w;
          for (int ch = 0; ch < 3; ++ch) acc[ch] += w * plane.rgb[px * 3 + ch];
        }
      const std::size_t o = std::size_t(r) * n + c;
      if (wsum > 0) {
        out.valid[o] = 1;
        for (int ch = 0; ch < 3; ++ch) out.rgb[o * 3 + ch] = float(acc[ch] / wsum);
      }
    }
  return out;
}

}  // namespace brdfmix
