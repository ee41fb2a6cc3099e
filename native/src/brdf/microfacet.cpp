#include "brdfmix/brdf/microfacet.h"

#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/fresnel.h"

namespace brdfmix {
namespace {

constexpr double kPi = 3.14159265358979323846;

void check_alpha(double alpha) {
  if (!(alpha > 0) || !std::isfinite(alpha))
    throw InvalidArgument("GGX alpha must be a finite number > 0 (alpha = roughness^2), got " + std::to_string(alpha));
}

}  // namespace

double ggx_d(double alpha, double cos_h) {
  if (cos_h <= 0) return 0;
  const double a2 = alpha * alpha;
  const double t = cos_h * cos_h * (a2 - 1) + 1;
  return a2 / (kPi * t * t);
}

double smith_lambda(double alpha, double cos_theta) {
  if (cos_theta <= 0) return HUGE_VAL;
  if (cos_theta >= 1) return 0;
  const double c2 = cos_theta * cos_theta;
  const double tan2 = (1 - c2) / c2;
  return 0.5 * (std::sqrt(1 + alpha * alpha * tan2) - 1);
}

double smith_g1(double alpha, double cos_theta) {
  if (cos_theta <= 0) return 0;
  return 1 / (1 + smith_lambda(alpha, cos_theta));
}

double smith_g2_height_correlated(double alpha, double cos_i, double cos_o) {
  if (cos_i <= 0 || cos_o <= 0) return 0;
  return 1 / (1 + smith_lambda(alpha, cos_i) + smith_lambda(alpha, cos_o));
}

double smith_g2_separable(double alpha, double cos_i, double cos_o) {
  return smith_g1(alpha, cos_i) * smith_g1(alpha, cos_o);
}

double ggx_lobe(double alpha, const double wi[3], const double wo[3], double* cos_d) {
  const double ci = wi[2], co = wo[2];
  if (ci <= 0 || co <= 0) return 0;
  double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  const double cos_h = h[2] / len;
  const double cd = (wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len;
  if (cos_d) *cos_d = cd;
  return ggx_d(alpha, cos_h) * smith_g2_height_correlated(alpha, ci, co) / (4 * ci * co);
}

GgxConductorBrdf::GgxConductorBrdf(double alpha, const Rgb& n, const Rgb& k) : alpha_(alpha), n_(n), k_(k) {
  check_alpha(alpha);
  for (int c = 0; c < 3; ++c)
    if (!(n[c] > 0) || !(k[c] >= 0))
      throw InvalidArgument("conductor index must have n > 0 and k >= 0 in every channel (channel " +
                            std::to_string(c) + ": n = " + std::to_string(n[c]) + ", k = " + std::to_string(k[c]) +
                            ")");
}

bool GgxConductorBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  double cos_d = 1;
  const double lobe = ggx_lobe(alpha_, wi, wo, &cos_d);
  for (int c = 0; c < 3; ++c) rgb[c] = lobe * fresnel_conductor(cos_d, n_[c], k_[c]);
  return true;
}

GgxDielectricBrdf::GgxDielectricBrdf(double alpha, double eta) : alpha_(alpha), eta_(eta) {
  check_alpha(alpha);
  if (!(eta > 1) || !std::isfinite(eta))
    throw InvalidArgument("dielectric index must be a finite number > 1, got " + std::to_string(eta));
}

bool GgxDielectricBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  double cos_d = 1;
  const double v = ggx_lobe(alpha_, wi, wo, &cos_d) * fresnel_dielectric(cos_d, eta_);
  rgb[0] = rgb[1] = rgb[2] = v;
  return true;
}

}  // namespace brdfmix
