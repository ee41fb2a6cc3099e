#include "brdfmix/io/tabulate.h"

#include <cmath>

#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

// One sample: true and the float values when valid. Shared by both tabulations so the plane is
// bit-identical to the full table's phi_d = 90 deg plane.
bool sample(const BrdfEvaluator& brdf, int th, int td, int pd, float out[3]) {
  double wi[3], wo[3];
  merl::directions_from_half_diff(merl::theta_h_of_bin(th), 0.0, merl::theta_d_of_bin(td), merl::phi_d_of_bin(pd), wi,
                                  wo);
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  double rgb[3];
  if (!brdf.eval(wi, wo, rgb)) return false;
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(rgb[c])) return false;
    out[c] = float(rgb[c]);
    if (!std::isfinite(out[c])) return false;
  }
  return true;
}

}  // namespace

TabularBrdf tabulate(const BrdfEvaluator& brdf) {
  TabularBrdf table;
  const std::size_t rows = std::size_t(merl::kThetaH) * merl::kThetaD;
  parallel_for(
      rows,
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t r = begin; r < end; ++r) {
          const int th = int(r / merl::kThetaD), td = int(r % merl::kThetaD);
          for (int pd = 0; pd < merl::kPhiD; ++pd) {
            const std::size_t s = merl::sample_index(th, td, pd);
            float v[3];
            const bool ok = sample(brdf, th, td, pd, v);
            table.valid[s] = ok ? 1 : 0;
            for (int c = 0; c < 3; ++c) table.at(c, s) = ok ? v[c] : 0.0f;
          }
        }
      },
      /*min_chunk=*/64);
  return table;
}

SlicePlane tabulate_plane(const BrdfEvaluator& brdf) {
  SlicePlane plane;
  for (int td = 0; td < merl::kThetaD; ++td)
    for (int th = 0; th < merl::kThetaH; ++th) {
      const std::size_t px = std::size_t(td) * merl::kThetaH + th;
      float v[3];
      const bool ok = sample(brdf, th, td, SlicePlane::kPhiDBin, v);
      plane.valid[px] = ok ? 1 : 0;
      for (int c = 0; c < 3; ++c) plane.rgb[px * 3 + c] = ok ? v[c] : 0.0f;
    }
  return plane;
}

}  // namespace brdfmix
