#include "brdfmix/render/sphere_renderer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/merl_grid.h"

namespace brdfmix {
namespace {

constexpr double kPi = merl::kPi;

struct Vec3 {
  double x, y, z;
};
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

bool finite_non_negative(const std::array<double, 3>& v) {
  for (double x : v)
    if (!std::isfinite(x) || x < 0) return false;
  return true;
}

std::string triple(const std::array<double, 3>& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) + ")";
}

// A light with its direction normalised once.
struct PreparedLight {
  Vec3 dir;
  double e[3];
};

// One quadrature point of the half-vector grid: h in the local frame and the grid's density
// (per solid angle of h) there.
struct QuadPoint {
  Vec3 h;
  double pdf;
};

// The constant environment is integrated over the half vector h rather than over wi: a midpoint
// grid in (u, v) with theta_h = u^2 pi/2 (MERL's own theta_h warp, so the nodes are dense where
// measured specular peaks are) and phi_h = 2 pi v; wi = 2 (wo.h) h - wo, d wi = 4 (wo.h) d h.
// For a lobe around h = n the integrand is smooth on this grid at every view; for Lambert it is
// smooth up to the kink where wi meets the horizon. n_theta = 2 n_phi because the integrand of
// an isotropic lobe varies more along theta_h than along phi_h.
std::vector<QuadPoint> make_quadrature(int n_phi) {
  const int n_theta = 2 * n_phi;
  std::vector<QuadPoint> q;
  q.reserve(std::size_t(n_theta) * n_phi);
  for (int i = 0; i < n_theta; ++i) {
    const double u = (i + 0.5) / n_theta;
    const double th = u * u * (kPi / 2);
    const double st = std::sin(th), ct = std::cos(th);
    // |d omega_h / (du dv)| = sin(theta_h) * (pi u) * (2 pi)
    const double pdf = 1 / (st * kPi * u * 2 * kPi);
    for (int j = 0; j < n_phi; ++j) {
      const double phi = 2 * kPi * (j + 0.5) / n_phi;
      q.push_back({{st * std::cos(phi), st * std::sin(phi), ct}, pdf});
    }
  }
  return q;
}

// The environment integral at local view wo by the half-vector grid: each node carries
// f cos(theta_i) L(wi) * 4 (wo.h) / (M pdf_h). radiance(wi_local, L) gives the radiance arriving
// from the local direction wi (1 for the albedo).
template <class Radiance>
void env_quadrature(const BrdfEvaluator& brdf, const std::vector<QuadPoint>& quad, const double wo[3],
                    const Radiance& radiance, double acc[3], std::size_t& invalid, std::size_t& evals) {
  acc[0] = acc[1] = acc[2] = 0;
  const double inv_m = 1.0 / double(quad.size());
  const Vec3 o{wo[0], wo[1], wo[2]};
  double f[3], L[3];
  for (const auto& q : quad) {
    const double oh = dot(o, q.h);
    if (oh <= 0) continue;  // this h reflects wo to no direction
    const double wi[3] = {2 * oh * q.h.x - o.x, 2 * oh * q.h.y - o.y, 2 * oh * q.h.z - o.z};
    if (wi[2] <= 0) continue;
    radiance(wi, L);
    if (L[0] == 0 && L[1] == 0 && L[2] == 0) continue;  // black ground: no evaluation needed
    ++evals;
    if (!brdf.eval(wi, wo, f)) {
      ++invalid;
      continue;
    }
    const double w = wi[2] * 4 * oh * inv_m / q.pdf;
    for (int c = 0; c < 3; ++c) acc[c] += f[c] * w * L[c];
  }
}

void unit_radiance(const double*, double L[3]) { L[0] = L[1] = L[2] = 1; }

// sky_dome_radiance for a normalised direction, no checks (the per-node hot path).
void dome_radiance(const SkyDome& dome, const Vec3& glow_dir, const Vec3& d, double L[3]) {
  const double y_up = std::max(d.y, 0.0);
  const double fade = std::clamp(1 + dome.ground_fade_rate * std::min(d.y, 0.0), 0.0, 1.0);
  const double g = std::pow(std::max(dot(d, glow_dir), 0.0), dome.glow_exponent);
  for (int c = 0; c < 3; ++c)
    L[c] = ((1 - y_up) * dome.horizon[c] + y_up * dome.zenith[c]) * fade + dome.glow_radiance[c] * g;
}

Vec3 normalised(const std::array<double, 3>& v) {
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / len, v[1] / len, v[2] / len};
}

void validate(const SphereRenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384)
    throw InvalidArgument("render_sphere: image size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                          " is outside 1..16384 pixels per side");
  if (!(o.margin >= 0 && o.margin < 1))
    throw InvalidArgument("render_sphere: margin " + std::to_string(o.margin) + " must be in [0, 1)");
  if (o.supersampling < 1 || o.supersampling > 16)
    throw InvalidArgument("render_sphere: supersampling " + std::to_string(o.supersampling) +
                          " must be in 1..16 samples per pixel axis");
  for (std::size_t i = 0; i < o.lights.size(); ++i) {
    const auto& d = o.lights[i].direction;
    const double len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (!std::isfinite(len2) || len2 <= 0)
      throw InvalidArgument("render_sphere: light " + std::to_string(i) + " has direction " + triple(d) +
                            "; give a non-zero finite direction towards the light");
    if (!finite_non_negative(o.lights[i].irradiance))
      throw InvalidArgument("render_sphere: light " + std::to_string(i) + " has irradiance " +
                            triple(o.lights[i].irradiance) + "; irradiance must be finite and >= 0");
  }
  if (o.environment == EnvironmentKind::SkyDome && o.env_albedo_nodes != 0)
    throw InvalidArgument(
        "render_sphere: env_albedo_nodes must be 0 with the sky dome: its image depends on "
        "the normal, not on theta_o alone");
  if (o.environment == EnvironmentKind::Constant || o.environment == EnvironmentKind::SkyDome) {
    if (o.environment == EnvironmentKind::Constant && !finite_non_negative(o.environment_radiance))
      throw InvalidArgument("render_sphere: environment radiance " + triple(o.environment_radiance) +
                            " must be finite and >= 0");
    if (o.env_albedo_nodes < 0 || o.env_albedo_nodes > 65536)
      throw InvalidArgument("render_sphere: env_albedo_nodes " + std::to_string(o.env_albedo_nodes) +
                            " must be 0 (integrate at every pixel) or up to 65536 theta_o nodes");
    if (o.env_samples < 16 || o.env_samples > (1 << 22))
      throw InvalidArgument("render_sphere: env_samples " + std::to_string(o.env_samples) +
                            " must be in 16..4194304 for an environment");
  }
}

}  // namespace

std::vector<DirectionalLight> sky_lights() {
  std::vector<DirectionalLight> out;
  out.reserve(kSkyDirections + 1);
  const double golden = kPi * (3 - std::sqrt(5.0));
  const double solid_angle = 2 * kPi / kSkyDirections;
  const double horizon[3] = {0.60, 0.57, 0.54}, zenith[3] = {0.25, 0.40, 0.80};
  for (int i = 0; i < kSkyDirections; ++i) {
    // Uniform in y = sin(elevation) gives equal solid angles on the hemisphere.
    const double y = 1 - (i + 0.5) / kSkyDirections;
    const double r = std::sqrt(std::max(0.0, 1 - y * y));
    const double phi = golden * i;
    DirectionalLight l;
    l.direction = {r * std::cos(phi), y, r * std::sin(phi)};
    for (int c = 0; c < 3; ++c) l.irradiance[c] = ((1 - y) * horizon[c] + y * zenith[c]) * solid_angle;
    out.push_back(l);
  }
  DirectionalLight sun;
  const double len = std::sqrt(0.5 * 0.5 + 0.7 * 0.7 + 0.5 * 0.5);
  sun.direction = {0.5 / len, 0.7 / len, 0.5 / len};
  sun.irradiance = {3.0, 2.85, 2.6};
  out.push_back(sun);
  return out;
}

const SkyDome& sky_dome() {
  static const SkyDome dome;
  return dome;
}

std::array<double, 3> sky_dome_radiance(const std::array<double, 3>& direction) {
  const double len2 = direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2];
  if (!std::isfinite(len2) || len2 <= 0)
    throw InvalidArgument("sky_dome_radiance: direction " + triple(direction) + " must be non-zero and finite");
  double L[3];
  dome_radiance(sky_dome(), normalised(sky_dome().glow_direction), normalised(direction), L);
  return {L[0], L[1], L[2]};
}

SphereRender render_sphere(const BrdfEvaluator& brdf, const SphereRenderOptions& options) {
  validate(options);
  const int W = options.width, H = options.height, S = options.supersampling;

  std::vector<PreparedLight> lights;
  std::vector<DirectionalLight> all = options.lights;
  if (options.environment == EnvironmentKind::Sky) {
    const auto sky = sky_lights();
    all.insert(all.end(), sky.begin(), sky.end());
  }
  for (const auto& l : all) {
    const double len =
        std::sqrt(l.direction[0] * l.direction[0] + l.direction[1] * l.direction[1] + l.direction[2] * l.direction[2]);
    lights.push_back({{l.direction[0] / len, l.direction[1] / len, l.direction[2] / len},
                      {l.irradiance[0], l.irradiance[1], l.irradiance[2]}});
  }
  const bool dome = options.environment == EnvironmentKind::SkyDome;
  const bool env = options.environment == EnvironmentKind::Constant || dome;
  const Vec3 glow_dir = normalised(sky_dome().glow_direction);
  const std::vector<QuadPoint> quad =
      env ? make_quadrature(std::max(2, int(std::sqrt(options.env_samples / 2.0)))) : std::vector<QuadPoint>{};
  const double* L = options.environment_radiance.data();

  // Isotropic shortcut: with a constant environment the image depends on theta_o only, so the
  // albedo is integrated once per theta_o node (midpoints of [0, pi/2]) and interpolated.
  const int n_albedo = env ? options.env_albedo_nodes : 0;
  std::vector<double> albedo(std::size_t(n_albedo) * 3, 0.0);
  std::vector<std::size_t> albedo_invalid(n_albedo, 0), albedo_evals(n_albedo, 0);
  parallel_for(
      std::size_t(n_albedo),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          const double th = (k + 0.5) / n_albedo * (kPi / 2);
          const double wo[3] = {std::sin(th), 0, std::cos(th)};
          env_quadrature(brdf, quad, wo, unit_radiance, &albedo[3 * k], albedo_invalid[k], albedo_evals[k]);
        }
      },
      1);

  SphereRender out;
  out.pixel_size = 2 * (1 + options.margin) / std::min(W, H);
  out.env_samples_used = int(quad.size());
  out.image.width = W;
  out.image.height = H;
  out.image.channels = 4;
  out.image.pixels.assign(std::size_t(W) * H * 4, 0.0f);
  out.mask.assign(std::size_t(W) * H, 0);
  std::vector<std::size_t> invalid_rows(H, 0), eval_rows(H, 0);
  const double ps = out.pixel_size;

  // Shades one surface point (normal n, world) into rgb; counts evaluations into the row's counters.
  auto shade = [&](const Vec3& n, double rgb[3], std::size_t& invalid, std::size_t& evals) {
    // Tangent from world up; n is never +-y on a visible point (that needs n.z = 0).
    Vec3 t{-n.y * n.x, 1 - n.y * n.y, -n.y * n.z};
    const double tl = std::sqrt(dot(t, t));
    t = {t.x / tl, t.y / tl, t.z / tl};
    const Vec3 b{n.y * t.z - n.z * t.y, n.z * t.x - n.x * t.z, n.x * t.y - n.y * t.x};
    const double wo[3] = {t.z, b.z, n.z};  // world view (0, 0, 1) in the local frame
    rgb[0] = rgb[1] = rgb[2] = 0;
    double f[3];
    for (const auto& l : lights) {
      const double wi[3] = {dot(l.dir, t), dot(l.dir, b), dot(l.dir, n)};
      if (wi[2] <= 0) continue;
      ++evals;
      if (!brdf.eval(wi, wo, f)) {
        ++invalid;
        continue;
      }
      for (int c = 0; c < 3; ++c) rgb[c] += f[c] * wi[2] * l.e[c];
    }
    if (!env) return;
    double acc[3];
    if (dome) {  // local wi -> world, then the dome's radiance; the ground is black below the fade
      const auto world_radiance = [&](const double* wi, double Lw[3]) {
        const Vec3 d{wi[0] * t.x + wi[1] * b.x + wi[2] * n.x, wi[0] * t.y + wi[1] * b.y + wi[2] * n.y,
                     wi[0] * t.z + wi[1] * b.z + wi[2] * n.z};
        dome_radiance(sky_dome(), glow_dir, d, Lw);
      };
      env_quadrature(brdf, quad, wo, world_radiance, acc, invalid, evals);
      for (int c = 0; c < 3; ++c) rgb[c] += acc[c];
      return;
    }
    if (albedo.empty()) {
      env_quadrature(brdf, quad, wo, unit_radiance, acc, invalid, evals);
    } else {  // isotropic shortcut: interpolate the albedo table in theta_o
      const double x = std::acos(std::clamp(n.z, -1.0, 1.0)) / (kPi / 2) * n_albedo - 0.5;
      const int k0 = std::clamp(int(std::floor(x)), 0, n_albedo - 1), k1 = std::min(k0 + 1, n_albedo - 1);
      const double fr = std::clamp(x - k0, 0.0, 1.0);
      for (int c = 0; c < 3; ++c) acc[c] = (1 - fr) * albedo[3 * k0 + c] + fr * albedo[3 * k1 + c];
    }
    for (int c = 0; c < 3; ++c) rgb[c] += acc[c] * L[c];
  };

  parallel_for(
      std::size_t(H),
      [&](std::size_t row_begin, std::size_t row_end) {
        for (std::size_t row = row_begin; row < row_end; ++row) {
          std::size_t invalid = 0, evals = 0;
          for (int col = 0; col < W; ++col) {
            double sum[3] = {0, 0, 0};
            int covered = 0;
            for (int sy = 0; sy < S; ++sy)
              for (int sx = 0; sx < S; ++sx) {
                const double x = (col + (sx + 0.5) / S - 0.5 * W) * ps;
                const double y = (0.5 * H - double(row) - (sy + 0.5) / S) * ps;
                const double r2 = x * x + y * y;
                if (r2 >= 1) continue;
                ++covered;
                double rgb[3];
                shade({x, y, std::sqrt(1 - r2)}, rgb, invalid, evals);
                for (int c = 0; c < 3; ++c) sum[c] += rgb[c];
              }
            const std::size_t p = row * W + col;
            const double inv = 1.0 / (S * S);
            float* px = &out.image.pixels[p * 4];
            for (int c = 0; c < 3; ++c) px[c] = float(sum[c] * inv);
            px[3] = float(covered * inv);
            const double xc = (col + 0.5 - 0.5 * W) * ps, yc = (0.5 * H - double(row) - 0.5) * ps;
            out.mask[p] = xc * xc + yc * yc < 1 ? 1 : 0;
          }
          invalid_rows[row] = invalid;
          eval_rows[row] = evals;
        }
      },
      1);
  for (int r = 0; r < H; ++r) {
    out.invalid_evaluations += invalid_rows[r];
    out.evaluations += eval_rows[r];
  }
  for (int k = 0; k < n_albedo; ++k) {
    out.invalid_evaluations += albedo_invalid[k];
    out.evaluations += albedo_evals[k];
  }
  return out;
}

}  // namespace brdfmix
