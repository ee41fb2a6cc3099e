#include "brdfmix/brdf/sheen.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/albedo.h"
#include "brdfmix/brdf/diffuse.h"

namespace brdfmix {
namespace {

constexpr double kPi = 3.14159265358979323846;

double sheen_lobe(double alpha, const double wi[3], const double wo[3]) {
  const double ci = wi[2], co = wo[2];
  double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  if (len <= 0) return 0;
  return charlie_d(alpha, h[2] / len) / (4 * (ci + co - ci * co));
}

struct WhiteSheen : BrdfEvaluator {
  double alpha;
  explicit WhiteSheen(double a) : alpha(a) {}
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    if (wi[2] <= 0 || wo[2] <= 0) return false;
    rgb[0] = rgb[1] = rgb[2] = sheen_lobe(alpha, wi, wo);
    return true;
  }
};

}  // namespace

double charlie_d(double alpha, double cos_h) {
  if (cos_h <= 0) return 0;
  const double sin2 = std::max(0.0, 1 - cos_h * cos_h);
  const double inv = 1 / alpha;
  return (2 + inv) * std::pow(sin2, 0.5 * inv) / (2 * kPi);
}

CharlieSheenBrdf::CharlieSheenBrdf(const Rgb& color, double alpha) : color_(color), alpha_(alpha) {
  check_unit_rgb(color, "sheen colour");
  if (!(alpha > 0 && alpha <= 1)) throw InvalidArgument("sheen alpha must be in (0, 1], got " + std::to_string(alpha));
  scale_ = std::min(1.0, 0.998 / max_directional_albedo(WhiteSheen(alpha), 45, 32));
}

bool CharlieSheenBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  const double v = scale_ * sheen_lobe(alpha_, wi, wo);
  for (int c = 0; c < 3; ++c) rgb[c] = color_[c] * v;
  return true;
}

RetroReflectionBrdf::RetroReflectionBrdf(const Rgb& color, double exponent) : color_(color), exponent_(exponent) {
  check_unit_rgb(color, "retro-reflection colour");
  if (!(exponent >= 1) || !std::isfinite(exponent))
    throw InvalidArgument("retro-reflection exponent must be a finite number >= 1, got " + std::to_string(exponent));
  norm_ = (exponent + 1) / (2 * kPi);
}

bool RetroReflectionBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  const double d = wi[0] * wo[0] + wi[1] * wo[1] + wi[2] * wo[2];
  const double v = d > 0 ? norm_ * std::pow(d, exponent_) : 0.0;
  for (int c = 0; c < 3; ++c) rgb[c] = color_[c] * v;
  return true;
}

}  // namespace brdfmix
