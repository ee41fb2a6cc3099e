#include "brdfmix/brdf/fresnel.h"

#include <algorithm>
#include <cmath>

namespace brdfmix {

void fresnel_dielectric_polarized(double cos_i, double eta, double& rs, double& rp) {
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  const double sin2_t = (1 - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1) {  // total internal reflection
    rs = rp = 1;
    return;
  }
  const double cos_t = std::sqrt(1 - sin2_t);
  const double s = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const double p = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  rs = s * s;
  rp = p * p;
}

double fresnel_dielectric(double cos_i, double eta) {
  double rs, rp;
  fresnel_dielectric_polarized(cos_i, eta, rs, rp);
  return 0.5 * (rs + rp);
}

double fresnel_conductor(double cos_i, double n, double k) {
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  const double cos2 = cos_i * cos_i, sin2 = 1 - cos2;
  const double t0 = n * n - k * k - sin2;
  const double a2b2 = std::sqrt(t0 * t0 + 4 * n * n * k * k);    // |eta^2 - sin^2|
  const double a = std::sqrt(std::max(0.0, 0.5 * (a2b2 + t0)));  // Re sqrt(eta^2 - sin^2)
  const double t1 = a2b2 + cos2, t2 = 2 * a * cos_i;
  const double rs = (t1 - t2) / (t1 + t2);
  const double t3 = cos2 * a2b2 + sin2 * sin2, t4 = t2 * sin2;
  const double rp = rs * (t3 - t4) / (t3 + t4);
  return 0.5 * (rs + rp);
}

}  // namespace brdfmix
