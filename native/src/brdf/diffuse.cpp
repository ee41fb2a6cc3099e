#include "brdfmix/brdf/diffuse.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/albedo.h"

namespace brdfmix {
namespace {
constexpr double kInvPi = 0.31830988618379067154;

// max(0, cos dphi) sin(alpha) tan(beta) = max(0, wi_xy . wo_xy) / max(cos_i, cos_o): no trigonometry.
double oren_nayar_term(double a, double b, const double wi[3], const double wo[3]) {
  const double dot_xy = wi[0] * wo[0] + wi[1] * wo[1];
  return a + b * std::max(0.0, dot_xy) / std::max(wi[2], wo[2]);
}

// The unnormalised white model, measured once per sigma to find the normalisation.
struct WhiteOrenNayar : BrdfEvaluator {
  double a, b;
  WhiteOrenNayar(double a_, double b_) : a(a_), b(b_) {}
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    if (wi[2] <= 0 || wo[2] <= 0) return false;
    rgb[0] = rgb[1] = rgb[2] = kInvPi * oren_nayar_term(a, b, wi, wo);
    return true;
  }
};
}  // namespace

void check_unit_rgb(const Rgb& c, const char* what) {
  for (int i = 0; i < 3; ++i)
    if (!(c[i] >= 0 && c[i] <= 1))
      throw InvalidArgument(std::string(what) + " must be in [0, 1] in every channel (channel " + std::to_string(i) +
                            " is " + std::to_string(c[i]) + ")");
}

LambertBrdf::LambertBrdf(const Rgb& rho) : rho_(rho) { check_unit_rgb(rho, "Lambert albedo"); }

bool LambertBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  for (int c = 0; c < 3; ++c) rgb[c] = rho_[c] * kInvPi;
  return true;
}

OrenNayarBrdf::OrenNayarBrdf(const Rgb& rho, double sigma) : rho_(rho) {
  check_unit_rgb(rho, "Oren-Nayar albedo");
  if (!(sigma >= 0) || !std::isfinite(sigma))
    throw InvalidArgument("Oren-Nayar sigma must be a finite angle >= 0 (radians), got " + std::to_string(sigma));
  const double s2 = sigma * sigma;
  a_ = 1 - 0.5 * s2 / (s2 + 0.33);
  b_ = 0.45 * s2 / (s2 + 0.09);
  if (b_ > 0) scale_ = std::min(1.0, 0.998 / max_directional_albedo(WhiteOrenNayar{a_, b_}, 45, 32));
}

bool OrenNayarBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  const double ci = wi[2], co = wo[2];
  if (ci <= 0 || co <= 0) return false;
  const double term = oren_nayar_term(a_, b_, wi, wo);
  for (int c = 0; c < 3; ++c) rgb[c] = scale_ * rho_[c] * kInvPi * term;
  return true;
}

}  // namespace brdfmix
