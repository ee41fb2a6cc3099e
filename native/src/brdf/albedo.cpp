#include "brdfmix/brdf/albedo.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Gauss-Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
void gauss_legendre(int m, std::vector<double>& x, std::vector<double>& w) {
  x.assign(m, 0);
  w.assign(m, 0);
  for (int i = 0; i < m; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (m + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= m; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = m * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1 / ((1 - z * z) * dp * dp);  // = 2 / ((1 - z^2) P'^2) on [-1, 1], halved for [0, 1]
  }
}

}  // namespace

std::array<double, 3> directional_albedo(const BrdfEvaluator& brdf, double theta_o, int resolution) {
  if (!(theta_o >= 0) || !(theta_o < kPi / 2))
    throw InvalidArgument("directional_albedo: theta_o must be in [0, pi/2) radians, got " + std::to_string(theta_o));
  if (resolution < 8)
    throw InvalidArgument("directional_albedo: resolution must be >= 8, got " + std::to_string(resolution));

  // Panels in u: [0, 2^-12], then graded by factors of sqrt(2) up to 1/8 for sharp lobes at the
  // normal (a GGX lobe of width alpha peaks near u = sqrt(alpha / theta_max)), then uniform panels of
  // 1/32 so that kinks of the integrand (a lobe's horizon, a max() in a model) cost little accuracy.
  // At grazing views the integrand also changes fast next to u = 1 (wi's horizon), on a scale
  // ~cos(theta_o) / 6 in 1 - u (shadowing, a cos_i / (cos_i + cos_o) visibility), so the last panel
  // is refined geometrically toward 1 down to cos(theta_o) / 16.
  const double so = std::sin(theta_o), co = std::cos(theta_o);
  std::vector<double> edges = {0.0};
  for (int e = 24; e >= 6; --e) edges.push_back(std::pow(2.0, -0.5 * e));
  for (int j = 5; j <= 31; ++j) edges.push_back(j / 32.0);
  for (double d = 1.0 / 64; d >= co / 16 && d > 1e-9; d *= 0.5) edges.push_back(1 - d);
  edges.push_back(1.0);
  const int m = std::max(3, resolution / 16);
  std::vector<double> gx, gw;
  gauss_legendre(m, gx, gw);
  std::vector<double> us, uw;
  for (std::size_t p = 0; p + 1 < edges.size(); ++p) {
    const double a = edges[p], b = edges[p + 1];
    for (int i = 0; i < m; ++i) {
      us.push_back(a + (b - a) * gx[i]);
      uw.push_back((b - a) * gw[i]);
    }
  }

  const double wo[3] = {so, 0, co};

  // Azimuths: theta_max(phi) turns from its forward to its backward value within |phi - pi/2| ~
  // cos(theta_o) / sin(theta_o) (and likewise at 3 pi / 2), nearly a step at grazing views. Each
  // quarter [0, pi/2], ... has 8 uniform panels, and the one touching pi/2 or 3 pi/2 is refined
  // geometrically down to that width, so grazing views cost only a few more panels.
  const int m_phi = std::max(2, resolution / 16);
  std::vector<double> px, pw;
  gauss_legendre(m_phi, px, pw);
  std::vector<double> dist = {kPi / 2};  // distances from the quarter's pi/2 end, decreasing
  for (int j = 7; j >= 1; --j) dist.push_back(j * kPi / 16);
  const double width = co / std::max(so, 1e-300);
  for (double d = kPi / 32; d > 0.25 * width && d > 1e-9; d *= 0.5) dist.push_back(d);
  dist.push_back(0.0);
  std::vector<double> phis, phi_w;
  for (int q = 0; q < 4; ++q)
    for (std::size_t p = 0; p + 1 < dist.size(); ++p)
      for (int i = 0; i < m_phi; ++i) {
        // quarter q spans [q pi/2, (q + 1) pi/2]; quarters 0 and 2 end at the critical azimuth.
        const double x = dist[p] + (dist[p + 1] - dist[p]) * px[i];  // distance from the critical end
        const double phi = (q % 2 == 0) ? (q + 1) * kPi / 2 - x : q * kPi / 2 + x;
        phis.push_back(phi);
        phi_w.push_back((dist[p] - dist[p + 1]) * pw[i]);
      }

  double acc[3] = {0, 0, 0};
  for (std::size_t j = 0; j < phis.size(); ++j) {
    const double phi = phis[j];
    const double cp = std::cos(phi), sp = std::sin(phi);
    const double theta_max = 0.5 * (std::atan2(so * cp, co) + kPi / 2);
    double row[3] = {0, 0, 0};
    for (std::size_t i = 0; i < us.size(); ++i) {
      const double u = us[i];
      const double th = theta_max * u * u;
      const double dth_du = 2 * theta_max * u;
      const double st = std::sin(th), ct = std::cos(th);
      const double h[3] = {st * cp, st * sp, ct};
      const double oh = wo[0] * h[0] + wo[2] * h[2];
      const double wi[3] = {2 * oh * h[0] - wo[0], 2 * oh * h[1] - wo[1], 2 * oh * h[2] - wo[2]};
      if (wi[2] <= 0 || oh <= 0) continue;  // only at the domain boundary (rounding)
      double f[3];
      if (!brdf.eval(wi, wo, f)) continue;
      const double weight = uw[i] * dth_du * st * 4 * oh * wi[2];  // dwh = sin th dth dphi
      for (int c = 0; c < 3; ++c) row[c] += weight * f[c];
    }
    for (int c = 0; c < 3; ++c) acc[c] += row[c] * phi_w[j];
  }
  return {acc[0], acc[1], acc[2]};
}

double max_directional_albedo(const BrdfEvaluator& brdf, int n_angles, int resolution) {
  if (n_angles < 2)
    throw InvalidArgument("max_directional_albedo: n_angles must be >= 2, got " + std::to_string(n_angles));
  std::vector<double> per_angle(std::size_t(n_angles) + 1, 0.0);
  parallel_for(
      per_angle.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t j = begin; j < end; ++j) {
          const double theta = j < std::size_t(n_angles) ? double(j) / n_angles * (kPi / 2) : 89.9 / 180 * kPi;
          for (double a : directional_albedo(brdf, theta, resolution)) per_angle[j] = std::max(per_angle[j], a);
        }
      },
      1);
  double best = 0;
  for (double a : per_angle) best = std::max(best, a);
  return best;
}

}  // namespace brdfmix
