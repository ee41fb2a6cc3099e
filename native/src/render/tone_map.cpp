#include "brdfmix/render/tone_map.h"

#include <algorithm>
#include <cmath>

namespace brdfmix {

double srgb_oetf(double linear) {
  if (!(linear > 0)) return 0;  // also NaN
  if (linear >= 1) return 1;
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
}

std::vector<float> tone_map_srgb(const float* linear, std::size_t n, float exposure) {
  const double scale = std::exp2(double(exposure));
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = float(srgb_oetf(double(linear[i]) * scale));
  return out;
}

Image tone_map_srgb(const Image& linear, float exposure) {
  Image out = linear;
  out.pixels = tone_map_srgb(linear.pixels.data(), linear.pixels.size(), exposure);
  if (linear.channels == 2 || linear.channels == 4) {
    const std::size_t a = std::size_t(linear.channels - 1);
    for (std::size_t i = a; i < out.pixels.size(); i += std::size_t(linear.channels)) out.pixels[i] = linear.pixels[i];
  }
  return out;
}

}  // namespace brdfmix
