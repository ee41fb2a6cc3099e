#include "brdfmix/brdf/tabular_brdf.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace brdfmix {

std::size_t TabularBrdf::valid_count() const { return std::size_t(std::count(valid.begin(), valid.end(), uint8_t(1))); }

bool TabularBrdf::lookup(const double wi[3], const double wo[3], Lookup mode, float rgb[3]) const {
  const auto hd = merl::half_diff_from_directions(wi, wo);
  const double x = merl::theta_h_coord(hd.theta_h);
  const double y = merl::theta_d_coord(hd.theta_d);
  const double z = merl::phi_d_coord(hd.phi_d);
  if (mode == Lookup::MerlBin) {
    const int i = std::clamp(int(x), 0, merl::kThetaH - 1);
    const int j = std::clamp(int(y), 0, merl::kThetaD - 1);
    const int k = std::clamp(int(z), 0, merl::kPhiD - 1);
    const std::size_t s = merl::sample_index(i, j, k);
    if (!valid[s]) return false;
    for (int c = 0; c < 3; ++c) rgb[c] = at(c, s);
    return true;
  }
  // Trilinear between bin starts; theta bins clamp at the last bin, phi_d wraps (phi_d + pi == phi_d).
  const double xc = std::clamp(x, 0.0, double(merl::kThetaH - 1));
  const double yc = std::clamp(y, 0.0, double(merl::kThetaD - 1));
  const int i0 = std::min(int(xc), merl::kThetaH - 2), j0 = std::min(int(yc), merl::kThetaD - 2);
  const int k0 = std::min(int(z), merl::kPhiD - 1);
  const double fx = xc - i0, fy = yc - j0, fz = z - k0;
  double acc[3] = {0, 0, 0}, wsum = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        const double w = (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (c ? fz : 1 - fz);
        if (w <= 0) continue;
        const std::size_t s = merl::sample_index(i0 + a, j0 + b, (k0 + c) % merl::kPhiD);
        if (!valid[s]) continue;
        wsum += w;
        for (int ch = 0; ch < 3; ++ch) acc[ch] += w * at(ch, s);
      }
  if (wsum <= 0) return false;
  for (int ch = 0; ch < 3; ++ch) rgb[ch] = float(acc[ch] / wsum);
  return true;
}

}  // namespace brdfmix
