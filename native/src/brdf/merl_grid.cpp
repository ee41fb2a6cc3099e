#include "brdfmix/brdf/merl_grid.h"

#include <algorithm>
#include <cmath>

namespace brdfmix {
namespace merl {
namespace {

// Right-handed rotations about the z (normal) and y (binormal) axes, as in MERL's reader.
void rotate_z(const double v[3], double angle, double out[3]) {
  const double c = std::cos(angle), s = std::sin(angle);
  out[0] = c * v[0] - s * v[1];
  out[1] = s * v[0] + c * v[1];
  out[2] = v[2];
}
void rotate_y(const double v[3], double angle, double out[3]) {
  const double c = std::cos(angle), s = std::sin(angle);
  out[0] = c * v[0] + s * v[2];
  out[1] = v[1];
  out[2] = -s * v[0] + c * v[2];
}

}  // namespace

HalfDiff half_diff_from_directions(const double wi[3], const double wo[3]) {
  double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  HalfDiff r{};
  if (len <= 0) {  // opposite directions: no half vector; report a grazing configuration
    r.theta_h = 0;
    r.theta_d = kPi / 2;
    return r;
  }
  for (double& x : h) x /= len;
  r.theta_h = std::acos(std::clamp(h[2], -1.0, 1.0));
  r.phi_h = std::atan2(h[1], h[0]);
  double tmp[3], d[3];
  rotate_z(wi, -r.phi_h, tmp);
  rotate_y(tmp, -r.theta_h, d);
  r.theta_d = std::acos(std::clamp(d[2], -1.0, 1.0));
  r.phi_d = std::atan2(d[1], d[0]);
  return r;
}

void directions_from_half_diff(double theta_h, double phi_h, double theta_d, double phi_d, double wi[3], double wo[3]) {
  const double st = std::sin(theta_d), ct = std::cos(theta_d);
  const double d_in[3] = {st * std::cos(phi_d), st * std::sin(phi_d), ct};
  const double d_out[3] = {-d_in[0], -d_in[1], ct};
  double tmp[3];
  rotate_y(d_in, theta_h, tmp);
  rotate_z(tmp, phi_h, wi);
  rotate_y(d_out, theta_h, tmp);
  rotate_z(tmp, phi_h, wo);
}

}  // namespace merl
}  // namespace brdfmix
