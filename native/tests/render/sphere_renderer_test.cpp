// The reference sphere renderer against closed forms: Lambert under directional lights, the white
// furnace (uniform environment) on Lambert and on a sharp normalised lobe, a tabulated Lambert
// table, the sky light set as a quadrature of its own radiance, coverage, determinism, bad input.
#include "brdfmix/render/sphere_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/tabular_evaluator.h"
#include "brdfmix/render/tone_map.h"
#include "test_util.h"

namespace {

using brdfmix::DirectionalLight;
using brdfmix::EnvironmentKind;
using brdfmix::SphereRenderOptions;
constexpr double kPi = 3.14159265358979323846;

class Lambert : public brdfmix::BrdfEvaluator {
 public:
  explicit Lambert(std::array<double, 3> rho) : rho_(rho) {}
  bool eval(const double[3], const double[3], double rgb[3]) const override {
    for (int c = 0; c < 3; ++c) rgb[c] = rho_[c] / kPi;
    return true;
  }

 private:
  std::array<double, 3> rho_;
};

// Normalised Blinn-Phong lobe divided so that its directional albedo is the NDF's projected
// area inside the upper hemisphere: f = D(h) cos(theta_h) / (4 (wo.h) cos(theta_i)),
// with D = (e + 2) / (2 pi) cos^e(theta_h). Then  integral f cos(theta_i) d wi = integral D cos d h = 1
// whenever the lobe lies inside the hemisphere (true for e = 1000 and theta_o < 60 deg).
class SharpLobe : public brdfmix::BrdfEvaluator {
 public:
  explicit SharpLobe(double e) : e_(e) {}
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    double h[3];
    const double oh = brdfmix_test::half_vector(wi, wo, h);
    const double d = (e_ + 2) / (2 * kPi) * std::pow(h[2], e_);
    const double v = d * h[2] / (4 * oh * wi[2]);
    rgb[0] = rgb[1] = rgb[2] = v;
    return true;
  }

 private:
  double e_;
};

// Pixel centre -> world position on the image plane, as documented in sphere_renderer.h.
void pixel_xy(const brdfmix::SphereRender& r, int row, int col, double& x, double& y) {
  x = (col + 0.5 - 0.5 * r.image.width) * r.pixel_size;
  y = (0.5 * r.image.height - row - 0.5) * r.pixel_size;
}

TEST(SphereRenderer, LambertUnderOneLightIsClosedForm) {
  SphereRenderOptions o;
  o.width = 96;
  o.height = 64;  // non-square: the sphere fits the shorter side
  const double l[3] = {0.3, 0.5, 0.81};
  o.lights = {{{l[0], l[1], l[2]}, {2.0, 1.5, 0.75}}};
  const std::array<double, 3> rho = {0.8, 0.5, 0.2};
  const auto r = brdfmix::render_sphere(Lambert(rho), o);
  ASSERT_EQ(r.image.channels, 4);
  EXPECT_NEAR(r.pixel_size, 2 * 1.02 / 64, 1e-15);
  const double ll = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
  int lit = 0;
  for (int row = 0; row < o.height; ++row)
    for (int col = 0; col < o.width; ++col) {
      double x, y;
      pixel_xy(r, row, col, x, y);
      const float* px = &r.image.pixels[(std::size_t(row) * o.width + col) * 4];
      const bool inside = x * x + y * y < 1;
      ASSERT_EQ(r.mask[std::size_t(row) * o.width + col], inside ? 1 : 0);
      ASSERT_EQ(px[3], inside ? 1.0f : 0.0f);
      double ndotl = 0;
      if (inside) ndotl = std::max(0.0, (x * l[0] + y * l[1] + std::sqrt(1 - x * x - y * y) * l[2]) / ll);
      for (int c = 0; c < 3; ++c) {
        const double expected = rho[c] / kPi * o.lights[0].irradiance[c] * ndotl;
        ASSERT_NEAR(px[c], expected, 1e-6 * expected + 1e-30) << row << "," << col;
      }
      lit += ndotl > 0;
    }
  EXPECT_GT(lit, 1000);
  EXPECT_EQ(r.invalid_evaluations, 0u);
}

TEST(SphereRenderer, WhiteFurnaceLambertGivesAlbedo) {
  SphereRenderOptions o;
  o.width = o.height = 64;
  o.environment = EnvironmentKind::Constant;
  o.environment_radiance = {1.0, 2.0, 0.5};
  o.env_samples = 1024;
  const std::array<double, 3> rho = {0.7, 0.4, 0.9};
  const auto r = brdfmix::render_sphere(Lambert(rho), o);
  EXPECT_EQ(r.env_samples_used, 2 * 22 * 22);  // n = floor(sqrt(1024 / 2))
  double worst = 0;
  for (std::size_t p = 0; p < r.mask.size(); ++p) {
    if (!r.mask[p]) continue;
    for (int c = 0; c < 3; ++c) {
      const double expected = rho[c] * o.environment_radiance[c];
      worst = std::max(worst, std::fabs(r.image.pixels[p * 4 + c] / expected - 1));
    }
  }
  // Measured: 0.10% worst over the sphere with 968 nodes (the kink where wi meets the horizon);
  // the stated bound is 0.5%.
  EXPECT_LT(worst, 5e-3);
  RecordProperty("worst_relative_error", std::to_string(worst));
}

class SharpLobeFurnace : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(SharpLobeFurnace, GivesOne) {
  // Lobes of about 1.8 and 0.6 degrees (exponents 1000, 10000): a stratified grid over wi would
  // miss them; the half-vector grid resolves them. Measured worst errors 1e-5 and 1e-4.
  const double exponent = GetParam().first, bound = GetParam().second;
  SphereRenderOptions o;
  o.width = o.height = 48;
  o.environment = EnvironmentKind::Constant;
  o.env_samples = 1024;
  const auto r = brdfmix::render_sphere(SharpLobe(exponent), o);
  double worst = 0;
  int n = 0;
  for (int row = 0; row < o.height; ++row)
    for (int col = 0; col < o.width; ++col) {
      double x, y;
      pixel_xy(r, row, col, x, y);
      if (x * x + y * y > std::pow(std::sin(60 * kPi / 180), 2)) continue;  // theta_o < 60 deg
      worst = std::max(worst, std::fabs(r.image.pixels[(std::size_t(row) * o.width + col) * 4] - 1.0));
      ++n;
    }
  EXPECT_GT(n, 1000);
  EXPECT_LT(worst, bound) << "exponent " << exponent;
  RecordProperty("worst_error", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(SphereRenderer, SharpLobeFurnace,
                         ::testing::Values(std::make_pair(1000.0, 1e-4), std::make_pair(10000.0, 1e-3)));

// An isotropic glossy BRDF with view-dependent albedo: Lambert + Schlick-Fresnel Blinn-Phong.
class Glossy : public brdfmix::BrdfEvaluator {
 public:
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    double h[3];
    const double oh = brdfmix_test::half_vector(wi, wo, h);
    const double fresnel = 0.04 + 0.96 * std::pow(1 - oh, 5);
    const double spec = fresnel * (300 + 2) / (2 * kPi) * std::pow(h[2], 300) / (4 * oh * std::max(wi[2], wo[2]));
    const double diffuse[3] = {0.5, 0.3, 0.1};
    for (int c = 0; c < 3; ++c) rgb[c] = diffuse[c] / kPi + spec;
    return true;
  }
};

// The isotropic shortcut (albedo at 256 theta_o nodes, interpolated) is as accurate as the
// per-pixel quadrature: both against a per-pixel reference with 16x the nodes. Measured worst
// relative errors (theta_o < 80 deg): per-pixel 0.11%, shortcut 0.13%; interpolation alone 6e-5.
TEST(SphereRenderer, AlbedoNodesMatchPerPixelQuadrature) {
  SphereRenderOptions o;
  o.width = o.height = 32;
  o.environment = EnvironmentKind::Constant;
  o.lights = {{{0.2, 0.9, 0.4}, {1, 1, 1}}};
  const Glossy f;
  o.env_samples = 16384;
  const auto reference = brdfmix::render_sphere(f, o);
  o.env_samples = 1024;
  const auto per_pixel = brdfmix::render_sphere(f, o);
  o.env_albedo_nodes = 256;
  const auto fast = brdfmix::render_sphere(f, o);
  double worst_fast = 0, worst_pixel = 0;
  for (int row = 0; row < o.height; ++row)
    for (int col = 0; col < o.width; ++col) {
      double x, y;
      pixel_xy(reference, row, col, x, y);
      if (x * x + y * y > std::pow(std::sin(80 * kPi / 180), 2)) continue;  // theta_o < 80 deg
      const std::size_t p = (std::size_t(row) * o.width + col) * 4;
      for (int c = 0; c < 3; ++c) {
        const double ref = reference.image.pixels[p + c];
        worst_fast = std::max(worst_fast, std::fabs(fast.image.pixels[p + c] / ref - 1));
        worst_pixel = std::max(worst_pixel, std::fabs(per_pixel.image.pixels[p + c] / ref - 1));
      }
    }
  EXPECT_LT(worst_fast, 2e-3);
  EXPECT_LT(worst_pixel, 2e-3);
  EXPECT_LT(fast.evaluations, per_pixel.evaluations / 2);
  RecordProperty("worst_relative_error_nodes", std::to_string(worst_fast));
  RecordProperty("worst_relative_error_per_pixel", std::to_string(worst_pixel));
}

std::shared_ptr<brdfmix::TabularBrdf> lambert_table(const std::array<double, 3>& rho) {
  auto t = std::make_shared<brdfmix::TabularBrdf>();
  for (int c = 0; c < 3; ++c)
    std::fill(t->values.begin() + std::ptrdiff_t(c * brdfmix::merl::kSamples),
              t->values.begin() + std::ptrdiff_t((c + 1) * brdfmix::merl::kSamples), float(rho[c] / kPi));
  return t;
}

TEST(SphereRenderer, TabulatedLambertMatchesAnalytic) {
  const std::array<double, 3> rho = {0.6, 0.3, 0.45};
  SphereRenderOptions o;
  o.width = o.height = 80;
  o.lights = {{{0.2, 0.9, 0.4}, {1, 1, 1}}, {{-0.7, 0.1, 0.7}, {0.5, 2, 1}}, {{0, 0, 1}, {0.3, 0.3, 0.3}}};
  o.environment = EnvironmentKind::Constant;
  o.env_samples = 256;
  const brdfmix::TabularEvaluator tab(lambert_table(rho));
  const auto a = brdfmix::render_sphere(Lambert(rho), o);
  const auto b = brdfmix::render_sphere(tab, o);
  ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
  for (std::size_t i = 0; i < a.image.pixels.size(); ++i)
    ASSERT_NEAR(b.image.pixels[i], a.image.pixels[i], 1e-6 * std::fabs(a.image.pixels[i]) + 1e-12) << i;
  EXPECT_EQ(b.invalid_evaluations, 0u);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(SphereRenderer, InvalidSamplesContributeZeroAndAreCounted) {
  auto t = lambert_table({0.5, 0.5, 0.5});
  std::fill(t->valid.begin(), t->valid.end(), uint8_t(0));
  SphereRenderOptions o;
  o.width = o.height = 32;
  o.lights = {{{0, 0, 1}, {1, 1, 1}}};
  const auto r = brdfmix::render_sphere(brdfmix::TabularEvaluator(t), o);
  EXPECT_GT(r.evaluations, 500u);
  EXPECT_EQ(r.invalid_evaluations, r.evaluations);
  for (std::size_t p = 0; p < r.mask.size(); ++p)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(r.image.pixels[p * 4 + c], 0.0f);
}

TEST(SphereRenderer, DeterministicAcrossRuns) {
  SphereRenderOptions o;
  o.width = o.height = 40;
  o.lights = {{{0.2, 0.9, 0.4}, {1, 1, 1}}};
  o.environment = EnvironmentKind::Constant;
  o.env_samples = 64;
  o.supersampling = 2;
  const SharpLobe f(50);
  const auto a = brdfmix::render_sphere(f, o), b = brdfmix::render_sphere(f, o);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  EXPECT_EQ(a.mask, b.mask);
}

TEST(SphereRenderer, SupersampledCoverageIsDiskArea) {
  SphereRenderOptions o;
  o.width = o.height = 50;
  o.supersampling = 8;
  const auto r = brdfmix::render_sphere(Lambert({1, 1, 1}), o);
  double area = 0;
  for (std::size_t p = 0; p < r.mask.size(); ++p) area += r.image.pixels[p * 4 + 3];
  area *= r.pixel_size * r.pixel_size;
  EXPECT_NEAR(area, kPi, 2e-3);  // unit disk; the error of 8 x 8 point sampling of the rim
}

TEST(SkyLights, QuadratureOfItsOwnRadiance) {
  const auto sky = brdfmix::sky_lights();
  ASSERT_EQ(sky.size(), std::size_t(brdfmix::kSkyDirections + 1));
  const double horizon[3] = {0.60, 0.57, 0.54}, zenith[3] = {0.25, 0.40, 0.80};
  // Irradiance on an upward surface from the sky (no sun): 2 pi * integral_0^1 L(y) y dy.
  double up[3] = {0, 0, 0};
  for (int i = 0; i < brdfmix::kSkyDirections; ++i) {
    const auto& d = sky[i].direction;
    EXPECT_NEAR(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0, 1e-12);
    EXPECT_GT(d[1], 0.0);
    for (int c = 0; c < 3; ++c) up[c] += sky[i].irradiance[c] * d[1];
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(up[c], 2 * kPi * (horizon[c] / 6 + zenith[c] / 3), 2e-3 * up[c]);
  EXPECT_NEAR(sky.back().irradiance[0], 3.0, 0);
}

TEST(SkyLights, SkyEnvironmentEqualsItsLights) {
  SphereRenderOptions a, b;
  a.width = b.width = a.height = b.height = 24;
  a.environment = EnvironmentKind::Sky;
  b.lights = brdfmix::sky_lights();
  const SharpLobe f(20);
  EXPECT_EQ(brdfmix::render_sphere(f, a).image.pixels, brdfmix::render_sphere(f, b).image.pixels);
}

// The dome's formula written out again from its documentation (sphere_renderer.h), for a world
// direction d of unit length.
std::array<double, 3> dome_formula(const double d[3]) {
  const auto& p = brdfmix::sky_dome();
  const double gl = std::sqrt(p.glow_direction[0] * p.glow_direction[0] + p.glow_direction[1] * p.glow_direction[1] +
                              p.glow_direction[2] * p.glow_direction[2]);
  const double cg = (d[0] * p.glow_direction[0] + d[1] * p.glow_direction[1] + d[2] * p.glow_direction[2]) / gl;
  const double yp = d[1] > 0 ? d[1] : 0;
  double fade = 1 + p.ground_fade_rate * (d[1] < 0 ? d[1] : 0);
  fade = fade < 0 ? 0 : (fade > 1 ? 1 : fade);
  std::array<double, 3> L;
  for (int c = 0; c < 3; ++c)
    L[c] = ((1 - yp) * p.horizon[c] + yp * p.zenith[c]) * fade +
           p.glow_radiance[c] * std::pow(cg > 0 ? cg : 0, p.glow_exponent);
  return L;
}

TEST(SkyDome, RadianceIsItsDocumentedFormula) {
  const auto& p = brdfmix::sky_dome();
  const double up[3] = {0, 1, 0}, side[3] = {1, 0, 0};
  const auto z = brdfmix::sky_dome_radiance({0, 3, 0});  // not normalised on purpose
  const auto h = brdfmix::sky_dome_radiance({1, 0, 0});
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(z[c], dome_formula(up)[c], 1e-14);
    EXPECT_NEAR(h[c], dome_formula(side)[c], 1e-14);
  }
  // Zenith: the zenith colour plus the glow at the sun's elevation; a continuous fade below the
  // horizon, black from asin(1 / rate) down.
  const double cg = 0.7 / std::sqrt(0.5 * 0.5 + 0.7 * 0.7 + 0.5 * 0.5);
  EXPECT_NEAR(z[0], p.zenith[0] + p.glow_radiance[0] * std::pow(cg, p.glow_exponent), 1e-12);
  const double y = -0.1, r = std::sqrt(1 - y * y);
  const auto below = brdfmix::sky_dome_radiance({-r, y, 0});  // away from the glow
  EXPECT_NEAR(below[1], p.horizon[1] * (1 + p.ground_fade_rate * y), 1e-12);
  const auto ground = brdfmix::sky_dome_radiance({0, -1, 0});
  EXPECT_EQ(ground[0] + ground[1] + ground[2], 0.0);
  const auto glow = brdfmix::sky_dome_radiance(p.glow_direction);
  EXPECT_GT(glow[0], p.glow_radiance[0]);  // glow peak on top of the sky
}

// Brute force, independent of the renderer's half-vector grid: the integral over a fine
// latitude-longitude grid of world directions of f(wi, wo) cos(theta_i) L(wi) at the surface point
// with normal n, the view (0, 0, 1), in an arbitrary frame around n (the lobes are isotropic).
std::array<double, 3> brute_force_dome(const brdfmix::BrdfEvaluator& f, const double n[3], int n_theta) {
  double t[3] = {1, 0, 0};
  const double tn = t[0] * n[0];
  for (int k = 0; k < 3; ++k) t[k] -= tn * n[k];
  const double tl = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  for (double& x : t) x /= tl;
  const double b[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
  const double v[3] = {0, 0, 1};
  const double wo[3] = {v[0] * t[0] + v[1] * t[1] + v[2] * t[2], v[0] * b[0] + v[1] * b[1] + v[2] * b[2],
                        v[0] * n[0] + v[1] * n[1] + v[2] * n[2]};
  std::array<double, 3> acc{0, 0, 0};
  const int n_phi = 2 * n_theta;
  const double dth = kPi / n_theta, dph = 2 * kPi / n_phi;
  double rgb[3];
  for (int i = 0; i < n_theta; ++i) {
    const double th = (i + 0.5) * dth;
    for (int j = 0; j < n_phi; ++j) {
      const double ph = (j + 0.5) * dph;
      const double d[3] = {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
      const double wi[3] = {d[0] * t[0] + d[1] * t[1] + d[2] * t[2], d[0] * b[0] + d[1] * b[1] + d[2] * b[2],
                            d[0] * n[0] + d[1] * n[1] + d[2] * n[2]};
      if (wi[2] <= 0) continue;
      f.eval(wi, wo, rgb);
      const auto L = dome_formula(d);
      const double w = wi[2] * std::sin(th) * dth * dph;
      for (int c = 0; c < 3; ++c) acc[c] += rgb[c] * L[c] * w;
    }
  }
  return acc;
}

TEST(SkyDome, RenderMatchesBruteForceIntegral) {
  SphereRenderOptions o;
  o.width = o.height = 32;
  o.environment = EnvironmentKind::SkyDome;
  o.env_samples = 4096;
  const Lambert lambert({0.7, 0.4, 0.9});
  const SharpLobe lobe(200);
  const auto rl = brdfmix::render_sphere(lambert, o);
  const auto rs = brdfmix::render_sphere(lobe, o);
  EXPECT_EQ(rl.invalid_evaluations, 0u);
  // Pixels across the sphere: centre, towards the glow (upper right), the lower rim whose mirror
  // directions look at the fading ground, the left limb.
  const int pixels[][2] = {{16, 16}, {8, 22}, {17, 16}, {16, 3}, {5, 10}};
  double worst_lambert = 0, worst_lobe = 0;
  for (const auto& rc : pixels) {
    double x, y;
    pixel_xy(rl, rc[0], rc[1], x, y);
    ASSERT_LT(x * x + y * y, 1);
    const double n[3] = {x, y, std::sqrt(1 - x * x - y * y)};
    const auto el = brute_force_dome(lambert, n, 720);
    const auto es = brute_force_dome(lobe, n, 1800);
    const std::size_t p = std::size_t(rc[0]) * o.width + rc[1];
    for (int c = 0; c < 3; ++c) {
      worst_lambert = std::max(worst_lambert, std::fabs(rl.image.pixels[p * 4 + c] / el[c] - 1));
      worst_lobe = std::max(worst_lobe, std::fabs(rs.image.pixels[p * 4 + c] / es[c] - 1));
    }
  }
  // Measured with 4050 nodes: Lambert 0.41% (at the limb, where the hemisphere's horizon cuts the
  // fading ground; 0.11% with 16200 nodes), lobe 1e-5 (smooth on the half-vector grid).
  EXPECT_LT(worst_lambert, 6e-3);
  EXPECT_LT(worst_lobe, 1e-4);
  RecordProperty("worst_lambert", std::to_string(worst_lambert));
  RecordProperty("worst_lobe", std::to_string(worst_lobe));
  std::printf("dome vs brute force: lambert %.2e lobe %.2e\n", worst_lambert, worst_lobe);
}

template <typename F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    FAIL() << "expected InvalidArgument mentioning '" << needle << "'";
  } catch (const brdfmix::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SphereRenderer, BadInputThrowsInvalidArgument) {
  const Lambert f({1, 1, 1});
  SphereRenderOptions o;
  o.width = 0;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "image size");
  o = {};
  o.environment = EnvironmentKind::SkyDome;
  o.env_albedo_nodes = 64;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "env_albedo_nodes must be 0 with the sky dome");
  expect_invalid([&] { brdfmix::sky_dome_radiance({0, 0, 0}); }, "must be non-zero");
  o = {};
  o.margin = 1.5;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "margin");
  o = {};
  o.supersampling = 0;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "supersampling");
  o = {};
  o.lights = {{{0, 0, 0}, {1, 1, 1}}};
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "light 0 has direction");
  o = {};
  o.lights = {{{0, 0, 1}, {1, 1, 1}}, {{0, 0, 1}, {1, -1, 1}}};
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "light 1 has irradiance");
  o = {};
  o.environment = EnvironmentKind::Constant;
  o.env_samples = 4;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "env_samples");
  o.env_samples = 64;
  o.env_albedo_nodes = -1;
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "env_albedo_nodes");
  o.env_albedo_nodes = 0;
  o.environment_radiance = {1, std::nan(""), 1};
  expect_invalid([&] { brdfmix::render_sphere(f, o); }, "environment radiance");
}

TEST(TabularEvaluator, RejectsWrongTable) {
  expect_invalid([] { brdfmix::TabularEvaluator e(nullptr); }, "null");
  auto t = std::make_shared<brdfmix::TabularBrdf>();
  t->values.resize(10);
  expect_invalid([&] { brdfmix::TabularEvaluator e(t); }, "4374000");
}

}  // namespace

namespace {

TEST(SphereRenderer, WritesExrAndTonemappedPng) {
  SphereRenderOptions o;
  o.width = 40;
  o.height = 30;
  o.lights = {{{0.3, 0.5, 0.81}, {2.0, 1.5, 0.75}}};
  const auto r = brdfmix::render_sphere(Lambert({0.8, 0.5, 0.2}), o);
  const std::string dir = ::testing::TempDir();
  brdfmix::write_image(dir + "/sphere_test.exr", r.image);
  const brdfmix::Image back = brdfmix::read_image(dir + "/sphere_test.exr");
  ASSERT_EQ(back.width, 40);
  ASSERT_EQ(back.height, 30);
  ASSERT_EQ(back.channels, 4);
  EXPECT_EQ(back.pixels, r.image.pixels);  // float EXR is lossless
  const brdfmix::Image png = brdfmix::tone_map_srgb(r.image, 0.0f);
  brdfmix::write_image(dir + "/sphere_test.png", png);
  const brdfmix::Image png_back = brdfmix::read_image(dir + "/sphere_test.png");
  ASSERT_EQ(png_back.pixels.size(), png.pixels.size());
  for (std::size_t i = 0; i < png.pixels.size(); ++i) ASSERT_NEAR(png_back.pixels[i], png.pixels[i], 0.5 / 255 + 1e-6);
}

}  // namespace
